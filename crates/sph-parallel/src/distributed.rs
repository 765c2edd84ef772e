//! A solver across processes: each rank steps its own slab of particles with copies of its
//! neighbours' particles near the cuts (the halo), and the step size is the minimum over the
//! ranks. Between steps the halo is dropped, particles that crossed a cut move to their new
//! owner, the cuts are moved when the load drifts, and a fresh halo is copied in.

use crate::comm::Communicator;
use crate::slabs::Slabs;
use crate::ParallelError;
use sph_core::{FieldHandle, ParticleKind, ParticleSet, Real, State, Vector, HALO_COPY, HALO_FIELD};
use sph_solver::{Solver, TimeStepReduction};
use std::sync::{Arc, Mutex};

/// How a run is divided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decomposition {
    /// The axis the slabs are cut along (`None`: the longest extent of the particles).
    pub axis: Option<usize>,
    /// How far from its slab a rank needs the particles of others, m: the kernel's support
    /// radius for the plain pair sums (with dynamic walls), twice that where a step reads a
    /// neighbour's own neighbourhood (Adami walls, shifting), and mDBC's longest mirror vector
    /// on top.
    pub halo_width: Real,
    /// How far a particle may move before the halo and the owners are settled again, m. The
    /// halo reaches `halo_width + skin`; between settlements the same halo rows are refreshed
    /// in place, so each rank's neighbour list (and its own skin) is reused as in one
    /// process. 0 settles after every step.
    pub skin: Real,
    /// The weight of a wall particle in the balance, against 1 for a fluid particle (0: the
    /// cuts balance the fluid alone).
    pub wall_weight: Real,
    /// Move the cuts when the largest rank holds more than this times the mean load.
    pub rebalance_above: Real,
    /// Look at the balance every this many steps (0: never rebalance).
    pub rebalance_every: u64,
}

/// The count of a rank's particles, and of the whole run, after the last exchange.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RankCounts {
    /// Particles this rank owns.
    pub owned: usize,
    /// Halo copies it holds.
    pub halo: usize,
    /// The largest number owned by a rank.
    pub max_owned: usize,
    /// Particles owned over all ranks.
    pub total: usize,
}

/// The step size as the minimum over the ranks.
struct GlobalMin<C>(Arc<Mutex<C>>);

impl<C: Communicator> TimeStepReduction for GlobalMin<C> {
    fn reduce(&mut self, dt: Real) -> Real {
        self.0.lock().expect("communicator").min(dt)
    }
}

/// One rank of a distributed run.
pub struct Distributed<const D: usize, C: Communicator> {
    comm: Arc<Mutex<C>>,
    rank: usize,
    size: usize,
    solver: Solver<D>,
    slabs: Slabs,
    halo: FieldHandle,
    options: Decomposition,
    counts: RankCounts,
    rebalances: u64,
    /// The owned rows sent to each rank at the last settlement, and the rows of the halo each
    /// rank sent here, in the order of their blocks (as they stand after any reordering).
    sent: Vec<Vec<usize>>,
    received: Vec<Vec<usize>>,
    /// The positions at the last settlement, row by row, and the set's generation since.
    reference: Vec<Vector<D>>,
    ids: Vec<u64>,
    generation: u64,
    settlements: u64,
    created_elsewhere: u64,
}

impl<const D: usize, C: Communicator + 'static> Distributed<D, C> {
    /// Divides a solver that every rank built from the same case: the cuts balance the whole
    /// set's fluid, and each rank keeps the particles of its slab.
    pub fn new(comm: C, solver: Solver<D>, options: Decomposition) -> Result<Self, ParallelError> {
        Self::divide(comm, solver, options, None)
    }

    /// Divides as [`Distributed::new`] does, at the cuts `cuts` (increasing, one fewer than
    /// the ranks) instead of balanced ones: for a study of where the cuts fall, or a test
    /// that puts a cut through a body or an open boundary's zone. The cuts still move when
    /// the balance is looked at (`rebalance_every`), unless that is 0.
    pub fn with_cuts(
        comm: C,
        solver: Solver<D>,
        options: Decomposition,
        cuts: Vec<Real>,
    ) -> Result<Self, ParallelError> {
        if cuts.len() + 1 != comm.size() {
            return Err(ParallelError::config("cuts", cuts.len(), "one fewer cuts than ranks"));
        }
        Self::divide(comm, solver, options, Some(cuts))
    }

    fn divide(
        comm: C,
        mut solver: Solver<D>,
        options: Decomposition,
        cuts: Option<Vec<Real>>,
    ) -> Result<Self, ParallelError> {
        check_options(&options)?;
        let (rank, size) = (comm.rank(), comm.size());
        let p = solver.particles_mut();
        let halo = halo_field(p)?;
        let axis = match options.axis {
            Some(a) if a < D => a,
            Some(a) => return Err(ParallelError::config("axis", a, "0, 1 or (in 3D) 2")),
            None => longest_axis(p.positions()),
        };
        if solver.model().periodicity().is_axis_periodic(axis) {
            return Err(ParallelError::config(
                "axis",
                axis,
                "an axis that is not periodic (slabs are not cut across a period)",
            ));
        }
        let p = solver.particles_mut();
        let slabs = match cuts {
            None => local_cuts(p, axis, size, options.wall_weight)?,
            Some(c) => Slabs::new(axis, c)?,
        };
        // A symmetry plane's images of the whole set go too: each rank lays its own.
        let elsewhere: Vec<bool> = {
            let own = p.owns();
            p.positions().iter().enumerate().map(|(i, x)| slabs.owner(x[axis]) != rank || !own(i)).collect()
        };
        p.remove_where(|i| elsewhere[i]);
        let mut d = Self::assemble(comm, solver, slabs, halo, options);
        d.refresh_halo();
        Ok(d)
    }

    /// A rank of a run from its checkpoint ([`Distributed::save_state`]): `solver` built from
    /// the same case, with the same options, on as many ranks as wrote it. The rank continues
    /// with the particles, halo, cuts and books it saved, so the run takes the steps it would
    /// have taken.
    pub fn resume(
        mut comm: C,
        mut solver: Solver<D>,
        options: Decomposition,
        s: &State,
    ) -> Result<Self, ParallelError> {
        let (rank, size) = (comm.rank(), comm.size());
        let restored = restore_rank(&mut solver, &options, s, rank, size);
        // Every rank learns whether every rank's checkpoint fits before the run's first
        // collective, so none waits there for a rank that stopped here.
        let everyone = comm.min(if restored.is_ok() { 1.0 } else { 0.0 }) >= 1.0;
        let r = match (restored, everyone) {
            (Err(e), _) => return Err(e),
            (Ok(_), false) => return Err(ParallelError::PeerFailed { step: solver.steps() }),
            (Ok(r), true) => r,
        };
        let mut d = Self::assemble(comm, solver, r.slabs, r.halo, options);
        (d.sent, d.received, d.reference, d.ids) = (r.sent, r.received, r.reference, r.ids);
        (d.rebalances, d.settlements, d.created_elsewhere) = (r.books[0], r.books[1], r.books[2]);
        let c = |k: usize| r.books[k] as usize;
        d.counts = RankCounts { owned: c(3), halo: c(4), max_owned: c(5), total: c(6) };
        d.generation = d.solver.particles().generation();
        Ok(d)
    }

    /// Writes this rank's part of a checkpoint: its solver ([`Solver::save_state`]: its own
    /// particles and halo copies), the cuts, the rows of the last settlement and the books.
    pub fn save_state(&self, s: &mut State) {
        self.solver.save_state(s);
        s.put_counts("parallel.rank", &[self.rank as u64, self.size as u64, self.slabs.axis() as u64]);
        s.put_reals("parallel.cuts", self.slabs.cuts());
        for (key, rows) in [("parallel.sent", &self.sent), ("parallel.received", &self.received)] {
            let flat: Vec<u64> = rows.iter().flatten().map(|&i| i as u64).collect();
            s.put_counts(key, &flat);
            s.put_counts(format!("{key}_lengths"), &rows.iter().map(|r| r.len() as u64).collect::<Vec<_>>());
        }
        s.put_vectors("parallel.reference", &self.reference);
        s.put_counts("parallel.ids", &self.ids);
        let c = self.counts;
        s.put_counts(
            "parallel.books",
            &[
                self.rebalances,
                self.settlements,
                self.created_elsewhere,
                c.owned as u64,
                c.halo as u64,
                c.max_owned as u64,
                c.total as u64,
            ],
        );
    }

    /// The rank around `solver` (its particles already this rank's), before any halo.
    fn assemble(
        comm: C,
        mut solver: Solver<D>,
        slabs: Slabs,
        halo: FieldHandle,
        options: Decomposition,
    ) -> Self {
        let (rank, size) = (comm.rank(), comm.size());
        let comm = Arc::new(Mutex::new(comm));
        solver.set_time_step_reduction(Box::new(GlobalMin(comm.clone())));
        solver.defer_refinement_fit();
        Self {
            comm,
            rank,
            size,
            solver,
            slabs,
            halo,
            options,
            counts: RankCounts::default(),
            rebalances: 0,
            sent: vec![Vec::new(); size],
            received: vec![Vec::new(); size],
            reference: Vec::new(),
            ids: Vec::new(),
            generation: 0,
            settlements: 0,
            created_elsewhere: 0,
        }
    }

    /// Advances one step on every rank; returns the step size, s (the same on every rank).
    pub fn step(&mut self) -> Result<Real, ParallelError> {
        let first_new = self.solver.particles().next_id();
        let dt = self.solver.step();
        let refine_first = self.solver.refinement_first_id();
        // The ids this rank's refinement drew in the step (its counter past `refine_first`):
        // what it created, and any it created and removed again.
        let refined_here = if dt.is_ok() {
            self.keep_own_new(first_new, refine_first);
            self.solver.particles().next_id().0 - refine_first.0
        } else {
            0
        };
        let moved = if dt.is_ok() { self.moved() } else { 0.0 };
        // One collective tells every rank whether any failed (so none waits on a collective
        // forever), how far a particle anywhere has moved since the last settlement, and how
        // many particles each rank's refinement created.
        let ok = if dt.is_ok() { 1.0 } else { 0.0 };
        let all = self.comm().all_gather(&[ok, moved, refined_here as Real]);
        let failed = all.iter().any(|v| v[0] < 1.0);
        let moved = all.iter().map(|v| v[1]).fold(0.0, Real::max);
        let dt = match (dt, failed) {
            (Ok(dt), false) => dt,
            (Err(e), _) => return Err(e.into()),
            (Ok(_), true) => return Err(ParallelError::PeerFailed { step: self.solver.steps() }),
        };
        let drawn: Vec<u64> = all.iter().map(|v| v[2] as u64).collect();
        let refined = drawn.iter().any(|&n| n > 0);
        if refined {
            self.number_refined(refine_first, &drawn);
        }
        let every = self.options.rebalance_every;
        let rebalance_due = every > 0 && self.solver.steps().is_multiple_of(every);
        // Settle (new owners, a new halo) when a particle anywhere has moved half the skin, or
        // the set changed, or the balance is due; else refresh in place.
        let settle = rebalance_due || moved > 0.5 * self.options.skin;
        if !settle {
            self.refresh_in_place();
        } else {
            self.drop_halo();
            self.migrate();
            if rebalance_due && self.rebalance()? {
                self.migrate();
            }
            self.refresh_halo();
        }
        // A refinement pass changed the particles somewhere (and so the set, so the above
        // settled): every rank fits h now that its halo holds every rank's new particles, as
        // one process fits it after its pass, and sends its own rows' new h to the copies.
        if refined {
            // The fit can fail on one rank alone (its cell list): every rank learns of it
            // before the exchange that follows, so none waits there for it.
            let fit = self.solver.fit_refinement(true);
            let everyone = self.comm().min(if fit.is_ok() { 1.0 } else { 0.0 }) >= 1.0;
            match (fit, everyone) {
                (Err(e), _) => return Err(e.into()),
                (Ok(()), false) => return Err(ParallelError::PeerFailed { step: self.solver.steps() }),
                (Ok(()), true) => {}
            }
            self.refresh_in_place();
        } else {
            self.solver.fit_refinement(false)?;
        }
        Ok(dt)
    }

    /// Removes the particles the open boundaries created in the last step (ids from
    /// `first_new` to `refine_first`) that lie in another rank's slab. An inlet creates its
    /// particles on every rank, the same ones with the same ids (its books are the same on
    /// every rank), and each rank keeps its own: one copy of each, with the id one process
    /// gives it. (Refinement's particles, from `refine_first` on, are this rank's own: those
    /// past a cut move to their owner at the settlement the changed set brings.)
    fn keep_own_new(&mut self, first_new: sph_core::ParticleId, refine_first: sph_core::ParticleId) {
        let (axis, rank) = (self.slabs.axis(), self.rank);
        let p = self.solver.particles();
        if refine_first == first_new {
            return;
        }
        // Own rows only: a symmetry plane's images (ids marked, above any counter) are halo
        // rows, laid anew by each rank from what it holds.
        let elsewhere: Vec<bool> = {
            let own = p.owns();
            (0..p.len())
                .map(|i| {
                    let id = p.ids()[i];
                    own(i)
                        && !id.is_image()
                        && id.0 >= first_new.0
                        && id.0 < refine_first.0
                        && self.slabs.owner(p.positions()[i][axis]) != rank
                })
                .collect()
        };
        if elsewhere.iter().any(|&e| e) {
            self.created_elsewhere += self.solver.particles_mut().remove_where(|i| elsewhere[i]) as u64;
        }
    }

    /// Every rank's refinement drew its ids from the same `refine_first` (`drawn`: how many
    /// each drew); the ranks take consecutive blocks in rank order instead, and every counter
    /// moves past the last block, so ids stay unique over the run and the counters in step
    /// for the inlets. Each rank's ids from `refine_first` on lie below its own count, so the
    /// shift always fits: a failure is a bug, and it stops the job (a rank that returned here
    /// alone would leave the others waiting).
    fn number_refined(&mut self, refine_first: sph_core::ParticleId, drawn: &[u64]) {
        let before: u64 = drawn[..self.rank].iter().sum();
        let total: u64 = drawn.iter().sum();
        let next = sph_core::ParticleId(refine_first.0 + total);
        self.solver
            .particles_mut()
            .shift_ids_from(refine_first, before, next)
            .expect("a rank's new ids shift into its block");
    }

    /// The particles this rank created and left to the rank whose slab they lie in (so the
    /// sum over the ranks of the solvers' created counts, less the sum of this, is the run's).
    pub fn created_elsewhere(&self) -> u64 {
        self.created_elsewhere
    }

    /// Sends the rows of the last settlement again and writes what arrives over the halo rows
    /// it filled: the same particles, their new state.
    fn refresh_in_place(&mut self) {
        let p = self.solver.particles();
        let send: Vec<Vec<u8>> = self
            .sent
            .iter()
            .map(|rows| {
                let mut b = Vec::new();
                if !rows.is_empty() {
                    p.encode_rows(rows, &mut b);
                }
                b
            })
            .collect();
        let got = self.comm().exchange(send);
        let halo = self.halo;
        let p = self.solver.particles_mut();
        for (rows, block) in self.received.iter().zip(&got) {
            if rows.is_empty() {
                continue;
            }
            // The blocks are this run's own encoding of rows it agreed on: a mismatch is a bug,
            // not bad input (and a rank that returned here alone would leave the others waiting).
            p.overwrite_encoded(rows, block).expect("a refreshed halo block decodes over its rows");
            let flag = p.scalar_mut(halo);
            rows.iter().for_each(|&i| flag[i] = HALO_COPY);
        }
    }

    /// The largest distance a particle of this rank has moved since the last settlement
    /// (infinite if the set is no longer the same particles). A reordering (the solver sorts
    /// by cell every few steps) moves rows, not particles: it is followed by id.
    fn moved(&mut self) -> Real {
        if self.solver.particles().generation() != self.generation && !self.follow_reordering() {
            return Real::INFINITY;
        }
        let p = self.solver.particles();
        p.positions().iter().zip(&self.reference).map(|(x, r)| (x - r).norm()).fold(0.0, Real::max)
    }

    /// After the solver reordered the rows (or a symmetry plane laid its images afresh),
    /// finds the rows of the last settlement again by their ids; false (settle afresh) if the
    /// set is no longer the same particles. Images are not followed: each is laid from a row
    /// that is, and starts its own reference where it stands.
    fn follow_reordering(&mut self) -> bool {
        let p = self.solver.particles();
        let real = |id: &u64| !sph_core::ParticleId(*id).is_image();
        let now_real = p.ids().iter().filter(|id| real(&id.0)).count();
        if self.ids.len() != self.reference.len() || now_real != self.ids.iter().filter(|id| real(id)).count()
        {
            return false;
        }
        let at: std::collections::HashMap<u64, usize> =
            p.ids().iter().enumerate().filter(|(_, id)| real(&id.0)).map(|(i, id)| (id.0, i)).collect();
        let mut new_of_old = vec![usize::MAX; self.ids.len()];
        let mut reference = p.positions().to_vec();
        for (old, id) in self.ids.iter().enumerate().filter(|(_, id)| real(id)) {
            let Some(&new) = at.get(id) else { return false };
            new_of_old[old] = new;
            reference[new] = self.reference[old];
        }
        // The rows sent and received are own rows and copies, never images.
        if self.sent.iter().chain(&self.received).flatten().any(|&i| new_of_old[i] == usize::MAX) {
            return false;
        }
        self.reference = reference;
        for rows in self.sent.iter_mut().chain(self.received.iter_mut()) {
            rows.iter_mut().for_each(|i| *i = new_of_old[*i]);
        }
        self.ids = p.ids().iter().map(|id| id.0).collect();
        self.generation = p.generation();
        true
    }

    /// The rank's solver (its particles include the halo; see [`HALO_FIELD`]).
    pub fn solver(&self) -> &Solver<D> {
        &self.solver
    }

    /// The slabs as they stand.
    pub fn slabs(&self) -> &Slabs {
        &self.slabs
    }

    /// The counts after the last exchange.
    pub fn counts(&self) -> RankCounts {
        self.counts
    }

    /// How many times the cuts have moved.
    pub fn rebalances(&self) -> u64 {
        self.rebalances
    }

    /// How many times owners and halo were settled (the start included); the other steps
    /// refreshed the halo in place.
    pub fn settlements(&self) -> u64 {
        self.settlements
    }

    /// The halo's reach from each cut, m.
    pub fn halo_width(&self) -> Real {
        self.options.halo_width
    }

    /// This rank and the number of ranks.
    pub fn rank(&self) -> (usize, usize) {
        (self.rank, self.size)
    }

    /// The sum over the ranks of `x` (diagnostics, loads), in rank order.
    pub fn sum(&mut self, x: &[Real]) -> Vec<Real> {
        self.comm().sum(x)
    }

    /// Every rank's owned particles, on rank 0 (in rank order, each rank's in its storage
    /// order); `None` on the other ranks. Every rank must call it.
    pub fn gather(&mut self) -> Result<Option<ParticleSet<D>>, ParallelError> {
        let p = self.solver.particles();
        let own = p.owns();
        let rows: Vec<usize> = (0..p.len()).filter(|&i| own(i)).collect();
        let mut block = Vec::new();
        p.encode_rows(&rows, &mut block);
        let mut send = vec![Vec::new(); self.size];
        send[0] = block;
        let got = self.comm().exchange(send);
        if self.rank != 0 {
            return Ok(None);
        }
        let mut all = p.clone();
        all.remove_where(|_| true);
        for b in &got {
            all.append_encoded(b)?;
        }
        Ok(Some(all))
    }

    fn comm(&self) -> std::sync::MutexGuard<'_, C> {
        self.comm.lock().expect("communicator")
    }

    /// Drops every halo row: the copies, and a symmetry plane's images (laid afresh from the
    /// new set at the next step).
    fn drop_halo(&mut self) {
        let halo = self.halo;
        let p = self.solver.particles_mut();
        let flags: Vec<bool> = p.scalar(halo).iter().map(|&h| h != 0.0).collect();
        p.remove_where(|i| flags[i]);
    }

    /// Sends each owned particle outside this rank's slab to the slab's owner.
    fn migrate(&mut self) {
        let (axis, rank) = (self.slabs.axis(), self.rank);
        let p = self.solver.particles();
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); self.size];
        for (i, x) in p.positions().iter().enumerate() {
            let o = self.slabs.owner(x[axis]);
            if o != rank {
                out[o].push(i);
            }
        }
        let mut leaving = vec![false; p.len()];
        out.iter().flatten().for_each(|&i| leaving[i] = true);
        self.send_and_append(&out, false);
        // The arrivals sit after the old rows; remove the leavers among the old rows.
        self.solver.particles_mut().remove_where(|i| i < leaving.len() && leaving[i]);
    }

    /// Copies to each other rank the owned particles within the halo width of its slab.
    fn refresh_halo(&mut self) {
        let axis = self.slabs.axis();
        let p = self.solver.particles();
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); self.size];
        {
            let own = p.owns();
            for (i, x) in p.positions().iter().enumerate().filter(|&(i, _)| own(i)) {
                for (d, rows) in out.iter_mut().enumerate() {
                    if d != self.rank
                        && self.slabs.distance(d, x[axis]) < self.options.halo_width + self.options.skin
                    {
                        rows.push(i);
                    }
                }
            }
        }
        let owned = p.len();
        self.received = self.send_and_append(&out, true);
        self.sent = out;
        let p = self.solver.particles();
        self.reference = p.positions().to_vec();
        self.ids = p.ids().iter().map(|id| id.0).collect();
        self.generation = p.generation();
        self.settlements += 1;
        let halo = p.len() - owned;
        let all = self.comm().all_gather(&[owned as Real]);
        let (max, total) = all.iter().fold((0.0, 0.0), |(m, t): (Real, Real), v| (m.max(v[0]), t + v[0]));
        self.counts = RankCounts { owned, halo, max_owned: max as usize, total: total as usize };
    }

    /// Encodes the rows for each rank, exchanges and appends what arrives (as halo or owned).
    /// Returns the rows that what each rank sent now fills.
    fn send_and_append(&mut self, out: &[Vec<usize>], as_halo: bool) -> Vec<Vec<usize>> {
        let p = self.solver.particles();
        let send: Vec<Vec<u8>> = out
            .iter()
            .enumerate()
            .map(|(d, rows)| {
                let mut b = Vec::new();
                if d != self.rank {
                    p.encode_rows(rows, &mut b);
                }
                b
            })
            .collect();
        let got = self.comm().exchange(send);
        let halo = self.halo;
        let p = self.solver.particles_mut();
        let mut ranges = vec![Vec::new(); self.size];
        for (s, b) in got.iter().enumerate() {
            if s == self.rank {
                continue;
            }
            let start = p.len();
            // Same case, same fields on every rank: a block that does not fit is a bug.
            let n = p.append_encoded(b).expect("ranks of one run share their particle fields");
            ranges[s] = (start..start + n).collect();
            if as_halo {
                p.scalar_mut(halo)[start..].fill(HALO_COPY);
            }
        }
        ranges
    }

    /// Moves the cuts when the largest rank holds more than the threshold times the mean.
    /// Returns whether they moved.
    fn rebalance(&mut self) -> Result<bool, ParallelError> {
        let axis = self.slabs.axis();
        let xs = load(self.solver.particles(), axis, self.options.wall_weight);
        let counts = self.comm().all_gather(&[xs.iter().map(|&(_, w)| w).sum::<Real>()]);
        let max = counts.iter().map(|v| v[0]).fold(0.0, Real::max);
        let mean = counts.iter().map(|v| v[0]).sum::<Real>() / self.size as Real;
        if max <= self.options.rebalance_above * mean {
            return Ok(false);
        }
        let (lo, hi) = span(&xs);
        let lo = self.comm().min(lo);
        let hi = -self.comm().min(-hi);
        if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
            return Ok(false);
        }
        let local = histogram(&xs, lo, hi, Slabs::bins(self.size));
        let global = self.comm().sum(&local);
        self.slabs = Slabs::balanced(axis, lo, hi, &global, self.size)?;
        self.rebalances += 1;
        Ok(true)
    }
}

/// What one rank's checkpoint gives back besides its solver (which it restores): the cuts,
/// the halo field, the rows of the last settlement, the reference positions and ids, the books.
struct Restored<const D: usize> {
    slabs: Slabs,
    halo: FieldHandle,
    sent: Vec<Vec<usize>>,
    received: Vec<Vec<usize>>,
    reference: Vec<Vector<D>>,
    ids: Vec<u64>,
    books: [u64; 7],
}

/// Restores this rank's solver from its checkpoint `s` and reads the rest of its part
/// ([`Distributed::resume`]), with no collective: the caller tells the other ranks.
fn restore_rank<const D: usize>(
    solver: &mut Solver<D>,
    options: &Decomposition,
    s: &State,
    rank: usize,
    size: usize,
) -> Result<Restored<D>, ParallelError> {
    check_options(options)?;
    let saved = s.counts_n("parallel.rank", 3)?;
    if saved[1] != size as u64 || saved[0] != rank as u64 {
        return Err(state_problem(
            "parallel.rank",
            format!(
                "holds rank {} of {} ranks; this is rank {rank} of {size} (a distributed run resumes on \
                 the number of ranks that wrote its checkpoints, each from its own file: mpirun -n {})",
                saved[0], saved[1], saved[1]
            ),
        ));
    }
    let halo = halo_field(solver.particles_mut())?;
    solver.restore_state(s)?;
    let slabs = Slabs::new(saved[2] as usize, s.reals("parallel.cuts")?.to_vec())?;
    if slabs.len() != size {
        return Err(state_problem("parallel.cuts", format!("cuts {} slabs for {size} ranks", slabs.len())));
    }
    let rows = |key: String| -> Result<Vec<Vec<usize>>, ParallelError> {
        let flat = s.counts(&key)?;
        let lens = s.counts_n(&format!("{key}_lengths"), size)?;
        let mut out = Vec::with_capacity(size);
        let mut at = 0usize;
        for &n in lens {
            let end = at.checked_add(n as usize).filter(|&e| e <= flat.len()).ok_or_else(|| {
                state_problem(&key, format!("holds {} rows, fewer than its lengths name", flat.len()))
            })?;
            out.push(flat[at..end].iter().map(|&i| i as usize).collect());
            at = end;
        }
        Ok(out)
    };
    let (sent, received) = (rows("parallel.sent".into())?, rows("parallel.received".into())?);
    let n = solver.particles().len();
    if sent.iter().chain(&received).flatten().any(|&i| i >= n) {
        return Err(state_problem("parallel.sent", format!("names a row past the {n} particles")));
    }
    let reference = s.vectors::<D>("parallel.reference", Some(n))?;
    let ids = s.counts_n("parallel.ids", n)?.to_vec();
    let mut books = [0; 7];
    books.copy_from_slice(s.counts_n("parallel.books", 7)?);
    Ok(Restored { slabs, halo, sent, received, reference, ids, books })
}

/// The halo field: the one a symmetry plane registered (its images are halo rows too, marked
/// `HALO_IMAGE`, beside this run's copies, `HALO_COPY`), or a new one.
fn halo_field<const D: usize>(p: &mut ParticleSet<D>) -> Result<FieldHandle, ParallelError> {
    match p.scalar_field(HALO_FIELD) {
        Some(h) => Ok(h),
        None => Ok(p.add_scalar_field(HALO_FIELD)?),
    }
}

/// A checkpoint record that does not fit this rank.
fn state_problem(key: &str, problem: String) -> ParallelError {
    ParallelError::Core(sph_core::CoreError::State { key: key.to_string(), problem })
}

/// Refuses options that would divide nothing or never settle, naming the field.
fn check_options(options: &Decomposition) -> Result<(), ParallelError> {
    let halo_width = options.halo_width;
    if !(halo_width.is_finite() && halo_width > 0.0) {
        return Err(ParallelError::config("halo_width", halo_width, "a finite length > 0"));
    }
    if !(options.wall_weight.is_finite() && options.wall_weight >= 0.0) {
        return Err(ParallelError::config("wall_weight", options.wall_weight, "a finite weight >= 0"));
    }
    if !(options.skin.is_finite() && options.skin >= 0.0) {
        return Err(ParallelError::config("skin", options.skin, "a finite length >= 0"));
    }
    if options.rebalance_above.is_nan() || options.rebalance_above < 1.0 {
        return Err(ParallelError::config("rebalance_above", options.rebalance_above, "a ratio >= 1"));
    }
    Ok(())
}

/// The axis of the largest extent of the positions.
fn longest_axis<const D: usize>(x: &[Vector<D>]) -> usize {
    let extent = |k: usize| {
        let (lo, hi) =
            x.iter().fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), p| (a.min(p[k]), b.max(p[k])));
        hi - lo
    };
    (0..D).fold(0, |best, k| if extent(k) > extent(best) { k } else { best })
}

/// Cuts from the whole set, which every rank holds at the start (the same on every rank).
fn local_cuts<const D: usize>(
    p: &ParticleSet<D>,
    axis: usize,
    size: usize,
    wall_weight: Real,
) -> Result<Slabs, ParallelError> {
    if size == 1 {
        return Slabs::new(axis, Vec::new());
    }
    let xs = load(p, axis, wall_weight);
    let (lo, hi) = span(&xs);
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        return Err(ParallelError::Decomposition(format!(
            "the particles span no length along axis {axis}: nothing to divide among {size} ranks"
        )));
    }
    let counts = histogram(&xs, lo, hi, Slabs::bins(size));
    Slabs::balanced(axis, lo, hi, &counts, size)
}

/// The coordinate along `axis` and the weight of each particle this rank owns, which the cuts
/// balance: 1 for fluid and buffer particles, `wall_weight` for wall particles (a wall
/// particle's row is built from the fluid's and holds only fluid, so it costs less, but its
/// per-particle passes cost something even with no fluid near).
fn load<const D: usize>(p: &ParticleSet<D>, axis: usize, wall_weight: Real) -> Vec<(Real, Real)> {
    let own = p.owns();
    (0..p.len())
        .filter(|&i| own(i))
        .map(|i| {
            (p.positions()[i][axis], if p.kinds()[i] == ParticleKind::Boundary { wall_weight } else { 1.0 })
        })
        .filter(|&(_, w)| w > 0.0)
        .collect()
}

/// The weights of `xs` summed in `bins` equal bins over `lo .. hi` (the upper end in the last
/// bin).
fn histogram(xs: &[(Real, Real)], lo: Real, hi: Real, bins: usize) -> Vec<Real> {
    let mut counts = vec![0.0; bins];
    let width = (hi - lo) / bins as Real;
    for &(x, w) in xs {
        let b =
            if width > 0.0 { ((x - lo) / width).floor().clamp(0.0, (bins - 1) as Real) as usize } else { 0 };
        counts[b] += w;
    }
    counts
}

/// The extent of the loaded coordinates.
fn span(xs: &[(Real, Real)]) -> (Real, Real) {
    xs.iter().fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), &(x, _)| (a.min(x), b.max(x)))
}
