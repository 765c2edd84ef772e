//! The books of refinement: what every split and merge created and removed.

use sph_core::Real;

/// Counts and masses of the splits and merges since the start (or of one pass).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Ledger {
    /// Parents split.
    pub splits: u64,
    /// Groups merged.
    pub merges: u64,
    /// Splits not made because a daughter would have come closer than its spacing to a wall
    /// particle (the parent stays as it is and is tried again at the next pass).
    pub blocked: u64,
    /// Merges not made because the merged particle would have come closer than half its
    /// spacing to another particle, or its group was spread wider than that spacing (the
    /// members stay and are tried again at the next pass).
    pub merge_blocked: u64,
    /// Daughters laid at their mirror image because the stencil put them beyond a symmetry
    /// plane ([`crate::Refiner::mirror_across`]); counted among `created` too.
    pub mirrored: u64,
    /// Particles created (daughters and merged particles).
    pub created: u64,
    /// Particles removed (parents and merge members).
    pub removed: u64,
    /// Mass of the particles created, kg (2D: kg/m).
    pub mass_created: Real,
    /// Mass of the particles removed, kg (2D: kg/m).
    pub mass_removed: Real,
}

impl std::ops::AddAssign for Ledger {
    fn add_assign(&mut self, o: Self) {
        self.splits += o.splits;
        self.merges += o.merges;
        self.blocked += o.blocked;
        self.merge_blocked += o.merge_blocked;
        self.mirrored += o.mirrored;
        self.created += o.created;
        self.removed += o.removed;
        self.mass_created += o.mass_created;
        self.mass_removed += o.mass_removed;
    }
}

impl Ledger {
    /// Net particles added.
    pub fn net(&self) -> i64 {
        self.created as i64 - self.removed as i64
    }
}
