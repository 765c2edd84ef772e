//! The structure-of-arrays particle state.
//!
//! [`ParticleSet`] keeps one `Vec` per field. Values are read and written through slices, so
//! no caller can change the length of one field alone. Every structural change (push, remove,
//! reorder) goes through [`ParticleSet::for_each_column`], which destructures the struct
//! exhaustively: a field added to the struct and forgotten there is a compile error.

use crate::{CoreError, Real, Result, State, Vector};

mod reflect;
mod rows;

/// What a particle is and how the solver treats it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum ParticleKind {
    /// Integrated by the momentum and continuity equations.
    Fluid = 0,
    /// A wall or body particle; its state is set by the boundary model.
    Boundary = 1,
    /// An open-boundary buffer particle with a prescribed state.
    Buffer = 2,
}

impl ParticleKind {
    /// The integer written to output files (0 fluid, 1 boundary, 2 buffer).
    pub const fn code(self) -> u8 {
        self as u8
    }
}

/// A stable particle identifier. Ids are handed out in increasing order and never reused,
/// whatever particles are created, removed or reordered. A symmetry plane's mirror image has
/// the id of its particle with [`ParticleId::IMAGE_BIT`] set, drawn from no counter: so the
/// ids a run hands out do not depend on how many images it holds (in a distributed run,
/// every process lays the images of what it holds, and the inlets rely on every process's
/// counter staying in step).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ParticleId(pub u64);

impl ParticleId {
    /// The bit that marks an image's id (the counter stays below it: 2^63 particles).
    pub const IMAGE_BIT: u64 = 1 << 63;

    /// The id of the mirror image of the particle with this id.
    pub const fn image(self) -> ParticleId {
        ParticleId(self.0 | Self::IMAGE_BIT)
    }

    /// Whether this is an image's id.
    pub const fn is_image(self) -> bool {
        self.0 & Self::IMAGE_BIT != 0
    }
}

/// Handle of an extra per-particle field registered with
/// [`ParticleSet::add_scalar_field`] or [`ParticleSet::add_vector_field`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FieldHandle(usize);

/// The state of one particle to be appended with [`ParticleSet::push`]. Extra fields start
/// at zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewParticle<const D: usize> {
    /// Position, m.
    pub position: Vector<D>,
    /// Velocity, m/s.
    pub velocity: Vector<D>,
    /// Mass, kg (in 2D: kg per metre of span).
    pub mass: Real,
    /// Density, kg/m^3.
    pub density: Real,
    /// Pressure, Pa.
    pub pressure: Real,
    /// Smoothing length h, m.
    pub smoothing_length: Real,
    /// Kind of particle.
    pub kind: ParticleKind,
}

/// Particle state in structure-of-arrays layout, for `D` = 2 or 3.
#[derive(Debug, Clone, Default)]
pub struct ParticleSet<const D: usize> {
    position: Vec<Vector<D>>,
    velocity: Vec<Vector<D>>,
    mass: Vec<Real>,
    density: Vec<Real>,
    pressure: Vec<Real>,
    smoothing_length: Vec<Real>,
    kind: Vec<ParticleKind>,
    id: Vec<ParticleId>,
    scalars: Vec<(String, Vec<Real>)>,
    vectors: Vec<(String, Vec<Vector<D>>)>,
    /// The id the next pushed particle receives.
    next_id: u64,
    /// Incremented by every structural change (push, removal, reorder).
    generation: u64,
    /// Reused work space of structural operations (kept to avoid allocation in the time loop).
    scratch_flags: Vec<bool>,
    scratch_index: Vec<u32>,
    /// The removals since the last push or reorder, newest last (at most [`REMOVAL_LOG`]):
    /// the generation each started from and its renumbering (old row to new row, or
    /// [`REMOVED`]), so that a structure built at one of those generations can follow them
    /// instead of being rebuilt ([`ParticleSet::removals_since`]).
    removals: Vec<(u64, Vec<u32>)>,
}

/// How many removals [`ParticleSet::removals_since`] can follow back.
const REMOVAL_LOG: usize = 4;

/// The new row of a removed particle in a renumbering ([`ParticleSet::removals_since`]).
pub const REMOVED: u32 = u32::MAX;

/// The values of the rows a renumbering keeps (`map[row] != REMOVED`), in their order: what a
/// per-row array becomes after the removal that `map` describes.
pub fn kept_rows<T: Copy>(values: &[T], map: &[u32]) -> Vec<T> {
    values.iter().zip(map).filter(|(_, &m)| m != REMOVED).map(|(&v, _)| v).collect()
}

/// An operation applied to every column of the particle set in turn.
trait ColumnOp {
    fn apply<T: Copy>(&mut self, column: &mut Vec<T>);
}

/// Mutable views of all the value columns at once, for loops that update several fields.
#[derive(Debug)]
pub struct FieldsMut<'a, const D: usize> {
    /// Positions, m.
    pub position: &'a mut [Vector<D>],
    /// Velocities, m/s.
    pub velocity: &'a mut [Vector<D>],
    /// Masses, kg.
    pub mass: &'a mut [Real],
    /// Densities, kg/m^3.
    pub density: &'a mut [Real],
    /// Pressures, Pa.
    pub pressure: &'a mut [Real],
    /// Smoothing lengths, m.
    pub smoothing_length: &'a mut [Real],
    /// Kinds (may change, e.g. buffer to fluid).
    pub kind: &'a mut [ParticleKind],
    /// Ids (read only).
    pub id: &'a [ParticleId],
}

impl<const D: usize> ParticleSet<D> {
    /// An empty set.
    pub fn new() -> Self {
        const { crate::assert_dimension::<D>() };
        Self {
            position: Vec::new(),
            velocity: Vec::new(),
            mass: Vec::new(),
            density: Vec::new(),
            pressure: Vec::new(),
            smoothing_length: Vec::new(),
            kind: Vec::new(),
            id: Vec::new(),
            scalars: Vec::new(),
            vectors: Vec::new(),
            next_id: 0,
            generation: 0,
            scratch_flags: Vec::new(),
            scratch_index: Vec::new(),
            removals: Vec::new(),
        }
    }

    /// Visits every column, including extra fields. The only place that lists the columns.
    fn for_each_column(&mut self, op: &mut impl ColumnOp) {
        let Self {
            position,
            velocity,
            mass,
            density,
            pressure,
            smoothing_length,
            kind,
            id,
            scalars,
            vectors,
            next_id: _,
            generation: _,
            scratch_flags: _,
            scratch_index: _,
            removals: _,
        } = self;
        op.apply(position);
        op.apply(velocity);
        op.apply(mass);
        op.apply(density);
        op.apply(pressure);
        op.apply(smoothing_length);
        op.apply(kind);
        op.apply(id);
        for (_, c) in scalars.iter_mut() {
            op.apply(c);
        }
        for (_, c) in vectors.iter_mut() {
            op.apply(c);
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// A counter that changes whenever particles are added, removed or reordered, so that
    /// structures indexed by particle (neighbour lists) know when they are stale.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The id the next particle pushed will get.
    pub fn next_id(&self) -> ParticleId {
        ParticleId(self.next_id)
    }

    /// Adds `by` to every id from `first` on (images left alone) and sets the id counter to
    /// `next`: for a distributed run, where each rank's refinement numbered the particles it
    /// created from the same `first`, and the ranks then take consecutive blocks of ids, so
    /// ids stay unique over the run and every rank's counter stays in step. Refused, with
    /// nothing changed, if `first` is past the counter, a shifted id would overflow or not
    /// lie below `next`, or `next` reaches the images' id bit. The structure, and with it the
    /// generation, are unchanged.
    pub fn shift_ids_from(&mut self, first: ParticleId, by: u64, next: ParticleId) -> Result<()> {
        let bad = |problem: String| {
            CoreError::invalid(
                "shifted ids",
                problem,
                "first <= the id counter, every shifted id below next < 2^63",
            )
        };
        if first.0 > self.next_id || next.0 < first.0 || next.0 >= ParticleId::IMAGE_BIT {
            return Err(bad(format!("first {}, next {}, counter {}", first.0, next.0, self.next_id)));
        }
        let moved = |id: &ParticleId| !id.is_image() && id.0 >= first.0;
        for id in self.id.iter().filter(|id| moved(id)) {
            match id.0.checked_add(by) {
                Some(t) if t < next.0 => {}
                _ => return Err(bad(format!("id {} shifted by {by} is not below next {}", id.0, next.0))),
            }
        }
        self.id.iter_mut().filter(|id| moved(id)).for_each(|id| id.0 += by);
        self.next_id = next.0;
        Ok(())
    }

    /// Reserves room for `additional` more particles in every column.
    pub fn reserve(&mut self, additional: usize) {
        struct Reserve(usize);
        impl ColumnOp for Reserve {
            fn apply<T: Copy>(&mut self, c: &mut Vec<T>) {
                c.reserve(self.0);
            }
        }
        self.for_each_column(&mut Reserve(additional));
    }

    /// Appends a particle and returns its new, never-used id. Extra fields start at zero.
    pub fn push(&mut self, p: NewParticle<D>) -> ParticleId {
        let NewParticle { position, velocity, mass, density, pressure, smoothing_length, kind } = p;
        let id = ParticleId(self.next_id);
        self.next_id += 1;
        self.new_structure();
        self.position.push(position);
        self.velocity.push(velocity);
        self.mass.push(mass);
        self.density.push(density);
        self.pressure.push(pressure);
        self.smoothing_length.push(smoothing_length);
        self.kind.push(kind);
        self.id.push(id);
        for (_, c) in &mut self.scalars {
            c.push(0.0);
        }
        for (_, c) in &mut self.vectors {
            c.push(Vector::<D>::zeros());
        }
        debug_assert!(self.columns_consistent());
        id
    }

    /// Appends a particle made from particle `template` (a daughter of a split, a merged
    /// particle): the values of `p`, and every extra field copied from `template`, so that what
    /// plug-ins keep per particle (an integrator's earlier state, a wall model's field) follows
    /// it. Returns the new, never-used id; `None` (and nothing pushed) if `template` is out of
    /// range.
    pub fn push_from(&mut self, template: usize, p: NewParticle<D>) -> Option<ParticleId> {
        if template >= self.len() {
            return None;
        }
        let id = self.push(p);
        let last = self.len() - 1;
        for (_, c) in &mut self.scalars {
            c[last] = c[template];
        }
        for (_, c) in &mut self.vectors {
            c[last] = c[template];
        }
        Some(id)
    }

    /// Removes the particles for which `remove(i)` is true, keeping the order of the rest.
    /// Returns the number removed. Removed ids are never handed out again.
    pub fn remove_where(&mut self, mut remove: impl FnMut(usize) -> bool) -> usize {
        let n = self.len();
        let mut flags = std::mem::take(&mut self.scratch_flags);
        flags.clear();
        flags.extend((0..n).map(&mut remove));
        let removed = flags.iter().filter(|&&f| f).count();
        if removed > 0 {
            struct Compact<'a>(&'a [bool]);
            impl ColumnOp for Compact<'_> {
                fn apply<T: Copy>(&mut self, c: &mut Vec<T>) {
                    let mut w = 0;
                    for r in 0..c.len() {
                        if !self.0[r] {
                            c[w] = c[r];
                            w += 1;
                        }
                    }
                    c.truncate(w);
                }
            }
            self.for_each_column(&mut Compact(&flags));
            self.log_removal(&flags);
            self.generation += 1;
        }
        self.scratch_flags = flags;
        debug_assert!(self.columns_consistent());
        removed
    }

    /// Marks a structural change other than a removal (a push, a reorder): a new generation,
    /// from which no earlier one can be followed.
    fn new_structure(&mut self) {
        self.generation += 1;
        self.removals.clear();
    }

    /// Records the renumbering of a removal (`flags[i]`: row i went) that starts from the
    /// present generation, dropping the oldest record past [`REMOVAL_LOG`].
    fn log_removal(&mut self, flags: &[bool]) {
        let mut map = if self.removals.len() == REMOVAL_LOG { self.removals.remove(0).1 } else { Vec::new() };
        map.clear();
        let mut next = 0u32;
        map.extend(flags.iter().map(|&gone| {
            if gone {
                REMOVED
            } else {
                next += 1;
                next - 1
            }
        }));
        self.removals.push((self.generation, map));
    }

    /// The renumbering from the set as it was at `generation` to the set now, if only
    /// removals have changed its structure since (no push, no reorder, and at most
    /// [`REMOVAL_LOG`] removals): `map[old row]` is the row now, or [`REMOVED`]. The rows kept
    /// keep their order, so `map` increases over them. `None` where the set has been changed
    /// otherwise since, or `generation` is the present one.
    pub fn removals_since(&self, generation: u64) -> Option<Vec<u32>> {
        let first = self.removals.iter().position(|(g, _)| *g == generation)?;
        let mut map = self.removals[first].1.clone();
        for (_, next) in &self.removals[first + 1..] {
            for m in map.iter_mut().filter(|m| **m != REMOVED) {
                *m = next[*m as usize];
            }
        }
        Some(map)
    }

    /// Reorders every column so that new index `k` holds what was at `order[k]`.
    /// `order` must be a permutation of `0..len()`. Allocation-free after the first call.
    pub fn permute(&mut self, order: &[u32]) -> Result<()> {
        let n = self.len();
        if order.len() != n {
            return Err(CoreError::LengthMismatch { what: "permutation", expected: n, got: order.len() });
        }
        // Validate and record one start per cycle.
        let mut seen = std::mem::take(&mut self.scratch_flags);
        let mut starts = std::mem::take(&mut self.scratch_index);
        seen.clear();
        seen.resize(n, false);
        starts.clear();
        let mut valid = true;
        for s in 0..n {
            if seen[s] {
                continue;
            }
            starts.push(s as u32);
            let mut j = s;
            loop {
                seen[j] = true;
                let k = order[j] as usize;
                if k >= n {
                    valid = false;
                    break;
                }
                if k == s {
                    break;
                }
                if seen[k] {
                    valid = false;
                    break;
                }
                j = k;
            }
            if !valid {
                break;
            }
        }
        if valid {
            struct Cycles<'a> {
                order: &'a [u32],
                starts: &'a [u32],
            }
            impl ColumnOp for Cycles<'_> {
                fn apply<T: Copy>(&mut self, c: &mut Vec<T>) {
                    for &s in self.starts {
                        let s = s as usize;
                        let first = c[s];
                        let mut j = s;
                        loop {
                            let k = self.order[j] as usize;
                            if k == s {
                                c[j] = first;
                                break;
                            }
                            c[j] = c[k];
                            j = k;
                        }
                    }
                }
            }
            self.for_each_column(&mut Cycles { order, starts: &starts });
            self.new_structure();
        }
        self.scratch_flags = seen;
        self.scratch_index = starts;
        if valid {
            Ok(())
        } else {
            Err(CoreError::invalid("permutation", "not a permutation of 0..len", "each index exactly once"))
        }
    }

    /// Registers an extra scalar field (zero for every particle) and returns its handle.
    pub fn add_scalar_field(&mut self, name: &str) -> Result<FieldHandle> {
        if self.scalars.iter().any(|(n, _)| n == name) {
            return Err(CoreError::Field(name.to_string(), "already registered"));
        }
        self.scalars.push((name.to_string(), vec![0.0; self.len()]));
        Ok(FieldHandle(self.scalars.len() - 1))
    }

    /// Registers an extra vector field (zero for every particle) and returns its handle.
    pub fn add_vector_field(&mut self, name: &str) -> Result<FieldHandle> {
        if self.vectors.iter().any(|(n, _)| n == name) {
            return Err(CoreError::Field(name.to_string(), "already registered"));
        }
        self.vectors.push((name.to_string(), vec![Vector::<D>::zeros(); self.len()]));
        Ok(FieldHandle(self.vectors.len() - 1))
    }

    /// Handle of a registered scalar field.
    pub fn scalar_field(&self, name: &str) -> Option<FieldHandle> {
        self.scalars.iter().position(|(n, _)| n == name).map(FieldHandle)
    }

    /// Handle of a registered vector field.
    pub fn vector_field(&self, name: &str) -> Option<FieldHandle> {
        self.vectors.iter().position(|(n, _)| n == name).map(FieldHandle)
    }

    /// Values of an extra scalar field.
    pub fn scalar(&self, h: FieldHandle) -> &[Real] {
        &self.scalars[h.0].1
    }

    /// Mutable values of an extra scalar field.
    pub fn scalar_mut(&mut self, h: FieldHandle) -> &mut [Real] {
        &mut self.scalars[h.0].1
    }

    /// Values of an extra vector field.
    pub fn vector(&self, h: FieldHandle) -> &[Vector<D>] {
        &self.vectors[h.0].1
    }

    /// Mutable values of an extra vector field.
    pub fn vector_mut(&mut self, h: FieldHandle) -> &mut [Vector<D>] {
        &mut self.vectors[h.0].1
    }

    /// Names and values of the extra scalar fields (for output).
    pub fn scalar_fields(&self) -> impl Iterator<Item = (&str, &[Real])> {
        self.scalars.iter().map(|(n, v)| (n.as_str(), v.as_slice()))
    }

    /// Names and values of the extra vector fields (for output).
    pub fn vector_fields(&self) -> impl Iterator<Item = (&str, &[Vector<D>])> {
        self.vectors.iter().map(|(n, v)| (n.as_str(), v.as_slice()))
    }

    /// Positions, m.
    pub fn positions(&self) -> &[Vector<D>] {
        &self.position
    }
    /// Velocities, m/s.
    pub fn velocities(&self) -> &[Vector<D>] {
        &self.velocity
    }
    /// Masses, kg (in 2D: kg per metre of span).
    pub fn masses(&self) -> &[Real] {
        &self.mass
    }
    /// Densities, kg/m^3.
    pub fn densities(&self) -> &[Real] {
        &self.density
    }
    /// Pressures, Pa.
    pub fn pressures(&self) -> &[Real] {
        &self.pressure
    }
    /// Smoothing lengths h, m.
    pub fn smoothing_lengths(&self) -> &[Real] {
        &self.smoothing_length
    }
    /// Kinds.
    pub fn kinds(&self) -> &[ParticleKind] {
        &self.kind
    }
    /// Stable ids.
    pub fn ids(&self) -> &[ParticleId] {
        &self.id
    }
    /// Mutable positions, m.
    pub fn positions_mut(&mut self) -> &mut [Vector<D>] {
        &mut self.position
    }
    /// Mutable velocities, m/s.
    pub fn velocities_mut(&mut self) -> &mut [Vector<D>] {
        &mut self.velocity
    }
    /// Mutable densities, kg/m^3.
    pub fn densities_mut(&mut self) -> &mut [Real] {
        &mut self.density
    }
    /// Mutable pressures, Pa.
    pub fn pressures_mut(&mut self) -> &mut [Real] {
        &mut self.pressure
    }

    /// All value columns at once as mutable slices.
    pub fn fields_mut(&mut self) -> FieldsMut<'_, D> {
        self.split_mut().0
    }

    /// The value columns as [`FieldsMut`], beside the extra fields, borrowed disjointly.
    #[allow(clippy::type_complexity)]
    fn split_mut(
        &mut self,
    ) -> (FieldsMut<'_, D>, &mut [(String, Vec<Real>)], &mut [(String, Vec<Vector<D>>)]) {
        let f = FieldsMut {
            position: &mut self.position,
            velocity: &mut self.velocity,
            mass: &mut self.mass,
            density: &mut self.density,
            pressure: &mut self.pressure,
            smoothing_length: &mut self.smoothing_length,
            kind: &mut self.kind,
            id: &self.id,
        };
        (f, &mut self.scalars, &mut self.vectors)
    }

    /// All value columns plus the extra scalar fields `scalars` and vector fields `vectors`
    /// as mutable slices at once (for integrators that keep earlier states as extra fields).
    /// Errors if a handle is repeated or out of range.
    #[allow(clippy::type_complexity)]
    pub fn fields_with_extras_mut<const S: usize, const V: usize>(
        &mut self,
        scalars: [FieldHandle; S],
        vectors: [FieldHandle; V],
    ) -> Result<(FieldsMut<'_, D>, [&mut [Real]; S], [&mut [Vector<D>]; V])> {
        let (f, all_scalars, all_vectors) = self.split_mut();
        let s = all_scalars
            .get_disjoint_mut(scalars.map(|h| h.0))
            .map_err(|_| CoreError::Field(format!("{scalars:?}"), "repeated or unknown scalar handle"))?
            .map(|(_, c)| c.as_mut_slice());
        let v = all_vectors
            .get_disjoint_mut(vectors.map(|h| h.0))
            .map_err(|_| CoreError::Field(format!("{vectors:?}"), "repeated or unknown vector handle"))?
            .map(|(_, c)| c.as_mut_slice());
        Ok((f, s, v))
    }

    /// Largest smoothing length present (0 for an empty set), m.
    pub fn max_smoothing_length(&self) -> Real {
        self.smoothing_length.iter().copied().fold(0.0, Real::max)
    }

    /// Smallest smoothing length present (infinity for an empty set), m.
    pub fn min_smoothing_length(&self) -> Real {
        self.smoothing_length.iter().copied().fold(Real::INFINITY, Real::min)
    }

    /// Number of particles of the given kind.
    pub fn count(&self, kind: ParticleKind) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }

    /// Index of the particle with the given id (linear search; for tests and diagnostics).
    pub fn index_of(&self, id: ParticleId) -> Option<usize> {
        self.id.iter().position(|&x| x == id)
    }

    /// Writes every column (extra fields by name), the id counter and the generation under
    /// `prefix` (a checkpoint).
    pub fn save_state(&self, prefix: &str, s: &mut State) {
        let Self {
            position,
            velocity,
            mass,
            density,
            pressure,
            smoothing_length,
            kind,
            id,
            scalars,
            vectors,
            next_id,
            generation,
            scratch_flags: _,
            scratch_index: _,
            removals: _,
        } = self;
        s.put_vectors(format!("{prefix}.position"), position);
        s.put_vectors(format!("{prefix}.velocity"), velocity);
        s.put_reals(format!("{prefix}.mass"), mass);
        s.put_reals(format!("{prefix}.density"), density);
        s.put_reals(format!("{prefix}.pressure"), pressure);
        s.put_reals(format!("{prefix}.smoothing_length"), smoothing_length);
        s.put_bytes(format!("{prefix}.kind"), &kind.iter().map(|k| k.code()).collect::<Vec<_>>());
        s.put_counts(format!("{prefix}.id"), &id.iter().map(|i| i.0).collect::<Vec<_>>());
        let names = |v: Vec<&str>| v.join("\n");
        s.put_text(
            format!("{prefix}.scalar_names"),
            &names(scalars.iter().map(|(n, _)| n.as_str()).collect()),
        );
        s.put_text(
            format!("{prefix}.vector_names"),
            &names(vectors.iter().map(|(n, _)| n.as_str()).collect()),
        );
        for (k, (_, c)) in scalars.iter().enumerate() {
            s.put_reals(format!("{prefix}.scalar.{k}"), c);
        }
        for (k, (_, c)) in vectors.iter().enumerate() {
            s.put_vectors(format!("{prefix}.vector.{k}"), c);
        }
        s.put_count(format!("{prefix}.next_id"), *next_id);
        s.put_count(format!("{prefix}.generation"), *generation);
    }

    /// Replaces every column with what [`ParticleSet::save_state`] wrote under `prefix`. The
    /// extra fields registered here must be those saved, in the same order (a set built from
    /// the same case), so that every plug-in's field handle stays valid. On error the set is
    /// left as it was.
    pub fn restore_state(&mut self, prefix: &str, s: &State) -> Result<()> {
        let key = |k: &str| format!("{prefix}.{k}");
        let bad = |k: &str, problem: String| CoreError::State { key: key(k), problem };
        let ids = s.counts(&key("id"))?;
        let n = ids.len();
        let next_id = s.count(&key("next_id"))?;
        if next_id >= ParticleId::IMAGE_BIT {
            return Err(bad(
                "next_id",
                format!("holds {next_id}; the counter stays below 2^63 (the images' id bit)"),
            ));
        }
        // Ids are unique and below the counter (an image's with its bit cleared); they need
        // not be sorted (reordering).
        if let Some(&big) = ids.iter().find(|&&i| i & !ParticleId::IMAGE_BIT >= next_id) {
            return Err(bad("id", format!("holds id {big}, not below the id counter {next_id}")));
        }
        let mut sorted = ids.to_vec();
        sorted.sort_unstable();
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            return Err(bad("id", "holds an id twice".into()));
        }
        let kind = s
            .bytes(&key("kind"))?
            .iter()
            .map(|&b| match b {
                0 => Ok(ParticleKind::Fluid),
                1 => Ok(ParticleKind::Boundary),
                2 => Ok(ParticleKind::Buffer),
                b => Err(bad("kind", format!("holds kind code {b}, expected 0, 1 or 2"))),
            })
            .collect::<Result<Vec<_>>>()?;
        if kind.len() != n {
            return Err(bad("kind", format!("holds {} kinds for {n} ids", kind.len())));
        }
        let check_names = |k: &str, have: Vec<&str>| -> Result<()> {
            let saved = s.text(&key(k))?;
            let saved: Vec<&str> = if saved.is_empty() { Vec::new() } else { saved.split('\n').collect() };
            if saved != have {
                return Err(bad(k, format!("names the fields {saved:?}, this run registers {have:?}")));
            }
            Ok(())
        };
        check_names("scalar_names", self.scalars.iter().map(|(n, _)| n.as_str()).collect())?;
        check_names("vector_names", self.vectors.iter().map(|(n, _)| n.as_str()).collect())?;
        let reals = |k: &str| s.reals_n(&key(k), n).map(<[Real]>::to_vec);
        let position = s.vectors::<D>(&key("position"), Some(n))?;
        let velocity = s.vectors::<D>(&key("velocity"), Some(n))?;
        let (mass, density, pressure, smoothing_length) =
            (reals("mass")?, reals("density")?, reals("pressure")?, reals("smoothing_length")?);
        let scalars =
            (0..self.scalars.len()).map(|k| reals(&format!("scalar.{k}"))).collect::<Result<Vec<_>>>()?;
        let vectors = (0..self.vectors.len())
            .map(|k| s.vectors::<D>(&key(&format!("vector.{k}")), Some(n)))
            .collect::<Result<Vec<_>>>()?;
        let generation = s.count(&key("generation"))?;
        self.position = position;
        self.velocity = velocity;
        self.mass = mass;
        self.density = density;
        self.pressure = pressure;
        self.smoothing_length = smoothing_length;
        self.kind = kind;
        self.id = ids.iter().map(|&i| ParticleId(i)).collect();
        for ((_, c), v) in self.scalars.iter_mut().zip(scalars) {
            *c = v;
        }
        for ((_, c), v) in self.vectors.iter_mut().zip(vectors) {
            *c = v;
        }
        self.next_id = next_id;
        self.generation = generation;
        self.removals.clear();
        debug_assert!(self.columns_consistent());
        Ok(())
    }

    fn columns_consistent(&mut self) -> bool {
        struct Lens(Vec<usize>);
        impl ColumnOp for Lens {
            fn apply<T: Copy>(&mut self, c: &mut Vec<T>) {
                self.0.push(c.len());
            }
        }
        let mut l = Lens(Vec::new());
        self.for_each_column(&mut l);
        l.0.windows(2).all(|w| w[0] == w[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn particle(x: Real) -> NewParticle<2> {
        NewParticle {
            position: Vector::<2>::new(x, -x),
            velocity: Vector::<2>::new(2.0 * x, 0.0),
            mass: x,
            density: 1000.0 + x,
            pressure: 3.0 * x,
            smoothing_length: 0.1 + x,
            kind: ParticleKind::Fluid,
        }
    }

    fn set(n: usize) -> ParticleSet<2> {
        let mut s = ParticleSet::new();
        let f = s.add_scalar_field("tag").unwrap();
        for i in 0..n {
            s.push(particle(i as Real));
            s.scalar_mut(f)[i] = 10.0 * i as Real;
        }
        s
    }

    /// Every column of particle `i` still belongs to the particle with the same id.
    fn coherent(s: &ParticleSet<2>) -> bool {
        let f = s.scalar_field("tag").unwrap();
        (0..s.len()).all(|i| {
            let x = s.ids()[i].0 as Real;
            s.masses()[i] == x
                && s.positions()[i] == Vector::<2>::new(x, -x)
                && s.velocities()[i].x == 2.0 * x
                && s.densities()[i] == 1000.0 + x
                && s.pressures()[i] == 3.0 * x
                && s.smoothing_lengths()[i] == 0.1 + x
                && s.scalar(f)[i] == 10.0 * x
        })
    }

    #[test]
    fn ids_from_a_point_shift_into_a_block_and_the_counter_follows() {
        let mut s = ParticleSet::<2>::new();
        for k in 0..5 {
            s.push(NewParticle {
                position: Vector::<2>::new(k as Real, 0.0),
                velocity: Vector::<2>::zeros(),
                mass: 1.0,
                density: 1000.0,
                pressure: 0.0,
                smoothing_length: 0.1,
                kind: ParticleKind::Fluid,
            });
        }
        let generation = s.generation();
        // Ids 3 and 4 were this rank's new ones; another rank took 3 ids before them.
        s.shift_ids_from(ParticleId(3), 3, ParticleId(9)).unwrap();
        let ids: Vec<u64> = s.ids().iter().map(|i| i.0).collect();
        assert_eq!(ids, vec![0, 1, 2, 6, 7]);
        assert_eq!((s.next_id(), s.generation()), (ParticleId(9), generation));
        // Refused, with nothing changed: a shifted id not below next, next below first,
        // first past the counter, next at the images' bit.
        for (first, by, next) in [(6, 2, 9), (6, 0, 5), (10, 0, 12), (0, 0, ParticleId::IMAGE_BIT)] {
            assert!(
                s.shift_ids_from(ParticleId(first), by, ParticleId(next)).is_err(),
                "{first} {by} {next}"
            );
            assert_eq!((s.ids()[4], s.next_id()), (ParticleId(7), ParticleId(9)));
        }
    }

    #[test]
    fn ids_are_never_reused() {
        let mut s = set(5);
        assert_eq!(s.remove_where(|i| i == 4), 1);
        let id = s.push(particle(5.0));
        assert_eq!(id, ParticleId(5));
        assert_eq!(s.next_id(), ParticleId(6));
    }

    #[test]
    fn removals_are_followed_back_to_any_generation_since_the_last_push() {
        let mut s = set(6);
        let g0 = s.generation();
        assert_eq!(s.removals_since(g0), None, "nothing removed since");
        s.remove_where(|i| i == 1 || i == 4);
        let g1 = s.generation();
        s.remove_where(|i| i == 0);
        // Rows 0..6 at g0: 1 and 4 went first, then row 0 of the rest (old row 0).
        assert_eq!(s.removals_since(g0), Some(vec![REMOVED, REMOVED, 0, 1, REMOVED, 2]));
        assert_eq!(s.removals_since(g1), Some(vec![REMOVED, 0, 1, 2]));
        assert_eq!(s.removals_since(s.generation()), None);
        // Every kept row's id is the one it had then.
        let ids: Vec<u64> = s.ids().iter().map(|i| i.0).collect();
        assert_eq!(ids, vec![2, 3, 5]);
        let g2 = s.generation();
        s.push(particle(9.0));
        assert_eq!(s.removals_since(g2), None, "a push ends the record");
        s.remove_where(|_| false);
        assert_eq!(s.removals_since(s.generation()), None, "an empty removal changes nothing");
        for k in 10..15 {
            s.push(particle(k as Real));
        }
        let g3 = s.generation();
        for _ in 0..5 {
            s.remove_where(|i| i == 0);
        }
        assert_eq!(s.removals_since(g3), None, "only the last four removals are kept");
        let g4 = s.generation();
        s.remove_where(|i| i == 0);
        assert_eq!(s.removals_since(g4), Some(vec![REMOVED, 0, 1, 2]));
        s.permute(&[2, 1, 0]).unwrap();
        assert_eq!(s.removals_since(g4), None, "a reorder ends the record");
    }

    #[test]
    fn structural_changes_bump_the_generation() {
        let mut s = set(4);
        let g = s.generation();
        s.positions_mut()[0].x = 7.0;
        assert_eq!(s.generation(), g, "value changes are not structural");
        s.permute(&[1, 0, 2, 3]).unwrap();
        let g2 = s.generation();
        assert!(g2 > g);
        assert_eq!(s.remove_where(|_| false), 0);
        s.remove_where(|i| i == 0);
        assert!(s.generation() > g2);
        let g3 = s.generation();
        s.push(particle(9.0));
        assert!(s.generation() > g3);
    }

    #[test]
    fn remove_keeps_every_field_together() {
        let mut s = set(10);
        assert_eq!(s.remove_where(|i| i % 3 == 0), 4);
        assert_eq!(s.len(), 6);
        assert!(coherent(&s));
        let ids: Vec<u64> = s.ids().iter().map(|i| i.0).collect();
        assert_eq!(ids, vec![1, 2, 4, 5, 7, 8]);
    }

    #[test]
    fn permute_moves_every_field_together() {
        let mut s = set(7);
        let order = [3u32, 0, 6, 5, 1, 2, 4];
        s.permute(&order).unwrap();
        assert!(coherent(&s));
        let ids: Vec<u32> = s.ids().iter().map(|i| i.0 as u32).collect();
        assert_eq!(ids, order);
    }

    #[test]
    fn permute_rejects_non_permutations() {
        let mut s = set(4);
        assert!(s.permute(&[0, 1, 1, 3]).is_err());
        assert!(s.permute(&[0, 1, 2]).is_err());
        assert!(s.permute(&[0, 1, 2, 9]).is_err());
        assert!(coherent(&s));
    }

    #[test]
    fn a_saved_set_comes_back_whole_and_a_different_one_is_refused() {
        let mut s = set(5);
        let f = s.add_scalar_field("a").unwrap();
        s.scalar_mut(f)[3] = 0.1 + 0.2;
        s.remove_where(|i| i == 1);
        s.permute(&[3, 0, 2, 1]).unwrap();
        let mut saved = State::new();
        s.save_state("p", &mut saved);
        let mut t = set(2);
        t.add_scalar_field("a").unwrap();
        t.restore_state("p", &saved).unwrap();
        assert_eq!(t.ids(), s.ids());
        assert_eq!(t.positions(), s.positions());
        assert_eq!(t.scalar(f), s.scalar(f));
        assert_eq!((t.next_id(), t.generation()), (s.next_id(), s.generation()));
        // A set with other extra fields (another integrator) is refused, and left alone.
        let mut u = set(2);
        u.add_scalar_field("b").unwrap();
        let e = u.restore_state("p", &saved).unwrap_err().to_string();
        assert!(e.contains("p.scalar_names") && e.contains("\"b\""), "{e}");
        assert_eq!(u.len(), 2);
        // A corrupted kind is named.
        saved.put_bytes("p.kind", &[0, 0, 7, 0]);
        let e = t.restore_state("p", &saved).unwrap_err().to_string();
        assert!(e.contains("p.kind") && e.contains('7'), "{e}");
    }

    proptest::proptest! {
        #[test]
        fn random_permutations_keep_particles_whole(seed in proptest::collection::vec(0u32..1000, 1..60)) {
            let n = seed.len();
            let mut s = set(n);
            let mut order: Vec<u32> = (0..n as u32).collect();
            order.sort_by_key(|&k| (seed[k as usize], k));
            s.permute(&order).unwrap();
            proptest::prop_assert!(coherent(&s));
            let ids: Vec<u32> = s.ids().iter().map(|i| i.0 as u32).collect();
            proptest::prop_assert_eq!(ids, order);
        }
    }
}
