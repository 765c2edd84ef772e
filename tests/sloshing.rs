//! Linear sloshing (cases/sloshing_2d.ron): the first mode of a 2D tank, released from rest,
//! rings at the frequency of linear theory, omega_1^2 = g k tanh(k h), k = pi / L; the level
//! gauges that measure it see the water column under them (the fluid-fraction probe of
//! sph_analysis::gauge).

mod common;

use sph_cases::run::run_case;
use sph_io::CsvTable;

/// omega_1 sqrt(L / g) of linear theory at h / L, from the reference table (its rows are
/// exact values of the formula; h / L must be one of them).
fn omega1(h_over_l: f64) -> f64 {
    let t = CsvTable::read(&common::root().join("tests/data/analytical_sloshing_linear_frequencies.csv"))
        .unwrap();
    let (ch, cw) = (t.column("h_over_L").unwrap(), t.column("omega1_sqrt_L_over_g").unwrap());
    let row = t.rows.iter().find(|r| (r[ch] - h_over_l).abs() < 1e-9).expect("a tabulated h/L");
    row[cw]
}

/// The period of a signal (t, y) from its zero crossings about its mean after `from`: twice
/// the mean spacing of the crossings, s; and how many crossings it used.
fn period(series: &[(f64, f64)], from: f64) -> (f64, usize) {
    let s: Vec<(f64, f64)> = series.iter().copied().filter(|p| p.0 >= from).collect();
    let mean = s.iter().map(|p| p.1).sum::<f64>() / s.len() as f64;
    let mut crossings = Vec::new();
    for w in s.windows(2) {
        let (a, b) = ((w[0].0, w[0].1 - mean), (w[1].0, w[1].1 - mean));
        if (a.1 < 0.0) != (b.1 < 0.0) {
            crossings.push(a.0 + (b.0 - a.0) * a.1 / (a.1 - b.1));
        }
    }
    let n = crossings.len();
    (2.0 * (crossings[n - 1] - crossings[0]) / (n - 1) as f64, n)
}

/// The bound, 2%: at dp = L / 100 the walls' and the floor's position is known to about dp/2
/// (the first fluid row sits dp/2 from them; a gap of that size changes L and h by about 1%
/// and 1.7%), which moves omega_1 by up to about 1%; the wave's own nonlinearity (k a = 0.016)
/// moves it by less than 0.1%, the fluid's compressibility (c0 = 10 sqrt(g h)) by less. A
/// wrong g, depth or tank length by 5% moves omega_1 by 2.5% or more.
#[test]
fn the_first_mode_rings_at_the_linear_frequency() {
    let case = common::case("sloshing_2d.ron");
    let opts = common::options("sloshing");
    run_case(&case, &common::root().join("cases"), &opts).unwrap();
    let gauges = CsvTable::read(&opts.out_dir.join("gauges.csv")).unwrap();
    let (t, left, right) =
        (gauges.values("t").unwrap(), gauges.values("left").unwrap(), gauges.values("right").unwrap());
    let (l, h, g) = (1.0, 0.3, 9.81);
    let t1 = 2.0 * std::f64::consts::PI / (omega1(h / l) * (g / l).sqrt());
    let series: Vec<(f64, f64)> = t.iter().copied().zip(left.iter().copied()).collect();
    let (measured, crossings) = period(&series, 0.0);
    let error = measured / t1 - 1.0;
    eprintln!(
        "sloshing: period {measured:.4} s from {crossings} crossings, linear theory {t1:.4} s ({:+.2}%)",
        100.0 * error
    );
    assert!(crossings >= 6, "{crossings} zero crossings");
    assert!(error.abs() < 0.02, "period {measured} s against {t1} s ({:+.2}%)", 100.0 * error);
    // The gauges see the standing wave: the two ends move in opposition, each starting from
    // its crest or trough (eta = +-a cos(0.05 pi) = +-4.94 mm about h), within dp/10.
    let (a, dp) = (0.005 * (0.05 * std::f64::consts::PI).cos(), case.dp);
    assert!(
        (left[0] - (h + a)).abs() < 0.1 * dp && (right[0] - (h - a)).abs() < 0.1 * dp,
        "{} {}",
        left[0],
        right[0]
    );
    let anti = left.iter().zip(&right).filter(|(l, r)| (*l - h) * (*r - h) < 0.0).count();
    assert!(anti as f64 > 0.9 * left.len() as f64, "the ends move in opposition {anti} of {}", left.len());
}
