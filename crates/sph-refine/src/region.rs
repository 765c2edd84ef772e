//! Refinement regions: where particles must be at least a given level. Regions are fixed in
//! the body frame; the bodies of naval-sph are fixed (the towing tank moves the water), so that
//! is the tank's frame.

use sph_core::{Real, Vector};
use std::sync::Arc;

/// A region of the domain with a refinement level.
pub trait Region<const D: usize>: Send + Sync + std::fmt::Debug {
    /// The level required inside (1 = one split from the case's dp).
    fn level(&self) -> u8;
    /// Whether `x` is inside.
    fn contains(&self, x: &Vector<D>) -> bool;
}

/// An axis-aligned box.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxRegion<const D: usize> {
    /// Lower corner, m.
    pub min: Vector<D>,
    /// Upper corner, m.
    pub max: Vector<D>,
    /// Level inside.
    pub level: u8,
}

impl<const D: usize> Region<D> for BoxRegion<D> {
    fn level(&self) -> u8 {
        self.level
    }
    fn contains(&self, x: &Vector<D>) -> bool {
        (0..D).all(|k| x[k] >= self.min[k] && x[k] <= self.max[k])
    }
}

/// The signed distance of a point to a body's surface, m (negative inside).
pub type Distance<const D: usize> = Arc<dyn Fn(&Vector<D>) -> Real + Send + Sync>;

/// The points within a distance of a body's surface, outside the body.
#[derive(Clone)]
pub struct Band<const D: usize> {
    /// Signed distance to the body's surface, m.
    pub distance: Distance<D>,
    /// Width of the band, m.
    pub width: Real,
    /// Level inside.
    pub level: u8,
    /// Name for messages (the body's).
    pub name: String,
}

impl<const D: usize> std::fmt::Debug for Band<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Band({}, width {} m, level {})", self.name, self.width, self.level)
    }
}

impl<const D: usize> Region<D> for Band<D> {
    fn level(&self) -> u8 {
        self.level
    }
    fn contains(&self, x: &Vector<D>) -> bool {
        (self.distance)(x) <= self.width
    }
}

/// The level required at `x`: the largest level of the regions that contain it, 0 outside
/// all of them.
pub fn target_level<const D: usize>(regions: &[Box<dyn Region<D>>], x: &Vector<D>) -> u8 {
    regions.iter().filter(|r| r.contains(x)).map(|r| r.level()).max().unwrap_or(0)
}
