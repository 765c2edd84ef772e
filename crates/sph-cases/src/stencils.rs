//! The stencil table of docs/refinement.md: for every kernel and pattern, the published
//! checks and the stencil a refined run uses, from `sph_refine::optimise`.

use sph_core::Real;
use sph_kernels::{CubicSpline, Kernel, QuinticSpline, WendlandC2};
use sph_refine::optimise::{
    admissible_centre_weight, best_alpha_equal_masses, field_error, lattice_error, level_stencil,
    optimal_centre_weight, Split,
};
use sph_refine::{Pattern, Stencil};
use std::fmt::Write;

/// Kitsionas & Whitworth (2002): children of h_c = h / 13^(1/3) at spacing 1.5 h_c, equal
/// masses (METHODS.md section 5).
fn kitsionas_whitworth() -> Stencil {
    let alpha = 13.0_f64.powf(-1.0 / 3.0);
    Stencil::equal_masses(Pattern::KitsionasWhitworth, 1.5 * alpha, alpha)
}

fn rows<const D: usize, K: Kernel<D>>(kernel: K, h_over_dp: Real, out: &mut String) {
    for pattern in Pattern::ALL.into_iter().filter(|p| p.dimension() == D) {
        let (alpha04, e_alpha04) = best_alpha_equal_masses::<D, K>(kernel, pattern, 0.4);
        let lc = optimal_centre_weight::<D, K>(kernel, pattern, 0.4, 0.9);
        let lc_ok = admissible_centre_weight::<D, K>(kernel, pattern, 0.4, 0.9);
        let published = Stencil { pattern, eps: 0.4, alpha: 0.9, lambda_centre: lc_ok };
        let e_pub = field_error::<D, K>(kernel, &published);
        let (level, inside) = level_stencil::<D, K>(kernel, pattern, h_over_dp);
        let lone = lattice_error::<D, K>(kernel, &level, h_over_dp, Split::One);
        let lc_text = match (pattern.has_centre(), lc == lc_ok) {
            (false, _) => "-".to_string(),
            (true, true) => format!("{lc:.6}"),
            (true, false) => format!("{lc:.6} (clamped to {lc_ok:.0})"),
        };
        let _ = writeln!(
            out,
            "| {}D | {} | {} | {lc_text} | {:.2e} | {alpha04:.3} | {:.2e} | {:.4} | {:.4} | {:.4} | {:.2e} | {:+.2} |",
            D,
            K::NAME,
            pattern.name(),
            e_pub,
            e_alpha04,
            level.eps,
            level.eps * h_over_dp,
            level.alpha,
            inside.rms,
            100.0 * lone.daughter_max,
        );
        if pattern == Pattern::KitsionasWhitworth {
            let kw = kitsionas_whitworth();
            let _ = writeln!(
                out,
                "| {}D | {} | KW as published | - | {:.2e} | - | - | {:.4} | {:.4} | {:.4} | {:.2e} | {:+.2} |",
                D,
                K::NAME,
                field_error::<D, K>(kernel, &kw),
                kw.eps,
                kw.eps * h_over_dp,
                kw.alpha,
                lattice_error::<D, K>(kernel, &kw, h_over_dp, Split::All).rms,
                100.0 * lattice_error::<D, K>(kernel, &kw, h_over_dp, Split::One).daughter_max,
            );
        }
    }
}

/// The table as markdown, for h/dp = `h_over_dp`.
pub fn table(h_over_dp: Real) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "| D | kernel | pattern | best lambda_c at (0.4, 0.9) | E there, lambda_c >= 0 | best alpha at eps 0.4, equal masses | E there | \
         level eps | eps h/dp | level alpha | lattice RMS, all split | lone split, worst daughter % |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    rows::<2, _>(CubicSpline, h_over_dp, &mut out);
    rows::<2, _>(WendlandC2, h_over_dp, &mut out);
    rows::<2, _>(QuinticSpline, h_over_dp, &mut out);
    rows::<3, _>(CubicSpline, h_over_dp, &mut out);
    rows::<3, _>(WendlandC2, h_over_dp, &mut out);
    rows::<3, _>(QuinticSpline, h_over_dp, &mut out);
    out
}
