//! The weakly compressible SPH right-hand side: continuity, momentum and XSPH, gathered per
//! particle in parallel.
//!
//! For particle i (sums over neighbours j, r_ij = x_i - x_j, h_ij = (h_i + h_j)/2):
//! - continuity: d rho_i/dt = sum_j m_j v_ij . grad_i W_ij (+ density diffusion, fluid j);
//! - momentum: dv_i/dt = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad_i W_ij + viscosity + g
//!   (against a wall particle j of a model whose walls do not feel tension, mDBC and Adami,
//!   p_i is taken as max(p_i, 0));
//! - continuity with a wall particle uses the wall's own velocity (zero: walls are fixed), not
//!   the velocity the boundary model gives it for the viscous term;
//! - XSPH: dx_i/dt = v_i + epsilon sum_j m_j (v_j - v_i) / rho_ij W_ij (fluid j).
//!
//! Each particle reads its neighbours and writes only its own entries, in an order fixed by
//! the positions, so results do not depend on the number of threads.

use crate::diffusion::DensityDiffusion;
use crate::gather::{Aux, GatherContext, Scratch};
use crate::loads::{BodyLoad, LoadSensor};
use crate::rhs::{Derivatives, ForceModel, ModelNames};
use crate::shifting::{ShiftContext, Shifting};
use crate::viscosity::Viscosity;
use crate::SolverError;
use rayon::prelude::*;
use sph_boundary::{BoundaryContext, BoundaryModel, WallCoupling};
use sph_core::{EquationOfState, ParticleKind, ParticleSet, Periodicity, Real, State, Vector};
use sph_kernels::Kernel;
use sph_neighbours::{CellList, NeighbourSearch, VerletList};

/// Skin of the Verlet neighbour list as a fraction of the search radius: the list is rebuilt
/// when a particle has moved 5% of the radius from the particles' common motion.
const SKIN_FRACTION: Real = 0.1;

/// Parameters of the physics shared by all models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicsParams<const D: usize> {
    /// Gravitational acceleration, m/s^2.
    pub gravity: Vector<D>,
    /// XSPH coefficient epsilon, in [0, 1].
    pub xsph_epsilon: Real,
    /// CFL number C of dt = C min(dt_force, dt_acoustic, dt_viscous), in (0, 1].
    pub cfl: Real,
    /// Periodic axes of the domain (pair vectors are taken to the nearest image).
    pub periodicity: Periodicity<D>,
}

impl<const D: usize> PhysicsParams<D> {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), SolverError> {
        if !(self.xsph_epsilon >= 0.0 && self.xsph_epsilon <= 1.0) {
            return Err(SolverError::config("xsph_epsilon", self.xsph_epsilon, "a number in [0, 1]"));
        }
        if !(self.cfl > 0.0 && self.cfl <= 1.0) {
            return Err(SolverError::config("cfl", self.cfl, "a number in (0, 1]"));
        }
        if !self.gravity.iter().all(|g| g.is_finite()) {
            return Err(SolverError::config("gravity", format!("{:?}", self.gravity), "finite components"));
        }
        if let Err(message) = self.periodicity.validate() {
            return Err(SolverError::config("periodicity", message, "finite origins and positive periods"));
        }
        Ok(())
    }
}

/// WCSPH physics generic over kernel, viscosity and density diffusion (chosen once, at the
/// top), with a boundary model behind a trait object.
pub struct Wcsph<const D: usize, K: Kernel<D>, V: Viscosity<D>, Dd: DensityDiffusion<D>> {
    kernel: K,
    viscosity: V,
    diffusion: Dd,
    eos: Box<dyn EquationOfState>,
    boundary: Box<dyn BoundaryModel<D, K>>,
    params: PhysicsParams<D>,
    search: VerletList<D>,
    sorter: CellList<D>,
    derivs: Derivatives<D>,
    aux: Vec<Aux>,
    dt_stable: Real,
    loads: LoadSensor<D>,
    shifting: Option<Box<dyn Shifting<D, K>>>,
    shifts: Vec<Vector<D>>,
    /// Wall particles, passive in the neighbour list: their rows hold only the fluid (and
    /// buffer) neighbours, the only ones their sums use (fixed walls have no wall-wall term).
    passive: Vec<bool>,
    /// Whether every particle had the same h at the last list update (no refinement): the
    /// gather then reads no h per pair.
    uniform_h: bool,
}

impl<const D: usize, K: Kernel<D>, V: Viscosity<D>, Dd: DensityDiffusion<D>> std::fmt::Debug
    for Wcsph<D, K, V, Dd>
{
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.names())
    }
}

impl<const D: usize, K: Kernel<D>, V: Viscosity<D>, Dd: DensityDiffusion<D>> Wcsph<D, K, V, Dd> {
    /// Assembles the physics. Fails on out-of-range parameters.
    pub fn new(
        kernel: K,
        viscosity: V,
        diffusion: Dd,
        eos: Box<dyn EquationOfState>,
        boundary: Box<dyn BoundaryModel<D, K>>,
        params: PhysicsParams<D>,
    ) -> Result<Self, SolverError> {
        params.validate()?;
        let mut search = VerletList::new(SKIN_FRACTION)?;
        search.set_periodicity(params.periodicity);
        let mut sorter = CellList::new();
        sorter.set_periodicity(params.periodicity);
        Ok(Self {
            kernel,
            viscosity,
            diffusion,
            eos,
            boundary,
            params,
            search,
            sorter,
            derivs: Derivatives::default(),
            aux: Vec::new(),
            dt_stable: Real::INFINITY,
            loads: LoadSensor::default(),
            shifting: None,
            shifts: Vec::new(),
            passive: Vec::new(),
            uniform_h: false,
        })
    }

    /// Declares the bodies whose loads are computed: wall particles with the value b + 1 in
    /// the field [`sph_boundary::BODY`] belong to body b, whose moment is taken about
    /// `reference_points[b]`, m.
    pub fn with_bodies(mut self, reference_points: Vec<Vector<D>>) -> Self {
        self.loads = LoadSensor::new(reference_points);
        self
    }

    /// Adds particle shifting after every step (off by default).
    pub fn with_shifting(mut self, shifting: Box<dyn Shifting<D, K>>) -> Self {
        self.shifting = Some(shifting);
        self
    }

    /// The neighbour list of the last evaluation.
    pub fn neighbour_list(&self) -> &VerletList<D> {
        &self.search
    }

    fn update_search(&mut self, particles: &mut ParticleSet<D>, reorder: bool) -> Result<(), SolverError> {
        let (h_min, h_max) = (particles.min_smoothing_length(), particles.max_smoothing_length());
        self.uniform_h = h_min == h_max;
        let radius = K::SUPPORT * h_max;
        if reorder {
            // Sort by cell for locality; the new generation forces a list rebuild below.
            self.sorter.update(particles.positions(), radius)?;
            particles.permute(self.sorter.cell_order())?;
        }
        // Wall rows without wall neighbours: a wall particle's continuity sum (dynamic walls)
        // and the load on it see only the fluid, and a wall-wall pair of fixed walls adds
        // exactly zero to both. In 3D the walls outnumber the fluid and most of their pairs
        // were wall-wall ones.
        self.set_passive(particles);
        // Uniform h: one radius (what every unrefined run does). Variable h (a refined run):
        // rows by each pair's own support, so fine particles do not carry the coarse radius.
        if h_min == h_max {
            self.search.update_with_passive(
                particles.positions(),
                radius,
                particles.generation(),
                &self.passive,
            )?;
        } else {
            self.search.update_variable_h_with_passive(
                particles.positions(),
                particles.smoothing_lengths(),
                K::SUPPORT,
                particles.generation(),
                &self.passive,
            )?;
        }
        Ok(())
    }

    /// The particles whose list rows hold only active neighbours: the walls.
    fn set_passive(&mut self, particles: &ParticleSet<D>) {
        self.passive.clear();
        self.passive.extend(particles.kinds().iter().map(|&k| k == ParticleKind::Boundary));
    }

    /// Pressure of every particle from its density.
    fn equation_of_state_pass(&mut self, particles: &mut ParticleSet<D>) {
        let eos = &*self.eos;
        let f = particles.fields_mut();
        (f.pressure, &*f.density)
            .into_par_iter()
            .with_min_len(1024)
            .for_each(|(p, &rho)| *p = eos.pressure(rho));
    }

    /// Per-particle factors of the pair terms, after the boundary model set the walls.
    fn pair_factor_pass(&mut self, particles: &ParticleSet<D>) {
        let eos = &*self.eos;
        let (rho, pre, mass) = (particles.densities(), particles.pressures(), particles.masses());
        self.aux.resize(rho.len(), Aux::default());
        self.aux.par_iter_mut().with_min_len(1024).enumerate().for_each(|(i, a)| {
            let inv_rho = 1.0 / rho[i];
            let c = eos.sound_speed(rho[i]);
            *a = Aux { p_rho2: pre[i] * inv_rho * inv_rho, vol: mass[i] * inv_rho, c, inv_c: 1.0 / c };
        });
    }

    /// Everything the pair sums read, borrowed from the particles and from `self`.
    fn context<'a>(&'a self, particles: &'a ParticleSet<D>) -> GatherContext<'a, D, K, V, Dd> {
        debug_assert!(
            !self.uniform_h || particles.min_smoothing_length() == particles.max_smoothing_length(),
            "h changed after the list update"
        );
        GatherContext {
            pos: particles.positions(),
            vel: particles.velocities(),
            rho: particles.densities(),
            mass: particles.masses(),
            hs: particles.smoothing_lengths(),
            kind: particles.kinds(),
            aux: &self.aux,
            list: &self.search,
            kernel: self.kernel,
            visc: self.viscosity,
            diff: self.diffusion,
            eps: self.params.xsph_epsilon,
            gravity: self.params.gravity,
            walls_in_sums: self.boundary.coupling() == WallCoupling::Particles,
            walls_feel_tension: self.boundary.walls_feel_tension(),
            periodicity: self.params.periodicity,
            periodic: self.params.periodicity.is_periodic(),
            uniform_h: self.uniform_h,
        }
    }

    fn gather(&mut self, particles: &ParticleSet<D>) {
        let mut d = std::mem::take(&mut self.derivs);
        let ctx = self.context(particles);
        let walls_evolve = self.boundary.evolves_wall_density();
        d.resize(ctx.pos.len());
        (&mut d.drho_dt[..], &mut d.accel[..], &mut d.xsph[..], &mut d.mu_max[..])
            .into_par_iter()
            .with_min_len(256)
            .enumerate()
            .for_each_init(Box::<Scratch<D>>::default, |s, (i, (drho, acc, xsph, mu))| {
                (*drho, *acc, *xsph, *mu) = ctx.rates_fast(i, walls_evolve, s)
            });
        self.derivs = d;
    }

    /// Force and moment of the fluid on every body, from the pair terms of the last gather.
    /// Left as they are when the wall model's walls are not in the fluid's sums.
    fn body_pass(&mut self, particles: &ParticleSet<D>) {
        if self.boundary.coupling() != WallCoupling::Particles {
            return;
        }
        let mut loads = std::mem::take(&mut self.loads);
        loads.measure(&self.context(particles), particles, &self.params.periodicity);
        self.loads = loads;
    }

    fn compute_time_step(&mut self, particles: &ParticleSet<D>) {
        let kind = particles.kinds();
        let hs = particles.smoothing_lengths();
        let d = &self.derivs;
        let aux = &self.aux[..];
        let visc = self.viscosity;
        // A halo copy's neighbourhood is cut at the edge of the halo: the process that owns the
        // particle limits the step by it.
        let own = particles.owns();
        let dt = (0..kind.len())
            .into_par_iter()
            .with_min_len(1024)
            .filter(|&i| kind[i] == ParticleKind::Fluid && own(i))
            .map(|i| {
                let h = hs[i];
                let a = d.accel[i].norm();
                let dt_f = if a > 0.0 { (h / a).sqrt() } else { Real::INFINITY };
                let dt_cv = h / (aux[i].c + d.mu_max[i]);
                dt_f.min(dt_cv).min(visc.time_step_limit(h))
            })
            .reduce(|| Real::INFINITY, Real::min);
        // With no fluid particle nothing limits dt: fall back to the acoustic limit h/c0.
        let dt = if dt.is_finite() {
            dt
        } else {
            particles.max_smoothing_length() / self.eos.reference_sound_speed()
        };
        self.dt_stable = self.params.cfl * dt;
    }
}

impl<const D: usize, K: Kernel<D>, V: Viscosity<D>, Dd: DensityDiffusion<D>> ForceModel<D>
    for Wcsph<D, K, V, Dd>
{
    fn initialise(&mut self, particles: &mut ParticleSet<D>) -> Result<(), SolverError> {
        self.boundary.initialise(particles, &*self.eos)?;
        self.loads.initialise(particles)
    }

    fn update_state(&mut self, particles: &mut ParticleSet<D>, reorder: bool) -> Result<(), SolverError> {
        self.update_search(particles, reorder)?;
        self.equation_of_state_pass(particles);
        Ok(())
    }

    fn neighbour_cells(&self) -> &CellList<D> {
        self.search.cells()
    }

    fn compute_rates(&mut self, particles: &mut ParticleSet<D>, time: Real) -> Result<(), SolverError> {
        let ctx = BoundaryContext {
            kernel: self.kernel,
            search: self.search.cells(),
            eos: &*self.eos,
            gravity: self.params.gravity,
            time,
        };
        self.boundary.prepare(particles, &ctx);
        self.pair_factor_pass(particles);
        self.gather(particles);
        if self.boundary.coupling() == WallCoupling::ForceOnly {
            let ctx = BoundaryContext {
                kernel: self.kernel,
                search: self.search.cells(),
                eos: &*self.eos,
                gravity: self.params.gravity,
                time,
            };
            self.boundary.add_forces(particles, &ctx, &mut self.derivs.accel);
        }
        self.body_pass(particles);
        self.compute_time_step(particles);
        Ok(())
    }

    fn derivatives(&self) -> &Derivatives<D> {
        &self.derivs
    }

    fn stable_time_step(&self) -> Real {
        self.dt_stable
    }

    fn evolves_wall_density(&self) -> bool {
        self.boundary.evolves_wall_density()
    }

    fn after_update(&mut self, particles: &mut ParticleSet<D>) {
        self.boundary.after_update(particles, &*self.eos);
    }

    fn eos(&self) -> &dyn EquationOfState {
        &*self.eos
    }

    fn gravity(&self) -> Vector<D> {
        self.params.gravity
    }

    fn periodicity(&self) -> Periodicity<D> {
        self.params.periodicity
    }

    fn body_loads(&self) -> Option<&[BodyLoad<D>]> {
        (self.boundary.coupling() == WallCoupling::Particles).then_some(self.loads.loads())
    }

    fn shift(&mut self, particles: &mut ParticleSet<D>, dt: Real) -> usize {
        let Some(shifting) = &self.shifting else {
            return 0;
        };
        let mut out = std::mem::take(&mut self.shifts);
        out.resize(particles.len(), Vector::<D>::zeros());
        let ctx = ShiftContext {
            pos: particles.positions(),
            mass: particles.masses(),
            rho: particles.densities(),
            hs: particles.smoothing_lengths(),
            kind: particles.kinds(),
            list: &self.search,
            kernel: self.kernel,
            periodicity: self.params.periodicity,
        };
        // The list belongs to the positions of the step's last evaluation; a structural
        // change since (none happens inside a step) would make its rows stale.
        if self.search.rows() != particles.len() {
            self.shifts = out;
            return 0;
        }
        let capped = shifting.displacements(&ctx, dt, &mut out);
        crate::shifting::apply(particles, &out);
        self.shifts = out;
        capped
    }

    /// A removal since the list's last build or renumbering (an outlet's, an inlet's) is
    /// followed by renumbering the list, which gives the rows a build from the kept reference
    /// positions gives (`VerletList::follow_removals`), so a checkpoint taken now restores the
    /// same list. Only removals made since the list was last brought up to date are followed:
    /// an outlet takes a few particles at most steps, and each forced a full build before.
    fn follow_removals(&mut self, particles: &ParticleSet<D>) {
        let now = particles.generation();
        if let Some(built) = self.search.generation().filter(|&g| g != now) {
            if let Some(map) = particles.removals_since(built) {
                self.search.follow_removals(&map, now);
            }
        }
    }

    fn neighbour_builds(&self) -> (u64, u64) {
        (self.search.builds(), self.search.followed_removals())
    }

    /// The neighbour list's last build: a restored run rebuilds it from the same positions,
    /// so its rows (and the order of every pair sum), its cells and its next rebuild are those
    /// of the run that saved it. A list made stale by particles created since its build (or
    /// removed, where it could not follow them) is not saved: both runs rebuild it at the next
    /// evaluation. Everything else the
    /// model holds is recomputed at every evaluation.
    fn save_state(&self, prefix: &str, particles: &ParticleSet<D>, s: &mut State) {
        match self.search.last_build(particles.generation()) {
            None => s.put_count(format!("{prefix}.search.built"), 0),
            Some((reference, hs, radius, kappa)) => {
                s.put_count(format!("{prefix}.search.built"), 1);
                s.put_vectors(format!("{prefix}.search.reference"), reference);
                s.put_reals(format!("{prefix}.search.reference_h"), hs);
                s.put_reals(format!("{prefix}.search.radius_kappa"), &[radius, kappa]);
            }
        }
    }

    fn restore_state(
        &mut self,
        prefix: &str,
        particles: &ParticleSet<D>,
        s: &State,
    ) -> Result<(), SolverError> {
        if s.count(&format!("{prefix}.search.built"))? == 0 {
            return Ok(());
        }
        let n = particles.len();
        let reference = s.vectors::<D>(&format!("{prefix}.search.reference"), Some(n))?;
        let key = format!("{prefix}.search.reference_h");
        let hs = s.reals(&key)?;
        if !(hs.is_empty() || hs.len() == n) {
            return Err(sph_core::CoreError::State {
                key,
                problem: format!("holds {} smoothing lengths for {n} particles", hs.len()),
            }
            .into());
        }
        let rk = s.reals_n(&format!("{prefix}.search.radius_kappa"), 2)?;
        self.set_passive(particles);
        self.search.rebuild_from(&reference, hs, rk[0], rk[1], particles.generation(), &self.passive)?;
        Ok(())
    }

    fn names(&self) -> ModelNames {
        ModelNames {
            dimension: D,
            kernel: K::NAME,
            viscosity: V::NAME,
            diffusion: Dd::NAME,
            boundary: self.boundary.name(),
            shifting: self.shifting.as_ref().map_or("none", |s| s.name()),
        }
    }
}
