//! The mass of the fluid beside a conforming 3D wall: the water the lattice laid there stands
//! for the true body's outside, not the lattice's.

use crate::case::Case;
use sph_core::{ParticleKind, ParticleSet, Real, Vector};
use sph_geometry::{fill_box, Shape3};

/// Whether x lies in one of the case's fluid blocks (their boxes, a shaped surface left out).
fn in_a_block(case: &Case, x: &Vector<3>) -> bool {
    case.geometry.fluid.iter().any(|b| (0..3).all(|k| x[k] >= b.min[k] && x[k] < b.max[k]))
}

/// The volume of the body inside the fluid blocks, m^3: the body's own volume where its
/// bounds lie in one block, else a count on a lattice of spacing dp/5 over its bounds.
fn wetted_volume(case: &Case, shape: &dyn Shape3) -> Real {
    let (lo, hi) = shape.bounds();
    if in_a_block(case, &lo) && in_a_block(case, &hi) && case.geometry.fluid.len() == 1 {
        return shape.volume();
    }
    let fine = case.dp / 5.0;
    let inside = fill_box(&lo, &hi, fine)
        .into_iter()
        .filter(|x| in_a_block(case, x) && shape.signed_distance(x) < 0.0)
        .count();
    inside as Real * fine.powi(3)
}

/// Gives the fluid beside each of `shapes` (the conforming solids at the case's spacing) the
/// mass of the water it stands for; `taken[i]` is the volume of the lattice cells that
/// `shapes[i]` took from the fluid blocks (the cells of the points inside it), m^3.
///
/// The fluid is the lattice less the points inside the body, so it holds the water of the
/// lattice's body (V_l = `taken`), while the conforming wall holds the fluid off the true body
/// (V, [`wetted_volume`]). The fluid's particles each fill their cell at their density, and
/// with the density from the continuity equation a particle keeps that volume wherever it
/// moves: V_l - V of water too little (or too much) would stay beside the body as a packing
/// defect and shift the level and the body's load by rho0 g (V_l - V) (the lattice walls'
/// buoyancy follows V_l, -5.3% .. +5.9% at R = 4 dp). So the fluid particles within dp of the
/// surface (0 <= signed distance < dp) share that difference: their masses are scaled by
/// 1 + (V_l - V) / (N dp^3), N their number, and the fluid holds the water of the true body's
/// outside.
pub(super) fn match_shell_masses<const D: usize>(
    case: &Case,
    shapes: &[&dyn Shape3],
    taken: &[Real],
    set: &mut ParticleSet<D>,
) {
    let dp = case.dp;
    if D != 3 {
        return;
    }
    for (&shape, &lattice) in shapes.iter().zip(taken) {
        let (lo, hi) = shape.bounds();
        let excess = lattice - wetted_volume(case, shape);
        let shell: Vec<usize> = (0..set.len())
            .filter(|&i| {
                let x = Vector::<3>::from_fn(|k, _| set.positions()[i][k]);
                set.kinds()[i] == ParticleKind::Fluid
                    && (0..3).all(|k| x[k] >= lo[k] - dp && x[k] <= hi[k] + dp)
                    && (0.0..dp).contains(&shape.signed_distance(&x))
            })
            .collect();
        if shell.is_empty() {
            continue;
        }
        let factor = 1.0 + excess / (shell.len() as Real * dp.powi(3));
        let fields = set.fields_mut();
        for &i in &shell {
            fields.mass[i] *= factor;
        }
    }
}
