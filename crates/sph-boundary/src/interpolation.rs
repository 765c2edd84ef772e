//! Kernel interpolation of fluid fields at an arbitrary point, zeroth order (Shepard) or first
//! order (kernel-gradient corrected, as in Liu & Liu 2006 and the mDBC of English et al. 2022).
//!
//! A field phi known on the fluid particles j is written near the point x as
//! phi_j ≈ phi(x) + grad phi · (x_j - x). Weighting by V_j W(x - x_j) and by V_j grad W and
//! summing gives the (D+1) x (D+1) system
//!
//! ```text
//! [ sum V W          sum V (x_j - x)^T W      ] [ phi      ]   [ sum V phi_j W     ]
//! [ sum V grad W     sum V grad W (x_j - x)^T ] [ grad phi ] = [ sum V phi_j grad W ]
//! ```
//!
//! with grad W taken with respect to x. Its determinant is dimensionless (each entry of the
//! lower block carries 1/length, each of the upper-right block a length). Where the
//! determinant is at least [`DETERMINANT_LIMIT`] the first-order solution is used; below it
//! (too few or too one-sided neighbours) the Shepard average sum V phi W / sum V W, and with no
//! fluid neighbour at all nothing.

// Index loops read as the matrix algebra they implement.
#![allow(clippy::needless_range_loop)]

use sph_core::{ParticleKind, Real, Vector};
use sph_kernels::Kernel;
use sph_neighbours::{CellList, NeighbourSearch};

/// Smallest determinant for which the first-order system is trusted (the value of
/// DualSPHysics' `DeterminantLimit`, English et al. 2022).
pub const DETERMINANT_LIMIT: Real = 1e-3;

/// Read-only views of the particle columns that an interpolation reads.
#[derive(Debug, Clone, Copy)]
pub struct FluidView<'a, const D: usize> {
    /// Positions, m.
    pub position: &'a [Vector<D>],
    /// Masses, kg.
    pub mass: &'a [Real],
    /// Densities, kg/m^3.
    pub density: &'a [Real],
    /// Smoothing lengths, m.
    pub smoothing_length: &'a [Real],
    /// Kinds: [`ParticleKind::Fluid`] particles are interpolated from, and
    /// [`ParticleKind::Buffer`] particles when `include_buffers`.
    pub kind: &'a [ParticleKind],
    /// Whether open-boundary buffer particles count as fluid.
    pub include_buffers: bool,
}

impl<const D: usize> FluidView<'_, D> {
    /// Whether particle `j` is a source of the interpolation.
    #[inline]
    pub fn is_source(&self, j: usize) -> bool {
        match self.kind[j] {
            ParticleKind::Fluid => true,
            ParticleKind::Buffer => self.include_buffers,
            ParticleKind::Boundary => false,
        }
    }
}

/// Which approximation an interpolation used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    /// First order: value and gradient from the corrected system.
    First,
    /// Zeroth order (Shepard): value only, zero gradient.
    Shepard,
    /// No fluid particle in the support: nothing to interpolate from.
    Empty,
}

/// The result of interpolating `F` fields at a point.
#[derive(Debug, Clone, Copy)]
pub struct Interpolated<const D: usize, const F: usize> {
    /// Field values at the point.
    pub value: [Real; F],
    /// Field gradients at the point (zero unless [`Order::First`]), per m.
    pub gradient: [Vector<D>; F],
    /// The approximation used.
    pub order: Order,
    /// Shepard sum sum_j V_j W(x - x_j) (1 for a full support).
    pub shepard: Real,
}

/// Where an interpolation finds the source particles around a point.
pub trait SourceSearch<const D: usize> {
    /// Calls `f(j, x - x_j, |x - x_j|^2)` for the source particles j of `view` (index into
    /// the view's columns) within the search radius of `x`, and possibly for others, which
    /// the interpolation skips.
    fn for_each_source_within(
        &self,
        view: &FluidView<'_, D>,
        x: &Vector<D>,
        f: impl FnMut(usize, Vector<D>, Real),
    );
}

/// A cell list of every particle: the interpolation visits walls too and skips them.
impl<const D: usize> SourceSearch<D> for CellList<D> {
    #[inline]
    fn for_each_source_within(
        &self,
        view: &FluidView<'_, D>,
        x: &Vector<D>,
        f: impl FnMut(usize, Vector<D>, Real),
    ) {
        self.for_each_within(view.position, x, f);
    }
}

/// A cell list of the source particles alone, with a radius of the kernel support of the
/// largest smoothing length and no skin: for the many interpolations of a step (the ghost node
/// of every mDBC wall particle) it visits no wall particle. In 3D the walls outnumber the fluid
/// and the skin widens the cells by a third of their volume, so a query of the cell list of
/// all particles at the Verlet radius looks at several times as many candidates.
#[derive(Debug, Clone, Default)]
pub struct SourceCells<const D: usize> {
    cells: CellList<D>,
    positions: Vec<Vector<D>>,
    index: Vec<u32>,
}

impl<const D: usize> SourceCells<D> {
    /// An empty list; [`SourceCells::update`] fills it.
    pub fn new() -> Self {
        Self { cells: CellList::new(), positions: Vec::new(), index: Vec::new() }
    }

    /// Takes the source particles of `view` in index order and sorts them into cells of
    /// `radius` (m) with `periodicity`.
    pub fn update(
        &mut self,
        view: &FluidView<'_, D>,
        radius: Real,
        periodicity: sph_core::Periodicity<D>,
    ) -> Result<(), sph_neighbours::NeighbourError> {
        self.positions.clear();
        self.index.clear();
        for (j, x) in view.position.iter().enumerate() {
            if view.is_source(j) {
                self.positions.push(*x);
                self.index.push(j as u32);
            }
        }
        self.cells.set_periodicity(periodicity);
        self.cells.update(&self.positions, radius)
    }
}

impl<const D: usize> SourceSearch<D> for SourceCells<D> {
    #[inline]
    fn for_each_source_within(
        &self,
        _view: &FluidView<'_, D>,
        x: &Vector<D>,
        mut f: impl FnMut(usize, Vector<D>, Real),
    ) {
        self.cells.for_each_within(&self.positions, x, |c, r, r2| f(self.index[c] as usize, r, r2));
    }
}

/// Interpolates `F` fluid fields at `x` with smoothing length `h` (the pair value
/// (h + h_j)/2 is used for each particle j). `fields(j)` gives the field values of particle j.
/// `search` must hold the current positions within its radius (its radius must cover the
/// kernel support at `x`): a [`CellList`] of all particles or the [`SourceCells`].
pub fn interpolate<const D: usize, const F: usize, K: Kernel<D>, S: SourceSearch<D>>(
    kernel: &K,
    search: &S,
    view: &FluidView<'_, D>,
    x: &Vector<D>,
    h: Real,
    fields: impl Fn(usize) -> [Real; F],
) -> Interpolated<D, F> {
    // Moment matrix a (first D+1 rows and columns used) and right-hand sides b[f].
    let mut a = [[0.0; 4]; 4];
    let mut b = [[0.0; 4]; F];
    let n = D + 1;
    let kappa = K::SUPPORT;
    search.for_each_source_within(view, x, |j, r, r2| {
        if !view.is_source(j) {
            return;
        }
        let hij = 0.5 * (h + view.smoothing_length[j]);
        if r2 >= kappa * kappa * hij * hij {
            return;
        }
        let dist = r2.sqrt();
        let (w, fw) = kernel.value_and_gradient_factor(dist, hij);
        let vol = view.mass[j] / view.density[j];
        // r = x - x_j; grad_x W = r fw; x_j - x = -r.
        let phi = fields(j);
        a[0][0] += vol * w;
        for k in 0..D {
            let gk = r[k] * fw;
            a[0][k + 1] -= vol * r[k] * w;
            a[k + 1][0] += vol * gk;
            for l in 0..D {
                a[k + 1][l + 1] -= vol * gk * r[l];
            }
        }
        for f in 0..F {
            b[f][0] += vol * phi[f] * w;
            for k in 0..D {
                b[f][k + 1] += vol * phi[f] * r[k] * fw;
            }
        }
    });
    let shepard = a[0][0];
    let mut out =
        Interpolated { value: [0.0; F], gradient: [Vector::<D>::zeros(); F], order: Order::Empty, shepard };
    if shepard <= 0.0 {
        return out;
    }
    if let Some(solutions) = solve(a, b, n) {
        for f in 0..F {
            out.value[f] = solutions[f][0];
            for k in 0..D {
                out.gradient[f][k] = solutions[f][k + 1];
            }
        }
        out.order = Order::First;
    } else {
        for f in 0..F {
            out.value[f] = b[f][0] / shepard;
        }
        out.order = Order::Shepard;
    }
    out
}

/// Solves a x = b for every right-hand side by Gaussian elimination with partial pivoting on
/// the leading n x n block; `None` if |det a| < [`DETERMINANT_LIMIT`].
fn solve<const F: usize>(mut a: [[Real; 4]; 4], mut b: [[Real; 4]; F], n: usize) -> Option<[[Real; 4]; F]> {
    let mut det = 1.0;
    for col in 0..n {
        let pivot = (col..n).max_by(|&p, &q| a[p][col].abs().total_cmp(&a[q][col].abs()))?;
        if a[pivot][col] == 0.0 {
            return None;
        }
        if pivot != col {
            a.swap(pivot, col);
            for rhs in b.iter_mut() {
                rhs.swap(pivot, col);
            }
            det = -det;
        }
        det *= a[col][col];
        for row in col + 1..n {
            let factor = a[row][col] / a[col][col];
            for k in col..n {
                a[row][k] -= factor * a[col][k];
            }
            for rhs in b.iter_mut() {
                rhs[row] -= factor * rhs[col];
            }
        }
    }
    if det.is_nan() || det.abs() < DETERMINANT_LIMIT {
        return None;
    }
    for rhs in b.iter_mut() {
        for row in (0..n).rev() {
            let mut s = rhs[row];
            for k in row + 1..n {
                s -= a[row][k] * rhs[k];
            }
            rhs[row] = s / a[row][row];
        }
    }
    Some(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_kernels::WendlandC2;

    /// Positions, masses, densities, smoothing lengths and kinds.
    type Columns = (Vec<Vector<2>>, Vec<Real>, Vec<Real>, Vec<Real>, Vec<ParticleKind>);

    /// A lattice of fluid particles filling y > 0, spacing dp.
    fn half_plane(dp: Real) -> Columns {
        let mut pos = Vec::new();
        for i in -20..20 {
            for j in 0..12 {
                pos.push(Vector::<2>::new((i as Real + 0.5) * dp, (j as Real + 0.5) * dp));
            }
        }
        let n = pos.len();
        (pos, vec![1000.0 * dp * dp; n], vec![1000.0; n], vec![1.5 * dp; n], vec![ParticleKind::Fluid; n])
    }

    #[test]
    fn first_order_reproduces_a_linear_field_outside_the_fluid() {
        let dp = 0.01;
        let (pos, mass, rho, hs, kind) = half_plane(dp);
        let view = FluidView {
            position: &pos,
            mass: &mass,
            density: &rho,
            smoothing_length: &hs,
            kind: &kind,
            include_buffers: false,
        };
        let mut cells = CellList::<2>::new();
        cells.update(&pos, 2.0 * 1.5 * dp * 1.1).unwrap();
        let field = |x: &Vector<2>| 3.0 + 2.0 * x[0] - 7.0 * x[1];
        // A point on the free edge (y = 0) and one inside.
        for x in [Vector::<2>::new(0.003, 0.0), Vector::<2>::new(-0.02, 0.04)] {
            let s = interpolate(&WendlandC2, &cells, &view, &x, 1.5 * dp, |j| [field(&pos[j])]);
            assert_eq!(s.order, Order::First);
            assert!((s.value[0] - field(&x)).abs() < 1e-10, "{} vs {}", s.value[0], field(&x));
            assert!((s.gradient[0] - Vector::<2>::new(2.0, -7.0)).norm() < 1e-8);
        }
        // Shepard at the edge is biased into the fluid: the corrected value is the point.
        let x = Vector::<2>::new(0.0, 0.0);
        let s = interpolate(&WendlandC2, &cells, &view, &x, 1.5 * dp, |j| [pos[j][1]]);
        assert!(s.shepard < 0.6 && s.shepard > 0.4, "half support: {}", s.shepard);
    }

    #[test]
    fn falls_back_to_shepard_and_to_empty() {
        let dp = 0.01;
        let pos = vec![Vector::<2>::new(0.0, 0.0)];
        let (mass, rho, hs, kind) = (vec![0.1], vec![1000.0], vec![1.5 * dp], vec![ParticleKind::Fluid]);
        let view = FluidView {
            position: &pos,
            mass: &mass,
            density: &rho,
            smoothing_length: &hs,
            kind: &kind,
            include_buffers: false,
        };
        let mut cells = CellList::<2>::new();
        cells.update(&pos, 3.0 * dp * 1.1).unwrap();
        let s = interpolate(&WendlandC2, &cells, &view, &Vector::<2>::new(0.005, 0.0), 1.5 * dp, |_| [4.0]);
        assert_eq!(s.order, Order::Shepard);
        assert!((s.value[0] - 4.0).abs() < 1e-12);
        let s = interpolate(&WendlandC2, &cells, &view, &Vector::<2>::new(0.5, 0.0), 1.5 * dp, |_| [4.0]);
        assert_eq!(s.order, Order::Empty);
    }

    #[test]
    fn solve_matches_a_known_system() {
        let a = [[2.0, 1.0, 0.0, 0.0], [1.0, 3.0, 1.0, 0.0], [0.0, 1.0, 4.0, 0.0], [0.0; 4]];
        let x = [1.0, -2.0, 0.5];
        let mut b = [[0.0; 4]; 1];
        for r in 0..3 {
            b[0][r] = (0..3).map(|k| a[r][k] * x[k]).sum();
        }
        let s = solve(a, b, 3).unwrap();
        for r in 0..3 {
            assert!((s[0][r] - x[r]).abs() < 1e-12);
        }
        let singular = [[1.0, 2.0, 0.0, 0.0], [2.0, 4.0, 0.0, 0.0], [0.0; 4], [0.0; 4]];
        assert!(solve(singular, [[1.0, 2.0, 0.0, 0.0]], 2).is_none());
    }
}
