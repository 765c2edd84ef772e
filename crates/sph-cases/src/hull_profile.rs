//! The wave profile along a hull from a finished run's hull-side gauges (`sph-cases
//! profile`): the time-mean elevation at each gauge beside a wall, eta g / U^2 against
//! 2x/L (-1 at the bow), beside a measured profile with the RMS difference, written as
//! hull_profile.csv and hull_profile.png.

use crate::case::Case;
use crate::surface::speed_of;
use crate::CaseError;
use sph_analysis::fit::interpolate;
use sph_core::Real;
use sph_io::{line_plot, CsvTable, Series};
use std::fmt::Write as _;
use std::path::Path;

/// The profile, and its difference from a measured one.
#[derive(Debug, Clone, PartialEq)]
pub struct HullProfile {
    /// (2x/L, eta g / U^2) at each hull-side gauge, bow first.
    pub points: Vec<(Real, Real)>,
    /// The measured profile (2x/L, eta g / U^2), if one was given.
    pub reference: Vec<(Real, Real)>,
    /// RMS of the difference at the gauges inside the measured range (None without one).
    pub rms: Option<Real>,
    /// Rows of gauges.csv averaged.
    pub rows: usize,
}

/// The profile along the first body of `case` from `run_dir/gauges.csv`: its gauges with
/// `beside_walls`, each the mean of the rows with t in (from, to], less the still level (as
/// for `sph-cases surface`), in eta g / U^2 with U = `speed` (m/s; default as for the
/// surface), at 2x/L = 2 (x - x_mid) / L over the body's length.
/// With a `reference` file (columns 2x/L and eta g / U^2, the first two), the RMS difference
/// at the gauges, the measured profile linearly interpolated to each.
///
/// # Errors
/// No body, no hull-side gauge, a missing column or file, or no row in the window.
pub fn hull_profile(
    case: &Case,
    run_dir: &Path,
    window: (Real, Real),
    speed: Option<Real>,
    reference: Option<&Path>,
) -> Result<HullProfile, CaseError> {
    if case.geometry.bodies.is_empty() {
        return Err(CaseError::invalid(
            "geometry.bodies",
            "[]",
            "a body whose profile the hull-side gauges read",
        ));
    }
    let (lo, hi) = case.body_solid(0)?.bounds();
    let (mid, length) = (0.5 * (lo[0] + hi[0]), hi[0] - lo[0]);
    let gauges: Vec<_> = case.gauges.iter().filter(|g| g.beside_walls).collect();
    if gauges.is_empty() {
        return Err(CaseError::invalid(
            "gauges",
            "no gauge with beside_walls",
            "hull-side gauges (beside_walls: true)",
        ));
    }
    let speed = speed_of(case, speed)?;
    let still = case.still_level();
    let table = CsvTable::read(&run_dir.join("gauges.csv"))?;
    let t = table.column("t")?;
    let rows: Vec<&Vec<Real>> = table.rows.iter().filter(|r| r[t] > window.0 && r[t] <= window.1).collect();
    if rows.is_empty() {
        return Err(CaseError::invalid(
            "--from",
            window.0,
            format!("a window with rows in {}", table.path.display()),
        ));
    }
    let scale = case.gravity.iter().map(|c| c * c).sum::<Real>().sqrt() / (speed * speed);
    let floor = case.geometry.tank_min[case.dimension - 1];
    let mut points = Vec::with_capacity(gauges.len());
    for g in gauges {
        let c = table.column(&g.name)?;
        let level = rows.iter().map(|r| r[c]).sum::<Real>() / rows.len() as Real;
        points.push((2.0 * (g.position[0] - mid) / length, (floor + level - still) * scale));
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (reference, rms) = match reference {
        Some(path) => {
            let measured = CsvTable::read(path)?.pairs();
            let d: Vec<Real> =
                points.iter().filter_map(|p| interpolate(&measured, p.0).map(|m| p.1 - m)).collect();
            let rms =
                (!d.is_empty()).then(|| (d.iter().map(|v| v * v).sum::<Real>() / d.len() as Real).sqrt());
            (measured, rms)
        }
        None => (Vec::new(), None),
    };
    Ok(HullProfile { points, reference, rms, rows: rows.len() })
}

/// Writes hull_profile.csv (`# comment` lines, then `x_2x_over_L,eta_g_over_U2`) and
/// hull_profile.png (the profile beside the measured one) into `dir`; returns a one-line
/// summary.
///
/// # Errors
/// A file that cannot be written.
pub fn write_hull_profile(p: &HullProfile, dir: &Path, comment: &str) -> Result<String, CaseError> {
    let rms = p
        .rms
        .map_or("no measured profile".to_string(), |r| format!("RMS difference from the measured {r:.3}"));
    let mut text = format!("# {comment}\n# {rms}\nx_2x_over_L,eta_g_over_U2\n");
    for (x, e) in &p.points {
        let _ = writeln!(text, "{x:.4},{e:.4}");
    }
    let path = dir.join("hull_profile.csv");
    std::fs::write(&path, text).map_err(|e| CaseError::output(&path, e))?;
    let mut series = vec![Series::line("SPH", p.points.clone())];
    if !p.reference.is_empty() {
        series.push(Series::markers("measured", p.reference.clone()));
    }
    let title = format!("wave profile along the hull; {rms}");
    line_plot(&dir.join("hull_profile.png"), &title, "2x/L (bow -1)", "eta g / U^2", &series)?;
    Ok(format!("{} hull-side gauges over {} rows; {rms}", p.points.len(), p.rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A gauges.csv made by hand for the Wigley case, each hull-side gauge at the still level
    /// plus a known eta(2x/L): the profile returns it, at the gauges' own 2x/L (the bow -1, the
    /// stern +1), and the RMS difference from a reference 0.05 above it is 0.05; rows outside
    /// the window are left out. A 5% wrong speed moves the profile by 10%.
    #[test]
    fn the_profile_of_known_levels_comes_back() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases");
        let case = Case::from_file(&dir.join("wigley_fn025_3d.ron")).unwrap();
        let run = std::env::temp_dir().join(format!("naval-sph-profile-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&run);
        std::fs::create_dir_all(&run).unwrap();
        let (u, g): (Real, Real) = (1.238, 9.81);
        let eta = |s: Real| 0.3 * (3.0 * s).sin() * u * u / g;
        let mut text = String::from("t");
        for gauge in &case.gauges {
            text.push(',');
            text.push_str(&gauge.name);
        }
        text.push('\n');
        for (t, extra) in [(0.5, 1.0), (1.0, 0.0), (1.5, 0.0)] {
            let _ = write!(text, "{t}");
            for gauge in &case.gauges {
                let s = 2.0 * (gauge.position[0] - 2.5) / 2.5;
                let _ = write!(text, ",{}", 0.6 + eta(s) + extra);
            }
            text.push('\n');
        }
        std::fs::write(run.join("gauges.csv"), text).unwrap();
        let reference = run.join("measured.csv");
        let mut m = String::from("# a reference\nx,eta\n");
        for k in -10..=10 {
            let s = k as Real / 10.0;
            let _ = writeln!(m, "{s},{}", eta(s) * g / (u * u) + 0.05);
        }
        std::fs::write(&reference, m).unwrap();
        let p = hull_profile(&case, &run, (0.75, 1.5), None, Some(&reference)).unwrap();
        assert_eq!((p.points.len(), p.rows), (21, 2));
        assert!((p.points[0].0 + 1.0).abs() < 1e-9 && (p.points[20].0 - 1.0).abs() < 1e-9, "{:?}", p.points);
        for &(s, e) in &p.points {
            assert!((e - 0.3 * (3.0 * s).sin()).abs() < 1e-9, "{s}: {e}");
        }
        assert!((p.rms.unwrap() - 0.05).abs() < 1e-9, "{:?}", p.rms);
        let fast = hull_profile(&case, &run, (0.75, 1.5), Some(1.05 * u), None).unwrap();
        assert!((fast.points[3].1 / p.points[3].1 - 1.0 / 1.1025).abs() < 1e-9);
        assert!(fast.rms.is_none());
        let summary = write_hull_profile(&p, &run, "test").unwrap();
        assert!(summary.contains("0.050"), "{summary}");
        let back = CsvTable::read(&run.join("hull_profile.csv")).unwrap();
        assert_eq!(back.header, ["x_2x_over_L", "eta_g_over_U2"]);
        assert_eq!(back.rows.len(), 21);
        assert!(run.join("hull_profile.png").exists());
        let e = hull_profile(&case, &run, (5.0, 6.0), None, None).unwrap_err().to_string();
        assert!(e.contains("--from"), "{e}");
        std::fs::remove_dir_all(&run).unwrap();
    }
}
