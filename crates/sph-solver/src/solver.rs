//! The time loop driver: steps, the open boundaries of each step, periodic reordering, and
//! stability checks.

use crate::integrator::Integrator;
use crate::rhs::Derivatives;
use crate::{format_vector, ForceModel, RightHandSide, SolverError};
use rayon::prelude::*;
use sph_boundary::open::{Exchange, NoOpenBoundaries, OpenBoundaries};
use sph_boundary::Mirror;
use sph_core::{ParticleId, ParticleKind, ParticleSet, Real, State, Vector};
use sph_refine::{Ledger, NoRefinement, Refiner};

/// Bounds that a healthy run stays inside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits<const D: usize> {
    /// Lower corner of the domain, m.
    pub domain_min: Vector<D>,
    /// Upper corner of the domain, m.
    pub domain_max: Vector<D>,
    /// Smallest admissible fluid density, kg/m^3.
    pub density_min: Real,
    /// Largest admissible fluid density, kg/m^3.
    pub density_max: Real,
}

/// What a solver is made of.
pub struct SolverParts<const D: usize> {
    /// The particles at the start.
    pub particles: ParticleSet<D>,
    /// The physics.
    pub model: Box<dyn ForceModel<D>>,
    /// The open boundaries (inlet and outlet zones) of every step.
    pub open: Box<dyn OpenBoundaries<D>>,
    /// The time integrator.
    pub integrator: Box<dyn Integrator<D>>,
    /// Bounds that a healthy run stays inside.
    pub limits: Limits<D>,
    /// Sort the particles by cell every this many steps (0: never).
    pub reorder_every: u64,
    /// Splitting and merging after each step ([`NoRefinement`]: uniform resolution).
    pub refine: Box<dyn Refiner<D>>,
    /// A symmetry plane's mirror images, refreshed before each step (`None`: no plane).
    pub symmetry: Option<Mirror<D>>,
}

impl<const D: usize> SolverParts<D> {
    /// The parts of a run without open boundaries.
    pub fn closed(
        particles: ParticleSet<D>,
        model: Box<dyn ForceModel<D>>,
        integrator: Box<dyn Integrator<D>>,
        limits: Limits<D>,
        reorder_every: u64,
    ) -> Self {
        Self {
            particles,
            model,
            open: Box::new(NoOpenBoundaries),
            integrator,
            limits,
            reorder_every,
            refine: Box::new(NoRefinement),
            symmetry: None,
        }
    }
}

/// The right-hand side as a step evaluates it: the force model's two stages with the open
/// boundaries setting their buffer particles in between (after the pressures, before the
/// wall model, which reads the buffer particles' state).
struct StepRhs<'a, const D: usize> {
    model: &'a mut dyn ForceModel<D>,
    open: &'a mut dyn OpenBoundaries<D>,
    reduction: &'a mut dyn TimeStepReduction,
}

/// How the step size of one process becomes the step of the run: the identity for a run in
/// one process, the minimum over all processes for a distributed run.
pub trait TimeStepReduction: Send {
    /// The step every process takes, from this process's stable step, s.
    fn reduce(&mut self, dt: Real) -> Real;
}

/// The step of a run in one process: its own.
#[derive(Debug, Clone, Copy, Default)]
pub struct OwnTimeStep;

impl TimeStepReduction for OwnTimeStep {
    fn reduce(&mut self, dt: Real) -> Real {
        dt
    }
}

impl<const D: usize> RightHandSide<D> for StepRhs<'_, D> {
    fn evaluate(
        &mut self,
        particles: &mut ParticleSet<D>,
        time: Real,
        reorder: bool,
    ) -> Result<(), SolverError> {
        self.model.update_state(particles, reorder)?;
        let (cells, eos, gravity) = (self.model.neighbour_cells(), self.model.eos(), self.model.gravity());
        self.open.prepare(particles, cells, eos, gravity, time);
        self.model.compute_rates(particles, time)
    }

    fn derivatives(&self) -> &Derivatives<D> {
        self.model.derivatives()
    }

    fn stable_time_step(&mut self) -> Real {
        self.reduction.reduce(self.model.stable_time_step())
    }

    fn evolves_wall_density(&self) -> bool {
        self.model.evolves_wall_density()
    }

    fn after_update(&mut self, particles: &mut ParticleSet<D>) {
        self.model.after_update(particles)
    }
}

/// Drives a run: owns the particles, the force model, the open boundaries and the integrator.
pub struct Solver<const D: usize> {
    particles: ParticleSet<D>,
    model: Box<dyn ForceModel<D>>,
    open: Box<dyn OpenBoundaries<D>>,
    integrator: Box<dyn Integrator<D>>,
    limits: Limits<D>,
    time: Real,
    steps: u64,
    reorder_every: u64,
    last_dt: Real,
    /// What crossed the open boundaries since the start.
    exchanged: Exchange,
    refine: Box<dyn Refiner<D>>,
    /// What refinement split and merged since the start (the initial refinement included).
    refined: Ledger,
    /// The id counter as the last step's refinement pass began.
    refine_first: ParticleId,
    /// Whether the caller fits the fields after a refinement pass ([`Solver::fit_refinement`],
    /// a distributed run: once the halo holds every rank's new particles), and whether a pass
    /// waits for it.
    refine_deferred: bool,
    refine_pending: bool,
    /// Particle shifts capped since the start.
    capped_shifts: u64,
    reduction: Box<dyn TimeStepReduction>,
    symmetry: Option<Mirror<D>>,
}

impl<const D: usize> std::fmt::Debug for Solver<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Solver({}, {}, t = {}, step {})",
            self.model.names(),
            self.integrator.name(),
            self.time,
            self.steps
        )
    }
}

impl<const D: usize> Solver<D> {
    /// Builds a solver, initialising the model, the open boundaries (which fill their zones)
    /// and the integrator on the particles.
    pub fn new(parts: SolverParts<D>) -> Result<Self, SolverError> {
        let SolverParts {
            mut particles,
            mut model,
            mut open,
            mut integrator,
            limits,
            reorder_every,
            mut refine,
            mut symmetry,
        } = parts;
        model.initialise(&mut particles)?;
        open.initialise(&mut particles, model.eos())?;
        // A split lays no daughter beyond the plane.
        if let Some(m) = &symmetry {
            refine.mirror_across(m.plane());
        }
        // The initial refinement before the integrator registers its fields (zero for all).
        let refined = refine.initialise(&mut particles)?;
        integrator.initialise(&mut particles)?;
        // The images last, so they carry every field the parts registered.
        if let Some(m) = &mut symmetry {
            m.initialise(&mut particles)?;
            // The initial refinement fitted h without the images: fitted again with them (the
            // fit reads only positions, volumes and levels, so this is the fit the whole
            // domain makes), and the images refreshed with it.
            if refined.splits + refined.merges > 0 {
                refine.settle(&mut particles, true)?;
                m.update(&mut particles)?;
            }
        }
        let s = Self {
            refine_first: particles.next_id(),
            refine_deferred: false,
            refine_pending: false,
            particles,
            model,
            open,
            integrator,
            limits,
            time: 0.0,
            steps: 0,
            reorder_every,
            last_dt: 0.0,
            exchanged: Exchange::default(),
            refine,
            refined,
            capped_shifts: 0,
            reduction: Box::new(OwnTimeStep),
            symmetry,
        };
        s.check()?;
        Ok(s)
    }

    /// Advances one step; returns the step size, s. On instability the state is left as it
    /// was after the failed step, for output.
    pub fn step(&mut self) -> Result<Real, SolverError> {
        if let Some(m) = &mut self.symmetry {
            m.update(&mut self.particles)?;
        }
        let reorder = self.reorder_every > 0 && self.steps.is_multiple_of(self.reorder_every);
        let mut rhs =
            StepRhs { model: &mut *self.model, open: &mut *self.open, reduction: &mut *self.reduction };
        let dt = self.integrator.step(&mut self.particles, &mut rhs, self.time, reorder)?;
        self.capped_shifts += self.model.shift(&mut self.particles, dt) as u64;
        self.time += dt;
        self.steps += 1;
        self.last_dt = dt;
        self.exchanged += self.open.exchange(&mut self.particles, self.model.eos(), self.time, dt);
        self.refine_first = self.particles.next_id();
        if self.refine.due(self.steps) {
            let ledger = self.refine.pass(&mut self.particles)?;
            self.refined += ledger;
            if self.refine_deferred {
                self.refine_pending = true;
            } else {
                self.settle_refinement(ledger.splits + ledger.merges > 0)?;
            }
        }
        if let Some(m) = &mut self.symmetry {
            m.follow_removals(&mut self.particles);
        }
        self.model.follow_removals(&self.particles);
        let periodicity = self.model.periodicity();
        if periodicity.is_periodic() {
            self.particles
                .positions_mut()
                .par_iter_mut()
                .with_min_len(4096)
                .for_each(|x| *x = periodicity.wrap(*x));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SolverError::Unstable {
                time: self.time,
                step: self.steps,
                id: u64::MAX,
                reason: format!("time step {dt} s is not positive and finite"),
                position: "-".into(),
            });
        }
        self.check()?;
        Ok(dt)
    }

    /// Checks every fluid particle for a NaN, a position outside the domain, or a density
    /// outside the admissible band. Reports the lowest index at fault (deterministic).
    pub fn check(&self) -> Result<(), SolverError> {
        if !self.any_suspect() {
            return Ok(());
        }
        let p = &self.particles;
        let (pos, vel, rho, kind) = (p.positions(), p.velocities(), p.densities(), p.kinds());
        let l = &self.limits;
        let periodicity = self.model.periodicity();
        // A halo copy (a distributed run) is checked by its owner, where its state is whole.
        let own = p.owns();
        let fault = (0..p.len()).into_par_iter().with_min_len(4096).find_map_first(|i| {
            if kind[i] != ParticleKind::Fluid || !own(i) {
                return None;
            }
            let (x, v, r) = (pos[i], vel[i], rho[i]);
            if !(x.iter().all(|c| c.is_finite()) && v.iter().all(|c| c.is_finite()) && r.is_finite()) {
                return Some((
                    i,
                    format!("has a non-finite state (velocity {}, density {r})", format_vector(&v)),
                ));
            }
            if (0..D).any(|k| {
                !periodicity.is_axis_periodic(k) && (x[k] < l.domain_min[k] || x[k] > l.domain_max[k])
            }) {
                return Some((
                    i,
                    format!(
                        "left the domain {} .. {}",
                        format_vector(&l.domain_min),
                        format_vector(&l.domain_max)
                    ),
                ));
            }
            if r < l.density_min || r > l.density_max {
                return Some((
                    i,
                    format!(
                        "has density {r:.3} kg/m^3 outside the admissible band [{}, {}]",
                        l.density_min, l.density_max
                    ),
                ));
            }
            None
        });
        match fault {
            None => Ok(()),
            Some((i, reason)) => Err(SolverError::Unstable {
                time: self.time,
                step: self.steps,
                id: p.ids()[i].0,
                reason,
                position: format_vector(&pos[i]),
            }),
        }
    }

    /// Whether any fluid particle might fail [`Self::check`]: the same tests without the
    /// message or the ownership, in blocks with no branch per particle, which the compiler
    /// vectorises. The full check, which finds the lowest index at fault, runs only when this
    /// says so (it took 5% of the 2D dam break's time, every step).
    fn any_suspect(&self) -> bool {
        let p = &self.particles;
        let l = &self.limits;
        let periodicity = self.model.periodicity();
        let (lo, hi): (Vector<D>, Vector<D>) = (
            Vector::<D>::from_fn(|k, _| {
                if periodicity.is_axis_periodic(k) {
                    Real::NEG_INFINITY
                } else {
                    l.domain_min[k]
                }
            }),
            Vector::<D>::from_fn(|k, _| {
                if periodicity.is_axis_periodic(k) {
                    Real::INFINITY
                } else {
                    l.domain_max[k]
                }
            }),
        );
        let (dmin, dmax) = (l.density_min, l.density_max);
        const BLOCK: usize = 4096;
        let (pos, vel, rho, kind) = (p.positions(), p.velocities(), p.densities(), p.kinds());
        (pos.par_chunks(BLOCK), vel.par_chunks(BLOCK), rho.par_chunks(BLOCK), kind.par_chunks(BLOCK))
            .into_par_iter()
            .any(|(x, v, r, k)| {
                let mut bad = false;
                for i in 0..x.len().min(v.len()).min(r.len()).min(k.len()) {
                    // NaN fails every comparison, so it is caught as out of range.
                    let mut ok = (r[i] >= dmin) & (r[i] <= dmax) & (r[i].abs() < Real::INFINITY);
                    for d in 0..D {
                        ok &= (x[i][d] >= lo[d]) & (x[i][d] <= hi[d]) & (x[i][d].abs() < Real::INFINITY);
                        ok &= v[i][d].abs() < Real::INFINITY;
                    }
                    bad |= (k[i] == ParticleKind::Fluid) & !ok;
                }
                bad
            })
    }

    /// Writes everything the next step depends on under `solver.`: the particles (every
    /// column, ids and the id counter), time, step, last step size, the books of the open
    /// boundaries and of refinement, the force model's neighbour list, the zones and the
    /// integrator (its corrector phase). A solver built from the same case and restored from
    /// it with [`Solver::restore_state`] takes the same steps, bit for bit.
    pub fn save_state(&self, s: &mut State) {
        s.put_text("solver.describe", &self.describe());
        self.particles.save_state("solver.particles", s);
        s.put_reals("solver.clock", &[self.time, self.last_dt]);
        s.put_counts("solver.counts", &[self.steps, self.capped_shifts]);
        self.exchanged.save_state("solver.exchanged", s);
        let l = &self.refined;
        s.put_counts(
            "solver.refined.counts",
            &[l.splits, l.merges, l.blocked, l.merge_blocked, l.created, l.removed, l.mirrored],
        );
        s.put_reals("solver.refined.mass", &[l.mass_created, l.mass_removed]);
        self.model.save_state("solver.model", &self.particles, s);
        self.open.save_state("solver.open", s);
        self.integrator.save_state("solver.integrator", s);
        if let Some(m) = &self.symmetry {
            m.save_state("solver.symmetry", s);
        }
    }

    /// Replaces the state of this solver (built from the same case) with what
    /// [`Solver::save_state`] wrote. On error the solver is in an unspecified state and must
    /// be dropped.
    pub fn restore_state(&mut self, s: &State) -> Result<(), SolverError> {
        let saved = s.text("solver.describe")?;
        if saved != self.describe() {
            return Err(sph_core::CoreError::State {
                key: "solver.describe".into(),
                problem: format!("is `{saved}`, this run is `{}`", self.describe()),
            }
            .into());
        }
        self.particles.restore_state("solver.particles", s)?;
        let clock = s.reals_n("solver.clock", 2)?;
        if !(clock.iter().all(|t| t.is_finite() && *t >= 0.0)) {
            return Err(sph_core::CoreError::State {
                key: "solver.clock".into(),
                problem: format!(
                    "holds time {} s and step {} s, expected finite times >= 0",
                    clock[0], clock[1]
                ),
            }
            .into());
        }
        (self.time, self.last_dt) = (clock[0], clock[1]);
        let c = s.counts_n("solver.counts", 2)?;
        let (steps, capped) = (c[0], c[1]);
        if steps == u64::MAX || capped == u64::MAX {
            return Err(sph_core::CoreError::State {
                key: "solver.counts".into(),
                problem: format!("holds {steps} steps and {capped} capped shifts; the count could not go on"),
            }
            .into());
        }
        (self.steps, self.capped_shifts) = (steps, capped);
        self.exchanged = Exchange::restore_state("solver.exchanged", s)?;
        // Checkpoints written before merge_blocked existed hold five counts, and those
        // written before mirrored existed six.
        let key = "solver.refined.counts";
        let c: [u64; 7] = match *s.counts(key)? {
            [a, b, c, d, e] => [a, b, c, 0, d, e, 0],
            [a, b, c, d, e, f] => [a, b, c, d, e, f, 0],
            _ => {
                let v = s.counts_n(key, 7)?;
                std::array::from_fn(|k| v[k])
            }
        };
        let m = s.reals_n("solver.refined.mass", 2)?;
        self.refined = Ledger {
            splits: c[0],
            merges: c[1],
            blocked: c[2],
            merge_blocked: c[3],
            created: c[4],
            removed: c[5],
            mirrored: c[6],
            mass_created: m[0],
            mass_removed: m[1],
        };
        self.model.restore_state("solver.model", &self.particles, s)?;
        self.open.restore_state("solver.open", s)?;
        self.integrator.restore_state("solver.integrator", s)?;
        if let Some(m) = &mut self.symmetry {
            m.restore_state("solver.symmetry", &self.particles, s)?;
        }
        self.check()
    }

    /// The particles, a symmetry plane's images included (halo rows, [`ParticleSet::owns`]);
    /// [`Solver::own_particles`] leaves them out.
    pub fn particles(&self) -> &ParticleSet<D> {
        &self.particles
    }

    /// The particles of the domain: [`Solver::particles`] without a symmetry plane's images
    /// (a copy when there are images, else the set itself).
    pub fn own_particles(&self) -> std::borrow::Cow<'_, ParticleSet<D>> {
        match &self.symmetry {
            Some(m) if m.image_count() > 0 => {
                let mut own = self.particles.clone();
                let own_rows = self.particles.owns();
                own.remove_where(|i| !own_rows(i));
                std::borrow::Cow::Owned(own)
            }
            _ => std::borrow::Cow::Borrowed(&self.particles),
        }
    }

    /// The symmetry plane's images (`None` without a plane).
    pub fn symmetry(&self) -> Option<&Mirror<D>> {
        self.symmetry.as_ref()
    }

    /// The particles, for a driver that moves them between processes between steps (a
    /// distributed run's migration and halo). Whatever it adds must carry the fields the parts
    /// registered, as [`ParticleSet::append_encoded`] does.
    pub fn particles_mut(&mut self) -> &mut ParticleSet<D> {
        &mut self.particles
    }

    /// Sets how this process's stable step becomes the step it takes (default: its own).
    pub fn set_time_step_reduction(&mut self, reduction: Box<dyn TimeStepReduction>) {
        self.reduction = reduction;
    }

    /// Simulated time, s.
    pub fn time(&self) -> Real {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Neighbour-list builds so far, and the removals the list followed without a build.
    pub fn neighbour_builds(&self) -> (u64, u64) {
        self.model.neighbour_builds()
    }

    /// The last step size, s.
    pub fn last_dt(&self) -> Real {
        self.last_dt
    }

    /// Particles created and removed, and mass in and out, at the open boundaries since the
    /// start.
    pub fn exchanged(&self) -> Exchange {
        self.exchanged
    }

    /// What refinement split and merged since the start, the initial refinement included.
    pub fn refined(&self) -> Ledger {
        self.refined
    }

    /// From now on a step's refinement pass splits and merges but leaves the fields (the
    /// smoothing lengths) to [`Solver::fit_refinement`]: for a distributed run, whose ranks
    /// fit h once every rank's new particles are in their neighbours' halos.
    pub fn defer_refinement_fit(&mut self) {
        self.refine_deferred = true;
    }

    /// After a step whose refinement pass was deferred: fits the fields if `changed` (a pass
    /// changed the particles on any rank). Does nothing if no pass is waiting.
    pub fn fit_refinement(&mut self, changed: bool) -> Result<(), SolverError> {
        if std::mem::take(&mut self.refine_pending) {
            self.settle_refinement(changed)?;
        }
        Ok(())
    }

    /// Fits the fields after a refinement pass that `changed` the particles. With a symmetry
    /// plane the images are laid afresh first (the set changed), so the fit near the plane
    /// reads the images of the new particles, not those of the parents a split removed; in a
    /// distributed run the settlement before this dropped them with the halo.
    fn settle_refinement(&mut self, changed: bool) -> Result<(), SolverError> {
        if changed {
            if let Some(m) = &mut self.symmetry {
                m.update(&mut self.particles)?;
            }
        }
        self.refine.settle(&mut self.particles, changed)?;
        Ok(())
    }

    /// The id counter as the last step's refinement pass began: the particles that pass
    /// created have ids from it on, those the step's open boundaries created ids below it.
    pub fn refinement_first_id(&self) -> ParticleId {
        self.refine_first
    }

    /// Particle shifts capped at a tenth of the spacing since the start.
    pub fn capped_shifts(&self) -> u64 {
        self.capped_shifts
    }

    /// The force model.
    pub fn model(&self) -> &dyn ForceModel<D> {
        &*self.model
    }

    /// One line describing the configuration.
    pub fn describe(&self) -> String {
        format!("{}, integrator {}", self.model.names(), self.integrator.name())
    }
}
