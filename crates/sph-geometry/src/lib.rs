//! Geometry of naval-sph: the lattices particles are laid on, the wall layers of a tank, and
//! the bodies (2D: circle, NACA 4-digit section) with signed distance, surface samples, wall
//! layers that conform to the surface and the mirror vectors of their particles.
//!
//! No serde and no I/O: the case layer turns its case-file descriptions into these types.
//!
//! - [`lattice`]: [`fill_box`] (points min + (k + 1/2) dp of a box) and [`tank_walls`] (the
//!   layers behind the floor, side walls and lid of a rectangular tank, with mirror vectors);
//! - [`Shape2`]: the outline of a 2D body, implemented by [`Circle`] and [`Naca4`];
//! - [`body_particles`]: the wall particles of a body, in layers at depths (k + 1/2) dp;
//! - [`polygon_signed_distance`] and [`polygon_area`] for closed polygons;
//! - [`Shape3`]: a closed 3D body, implemented by [`Sphere`], [`Cuboid`] and the analytic
//!   [`Wigley`] hull, and by [`MeshSolid`], a closed triangle mesh (an STL hull; distance and
//!   inside test by `parry3d-f64`); [`solid_particles`]: its wall layers on the fluid's
//!   lattice, with mirror vectors, or [`conforming_solid_particles`]: layers at depths
//!   (k + 1/2) dp that conform to its surface, as the 2D bodies have.
//!
//! All lengths are in metres, angles in degrees where the name says so.
#![deny(missing_docs)]

mod body_layers;
mod circle;
mod conforming;
pub mod lattice;
mod mesh;
mod naca4;
mod polygon;
mod shape;
mod solid;
mod wigley;

pub use body_layers::{body_particle_estimate, body_particles};
pub use circle::Circle;
pub use conforming::{conforming_solid_particles, DomainFace};
pub use lattice::{box_body, box_points, fill_box, tank_wall_count, tank_walls};
pub use mesh::MeshSolid;
pub use naca4::Naca4;
pub use polygon::{polygon_area, polygon_signed_distance};
pub use shape::{Shape2, SurfaceSample};
pub use solid::{
    box_signed_distance, solid_particle_bound, solid_particle_count, solid_particles, Cuboid, Shape3, Sphere,
};
pub use wigley::Wigley;

pub use sph_core::{Real, Vector};

use thiserror::Error;

/// Errors of the geometry: a shape parameter out of its range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeometryError {
    /// A parameter of a shape is invalid; the message names it, its value and what is allowed.
    #[error("{0}")]
    InvalidShape(String),
}

#[cfg(test)]
mod shape_tests;
#[cfg(test)]
mod solid_tests;
