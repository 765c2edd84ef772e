//! Density diffusion of Fourtakas, Domínguez, Vacondio & Rogers (2019, Comput. Fluids
//! 190:346, doi:10.1016/j.compfluid.2019.06.009): the Molteni & Colagrossi term applied to
//! the dynamic part of the density difference only,
//! (rho_j - rho_i) - rho^H_ij,  rho^H_ij = rho0 [(1 + rho0 g z_ij / B)^(1/gamma) - 1],
//! where z_ij is the height of i above j and B, gamma those of the Tait equation of state.
//! In still water the term vanishes, so hydrostatic pressure is not diffused away.
//!
//! That reference ([`HydrostaticReference::Surface`], the paper's) is the density difference
//! of a column whose particle i sits at the free surface. Below it, it overstates the
//! hydrostatic difference (by 5% at the floor of a 0.5 m tank with c0 = 10 sqrt(g d)), and it
//! is not antisymmetric: rho^H_ij + rho^H_ji = 2 rho0 (1/gamma)(1/gamma - 1) x^2 / 2 for
//! x = rho0 g z_ij / B, so the two sides of every pair with a height difference add density
//! that no flux brings. The fluid is compressed everywhere a little, the level of an open
//! channel falls and its outlet takes the excess (issue 16: 1.4% of the water of the
//! towing-tank current in five flow-through times). The default reference
//! ([`HydrostaticReference::Local`]) is the hydrostatic difference from the local
//! compressibility, rho^H_ij = g . r_ji (rho_i + rho_j) / (2 c_i c_j), since
//! d rho / dz = -rho g / c^2: exact to second order in the pair's height at every depth and
//! antisymmetric, so the term moves density between particles and creates none.

use super::DensityDiffusion;
use crate::Pair;
use sph_core::{EquationOfState, Real, Tait, Vector};

/// The hydrostatic density difference that the Fourtakas term leaves alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HydrostaticReference {
    /// From each pair's local compressibility, g . r_ji (rho_i + rho_j) / (2 c_i c_j):
    /// antisymmetric and exact to second order at any depth.
    #[default]
    Local,
    /// The paper's rho0 [(1 + rho0 g z_ij / B)^(1/gamma) - 1], exact for a particle i at the
    /// surface only and not antisymmetric (it adds density; see the module's notes).
    Surface,
}

/// Fourtakas et al. density diffusion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fourtakas2019<const D: usize> {
    delta: Real,
    reference: HydrostaticReference,
    c0: Real,
    rho0: Real,
    inv_gamma: Real,
    /// -rho0 g / B, 1/m (so that x = g_scaled . r_ij = rho0 |g| z_ij / B).
    g_scaled: Vector<D>,
    /// Gravity, m/s^2.
    g: Vector<D>,
}

impl<const D: usize> Fourtakas2019<D> {
    /// Builds the term for coefficient `delta`, gravity `g` (m/s^2) and the hydrostatic
    /// `reference`, with the constants of the fluid's Tait equation of state (rho0, c0, B and
    /// gamma): the term is defined for a Tait fluid only, which the argument's type says.
    pub fn new(delta: Real, tait: &Tait, g: Vector<D>, reference: HydrostaticReference) -> Self {
        let (rho0, c0) = (tait.reference_density(), tait.reference_sound_speed());
        let g_scaled = g * (-rho0 / tait.b());
        Self { delta, reference, c0, rho0, inv_gamma: 1.0 / tait.gamma(), g_scaled, g }
    }

    /// The hydrostatic density difference rho_j - rho_i of the pair, kg/m^3, with the
    /// term's reference.
    #[inline(always)]
    pub fn hydrostatic(&self, p: &Pair<D>) -> Real {
        match self.reference {
            HydrostaticReference::Local => {
                self.local_difference_inv(&p.r_ij, p.rho_i, p.rho_j, p.inv_c_i, p.inv_c_j)
            }
            HydrostaticReference::Surface => self.surface_difference(&p.r_ij),
        }
    }

    /// g . r_ji (rho_i + rho_j) / (2 c_i c_j), kg/m^3, for pair offset r_ij = x_i - x_j,
    /// densities (kg/m^3) and sound speeds (m/s) of the two particles.
    #[inline(always)]
    pub fn local_difference(&self, r_ij: &Vector<D>, rho_i: Real, rho_j: Real, c_i: Real, c_j: Real) -> Real {
        self.local_difference_inv(r_ij, rho_i, rho_j, 1.0 / c_i, 1.0 / c_j)
    }

    /// [`Self::local_difference`] from the inverse sound speeds 1/c_i, 1/c_j (s/m), which the
    /// gather computes once per particle: no division per pair (it was 8% of the 3D dam
    /// break's time).
    #[inline(always)]
    pub fn local_difference_inv(
        &self,
        r_ij: &Vector<D>,
        rho_i: Real,
        rho_j: Real,
        inv_c_i: Real,
        inv_c_j: Real,
    ) -> Real {
        -self.g.dot(r_ij) * 0.5 * (rho_i + rho_j) * (inv_c_i * inv_c_j)
    }

    /// The term for the pair with hydrostatic density difference `hydrostatic`, kg/m^3.
    #[inline(always)]
    fn rate_with(&self, p: &Pair<D>, hydrostatic: Real) -> Real {
        let rg = -p.fw * p.r2;
        let drho = (p.rho_j - p.rho_i) - hydrostatic;
        self.delta * p.h * self.c0 * 2.0 * drho * rg * p.inv_r2_eta2 * p.vol_j
    }

    /// The paper's rho^H_ij = rho0 [(1 + rho0 g z_ij / B)^(1/gamma) - 1], kg/m^3, for pair
    /// offset r_ij.
    #[inline(always)]
    pub fn surface_difference(&self, r_ij: &Vector<D>) -> Real {
        let x = self.g_scaled.dot(r_ij);
        let a = self.inv_gamma;
        if x.abs() < 1e-3 {
            // (1 + x)^a - 1 to O(x^4): the terms below 1e-12 relative are dropped.
            self.rho0 * x * a * (1.0 + x * (a - 1.0) * 0.5 * (1.0 + x * (a - 2.0) / 3.0))
        } else {
            self.rho0 * (a * x.ln_1p()).exp_m1()
        }
    }
}

impl<const D: usize> DensityDiffusion<D> for Fourtakas2019<D> {
    const NAME: &'static str = "fourtakas";

    #[inline(always)]
    fn rate(&self, p: &Pair<D>) -> Real {
        self.rate_with(p, self.hydrostatic(p))
    }

    /// The local reference, the only one whose [`Self::straight_line`] is true (callers
    /// call this only then).
    #[inline(always)]
    fn rate_straight(&self, p: &Pair<D>) -> Real {
        debug_assert!(self.straight_line(), "rate_straight called for the surface reference");
        self.rate_with(p, self.local_difference_inv(&p.r_ij, p.rho_i, p.rho_j, p.inv_c_i, p.inv_c_j))
    }

    /// The paper's reference calls `ln_1p` and `exp_m1` for pairs far apart in height.
    fn straight_line(&self) -> bool {
        self.reference == HydrostaticReference::Local
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::{EquationOfState, Tait};

    fn term(reference: HydrostaticReference) -> (Tait, Fourtakas2019<2>) {
        let eos = Tait::new(1000.0, 22.0, 7.0).unwrap();
        let f = Fourtakas2019::new(0.1, &eos, Vector::<2>::new(0.0, -9.81), reference);
        (eos, f)
    }

    /// The exact density difference of a Tait column at rest between depths (m) `zi` and
    /// `zj` below its surface (p = rho g z integrated with rho(p), by fine steps).
    fn column(eos: &Tait, zi: Real, zj: Real) -> Real {
        let rho_at = |z: Real| {
            let (mut p, n) = (0.0, 20_000);
            let dz = z / n as Real;
            for _ in 0..n {
                // Midpoint step of dp/dz = rho(p) g.
                let half = p + 0.5 * dz * eos.density(p) * 9.81;
                p += dz * eos.density(half) * 9.81;
            }
            eos.density(p)
        };
        rho_at(zj) - rho_at(zi)
    }

    #[test]
    fn surface_reference_is_the_tait_column_below_a_surface_particle() {
        let (eos, f) = term(HydrostaticReference::Surface);
        // i at the surface, j at depth dz below: rho_j - rho_i is the exact hydrostatic density.
        for dz in [1e-4, 0.003, 0.05, 0.5] {
            let exact = eos.density(1000.0 * 9.81 * dz) - 1000.0;
            let got = f.surface_difference(&Vector::<2>::new(0.0, dz));
            assert!((got - exact).abs() <= 1e-10 * exact.abs().max(1e-12), "dz {dz}: {got} vs {exact}");
        }
        // Horizontal neighbours have no hydrostatic difference.
        assert_eq!(f.surface_difference(&Vector::<2>::new(0.01, 0.0)), 0.0);
    }

    #[test]
    fn local_reference_is_the_tait_column_at_every_depth_and_antisymmetric() {
        let (eos, f) = term(HydrostaticReference::Local);
        let (_, surface) = term(HydrostaticReference::Surface);
        // A pair 0.075 m apart in height (2h at dp = 0.05 m), i at depth zi of a column.
        let dz = 0.075;
        for zi in [0.0, 0.2, 0.425] {
            let exact = column(&eos, zi, zi + dz);
            let (rho_i, rho_j) = (1000.0 + column(&eos, 0.0, zi), 1000.0 + column(&eos, 0.0, zi + dz));
            let (c_i, c_j) = (eos.sound_speed(rho_i), eos.sound_speed(rho_j));
            let r = Vector::<2>::new(0.0, dz);
            let local = f.local_difference(&r, rho_i, rho_j, c_i, c_j);
            // Second order in the height: the error is below 1e-5 of the difference.
            assert!((local / exact - 1.0).abs() < 1e-5, "zi {zi}: local {local} vs column {exact}");
            // From j's side it is the same difference with the opposite sign, exactly.
            assert_eq!(f.local_difference(&-r, rho_j, rho_i, c_j, c_i), -local);
            // The paper's reference overstates it below the surface: by 4.6% at 0.46 m here.
            let paper = surface.surface_difference(&r);
            if zi > 0.4 {
                assert!(paper / exact - 1.0 > 0.04, "zi {zi}: paper {paper} vs column {exact}");
            }
        }
    }

    #[test]
    fn surface_reference_is_not_antisymmetric_and_the_local_one_is() {
        // The sum over both sides of a pair at rest in hydrostatic balance: what the term
        // adds to the fluid's density, which diffusion should never do.
        let (eos, paper) = term(HydrostaticReference::Surface);
        let r = Vector::<2>::new(0.0, 0.075);
        let excess = -(paper.surface_difference(&r) + paper.surface_difference(&-r));
        let x = 1000.0 * 9.81 * 0.075 / eos.b();
        let a = 1.0 / 7.0;
        let predicted = -1000.0 * a * (a - 1.0) * x * x;
        assert!(excess > 0.0 && (excess / predicted - 1.0).abs() < 0.01, "{excess} vs {predicted}");
        let (_, local) = term(HydrostaticReference::Local);
        let c = eos.sound_speed(1004.0);
        assert_eq!(
            local.local_difference(&r, 1003.0, 1005.0, c, c)
                + local.local_difference(&-r, 1005.0, 1003.0, c, c),
            0.0
        );
    }
}
