//! The types of the case file, one per section, as RON reads them.
//!
//! Every field is required unless its doc says what the default is; unknown fields are
//! refused. Units are SI (m, s, kg, Pa). Vectors have one component per dimension.

use serde::{Deserialize, Serialize};
use sph_core::{Real, Vector};
use sph_geometry::{Circle, Cuboid, GeometryError, MeshSolid, Naca4, Shape2, Shape3, Sphere, Wigley};
use sph_kernels::{CubicSpline, Kernel, QuinticSpline, WendlandC2};

/// A case file.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Short name (used for the default output folder).
    pub name: String,
    /// What the case is and where its set-up comes from.
    #[serde(default)]
    pub description: String,
    /// Number of dimensions: 2 or 3.
    pub dimension: usize,
    /// Initial particle spacing dp, m (> 0).
    pub dp: Real,
    /// Smoothing length as a multiple of dp, h = h_over_dp * dp (in [0.5, 3]).
    pub h_over_dp: Real,
    /// Rest density rho0, kg/m^3 (> 0).
    pub rho0: Real,
    /// Gravitational acceleration, m/s^2 (one component per dimension).
    pub gravity: Vec<Real>,
    /// Smoothing kernel.
    pub kernel: KernelName,
    /// Equation of state.
    pub eos: EosConfig,
    /// Viscosity model.
    pub viscosity: ViscosityConfig,
    /// Density diffusion (delta-SPH) term.
    pub density_diffusion: DiffusionConfig,
    /// XSPH coefficient epsilon, in [0, 1].
    pub xsph_epsilon: Real,
    /// Wall model.
    pub boundary: BoundaryName,
    /// Velocity condition of the wall models that mirror the fluid velocity (`Mdbc`, `Adami`):
    /// `NoSlip` or `FreeSlip` (default `NoSlip`). `Dynamic` walls are at rest and `Monaghan`
    /// walls are frictionless; for them the field must be left out.
    #[serde(default)]
    pub wall_slip: Option<WallSlipName>,
    /// Time integrator.
    pub integrator: IntegratorConfig,
    /// CFL number, in (0, 1].
    pub cfl: Real,
    /// Simulated time to run, s (> 0).
    pub end_time: Real,
    /// Interval between VTK snapshots, s (> 0).
    pub output_interval: Real,
    /// Interval between rows of diagnostics.csv and gauges.csv, s (> 0).
    pub diagnostics_interval: Real,
    /// Reorder particles by cell every this many steps (default 20; 0: never).
    #[serde(default = "default_reorder")]
    pub reorder_every: u64,
    /// Admissible fluid density band as fractions of rho0 (default (0.8, 1.25)); a run whose
    /// fluid leaves it stops as unstable.
    #[serde(default = "default_band")]
    pub density_band: (Real, Real),
    /// Tank and fluid.
    pub geometry: Geometry,
    /// Water-level gauges (default none).
    #[serde(default)]
    pub gauges: Vec<Gauge>,
    /// Track the dam-break front (default none).
    #[serde(default)]
    pub front: Option<Front>,
    /// Validation metric to plot and report against reference data (default none).
    #[serde(default)]
    pub validation: Option<Validation>,
    /// Reference speed of the drag and lift coefficients in forces.csv (default none: forces
    /// only). The reference length is each body's diameter (cylinder) or chord (foil).
    #[serde(default)]
    pub force_coefficients: Option<ForceCoefficients>,
    /// Variable resolution: particles split in finer regions and merge back outside them
    /// (default none: uniform resolution, dp everywhere).
    #[serde(default)]
    pub refinement: Option<RefinementConfig>,
    /// Particle shifting after every step (default none).
    #[serde(default)]
    pub shifting: Option<ShiftingConfig>,
}

/// Particle shifting models.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
pub enum ShiftingConfig {
    /// The shifting of delta-plus SPH (Sun et al. 2017), with the flow's reference speed U,
    /// m/s (> 0): the shift per step is 4 h U dt times the concentration gradient.
    DeltaPlus {
        /// Reference speed of the flow, m/s.
        speed: Real,
    },
}

/// Variable resolution by splitting and merging (crate `sph-refine`).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RefinementConfig {
    /// Split pattern: `Hexagon` or `Square` in 2D, `Icosahedron` or `KitsionasWhitworth` in 3D.
    /// Level k has spacing dp / r^k with r = (daughters)^(1/D): 2 for the square, sqrt 7 for
    /// the hexagon, 13^(1/3) in 3D.
    pub pattern: PatternName,
    /// Separation and smoothing length of the daughters (default `Level`).
    #[serde(default)]
    pub stencil: StencilConfig,
    /// Run the split/merge pass every this many steps (default 10; at least 1).
    #[serde(default = "default_refine_every")]
    pub every: u64,
    /// Merge particles above the level of their region back (default true).
    #[serde(default = "default_true")]
    pub merge: bool,
    /// Where particles must be finer: each region with its level (1 to 4).
    pub regions: Vec<RegionConfig>,
}

fn default_refine_every() -> u64 {
    10
}

fn default_true() -> bool {
    true
}

/// Split patterns.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
pub enum PatternName {
    /// 2D: hexagon of 6 with a centre daughter (Vacondio et al. 2013).
    Hexagon,
    /// 2D: square of 4.
    Square,
    /// 3D: icosahedron of 12 with a centre daughter (Vacondio et al. 2016).
    Icosahedron,
    /// 3D: centre and 12 hexagonal-close-packed daughters (Kitsionas & Whitworth 2002).
    KitsionasWhitworth,
}

/// How the daughters are placed.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq)]
pub enum StencilConfig {
    /// alpha = 1/r, so h/dp is the same at every level, equal masses, and the separation that
    /// minimises the density error inside a refined region for the case's kernel and h/dp
    /// (computed at start; docs/refinement.md has the table).
    #[default]
    Level,
    /// Given values: separation eps (in units of the parent's h, (0, 2]), smoothing-length
    /// ratio alpha ((0, 1.5]) and the centre daughter's mass fraction (default: equal masses).
    Given {
        /// Separation in units of the parent's h.
        eps: Real,
        /// Daughter h over parent h.
        alpha: Real,
        /// Mass fraction of the centre daughter (patterns with one).
        #[serde(default)]
        lambda_centre: Option<Real>,
    },
}

/// A refinement region.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum RegionConfig {
    /// An axis-aligned box.
    Box {
        /// Lower corner, m.
        min: Vec<Real>,
        /// Upper corner, m.
        max: Vec<Real>,
        /// Level inside (1 to 4).
        level: u8,
    },
    /// The water within `width` of a body's surface.
    Band {
        /// Index of the body in `geometry.bodies`.
        body: usize,
        /// Width, m (> 0).
        width: Real,
        /// Level inside (1 to 4).
        level: u8,
    },
}

/// Reference values of the force coefficients C = F / (rho0 U^2 L / 2).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ForceCoefficients {
    /// Reference speed U, m/s (> 0).
    pub speed: Real,
}

fn default_reorder() -> u64 {
    20
}

fn default_band() -> (Real, Real) {
    (0.8, 1.25)
}

/// Kernel choice.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
pub enum KernelName {
    /// Cubic spline (Monaghan & Lattanzio 1985), support 2h.
    CubicSpline,
    /// Wendland C2, support 2h.
    WendlandC2,
    /// Quintic spline (Morris 1996), support 3h.
    QuinticSpline,
}

impl KernelName {
    /// Support radius as a multiple of h.
    /// Support radius as a multiple of h, from the kernel itself (the one place it is set).
    pub fn support(self) -> Real {
        match self {
            KernelName::CubicSpline => <CubicSpline as Kernel<2>>::SUPPORT,
            KernelName::WendlandC2 => <WendlandC2 as Kernel<2>>::SUPPORT,
            KernelName::QuinticSpline => <QuinticSpline as Kernel<2>>::SUPPORT,
        }
    }
}

/// Equation of state.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum EosConfig {
    /// Tait: p = B[(rho/rho0)^gamma - 1], B = c0^2 rho0/gamma.
    Tait {
        /// Exponent gamma (> 0; 7 for water).
        gamma: Real,
        /// Speed of sound c0.
        sound_speed: SoundSpeed,
    },
    /// Linear: p = c0^2 (rho - rho0).
    Linear {
        /// Speed of sound c0.
        sound_speed: SoundSpeed,
    },
}

/// How c0 is chosen. The rule: c0 at least ten times the largest flow speed keeps the Mach
/// number below 0.1 and density variations near 1%.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
pub enum SoundSpeed {
    /// c0 given directly, m/s.
    Fixed(Real),
    /// c0 = factor * speed (factor >= 10 for Mach <= 0.1; speed the largest flow speed, m/s).
    TimesFlowSpeed(Real, Real),
    /// c0 = factor * sqrt(|g| * height), height in m (for a dam break of height H the front
    /// speed is near sqrt(2 g H), so height = 2H and factor 10 gives Mach 0.1).
    TimesGravitySpeed(Real, Real),
}

/// Viscosity model.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum ViscosityConfig {
    /// Monaghan (1992) artificial viscosity.
    Artificial {
        /// Linear coefficient (>= 0).
        alpha: Real,
        /// Quadratic coefficient (>= 0).
        beta: Real,
    },
    /// Laminar viscosity of Lo & Shao (2002).
    LoShao {
        /// Kinematic viscosity, m^2/s (> 0).
        nu: Real,
    },
    /// Laminar viscosity of Morris et al. (1997).
    Morris {
        /// Kinematic viscosity, m^2/s (> 0).
        nu: Real,
    },
}

/// Density diffusion.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum DiffusionConfig {
    /// No diffusion term.
    None,
    /// Molteni & Colagrossi (2009).
    Molteni {
        /// Coefficient delta, in [0, 1] (0.1 is usual).
        delta: Real,
    },
    /// Fourtakas et al. (2019), Tait EOS only.
    Fourtakas {
        /// Coefficient delta, in [0, 1] (0.1 is usual).
        delta: Real,
        /// The hydrostatic density difference the term leaves alone (default `Local`; see
        /// `sph_solver::diffusion::Fourtakas2019`).
        #[serde(default)]
        hydrostatic: HydrostaticName,
    },
}

/// The hydrostatic reference of Fourtakas diffusion.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq, Default)]
pub enum HydrostaticName {
    /// From each pair's local compressibility: antisymmetric, exact to second order at any
    /// depth (the default).
    #[default]
    Local,
    /// The paper's, exact below a particle at the surface only; it adds density to a
    /// flowing fluid (docs/towing_tank.md).
    Surface,
}

/// Wall model (see docs/boundaries.md).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
pub enum BoundaryName {
    /// Dalrymple & Knio (2001) dynamic boundary particles.
    Dynamic,
    /// Monaghan & Kos (1999) repulsive boundary force.
    Monaghan,
    /// Modified dynamic boundary, English et al. (2022).
    Mdbc,
    /// Generalised wall, Adami, Hu & Adams (2012).
    Adami,
}

impl BoundaryName {
    /// Every wall model, in the order of the artefact table.
    pub const ALL: [BoundaryName; 4] =
        [BoundaryName::Dynamic, BoundaryName::Monaghan, BoundaryName::Mdbc, BoundaryName::Adami];

    /// The name as written in case files.
    pub fn as_str(self) -> &'static str {
        match self {
            BoundaryName::Dynamic => "Dynamic",
            BoundaryName::Monaghan => "Monaghan",
            BoundaryName::Mdbc => "Mdbc",
            BoundaryName::Adami => "Adami",
        }
    }
}

/// Velocity condition of a wall that mirrors the fluid velocity.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
pub enum WallSlipName {
    /// Zero velocity at the wall surface.
    NoSlip,
    /// Zero normal velocity only.
    FreeSlip,
}

/// Time integrator.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum IntegratorConfig {
    /// Verlet with a corrective step every `corrector_every` steps (DualSPHysics: 40).
    Verlet {
        /// Steps between corrective steps (>= 1).
        corrector_every: u32,
    },
    /// Symplectic predictor-corrector.
    Symplectic,
}

/// A rectangular tank with walls of fixed particles, and blocks of fluid inside it.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// Inner lower corner of the tank (the wall surfaces), m.
    pub tank_min: Vec<Real>,
    /// Inner upper corner of the tank, m.
    pub tank_max: Vec<Real>,
    /// Whether the tank has a lid (default false).
    #[serde(default)]
    pub closed_top: bool,
    /// Height above an open top that splashes may reach before the run is stopped as
    /// unstable, m (default: the tank height).
    #[serde(default)]
    pub headroom: Option<Real>,
    /// Layers of wall particles (default: enough to cover the kernel support).
    #[serde(default)]
    pub wall_layers: Option<usize>,
    /// Which axes are periodic, one flag per axis (default none). A periodic axis has no walls
    /// across it and wraps with the period `tank_max - tank_min`; the vertical axis cannot be
    /// periodic.
    #[serde(default)]
    pub periodic: Option<Vec<bool>>,
    /// Bodies made of wall particles inside the tank (cylinders and foils in 2D, boxes in 3D;
    /// default none).
    #[serde(default)]
    pub bodies: Vec<BodyConfig>,
    /// Open boundaries: inlet and outlet buffer zones (default none). The tank has no wall at
    /// the end behind a zone.
    #[serde(default)]
    pub open_boundaries: Vec<OpenBoundaryConfig>,
    /// Fluid blocks, each filled on the lattice of spacing dp, at rest with hydrostatic
    /// density under its own top.
    pub fluid: Vec<FluidBlock>,
    /// A face of the tank that is a symmetry plane instead of a wall (default none): the
    /// centre plane of a hull, so a case holds half the tank. The face gets no wall; the
    /// particles near it see their mirror images across it (`sph_boundary::Mirror`). A
    /// vertical face (normal to a horizontal axis), e.g. `Some(TankFace(axis: 1, side: Low))`
    /// for y = tank_min[1].
    #[serde(default)]
    pub symmetry_plane: Option<TankFace>,
    /// How the walls of the curved 3D bodies (Sphere, Wigley, Stl) are laid out (3D only;
    /// default `Lattice`). 2D outlines and boxes always have conforming layers.
    #[serde(default)]
    pub solid_walls: Option<SolidWalls>,
}

/// The wall layout of a curved 3D body.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
pub enum SolidWalls {
    /// The points of the fluid's lattice inside the body within the wall layers, each with the
    /// mirror vector to the true surface (`sph_geometry::solid_particles`); the fluid keeps
    /// every lattice point outside. The body the flow sees holds the lattice's volume, which
    /// depends on where the body sits in the lattice cell.
    Lattice,
    /// Layers at depths (k + 1/2) dp that follow the surface, about one particle per dp^2
    /// (`sph_geometry::conforming_solid_particles`), as the 2D bodies have; the fluid keeps
    /// every lattice point outside, and the fluid within dp of the body takes the mass of the
    /// true body's outside. The body the flow sees is the true one.
    Conforming,
}

/// One face of the tank: the plane `x[axis] = tank_min[axis]` (`Low`) or `tank_max[axis]`
/// (`High`).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct TankFace {
    /// The axis the face is normal to (0 = x, 1 = y, 2 = z).
    pub axis: usize,
    /// Which end of that axis.
    pub side: FaceSide,
}

/// An end of an axis of the tank.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
pub enum FaceSide {
    /// The face at `tank_min`.
    Low,
    /// The face at `tank_max`.
    High,
}

/// A body of fixed wall particles, in layers that follow its surface, with wall normals.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum BodyConfig {
    /// A circular cylinder.
    Cylinder {
        /// Centre, m.
        centre: Vec<Real>,
        /// Radius, m (at least 2 dp).
        radius: Real,
    },
    /// A NACA 4-digit section (Abbott & von Doenhoff 1959), closed trailing edge.
    Naca {
        /// The four digits, e.g. "0012".
        code: String,
        /// Chord, m.
        chord: Real,
        /// Angle of attack, degrees; positive raises the leading edge (which faces -x).
        angle_of_attack: Real,
        /// World position of the pivot, m.
        pivot: Vec<Real>,
        /// Chord fraction of the pivot along the chord line, in [0, 1] (0.5: mid-chord).
        pivot_chord_fraction: Real,
    },
    /// A solid rectangular box (3D only), e.g. a column standing on the floor: wall layers
    /// behind each face that does not lie on a tank wall. Corners on the tank's lattice (a
    /// whole number of dp from `tank_min`) put its particles on the fluid's lattice.
    Box {
        /// Lower corner, m.
        min: Vec<Real>,
        /// Upper corner, m (the top may rise above an open tank's top).
        max: Vec<Real>,
    },
    /// A sphere (3D only).
    Sphere {
        /// Centre, m.
        centre: Vec<Real>,
        /// Radius, m (at least 2 dp).
        radius: Real,
    },
    /// The Wigley parabolic hull (3D only), y = (B/2) (1 - (2x/L)^2) (1 - (z/T)^2) below the
    /// waterline, wall-sided above it up to a flat deck; the bow towards -x (2x/L = -1), so a
    /// current along +x meets the bow first. Its centre plane may lie on a tank side wall
    /// (y = tank_min[1]): the half hull of a case with a symmetry plane.
    Wigley {
        /// Length L, m.
        length: Real,
        /// Beam B, m.
        beam: Real,
        /// Draft T, m.
        draft: Real,
        /// Height of the deck above the design waterline, m (above the waves: 0.5 T or more).
        freeboard: Real,
        /// Midship on the centre plane at the design waterline, m.
        midship: Vec<Real>,
    },
    /// A closed triangulated body (3D only) from an STL file (binary or ASCII, coordinates in
    /// m, triangles counter-clockwise seen from outside), e.g. a hull from a CAD tool; the
    /// path is relative to the working directory.
    Stl {
        /// The STL file.
        file: String,
    },
}

impl BodyConfig {
    /// The outline of the body (2D); the error names the parameter, its value and what is
    /// allowed.
    pub fn shape(&self) -> Result<Box<dyn Shape2>, GeometryError> {
        let point = |name: &str, v: &[Real]| {
            if v.len() == 2 {
                Ok(sph_core::Vector::<2>::new(v[0], v[1]))
            } else {
                Err(GeometryError::InvalidShape(format!("{name} has {} components, 2 expected", v.len())))
            }
        };
        Ok(match self {
            BodyConfig::Cylinder { centre, radius } => {
                Box::new(Circle::new(point("centre", centre)?, *radius)?)
            }
            BodyConfig::Naca { code, chord, angle_of_attack, pivot, pivot_chord_fraction } => Box::new(
                Naca4::new(code, *chord, *angle_of_attack, point("pivot", pivot)?, *pivot_chord_fraction)?,
            ),
            BodyConfig::Box { .. }
            | BodyConfig::Sphere { .. }
            | BodyConfig::Wigley { .. }
            | BodyConfig::Stl { .. } => {
                return Err(GeometryError::InvalidShape(format!(
                    "a {} body is a 3D solid and has no 2D outline",
                    self.kind_name()
                )))
            }
        })
    }

    /// The solid of the body (3D); the error names the parameter, its value and what is
    /// allowed.
    pub fn solid(&self) -> Result<Box<dyn Shape3>, GeometryError> {
        let point = |name: &str, v: &[Real]| {
            if v.len() == 3 {
                Ok(sph_core::Vector::<3>::new(v[0], v[1], v[2]))
            } else {
                Err(GeometryError::InvalidShape(format!("{name} has {} components, 3 expected", v.len())))
            }
        };
        Ok(match self {
            BodyConfig::Box { min, max } => {
                Box::new(Cuboid { min: point("min", min)?, max: point("max", max)? })
            }
            BodyConfig::Sphere { centre, radius } => {
                Box::new(Sphere::new(point("centre", centre)?, *radius)?)
            }
            BodyConfig::Wigley { length, beam, draft, freeboard, midship } => {
                Box::new(Wigley::new(*length, *beam, *draft, *freeboard, point("midship", midship)?)?)
            }
            BodyConfig::Stl { file } => {
                let path = std::path::Path::new(file);
                let mesh = sph_io::read_stl(path).map_err(|e| GeometryError::InvalidShape(e.to_string()))?;
                Box::new(MeshSolid::new(&mesh.vertices, &mesh.triangles, file)?)
            }
            BodyConfig::Cylinder { .. } | BodyConfig::Naca { .. } => {
                return Err(GeometryError::InvalidShape(format!(
                    "a {} body is a 2D outline and has no 3D solid",
                    self.kind_name()
                )))
            }
        })
    }

    /// The variant's name in the case file.
    pub fn kind_name(&self) -> &'static str {
        match self {
            BodyConfig::Cylinder { .. } => "Cylinder",
            BodyConfig::Naca { .. } => "Naca",
            BodyConfig::Box { .. } => "Box",
            BodyConfig::Sphere { .. } => "Sphere",
            BodyConfig::Wigley { .. } => "Wigley",
            BodyConfig::Stl { .. } => "Stl",
        }
    }

    /// Whether the body is a 3D solid (Box, Sphere, Wigley, Stl).
    pub fn is_solid(&self) -> bool {
        matches!(
            self,
            BodyConfig::Box { .. }
                | BodyConfig::Sphere { .. }
                | BodyConfig::Wigley { .. }
                | BodyConfig::Stl { .. }
        )
    }

    /// The point about which the body's moment is taken: a cylinder's centre, a foil's pivot,
    /// a box's centre, a sphere's centre, a hull's midship at the waterline, m.
    pub fn reference_point(&self) -> Vec<Real> {
        match self {
            BodyConfig::Cylinder { centre, .. } => centre.clone(),
            BodyConfig::Naca { pivot, .. } => pivot.clone(),
            BodyConfig::Box { min, max } => min.iter().zip(max).map(|(a, b)| 0.5 * (a + b)).collect(),
            BodyConfig::Sphere { centre, .. } => centre.clone(),
            BodyConfig::Wigley { midship, .. } => midship.clone(),
            // The centre of the mesh's bounds (the case validation has read the file).
            BodyConfig::Stl { .. } => self.solid().map_or(vec![0.0; 3], |s| {
                let (lo, hi) = s.bounds();
                (0..3).map(|k| 0.5 * (lo[k] + hi[k])).collect()
            }),
        }
    }

    /// The reference length of the body's force coefficients: a cylinder's diameter, a foil's
    /// chord, a box's length along x, a sphere's diameter, a hull's length (an STL body's
    /// extent along x), m.
    pub fn reference_length(&self) -> Real {
        match self {
            BodyConfig::Cylinder { radius, .. } => 2.0 * radius,
            BodyConfig::Naca { chord, .. } => *chord,
            BodyConfig::Box { min, max } => max.first().zip(min.first()).map_or(0.0, |(b, a)| b - a),
            BodyConfig::Sphere { radius, .. } => 2.0 * radius,
            BodyConfig::Wigley { length, .. } => *length,
            BodyConfig::Stl { .. } => self.solid().map_or(0.0, |s| {
                let (lo, hi) = s.bounds();
                hi[0] - lo[0]
            }),
        }
    }

    /// The reference area of a 3D body's force coefficients, m^2: the wetted surface below
    /// the design waterline of a Wigley hull (C_T = R / (rho0 U^2 S / 2), the naval
    /// convention), half of it for a half hull whose centre plane is the side wall y =
    /// `side_wall` (its loads are the half hull's too); the frontal area, the projection on
    /// the y-z plane, of a sphere (pi R^2), a box and an STL body (its bounds'). None for a 2D
    /// body, whose coefficients take `reference_length`.
    pub fn reference_area(&self, side_wall: Real, dp: Real) -> Option<Real> {
        let frontal = |lo: &[Real], hi: &[Real]| (hi[1] - lo[1]) * (hi[2] - lo[2]);
        match self {
            BodyConfig::Cylinder { .. } | BodyConfig::Naca { .. } => None,
            BodyConfig::Box { min, max } => (min.len() == 3).then(|| frontal(min, max)),
            BodyConfig::Sphere { radius, .. } => Some(std::f64::consts::PI * radius * radius),
            BodyConfig::Wigley { length, beam, draft, midship, .. } => {
                let s = Wigley::new(*length, *beam, *draft, 0.0, Vector::<3>::zeros()).ok()?.wetted_surface();
                let half = midship.get(1).is_some_and(|y| (y - side_wall).abs() <= 1e-9 * dp);
                Some(if half { 0.5 * s } else { s })
            }
            BodyConfig::Stl { .. } => self.solid().ok().map(|s| {
                let (lo, hi) = s.bounds();
                frontal(lo.as_slice(), hi.as_slice())
            }),
        }
    }

    /// The angle of attack, rad (0 but for a foil).
    pub fn angle_of_attack(&self) -> Real {
        match self {
            BodyConfig::Naca { angle_of_attack, .. } => angle_of_attack.to_radians(),
            BodyConfig::Cylinder { .. }
            | BodyConfig::Box { .. }
            | BodyConfig::Sphere { .. }
            | BodyConfig::Wigley { .. }
            | BodyConfig::Stl { .. } => 0.0,
        }
    }
}

/// A box of fluid.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FluidBlock {
    /// Lower corner, m.
    pub min: Vec<Real>,
    /// Upper corner, m.
    pub max: Vec<Real>,
    /// Initial velocity, m/s (default at rest).
    #[serde(default)]
    pub velocity: Option<Vec<Real>>,
    /// Pressure at the top of the block, Pa, added to the hydrostatic pressure below it
    /// (default 0: a free surface). A closed flow uses it as a background pressure that keeps
    /// the fluid out of tension in the low-pressure regions (the wake of a body).
    #[serde(default)]
    pub pressure: Real,
    /// The shape of the block's free surface (default flat, at `max`): each column of the
    /// lattice is stretched to reach it, and the density is hydrostatic under it.
    #[serde(default)]
    pub surface: Option<SurfaceShape>,
}

/// A free surface that is not flat: the top of a fluid block at each horizontal position.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum SurfaceShape {
    /// A standing wave along x, the first mode of a tank of length L when the wavelength is 2 L:
    /// the top at max + amplitude cos(2 pi (x - min_x) / wavelength), m.
    Cosine {
        /// Amplitude, m (finite, |amplitude| below half the block's height).
        amplitude: Real,
        /// Wavelength, m (> 0).
        wavelength: Real,
    },
}

impl SurfaceShape {
    /// The height of the surface above the block's `max` at horizontal position `x` (m), for
    /// a block whose lower corner is at `min_x`, m.
    pub fn offset(&self, x: Real, min_x: Real) -> Real {
        match *self {
            SurfaceShape::Cosine { amplitude, wavelength } => {
                amplitude * (2.0 * std::f64::consts::PI * (x - min_x) / wavelength).cos()
            }
        }
    }

    /// The largest height of the surface above `max`, m.
    pub fn crest(&self) -> Real {
        match *self {
            SurfaceShape::Cosine { amplitude, .. } => amplitude.abs(),
        }
    }
}

/// Whether a zone lets fluid in or out.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
pub enum OpenKind {
    /// Prescribed velocity, hydrostatic pressure; buffer particles become fluid.
    Inlet,
    /// Hydrostatic pressure, velocity prescribed or extrapolated; fluid becomes buffer.
    Outlet,
}

/// An open boundary: the slab of `layers` particle layers behind a plane (see
/// docs/towing_tank.md).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OpenBoundaryConfig {
    /// Inlet or outlet.
    pub kind: OpenKind,
    /// A point on the plane, m.
    pub point: Vec<Real>,
    /// Unit normal of the plane pointing into the fluid: a horizontal axis direction, e.g.
    /// [1.0, 0.0] for an inlet at the low-x end.
    pub normal: Vec<Real>,
    /// Layers of buffer particles; the zone is layers * dp thick, at least the kernel support
    /// and 2 layers (default: kernel support / dp rounded up, plus one).
    #[serde(default)]
    pub layers: Option<usize>,
    /// Height of the free surface above which the zone holds no particles, and under which
    /// its pressure is hydrostatic, m; in a closed channel, the lid height.
    pub level: Real,
    /// Pressure at the level, Pa (default 0).
    #[serde(default)]
    pub pressure: Real,
    /// Velocity of the buffer particles.
    pub velocity: BufferVelocityConfig,
    /// Density (and pressure) of the buffer particles: `Hydrostatic` under `level` (default),
    /// or, at an inlet only, `Extrapolated` from the fluid across the plane (a closed flow
    /// whose upstream pressure the flow itself sets, such as the drag of a body).
    #[serde(default)]
    pub density: ZoneDensity,
    /// Inlet only: the velocity rises smoothly from zero over this time, s (default 0: none).
    #[serde(default)]
    pub ramp_time: Real,
}

/// The density of an open boundary's buffer particles.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq, Default)]
pub enum ZoneDensity {
    /// Hydrostatic under the zone's level.
    #[default]
    Hydrostatic,
    /// Inlet only: the fluid density at the mirror image across the plane.
    Extrapolated,
}

/// The velocity of an open boundary's buffer particles.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
pub enum BufferVelocityConfig {
    /// One velocity, m/s (one component per dimension).
    Uniform(Vec<Real>),
    /// Speed of the flow through the zone against height (into the domain at an inlet, out
    /// of it at an outlet; > 0): (z, speed) pairs with increasing z, linearly interpolated,
    /// m and m/s.
    Profile(Vec<(Real, Real)>),
    /// Outlet only: the fluid velocity at the mirror image across the plane.
    Extrapolated,
}

/// A water-level gauge: the height of the free surface over a point of the floor, where the
/// kernel-interpolated fluid fraction along the vertical falls below one half
/// (`sph_analysis::gauge`).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Gauge {
    /// Column name in gauges.csv.
    pub name: String,
    /// Horizontal position (D - 1 components), m.
    pub position: Vec<Real>,
    /// Distance between the points of the gauge's scan up its vertical, m (in (0, dp];
    /// default dp/10). The level is interpolated between points, so it is finer than this.
    #[serde(default)]
    pub step: Option<Real>,
    /// Whether the gauge stands beside a wall (within the kernel's support of a hull's side):
    /// its fluid fraction is then taken of the part of the support the wall leaves free
    /// (`sph_analysis::gauge::water_level_beside_walls`); default false.
    #[serde(default)]
    pub beside_walls: bool,
}

impl Gauge {
    /// The step of the scan, m: as given, or dp/10.
    pub fn step(&self, dp: Real) -> Real {
        self.step.unwrap_or(0.1 * dp)
    }
}

/// Dam-break front tracking along x.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Front {
    /// x of the wall behind the column, m.
    pub wall_x: Real,
}

/// A validation metric computed after the run.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum Validation {
    /// Front position Z = x/a against T = t sqrt(2 g / a) (Martin & Moyce 1952).
    DamBreakFront {
        /// Reference CSV (T, Z), relative to the case file.
        reference: String,
        /// Column base a, m.
        column_width: Real,
        /// Range of T over which the mean relative error is taken.
        t_range: (Real, Real),
    },
    /// Hydrostatic pressure profile of a tank at rest.
    Hydrostatic,
    /// The steady wave train behind a submerged body (2D): the mean free-surface elevation
    /// over the steady part of the run, its waves against linear theory, and the lift
    /// (free_surface.csv, free_surface.png, waves.csv).
    WaveTrain {
        /// Undisturbed free-surface level, m.
        level: Real,
        /// Time from which the run counts as steady, s (< end_time).
        steady_from: Real,
        /// Range of x over which the surface is measured, m.
        x_range: (Real, Real),
        /// x from which waves are counted (behind the body), m.
        waves_from: Real,
        /// Start positions (x, vertical) of the particles whose paths are drawn (default
        /// none): the fluid particle nearest each is followed (paths.csv, paths.png).
        #[serde(default)]
        paths: Vec<Vec<Real>>,
        /// When the followed particles are chosen (default `Steady`: at `steady_from`, so the
        /// paths are those of the steady flow and do not cross the start-up vortex).
        #[serde(default)]
        paths_release: PathRelease,
    },
}

/// When a wave-train case picks the particles whose paths it draws.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq, Default)]
pub enum PathRelease {
    /// At the first diagnostics time at or after `steady_from`.
    #[default]
    Steady,
    /// At t = 0 (the paths cross the start-up).
    Start,
}
