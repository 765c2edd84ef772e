//! Neighbour search for SPH.
#![deny(missing_docs)]
