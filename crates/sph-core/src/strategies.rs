//! Proptest strategies shared by the tests of several crates (feature `strategies`).

use crate::{Real, Vector};
use proptest::prelude::*;

/// A cloud of `n` points (n in `count`) uniformly in the cube [0, extent]^D, m.
pub fn cloud<const D: usize>(
    count: std::ops::Range<usize>,
    extent: Real,
) -> impl Strategy<Value = Vec<Vector<D>>> {
    proptest::collection::vec(proptest::array::uniform::<_, D>(0.0..extent), count)
        .prop_map(|v| v.into_iter().map(Vector::<D>::from).collect())
}

/// A cloud whose coordinates are integer multiples of `step`: many points lie exactly on cell
/// faces of a grid of that spacing, and many share a cell.
pub fn lattice_cloud<const D: usize>(
    count: std::ops::Range<usize>,
    cells: u32,
    step: Real,
) -> impl Strategy<Value = Vec<Vector<D>>> {
    proptest::collection::vec(proptest::array::uniform::<_, D>(0..=cells), count)
        .prop_map(move |v| v.into_iter().map(|a| Vector::<D>::from(a.map(|k| k as Real * step))).collect())
}
