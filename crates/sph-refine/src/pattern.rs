//! Split patterns and stencils: where the daughters of a parent go, with what mass and
//! smoothing length.
//!
//! A parent (m, x, v, h) becomes daughters k with m_k = lambda_k m, x_k = x + eps h d_k,
//! h_k = alpha h and v_k = v (Feldman & Bonet 2007: the only choice that conserves momentum and
//! kinetic energy). The unit directions d_k are the pattern; (eps, alpha, lambda) the stencil.
//! Every pattern is symmetric (sum_k d_k = 0), so sum lambda_k = 1 with equal vertex weights
//! keeps mass and centre of mass, and therefore linear and angular momentum, exactly.

use sph_core::{Real, Vector};

/// The arrangement of the daughters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Pattern {
    /// 2D: a hexagon of 6 and a centre daughter (Vacondio et al. 2013).
    Hexagon,
    /// 2D: the 4 corners of a square, no centre (for comparison; r = 2 exactly).
    Square,
    /// 3D: the 12 vertices of an icosahedron and a centre daughter (Vacondio et al. 2016).
    Icosahedron,
    /// 3D: a centre and its 12 hexagonal-close-packed neighbours (Kitsionas & Whitworth 2002).
    KitsionasWhitworth,
}

impl Pattern {
    /// Every pattern.
    pub const ALL: [Pattern; 4] =
        [Pattern::Hexagon, Pattern::Square, Pattern::Icosahedron, Pattern::KitsionasWhitworth];

    /// The name used in case files and tables.
    pub const fn name(self) -> &'static str {
        match self {
            Pattern::Hexagon => "Hexagon",
            Pattern::Square => "Square",
            Pattern::Icosahedron => "Icosahedron",
            Pattern::KitsionasWhitworth => "KitsionasWhitworth",
        }
    }

    /// The dimension the pattern lives in.
    pub const fn dimension(self) -> usize {
        match self {
            Pattern::Hexagon | Pattern::Square => 2,
            Pattern::Icosahedron | Pattern::KitsionasWhitworth => 3,
        }
    }

    /// Whether one daughter stays at the parent's position.
    pub const fn has_centre(self) -> bool {
        !matches!(self, Pattern::Square)
    }

    /// Number of daughters, centre included.
    pub const fn daughters(self) -> usize {
        match self {
            Pattern::Hexagon => 7,
            Pattern::Square => 4,
            Pattern::Icosahedron | Pattern::KitsionasWhitworth => 13,
        }
    }

    /// The spacing ratio of one level to the next, N^(1/D): a level-k particle has the mass
    /// m_0 / N^k and so the spacing dp / N^(k/D) (2 for the square, sqrt 7 = 2.646 for the
    /// hexagon, 13^(1/3) = 2.351 in 3D).
    pub fn level_ratio(self) -> Real {
        (self.daughters() as Real).powf(1.0 / self.dimension() as Real)
    }

    /// The unit directions of the vertex daughters (the centre is not listed), in `D`
    /// dimensions. Panics if `D` is not the pattern's dimension (a programming error: the case
    /// validator refuses such a pairing first).
    pub fn directions<const D: usize>(self) -> Vec<Vector<D>> {
        assert_eq!(D, self.dimension(), "pattern {} is {}D", self.name(), self.dimension());
        let raw: Vec<[Real; 3]> = match self {
            Pattern::Hexagon => (0..6)
                .map(|k| {
                    let a = std::f64::consts::PI / 3.0 * k as Real;
                    [a.cos(), a.sin(), 0.0]
                })
                .collect(),
            Pattern::Square => (0..4)
                .map(|k| {
                    let a = std::f64::consts::FRAC_PI_4 + std::f64::consts::FRAC_PI_2 * k as Real;
                    [a.cos(), a.sin(), 0.0]
                })
                .collect(),
            Pattern::Icosahedron => {
                // (0, +-1, +-phi) and its cyclic permutations, normalised.
                let phi = 0.5 * (1.0 + 5.0_f64.sqrt());
                let n = (1.0 + phi * phi).sqrt();
                let mut v = Vec::with_capacity(12);
                for s1 in [-1.0, 1.0] {
                    for s2 in [-1.0, 1.0] {
                        v.push([0.0, s1 / n, s2 * phi / n]);
                        v.push([s1 / n, s2 * phi / n, 0.0]);
                        v.push([s2 * phi / n, 0.0, s1 / n]);
                    }
                }
                v
            }
            Pattern::KitsionasWhitworth => {
                // Hexagonal close packing around the centre: a hexagon in the plane, and three
                // above and three below at height sqrt(2/3), all at unit distance.
                let mut v: Vec<[Real; 3]> = (0..6)
                    .map(|k| {
                        let a = std::f64::consts::PI / 3.0 * k as Real;
                        [a.cos(), a.sin(), 0.0]
                    })
                    .collect();
                let (rho, z) = (1.0 / 3.0_f64.sqrt(), (2.0 / 3.0_f64).sqrt());
                for k in 0..3 {
                    let a = std::f64::consts::FRAC_PI_6 + 2.0 * std::f64::consts::FRAC_PI_3 * k as Real;
                    v.push([rho * a.cos(), rho * a.sin(), z]);
                    v.push([rho * a.cos(), rho * a.sin(), -z]);
                }
                v
            }
        };
        raw.into_iter().map(|c| Vector::<D>::from_fn(|i, _| c[i])).collect()
    }
}

/// A pattern with its separation, smoothing-length ratio and centre mass fraction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stencil {
    /// The pattern.
    pub pattern: Pattern,
    /// Daughter distance from the parent in units of the parent's h.
    pub eps: Real,
    /// Daughter smoothing length over the parent's.
    pub alpha: Real,
    /// Mass fraction of the centre daughter (0 for a pattern without one); the vertex
    /// daughters share the rest equally.
    pub lambda_centre: Real,
}

impl Stencil {
    /// Equal masses for every daughter.
    pub fn equal_masses(pattern: Pattern, eps: Real, alpha: Real) -> Self {
        let lambda_centre = if pattern.has_centre() { 1.0 / pattern.daughters() as Real } else { 0.0 };
        Self { pattern, eps, alpha, lambda_centre }
    }

    /// Mass fraction of each vertex daughter.
    pub fn lambda_vertex(&self) -> Real {
        (1.0 - self.lambda_centre)
            / (self.pattern.daughters() - usize::from(self.pattern.has_centre())) as Real
    }

    /// Checks the ranges: eps in (0, 2], alpha in (0, 1.5], lambda_centre in [0, 1) (0 without
    /// a centre). Returns the name of the offending field, its value and what is allowed.
    pub fn check(&self) -> Result<(), (&'static str, Real, &'static str)> {
        if !(self.eps > 0.0 && self.eps <= 2.0) {
            return Err(("eps", self.eps, "a number in (0, 2]"));
        }
        if !(self.alpha > 0.0 && self.alpha <= 1.5) {
            return Err(("alpha", self.alpha, "a number in (0, 1.5]"));
        }
        let ok = if self.pattern.has_centre() {
            self.lambda_centre >= 0.0 && self.lambda_centre < 1.0
        } else {
            self.lambda_centre == 0.0
        };
        if !ok {
            return Err((
                "lambda_centre",
                self.lambda_centre,
                "in [0, 1) for a pattern with a centre daughter, 0 for the square",
            ));
        }
        Ok(())
    }

    /// The daughters of a parent at `x` with smoothing length `h`: (position, mass fraction),
    /// the centre first when there is one.
    pub fn daughters<const D: usize>(&self, x: &Vector<D>, h: Real) -> Vec<(Vector<D>, Real)> {
        let mut out = Vec::with_capacity(self.pattern.daughters());
        if self.pattern.has_centre() {
            out.push((*x, self.lambda_centre));
        }
        let lv = self.lambda_vertex();
        out.extend(self.pattern.directions::<D>().into_iter().map(|d| (x + d * (self.eps * h), lv)));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_pattern<const D: usize>(p: Pattern) {
        let dirs = p.directions::<D>();
        assert_eq!(dirs.len() + usize::from(p.has_centre()), p.daughters());
        let sum: Vector<D> = dirs.iter().sum();
        assert!(sum.norm() < 1e-12, "{}: sum of directions {sum:?}", p.name());
        for d in &dirs {
            assert!((d.norm() - 1.0).abs() < 1e-12, "{}: |d| = {}", p.name(), d.norm());
        }
        // Every pair of vertices is at least 1 apart (icosahedron: 1.05; the others: 1).
        let min = dirs
            .iter()
            .enumerate()
            .flat_map(|(a, x)| dirs[a + 1..].iter().map(move |y| (x - y).norm()))
            .fold(Real::INFINITY, Real::min);
        assert!(min > 0.99, "{}: nearest vertices {min}", p.name());
    }

    #[test]
    fn patterns_are_unit_symmetric_and_spread() {
        check_pattern::<2>(Pattern::Hexagon);
        check_pattern::<2>(Pattern::Square);
        check_pattern::<3>(Pattern::Icosahedron);
        check_pattern::<3>(Pattern::KitsionasWhitworth);
        assert!((Pattern::Square.level_ratio() - 2.0).abs() < 1e-12);
        assert!((Pattern::Hexagon.level_ratio() - 7.0_f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn stencils_keep_mass_and_centre_of_mass() {
        for p in Pattern::ALL {
            let s = Stencil::equal_masses(p, 0.4, 0.6);
            let (sum_l, centre) = if p.dimension() == 2 {
                let d = s.daughters::<2>(&Vector::<2>::new(1.0, 2.0), 0.1);
                (d.iter().map(|x| x.1).sum::<Real>(), d.iter().map(|x| x.0 * x.1).sum::<Vector<2>>().norm())
            } else {
                let d = s.daughters::<3>(&Vector::<3>::new(1.0, 2.0, 0.0), 0.1);
                (d.iter().map(|x| x.1).sum::<Real>(), d.iter().map(|x| x.0 * x.1).sum::<Vector<3>>().norm())
            };
            assert!((sum_l - 1.0).abs() < 1e-14, "{}", p.name());
            assert!((centre - 5.0_f64.sqrt()).abs() < 1e-12, "{}: {centre}", p.name());
        }
        assert!(Stencil { pattern: Pattern::Square, eps: 0.4, alpha: 0.5, lambda_centre: 0.1 }
            .check()
            .is_err());
        assert!(Stencil::equal_masses(Pattern::Hexagon, 0.0, 0.5).check().is_err());
    }
}
