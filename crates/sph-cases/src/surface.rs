//! The free surface of a finished 3D run seen from above (`sph-cases surface`): the
//! time-mean elevation over a horizontal grid (`sph_analysis::surface`), written as
//! surface.csv and a top-view picture, and the cusp line of the first body's wave pattern
//! against Kelvin's 19.47 degrees, written as cusp.csv.

use crate::case::{BufferVelocityConfig, Case, KernelName, OpenKind};
use crate::sweep::{no_snapshot, visit_snapshots};
use crate::CaseError;
use sph_analysis::surface::{
    cusp_line, elevation_map, kelvin_angle_deg, CuspFit, CuspSearch, Grid, Levels, MeanMap,
};
use sph_core::{ParticleSet, Real};
use sph_io::scatter_field_plot;
use sph_kernels::{CubicSpline, QuinticSpline, WendlandC2};
use std::fmt::Write as _;
use std::path::Path;

/// What `sph-cases surface` was asked for; `None` takes the default each field names.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SurfaceOptions {
    /// Average the snapshots at or after this time, s.
    pub from: Real,
    /// ... and at or before this time, s (infinite: to the end).
    pub to: Real,
    /// Node spacing of the map, m (default the case's dp).
    pub spacing: Option<Real>,
    /// The speed U of eta g / U^2, m/s (default the case's force-coefficient speed, else the
    /// first inlet's uniform speed).
    pub speed: Option<Real>,
    /// The cusp stations X = x - x_bow in [cusp_from, cusp_to], m (default from half the
    /// first body's length behind its bow to the end of the map).
    pub cusp_from: Option<Real>,
    /// See `cusp_from`.
    pub cusp_to: Option<Real>,
    /// Lateral clearance of the cusp search from the track, m (default the body's half
    /// breadth and 3 dp).
    pub clearance: Option<Real>,
}

/// The map and its cusp line.
#[derive(Debug, Clone)]
pub struct SurfaceReport {
    /// The nodes.
    pub grid: Grid,
    /// Time-mean elevation above the still level at each node, m (NaN inside walls).
    pub eta: Vec<Real>,
    /// Snapshots with a value at each node.
    pub count: Vec<u32>,
    /// Snapshots averaged.
    pub snapshots: usize,
    /// The speed U of eta g / U^2, m/s.
    pub speed: Real,
    /// The still level, m.
    pub still: Real,
    /// |g|, m/s^2.
    pub g: Real,
    /// Where the cusp was looked for (none for a case without a body).
    pub search: Option<CuspSearch>,
    /// The cusp line (none without a body, or with fewer than three crests found).
    pub cusp: Option<CuspFit>,
    /// The case's symmetry plane (the picture shows the map and its image).
    pub mirror: Option<sph_core::SymmetryPlane>,
}

/// The speed of eta g / U^2: asked, the force coefficients', or the first inlet's.
pub(crate) fn speed_of(case: &Case, asked: Option<Real>) -> Result<Real, CaseError> {
    let inlet =
        case.geometry.open_boundaries.iter().find(|b| b.kind == OpenKind::Inlet).and_then(|b| {
            match &b.velocity {
                BufferVelocityConfig::Uniform(v) => Some(v.iter().map(|c| c * c).sum::<Real>().sqrt()),
                _ => None,
            }
        });
    let speed = asked.or(case.force_coefficients.map(|f| f.speed)).or(inlet).ok_or_else(|| {
        CaseError::invalid(
            "--speed",
            "none",
            "a speed U > 0 (the case has no force-coefficient speed and no uniform inlet)",
        )
    })?;
    if !(speed > 0.0 && speed.is_finite()) {
        return Err(CaseError::invalid("--speed", speed, "a finite speed > 0, m/s"));
    }
    Ok(speed)
}

/// The map's grid over the fluid blocks' horizontal extent.
fn grid_of(case: &Case, spacing: Option<Real>) -> Result<Grid, CaseError> {
    let spacing = spacing.unwrap_or(case.dp);
    if !(spacing > 0.0 && spacing.is_finite()) {
        return Err(CaseError::invalid("--spacing", spacing, "a finite spacing > 0, m"));
    }
    let (mut lo, mut hi) = ([Real::INFINITY; 2], [Real::NEG_INFINITY; 2]);
    for f in &case.geometry.fluid {
        for c in 0..2 {
            lo[c] = lo[c].min(f.min[c]);
            hi[c] = hi[c].max(f.max[c]);
        }
    }
    let grid = Grid::covering(lo, hi, spacing);
    if grid.is_empty() {
        return Err(CaseError::invalid("--spacing", spacing, "a spacing smaller than the fluid's extent"));
    }
    Ok(grid)
}

/// The cusp search around the first body: its bow (the upstream end of its bounds, on the
/// centre of its breadth) and the options' range and clearance.
fn search_of(case: &Case, grid: &Grid, o: &SurfaceOptions) -> Result<Option<CuspSearch>, CaseError> {
    if case.geometry.bodies.is_empty() {
        return Ok(None);
    }
    let (lo, hi) = case.body_solid(0)?.bounds();
    let apex = [lo[0], 0.5 * (lo[1] + hi[1])];
    let end = grid.node(grid.nx.saturating_sub(1), 0)[0] - apex[0];
    let search = CuspSearch {
        apex,
        from: o.cusp_from.unwrap_or(0.5 * (hi[0] - lo[0])),
        to: o.cusp_to.unwrap_or(end),
        clearance: o.clearance.unwrap_or(0.5 * (hi[1] - lo[1]) + 3.0 * case.dp),
    };
    if search.from >= search.to || search.from.is_nan() || search.to.is_nan() {
        return Err(CaseError::invalid(
            "--cusp-from",
            search.from,
            format!("a station before --cusp-to ({})", search.to),
        ));
    }
    Ok(Some(search))
}

/// The elevation map of one snapshot with the case's kernel.
fn map_of(case: &Case, p: &ParticleSet<3>, grid: &Grid, levels: &Levels) -> Vec<Real> {
    match case.kernel {
        KernelName::CubicSpline => elevation_map(p, &CubicSpline, grid, levels),
        KernelName::WendlandC2 => elevation_map(p, &WendlandC2, grid, levels),
        KernelName::QuinticSpline => elevation_map(p, &QuinticSpline, grid, levels),
    }
}

/// The time-mean surface of a finished 3D run over its snapshots in [from, to], and its cusp
/// line.
///
/// # Errors
/// A 2D case, a bad option (named), an unreadable snapshot, or no snapshot in the window.
pub fn surface_of_run(case: &Case, run_dir: &Path, o: &SurfaceOptions) -> Result<SurfaceReport, CaseError> {
    if case.dimension != 3 {
        return Err(CaseError::invalid("dimension", case.dimension, "3 (the surface map is of a 3D run)"));
    }
    let grid = grid_of(case, o.spacing)?;
    let speed = speed_of(case, o.speed)?;
    let search = search_of(case, &grid, o)?;
    let still = case.still_level();
    let levels = Levels {
        floor: case.geometry.tank_min[2],
        still,
        dp: case.dp,
        step: case.dp / 10.0,
        mirror: case.symmetry_plane(),
    };
    let mut mean = MeanMap::default();
    let (snapshots, times) = visit_snapshots::<3>(run_dir, o.from, o.to, |p| {
        mean.add(&map_of(case, p, &grid, &levels));
        Ok(())
    })?;
    if snapshots == 0 {
        return Err(no_snapshot(o.from, &times));
    }
    let (eta, count) = mean.mean();
    let count = count.to_vec();
    let cusp = search.as_ref().and_then(|s| cusp_line(&grid, &eta, s));
    let g = case.gravity.iter().map(|c| c * c).sum::<Real>().sqrt();
    let mirror = levels.mirror;
    Ok(SurfaceReport { grid, eta, count, snapshots, speed, still, g, search, cusp, mirror })
}

/// Writes surface.csv (x, y, eta_m, eta_g_over_U2, samples), cusp.csv (the stations, with
/// the crests' peaks marked) and surface.png (the top view, with the map's image across a
/// symmetry plane) into `dir`, each CSV after a `# comment` line, and returns a
/// markdown summary.
///
/// # Errors
/// A file that cannot be written.
pub fn write_surface(r: &SurfaceReport, dir: &Path, comment: &str) -> Result<String, CaseError> {
    let scale = r.g / (r.speed * r.speed);
    let mut text = format!("# {comment}\nx,y,eta_m,eta_g_over_U2,samples\n");
    let (mut points, mut values) = (Vec::with_capacity(r.grid.len()), Vec::with_capacity(r.grid.len()));
    for j in 0..r.grid.ny {
        for i in 0..r.grid.nx {
            let k = j * r.grid.nx + i;
            let [x, y] = r.grid.node(i, j);
            let _ = writeln!(text, "{x:.5},{y:.5},{:.6e},{:.5},{}", r.eta[k], r.eta[k] * scale, r.count[k]);
            points.push((x, y));
            values.push(r.eta[k] * scale);
            if let Some(plane) = r.mirror {
                let image = plane.reflect_point(sph_core::Vector::<3>::new(x, y, 0.0));
                points.push((image[0], image[1]));
                values.push(r.eta[k] * scale);
            }
        }
    }
    let path = dir.join("surface.csv");
    std::fs::write(&path, text).map_err(|e| CaseError::output(&path, e))?;
    let mut md = format!(
        "{} snapshots, {} x {} nodes at {} m; still level {} m; U = {} m/s\n",
        r.snapshots, r.grid.nx, r.grid.ny, r.grid.spacing, r.still, r.speed
    );
    // The colours span the 95th percentile of |eta| either way: the few nodes at the bow and
    // in the hull's shoulders would otherwise leave the waves one colour.
    let mut sizes: Vec<Real> = values.iter().filter(|v| v.is_finite()).map(|v| v.abs()).collect();
    sizes.sort_by(Real::total_cmp);
    let clip = sizes.get((0.95 * sizes.len() as Real) as usize).copied().unwrap_or(Real::INFINITY);
    let shown: Vec<Real> = values.iter().map(|v| v.clamp(-clip, clip)).collect();
    let cusp = match &r.cusp {
        Some(c) if !c.peaks.is_empty() => {
            format!("; crest peaks {:.1} deg (Kelvin {:.2})", c.peaks_angle_deg, kelvin_angle_deg())
        }
        Some(c) => format!("; crests {:.1} deg (Kelvin {:.2})", c.angle_deg, kelvin_angle_deg()),
        None => String::new(),
    };
    let title = format!("mean eta g/U^2, clipped at +-{clip:.3}{cusp}");
    scatter_field_plot(&dir.join("surface.png"), &title, &points, &shown, "eta g / U^2")?;
    if let (Some(s), Some(c)) = (&r.search, &r.cusp) {
        let mut text = format!("# {comment}\nX_m,Y_m,eta_m,crest_peak\n");
        for st in &c.stations {
            let peak = u8::from(c.peaks.contains(st));
            let _ = writeln!(text, "{:.5},{:.5},{:.6e},{peak}", st.0, st.1, st.2);
        }
        let path = dir.join("cusp.csv");
        std::fs::write(&path, text).map_err(|e| CaseError::output(&path, e))?;
        let _ = writeln!(
            md,
            "cusp line from the bow at ({:.4}, {:.4}) m, X in [{:.3}, {:.3}] m, clearance {:.3} m: {} stations; \
             through the bow {:.2} deg (Kelvin {:.2}), free fit {:.2} deg with offset {:.3} m; RMS about the line {:.3} m\n\
             crest peaks (X, Y, eta g/U^2): {}; the line through the bow and the peaks: {:.2} deg",
            s.apex[0],
            s.apex[1],
            s.from,
            s.to,
            s.clearance,
            c.stations.len(),
            c.angle_deg,
            kelvin_angle_deg(),
            c.free_angle_deg,
            c.free_offset,
            c.rms,
            c.peaks.iter().map(|p| format!("({:.3}, {:.3}, {:.4})", p.0, p.1, p.2 * scale)).collect::<Vec<_>>().join(", "),
            c.peaks_angle_deg
        );
    } else if r.search.is_some() {
        md.push_str("no cusp line: fewer than three crests beyond the clearance\n");
    }
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Wigley case's own start, written as a run's only snapshot: the still water reads
    /// eta = 0 within dp/10 (the gauge's accuracy) at every node outside the hull's waterline,
    /// beside the hull, the far wall and the symmetry plane too; the nodes more than dp inside
    /// the waterline are masked and none more than dp outside it (between, the lattice's hull
    /// decides; two nodes 2 mm inside the waterline are unmasked and read 0.24 dp high). The
    /// worst node in the water, 0.08 dp, is 4.5 mm off the hull's side near the stern, where
    /// the lattice's hull is a staircase that the beside-walls fraction takes out only
    /// approximately. A 2D case and bad options are refused by name.
    #[test]
    fn the_still_start_of_the_wigley_case_reads_flat_with_the_hull_masked() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases");
        let case = Case::from_file(&dir.join("wigley_fn025_3d.ron")).unwrap();
        let (solver, _) = crate::build::solver::<3>(&case).unwrap();
        let run = std::env::temp_dir().join(format!("naval-sph-surface-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&run);
        std::fs::create_dir_all(run.join("vtk")).unwrap();
        let mut pvd = sph_io::PvdSeries::new(&run, "particles").unwrap();
        sph_io::write_vtu(&run.join("vtk/p0.vtu"), &solver.own_particles(), 0.0).unwrap();
        pvd.add(0.0, "vtk/p0.vtu").unwrap();
        let o = SurfaceOptions { to: Real::INFINITY, ..SurfaceOptions::default() };
        let r = surface_of_run(&case, &run, &o).unwrap();
        assert_eq!((r.grid.nx, r.grid.ny, r.snapshots, r.still, r.speed), (150, 30, 1, 0.6, 1.238));
        let (length, beam, bow) = (2.5, 0.25, 1.25);
        let (mut worst, mut masked, mut worst_at) = (0.0 as Real, 0, [0.0; 2]);
        for j in 0..r.grid.ny {
            for i in 0..r.grid.nx {
                let [x, y] = r.grid.node(i, j);
                let xi = (2.0 * (x - bow) / length - 1.0).clamp(-1.0, 1.0);
                let half = 0.5 * beam * (1.0 - xi * xi);
                let eta = r.eta[j * r.grid.nx + i];
                if y < half - case.dp {
                    assert!(eta.is_nan(), "({x}, {y}) inside the hull: {eta}");
                }
                if y > half + case.dp {
                    assert!(eta.is_finite(), "({x}, {y}) outside the hull is masked");
                }
                if eta.is_nan() {
                    masked += 1;
                } else if y >= half && eta.abs() / case.dp > worst {
                    (worst, worst_at) = (eta.abs() / case.dp, [x, y]);
                } else if eta.abs() > 0.1 * case.dp {
                    eprintln!("({x:.3}, {y:.3}), {:.3} m inside the hull: {:.3} dp", half - y, eta / case.dp);
                }
            }
        }
        eprintln!("{masked} nodes masked; worst |eta| = {worst:.3} dp at {worst_at:?}");
        assert!(worst < 0.1, "worst {worst} dp");
        let md = write_surface(&r, &run, "test").unwrap();
        assert!(md.contains("150 x 30 nodes"), "{md}");
        let csv = std::fs::read_to_string(run.join("surface.csv")).unwrap();
        assert_eq!(csv.lines().count(), 2 + 150 * 30);
        assert!(run.join("surface.png").exists());
        for (bad, field) in [
            (SurfaceOptions { spacing: Some(0.0), ..o }, "--spacing"),
            (SurfaceOptions { speed: Some(Real::NAN), ..o }, "--speed"),
            (SurfaceOptions { cusp_from: Some(3.0), cusp_to: Some(1.0), ..o }, "--cusp-from"),
        ] {
            let e = surface_of_run(&case, &run, &bad).unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
        let flat = Case::from_file(&dir.join("dam_break_2d.ron")).unwrap();
        let e = surface_of_run(&flat, &run, &o).unwrap_err().to_string();
        assert!(e.contains("dimension") && e.contains('2'), "{e}");
        std::fs::remove_dir_all(&run).unwrap();
    }
}
