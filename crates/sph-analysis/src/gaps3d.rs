//! The boundary-layer artefact around a 3D body, measured as [`crate::gaps`] measures it in
//! 2D: the gap ratio G = (<d1> - dp/2) / h, d1 being, for each sample point of the body's
//! submerged surface, the signed distance from the surface of the fluid particle nearest to the
//! point; and the effective thickness t_eff / t = 1 + 2 G h / t, with t the body's smallest
//! extent (a sphere's diameter, a hull's beam).
//!
//! The sample points are the surface points nearest to the nodes of a lattice of spacing dp/2
//! that lie within dp/4 of the surface, so about one per (dp/2)^2 of surface for any
//! [`Shape3`]. Points above `level - 2h` (the meniscus), within dp of the floor (where a body
//! rests on it) or beyond a symmetry plane are left out. They are binned by the way the surface faces: the underside
//! (outward normal n_z < -1/3), the sides, and the top (n_z > 1/3).

use crate::gaps::{cells, nearest_fluid, BinGap, BodyGaps, Resolution, SurfaceGap};
use crate::AnalysisError;
use sph_core::{ParticleSet, Real, SymmetryPlane, Vector};
use sph_geometry::Shape3;

/// The bins of a 3D body's surface.
pub const FACING: [&str; 3] = ["underside", "sides", "top"];

/// Where the fluid of a snapshot is: the still level and the floor, m, and the symmetry
/// plane, beyond which the body's surface is not sampled (its water there is the image of the
/// water here).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Water {
    /// The still level, m.
    pub level: Real,
    /// The floor, m.
    pub floor: Real,
    /// The case's symmetry plane.
    pub mirror: Option<SymmetryPlane>,
}

/// The sample points of the surface of `shape` at about `spacing` (m), each with its bin of
/// [`FACING`].
pub fn surface_samples(shape: &dyn Shape3, spacing: Real) -> Vec<(Vector<3>, usize)> {
    let (lo, hi) = shape.bounds();
    let n = |c: usize| ((hi[c] - lo[c]) / spacing).ceil() as i64 + 2;
    let mut out = Vec::new();
    for i in -1..n(0) {
        for j in -1..n(1) {
            for k in -1..n(2) {
                let x = lo + Vector::<3>::new(i as Real, j as Real, k as Real) * spacing;
                let d = shape.signed_distance(&x);
                if d.abs() >= 0.5 * spacing || d.abs() < 1e-9 * spacing {
                    continue;
                }
                let c = shape.closest_point(&x);
                let n_z = (x[2] - c[2]) / d;
                let bin = if n_z < -1.0 / 3.0 {
                    0
                } else if n_z > 1.0 / 3.0 {
                    2
                } else {
                    1
                };
                out.push((c, bin));
            }
        }
    }
    out
}

/// The gaps around each of `bodies` (shape and name) on one snapshot (see the module docs).
///
/// # Errors
/// A particle set that the cell list refuses (non-finite positions).
pub fn measure_bodies_3d(
    bodies: &[(&dyn Shape3, String)],
    res: Resolution,
    water: Water,
    particles: &ParticleSet<3>,
) -> Result<BodyGaps, AnalysisError> {
    let c = cells(particles, res.support * res.h)?;
    let pos = particles.positions();
    let mut out = BodyGaps { bins: Vec::new(), surfaces: Vec::new() };
    for (shape, name) in bodies {
        let mut acc = [(0.0, 0usize); 3];
        for (point, bin) in surface_samples(*shape, 0.5 * res.dp) {
            let beyond = water.mirror.is_some_and(|m| m.depth(&point) < 0.0);
            if beyond || point[2] > water.level - 2.0 * res.h || point[2] < water.floor + res.dp {
                continue;
            }
            if let Some(j) = nearest_fluid(&c, particles, &point) {
                acc[bin].0 += shape.signed_distance(&pos[j]);
                acc[bin].1 += 1;
            }
        }
        let gap =
            |sum: Real, n: usize| if n > 0 { (sum / n as Real - 0.5 * res.dp) / res.h } else { Real::NAN };
        for (b, &(sum, n)) in acc.iter().enumerate() {
            out.bins.push(BinGap {
                surface: name.clone(),
                bin: FACING[b].to_string(),
                mean_distance: if n > 0 { sum / n as Real } else { Real::NAN },
                gap_ratio: gap(sum, n),
                samples: n,
            });
        }
        let (sum, n) = acc.iter().fold((0.0, 0), |(s, m), a| (s + a.0, m + a.1));
        let (lo, hi) = shape.bounds();
        let t = (0..3).map(|k| hi[k] - lo[k]).fold(Real::INFINITY, Real::min);
        let g = gap(sum, n);
        out.surfaces.push(SurfaceGap {
            surface: name.clone(),
            gap_ratio: g,
            thickness: Some(t),
            thickness_ratio: Some(1.0 + 2.0 * g * res.h / t),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::{NewParticle, ParticleKind};
    use sph_geometry::Sphere;

    fn push_fluid(p: &mut ParticleSet<3>, position: Vector<3>, h: Real) {
        p.push(NewParticle {
            position,
            velocity: Vector::<3>::zeros(),
            mass: 1.0,
            density: 1000.0,
            pressure: 0.0,
            smoothing_length: h,
            kind: ParticleKind::Fluid,
        });
    }

    /// Fluid particles on a spherical shell at distance `gap` from a sphere's surface (and a
    /// second shell dp further out): G comes back as (gap - dp/2) / h, so the fluid at dp/2
    /// reads G = 0 and one a further h out reads G = 1; the samples cover the sphere in the
    /// three bins in proportion to their areas (1/3, 1/3, 1/3 of a sphere's area for
    /// |n_z| = 1/3 cuts); the samples above the meniscus are left out.
    #[test]
    fn fluid_at_a_known_distance_gives_its_gap_ratio() {
        let (dp, r) = (0.01, 0.05);
        let h = 1.5 * dp;
        let sphere = Sphere::new(Vector::<3>::new(0.0, 0.0, 0.0), r).unwrap();
        let res = Resolution { dp, h, support: 2.0 };
        let water = Water { level: 1.0, floor: -1.0, mirror: None };
        for gap in [0.5 * dp, 0.5 * dp + h] {
            let mut p = ParticleSet::<3>::new();
            for shell in [r + gap, r + gap + dp] {
                // A Fibonacci sphere of about one point per (dp/2)^2.
                let n = (4.0 * std::f64::consts::PI * shell * shell / (0.25 * dp * dp)) as usize;
                for k in 0..n {
                    let z = 1.0 - 2.0 * (k as Real + 0.5) / n as Real;
                    let phi = k as Real * std::f64::consts::PI * (3.0 - (5.0 as Real).sqrt());
                    let rho = (1.0 - z * z).sqrt();
                    push_fluid(&mut p, Vector::<3>::new(rho * phi.cos(), rho * phi.sin(), z) * shell, h);
                }
            }
            let m = measure_bodies_3d(&[(&sphere, "sphere".into())], res, water, &p).unwrap();
            let expected = (gap - 0.5 * dp) / h;
            let s = &m.surfaces[0];
            eprintln!("gap {gap}: G = {:.4} (exact {expected}), bins {:?}", s.gap_ratio, m.bins);
            assert!((s.gap_ratio - expected).abs() < 0.01, "{s:?}");
            assert!((s.thickness_ratio.unwrap() - (1.0 + 2.0 * expected * h / (2.0 * r))).abs() < 0.01);
            let total: usize = m.bins.iter().map(|b| b.samples).sum();
            for b in &m.bins {
                let share = b.samples as Real / total as Real;
                assert!((share - 1.0 / 3.0).abs() < 0.05, "{b:?} of {total}");
            }
        }
        let dry = Water { level: 2.0 * h, floor: -1.0, mirror: None };
        let p = ParticleSet::<3>::new();
        let m = measure_bodies_3d(&[(&sphere, "sphere".into())], res, dry, &p).unwrap();
        assert!(m.surfaces[0].gap_ratio.is_nan(), "no fluid, no gap: {:?}", m.surfaces[0]);
        // A plane through the centre leaves half the samples.
        let plane = SymmetryPlane { axis: 1, at: 0.0, domain_above: true };
        let (mut p, full) = (ParticleSet::<3>::new(), Water { level: 1.0, floor: -1.0, mirror: None });
        push_fluid(&mut p, Vector::<3>::new(0.0, 0.0, r + 0.5 * dp), h);
        let big = Resolution { support: 100.0, ..res };
        let whole: usize = measure_bodies_3d(&[(&sphere, "s".into())], big, full, &p)
            .unwrap()
            .bins
            .iter()
            .map(|b| b.samples)
            .sum();
        let half: usize =
            measure_bodies_3d(&[(&sphere, "s".into())], big, Water { mirror: Some(plane), ..full }, &p)
                .unwrap()
                .bins
                .iter()
                .map(|b| b.samples)
                .sum();
        assert!((half as Real / whole as Real - 0.5).abs() < 0.05, "{half} of {whole}");
        let all = surface_samples(&sphere, 0.5 * dp).len() as Real;
        let area = 4.0 * std::f64::consts::PI * r * r / (0.25 * dp * dp);
        assert!((all / area - 1.0).abs() < 0.5, "{all} samples for {area} cells of (dp/2)^2");
    }
}
