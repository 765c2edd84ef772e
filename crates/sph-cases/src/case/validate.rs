//! Range checks of a case, section by section: each section of the schema checks its own
//! fields ([`Validate`]), given the case around it for what it depends on (the dimension, dp,
//! the tank). Every error names the field (a path into the case file), the value found and
//! what is allowed.

use super::schema::{
    BodyConfig, BoundaryName, BufferVelocityConfig, Case, DiffusionConfig, EosConfig, FaceSide, FluidBlock,
    Gauge, Geometry, IntegratorConfig, OpenBoundaryConfig, OpenKind, SurfaceShape, Validation,
    ViscosityConfig, ZoneDensity,
};
use super::schema::{PatternName, RefinementConfig, RegionConfig, StencilConfig};
use crate::CaseError;
use sph_core::Real;
use sph_io::format_real;

/// The most fluid blocks, and the most bodies, of a case.
pub(crate) const MAX_LIST: usize = 1000;

/// A section of the case file that checks its own fields. `field` is the section's path in the
/// file (e.g. `geometry.bodies[1]`), which the errors start with.
pub(crate) trait Validate {
    /// Checks the section's fields against their ranges and the rest of `case`.
    fn validate(&self, case: &Case, field: &str) -> Result<(), CaseError>;
}

impl Case {
    /// Checks every field's range; the error names the field, the value and what is allowed.
    pub fn validate(&self) -> Result<(), CaseError> {
        self.validate_scalars()?;
        self.eos.validate(self, "eos")?;
        self.viscosity.validate(self, "viscosity")?;
        self.density_diffusion.validate(self, "density_diffusion")?;
        self.integrator.validate(self, "integrator")?;
        self.geometry.validate(self, "geometry")?;
        self.validate_pressure_scales()?;
        if let Some(f) = self.force_coefficients {
            positive("force_coefficients.speed", f.speed)?;
        }
        self.validate_wall_slip()?;
        self.validate_wall_model_bodies()?;
        for (k, g) in self.gauges.iter().enumerate() {
            g.validate(self, &format!("gauges[{k}]"))?;
        }
        if let Some(v) = &self.validation {
            v.validate(self, "validation")?;
        }
        if let Some(r) = &self.refinement {
            r.validate(self, "refinement")?;
        }
        if let Some(super::schema::ShiftingConfig::DeltaPlus { speed }) = self.shifting {
            positive("shifting.speed", speed)?;
        }
        Ok(())
    }

    /// The top-level numbers: dimension, resolution, fluid, time stepping and output.
    fn validate_scalars(&self) -> Result<(), CaseError> {
        let d = self.dimension;
        if d != 2 && d != 3 {
            return Err(CaseError::invalid("dimension", d, "2 or 3"));
        }
        positive("dp", self.dp)?;
        if !(self.h_over_dp >= 0.5 && self.h_over_dp <= 3.0) {
            return Err(CaseError::invalid("h_over_dp", self.h_over_dp, "a number in [0.5, 3]"));
        }
        positive("rho0", self.rho0)?;
        vector("gravity", &self.gravity, d)?;
        unit("xsph_epsilon", self.xsph_epsilon, "a number in [0, 1]")?;
        if !(self.cfl > 0.0 && self.cfl <= 1.0) {
            return Err(CaseError::invalid("cfl", self.cfl, "a number in (0, 1]"));
        }
        positive("end_time", self.end_time)?;
        positive("output_interval", self.output_interval)?;
        positive("diagnostics_interval", self.diagnostics_interval)?;
        let (lo, hi) = self.density_band;
        if !(lo > 0.0 && lo < 1.0 && hi > 1.0 && hi.is_finite()) {
            return Err(CaseError::invalid(
                "density_band",
                format!("({lo}, {hi})"),
                "(low, high) with 0 < low < 1 < high, as fractions of rho0",
            ));
        }
        Ok(())
    }

    /// The pressure scales of the run, B = rho0 c0^2 / gamma (the stiffness of the equation of
    /// state; gamma = 1 for the linear one) and rho0 |g| H (the hydrostatic pressure over the
    /// tank's height), finite and B > 0: each field may be in its range and their product
    /// overflow or underflow, which gives infinite pressures and NaN densities at the start
    /// (issue 20: rho0 = 1e308, or a sound speed of 1e-200 m/s whose square is 0).
    fn validate_pressure_scales(&self) -> Result<(), CaseError> {
        let c0 = self.sound_speed();
        let gamma = match self.eos {
            EosConfig::Tait { gamma, .. } => gamma,
            EosConfig::Linear { .. } => 1.0,
        };
        let stiffness = self.rho0 * c0 * c0 / gamma;
        if !(stiffness.is_finite() && stiffness > 0.0) {
            return Err(CaseError::invalid(
                "eos.sound_speed",
                format!(
                    "c0 = {} m/s with rho0 = {} kg/m^3 and gamma = {}, B = {}",
                    format_real(c0),
                    format_real(self.rho0),
                    format_real(gamma),
                    format_real(stiffness)
                ),
                "a pressure scale B = rho0 c0^2 / gamma that is a finite number > 0 (Pa)",
            ));
        }
        let up = self.dimension - 1;
        let height = self.geometry.tank_max[up] - self.geometry.tank_min[up];
        let head = self.rho0 * self.gravity_magnitude() * height;
        if !head.is_finite() {
            return Err(CaseError::invalid(
                "rho0",
                format_real(self.rho0),
                format!(
                    "a density whose hydrostatic pressure rho0 |g| H over the tank's height \
                     (H = {} m, |g| = {} m/s^2) is a finite number of Pa",
                    format_real(height),
                    format_real(self.gravity_magnitude())
                ),
            ));
        }
        // The hydrostatic density rho0 (1 + p / B)^(1/gamma) must be a number: a B that does
        // not underflow to 0 may still be so small against p that p / B overflows.
        if !(head / stiffness).is_finite() {
            return Err(CaseError::invalid(
                "eos.sound_speed",
                format!("c0 = {} m/s, B = {} Pa", format_real(c0), format_real(stiffness)),
                format!(
                    "a pressure scale B = rho0 c0^2 / gamma against which the hydrostatic pressure \
                     rho0 |g| H = {} Pa is finite",
                    format_real(head)
                ),
            ));
        }
        Ok(())
    }

    fn validate_wall_slip(&self) -> Result<(), CaseError> {
        match self.wall_slip {
            Some(slip) if matches!(self.boundary, BoundaryName::Dynamic | BoundaryName::Monaghan) => {
                Err(CaseError::invalid(
                    "wall_slip",
                    format!("{slip:?}"),
                    "left out for boundary Dynamic (walls at rest) and Monaghan (frictionless); \
                     NoSlip or FreeSlip for Mdbc and Adami",
                ))
            }
            _ => Ok(()),
        }
    }

    /// Monaghan & Kos's repulsive wall runs cylinders, not NACA sections: near the trailing
    /// edge the section is thinner than the kernel support (1.4 dp at 24 mm from the edge of
    /// the 0.203 m foil at dp = 5 mm), fluid gets into it and the run goes unstable within
    /// 0.03 s (docs/boundaries.md).
    fn validate_wall_model_bodies(&self) -> Result<(), CaseError> {
        if self.boundary != BoundaryName::Monaghan {
            return Ok(());
        }
        match self.geometry.bodies.iter().position(|b| matches!(b, BodyConfig::Naca { .. })) {
            Some(k) => Err(CaseError::invalid(
                "boundary",
                "Monaghan",
                format!(
                    "Dynamic, Mdbc or Adami for a case with a NACA section (geometry.bodies[{k}]): \
                     the repulsive wall lets fluid into the section where it is thinner than the \
                     kernel support, near its trailing edge, and the run goes unstable \
                     (docs/boundaries.md); Monaghan runs cylinders"
                ),
            )),
            None => Ok(()),
        }
    }

    /// The Tait parameter gamma that Fourtakas diffusion needs; the one place where that
    /// requirement is checked (the case validation and the solver's build both ask here).
    pub fn fourtakas_gamma(&self) -> Result<Real, CaseError> {
        match self.eos {
            EosConfig::Tait { gamma, .. } => Ok(gamma),
            EosConfig::Linear { .. } => {
                Err(CaseError::invalid("density_diffusion", "Fourtakas", "Fourtakas needs eos: Tait"))
            }
        }
    }
}

impl Validate for EosConfig {
    fn validate(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        if let EosConfig::Tait { gamma, .. } = self {
            positive(&format!("{field}.gamma"), *gamma)?;
        }
        positive(&format!("{field}.sound_speed"), case.sound_speed())
    }
}

impl Validate for ViscosityConfig {
    fn validate(&self, _case: &Case, field: &str) -> Result<(), CaseError> {
        match *self {
            ViscosityConfig::Artificial { alpha, beta } => {
                non_negative(&format!("{field}.alpha"), alpha)?;
                non_negative(&format!("{field}.beta"), beta)
            }
            ViscosityConfig::LoShao { nu } | ViscosityConfig::Morris { nu } => {
                positive(&format!("{field}.nu"), nu)
            }
        }
    }
}

impl Validate for DiffusionConfig {
    fn validate(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        match *self {
            DiffusionConfig::None => Ok(()),
            DiffusionConfig::Molteni { delta } => {
                unit(&format!("{field}.delta"), delta, "a number in [0, 1]")
            }
            DiffusionConfig::Fourtakas { delta, .. } => {
                unit(&format!("{field}.delta"), delta, "a number in [0, 1]")?;
                case.fourtakas_gamma().map(|_| ())
            }
        }
    }
}

impl Validate for IntegratorConfig {
    fn validate(&self, _case: &Case, field: &str) -> Result<(), CaseError> {
        match self {
            IntegratorConfig::Verlet { corrector_every: 0 } => {
                Err(CaseError::invalid(format!("{field}.corrector_every"), 0, "an integer >= 1"))
            }
            _ => Ok(()),
        }
    }
}

impl Validate for Geometry {
    fn validate(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        let d = case.dimension;
        vector(&format!("{field}.tank_min"), &self.tank_min, d)?;
        vector(&format!("{field}.tank_max"), &self.tank_max, d)?;
        for k in 0..d {
            if self.tank_max[k] - self.tank_min[k] < 2.0 * case.dp {
                return Err(CaseError::invalid(
                    format!("{field}.tank_max[{k}]"),
                    self.tank_max[k],
                    "at least 2 dp above geometry.tank_min in every axis",
                ));
            }
        }
        if let Some(h) = self.headroom {
            if !(h.is_finite() && h >= 0.0) {
                return Err(CaseError::invalid(format!("{field}.headroom"), h, "a finite number >= 0 (m)"));
            }
        }
        if let Some(l) = self.wall_layers {
            if !(1..=12).contains(&l) {
                return Err(CaseError::invalid(format!("{field}.wall_layers"), l, "an integer in 1..=12"));
            }
        }
        if self.fluid.is_empty() {
            return Err(CaseError::invalid(format!("{field}.fluid"), "[]", "at least one fluid block"));
        }
        // Every pair of blocks is checked for overlap and every wall particle is tested against
        // every block (and every lattice point against every body): bounded lists keep those
        // quadratic costs bounded (issue 20: 10^6 blocks would take hours to check).
        for (name, len) in [("fluid", self.fluid.len()), ("bodies", self.bodies.len())] {
            if len > MAX_LIST {
                return Err(CaseError::invalid(
                    format!("{field}.{name}"),
                    format!("a list of {len}"),
                    format!("at most {MAX_LIST} entries"),
                ));
            }
        }
        self.validate_periodic(case, field)?;
        for (b, body) in self.bodies.iter().enumerate() {
            body.validate(case, &format!("{field}.bodies[{b}]"))?;
        }
        for (z, zone) in self.open_boundaries.iter().enumerate() {
            zone.validate_beside(case, &format!("{field}.open_boundaries[{z}]"), &self.open_boundaries[..z])?;
        }
        for (b, block) in self.fluid.iter().enumerate() {
            block.validate(case, &format!("{field}.fluid[{b}]"))?;
        }
        self.validate_symmetry(case, field)?;
        if let (Some(walls), 2) = (self.solid_walls, d) {
            return Err(CaseError::invalid(
                format!("{field}.solid_walls"),
                format!("Some({walls:?})"),
                "None in 2D: a 2D outline always has layers that conform to it (the field is \
                 for the curved 3D bodies)",
            ));
        }
        self.validate_no_overlap(case, field)
    }
}

impl Geometry {
    fn validate_periodic(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        let d = case.dimension;
        let Some(p) = &self.periodic else { return Ok(()) };
        if p.len() != d {
            return Err(CaseError::invalid(
                format!("{field}.periodic"),
                format!("{p:?}"),
                "one flag per axis (as many as the dimension)",
            ));
        }
        if p[d - 1] && case.gravity_magnitude() > 0.0 {
            return Err(CaseError::invalid(
                format!("{field}.periodic[{}]", d - 1),
                true,
                "false under gravity: the vertical axis carries the floor (it may be periodic \
                 only when gravity is zero)",
            ));
        }
        // The neighbour search needs at least 3 cells of one search radius per period.
        let radius = case.kernel.support() * case.h() * 1.1;
        for (k, &periodic) in p.iter().enumerate() {
            let len = self.tank_max[k] - self.tank_min[k];
            let cells = len / case.dp;
            if periodic && (cells - cells.round()).abs() > 1e-6 * cells.max(1.0) {
                return Err(CaseError::invalid(
                    format!("{field}.periodic[{k}]"),
                    format!("true with a period of {len} m = {cells:.4} dp"),
                    "a period that is a whole number of dp (otherwise the lattice has a seam)",
                ));
            }
            if periodic && len < 3.0 * radius {
                return Err(CaseError::invalid(
                    format!("{field}.periodic[{k}]"),
                    format!("true with a period of {len} m"),
                    "a period of at least 3 search radii (3.3 kappa h)",
                ));
            }
        }
        Ok(())
    }

    /// A symmetry plane is a vertical face of the tank (gravity lies in it, so the image of
    /// the hydrostatic column is the column), not periodic, not behind an open boundary, and
    /// not in a run that splits particles (the two have not been checked together).
    fn validate_symmetry(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        let Some(face) = self.symmetry_plane else { return Ok(()) };
        let d = case.dimension;
        let name = format!("{field}.symmetry_plane");
        if face.axis + 1 >= d {
            return Err(CaseError::invalid(
                format!("{name}.axis"),
                face.axis,
                if d == 2 { "0 (x) in 2D: a vertical face" } else { "0 (x) or 1 (y) in 3D: a vertical face" },
            ));
        }
        if (0..d - 1).any(|k| case.gravity[k] != 0.0) {
            return Err(CaseError::invalid(
                "gravity",
                format!("{:?}", case.gravity),
                "vertical (along the last axis) in a case with a symmetry plane",
            ));
        }
        if case.is_periodic(face.axis) {
            return Err(CaseError::invalid(
                name,
                format!("{face:?}"),
                "a face of an axis that is not periodic (a periodic axis has no faces)",
            ));
        }
        let end = match face.side {
            FaceSide::Low => 0,
            FaceSide::High => 1,
        };
        for (z, zone) in self.open_boundaries.iter().enumerate() {
            let a = Case::open_axis(zone);
            if a == face.axis && (if zone.normal[a] > 0.0 { 0 } else { 1 }) == end {
                return Err(CaseError::invalid(
                    name,
                    format!("{face:?}"),
                    format!("a face with no open boundary behind it ({field}.open_boundaries[{z}] is)"),
                ));
            }
        }
        Ok(())
    }

    /// Two fluid blocks that share lattice points would lay coincident particles.
    fn validate_no_overlap(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        // Blocks overlap when their boxes share more than a face: the lattice points of a box
        // lie dp/2 inside it, so boxes that only touch share none.
        let eps = 1e-9 * case.dp;
        for (b, block) in self.fluid.iter().enumerate() {
            for (a, other) in self.fluid.iter().enumerate().take(b) {
                let overlap = (0..case.dimension)
                    .all(|k| block.min[k] < other.max[k] - eps && other.min[k] < block.max[k] - eps);
                if overlap {
                    return Err(CaseError::invalid(
                        format!("{field}.fluid[{b}]"),
                        format!("{:?} .. {:?}", block.min, block.max),
                        format!(
                            "a block that does not overlap {field}.fluid[{a}] ({:?} .. {:?}): overlapping \
                             blocks lay coincident particles",
                            other.min, other.max
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

impl Validate for BodyConfig {
    fn validate(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        let (d, g) = (case.dimension, &case.geometry);
        match self {
            BodyConfig::Box { min, max } => return validate_box(case, field, min, max),
            BodyConfig::Sphere { centre, radius } => return validate_sphere(case, field, centre, *radius),
            BodyConfig::Wigley { .. } => return validate_wigley(self, case, field),
            BodyConfig::Stl { file } => return validate_stl(self, case, field, file),
            BodyConfig::Cylinder { .. } | BodyConfig::Naca { .. } => {}
        }
        if d != 2 {
            return Err(CaseError::invalid(
                field,
                format!("a {} body", self.kind_name()),
                "Cylinder and Naca bodies in 2D only (Box, Sphere, Wigley or Stl in 3D)",
            ));
        }
        let inside = |name: &str, x: &[Real]| -> Result<(), CaseError> {
            let path = format!("{field}.{name}");
            vector(&path, x, d)?;
            for (k, &xk) in x.iter().enumerate() {
                if xk <= g.tank_min[k] || xk >= g.tank_max[k] {
                    return Err(CaseError::invalid(format!("{path}[{k}]"), xk, "inside the tank"));
                }
            }
            Ok(())
        };
        match self {
            BodyConfig::Cylinder { centre, radius } => {
                inside("centre", centre)?;
                if !(radius.is_finite() && *radius >= 2.0 * case.dp) {
                    return Err(CaseError::invalid(
                        format!("{field}.radius"),
                        radius,
                        "a finite radius of at least 2 dp (m)",
                    ));
                }
            }
            BodyConfig::Naca { pivot, .. } => {
                inside("pivot", pivot)?;
                self.shape().map_err(|e| CaseError::invalid(field, "Naca", e.to_string()))?;
            }
            BodyConfig::Box { .. }
            | BodyConfig::Sphere { .. }
            | BodyConfig::Wigley { .. }
            | BodyConfig::Stl { .. } => {}
        }
        Ok(())
    }
}

/// A box body: 3D, corners with D finite components, at least dp along every axis, inside
/// the tank (its top may rise above the tank's top).
fn validate_box(case: &Case, field: &str, min: &[Real], max: &[Real]) -> Result<(), CaseError> {
    let (d, g) = (case.dimension, &case.geometry);
    only_3d(case, field, "Box")?;
    vector(&format!("{field}.min"), min, d)?;
    vector(&format!("{field}.max"), max, d)?;
    let eps = 1e-9 * case.dp;
    for k in 0..d {
        if min[k] < g.tank_min[k] - eps {
            return Err(CaseError::invalid(
                format!("{field}.min[{k}]"),
                min[k],
                format!("inside the tank: at least geometry.tank_min[{k}] = {}", g.tank_min[k]),
            ));
        }
        if k + 1 < d && max[k] > g.tank_max[k] + eps {
            return Err(CaseError::invalid(
                format!("{field}.max[{k}]"),
                max[k],
                format!("inside the tank: at most geometry.tank_max[{k}] = {}", g.tank_max[k]),
            ));
        }
        if max[k] - min[k] < case.dp - eps {
            return Err(CaseError::invalid(
                format!("{field}.max[{k}]"),
                max[k],
                format!("at least dp = {} above min[{k}] = {}", case.dp, min[k]),
            ));
        }
    }
    Ok(())
}

/// A 3D body's refusal in 2D.
fn only_3d(case: &Case, field: &str, kind: &str) -> Result<(), CaseError> {
    if case.dimension == 3 {
        return Ok(());
    }
    Err(CaseError::invalid(
        field,
        format!("a {kind} body"),
        "Box, Sphere, Wigley and Stl bodies in 3D only (Cylinder or Naca in 2D)",
    ))
}

/// The first axis along which the box [lo, hi] leaves the tank, if any (it may rise through
/// an open top).
fn axis_outside_tank(case: &Case, lo: &[Real], hi: &[Real]) -> Option<usize> {
    let g = &case.geometry;
    (0..3).find(|&k| lo[k] < g.tank_min[k] || ((k < 2 || g.closed_top) && hi[k] > g.tank_max[k]))
}

/// A finite length of at least `least` m.
fn length_at_least(path: String, v: Real, least: Real, what: &str) -> Result<(), CaseError> {
    if v.is_finite() && v >= least {
        Ok(())
    } else {
        Err(CaseError::invalid(path, v, format!("a finite {what} of at least {least} m")))
    }
}

/// A sphere: 3D, a finite radius of at least 2 dp, inside the tank (it may rise through an
/// open top).
fn validate_sphere(case: &Case, field: &str, centre: &[Real], radius: Real) -> Result<(), CaseError> {
    only_3d(case, field, "Sphere")?;
    let g = &case.geometry;
    vector(&format!("{field}.centre"), centre, 3)?;
    length_at_least(format!("{field}.radius"), radius, 2.0 * case.dp, "radius (2 dp)")?;
    let lo: Vec<Real> = centre.iter().map(|c| c - radius).collect();
    let hi: Vec<Real> = centre.iter().map(|c| c + radius).collect();
    if let Some(k) = axis_outside_tank(case, &lo, &hi) {
        return Err(CaseError::invalid(
            format!("{field}.centre[{k}]"),
            centre[k],
            format!(
                "a centre that keeps the sphere of radius {radius} m inside the tank, \
                 [{} + {radius}, {} - {radius}]",
                g.tank_min[k], g.tank_max[k]
            ),
        ));
    }
    Ok(())
}

/// An STL body: 3D, a readable closed mesh inside the tank (it may rise through an open top).
fn validate_stl(body: &BodyConfig, case: &Case, field: &str, file: &str) -> Result<(), CaseError> {
    only_3d(case, field, "Stl")?;
    let solid = body.solid().map_err(|e| CaseError::invalid(format!("{field}.file"), file, e.to_string()))?;
    let (lo, hi) = solid.bounds();
    let g = &case.geometry;
    if let Some(k) = axis_outside_tank(case, lo.as_slice(), hi.as_slice()) {
        return Err(CaseError::invalid(
            format!("{field}.file"),
            file,
            format!(
                "a mesh inside the tank: its bounds along axis {k} are [{}, {}], the tank's [{}, {}]",
                lo[k], hi[k], g.tank_min[k], g.tank_max[k]
            ),
        ));
    }
    Ok(())
}

/// A Wigley hull: 3D, dimensions of at least 2 dp (the beam: one lattice point across each
/// half), its length and keel inside the tank, the centre plane either on the tank's low side
/// wall (a half hull) or with the whole beam inside, and a closed lid above the deck.
fn validate_wigley(body: &BodyConfig, case: &Case, field: &str) -> Result<(), CaseError> {
    let BodyConfig::Wigley { length, beam, draft, freeboard, midship } = body else {
        return Ok(());
    };
    only_3d(case, field, "Wigley")?;
    let (g, dp, eps) = (&case.geometry, case.dp, 1e-9 * case.dp);
    vector(&format!("{field}.midship"), midship, 3)?;
    length_at_least(format!("{field}.length"), *length, 2.0 * dp, "length (2 dp)")?;
    length_at_least(format!("{field}.beam"), *beam, 2.0 * dp, "beam (2 dp)")?;
    length_at_least(format!("{field}.draft"), *draft, 2.0 * dp, "draft (2 dp)")?;
    length_at_least(format!("{field}.freeboard"), *freeboard, 0.0, "height")?;
    let out = |k: usize, allowed: String| {
        Err(CaseError::invalid(format!("{field}.midship[{k}]"), midship[k], allowed))
    };
    if midship[0] - 0.5 * length < g.tank_min[0] || midship[0] + 0.5 * length > g.tank_max[0] {
        return out(
            0,
            format!("bow and stern inside the tank: in [{} + L/2, {} - L/2]", g.tank_min[0], g.tank_max[0]),
        );
    }
    let on_wall = (midship[1] - g.tank_min[1]).abs() <= eps;
    if !on_wall && (midship[1] - 0.5 * beam < g.tank_min[1] || midship[1] + 0.5 * beam > g.tank_max[1]) {
        return out(
            1,
            format!(
                "the centre plane on the side wall y = {} (a half hull) or the beam inside the tank",
                g.tank_min[1]
            ),
        );
    }
    if midship[1] + 0.5 * beam > g.tank_max[1] {
        return out(1, format!("the beam inside the tank: at most {} - B/2", g.tank_max[1]));
    }
    if midship[2] - draft < g.tank_min[2] + dp || (g.closed_top && midship[2] + freeboard > g.tank_max[2]) {
        return out(2, format!("the keel above the floor {} + dp and the deck below a lid", g.tank_min[2]));
    }
    Ok(())
}

impl Validate for FluidBlock {
    fn validate(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        let (d, g) = (case.dimension, &case.geometry);
        let eps = 1e-9 * case.dp;
        if let Some(v) = &self.velocity {
            vector(&format!("{field}.velocity"), v, d)?;
        }
        if !(self.pressure.is_finite() && self.pressure >= 0.0) {
            return Err(CaseError::invalid(
                format!("{field}.pressure"),
                self.pressure,
                "a finite pressure >= 0 (Pa)",
            ));
        }
        vector(&format!("{field}.min"), &self.min, d)?;
        vector(&format!("{field}.max"), &self.max, d)?;
        if let Some(SurfaceShape::Cosine { amplitude, wavelength }) = self.surface {
            let height = self.max[d - 1] - self.min[d - 1];
            if !(amplitude.is_finite() && amplitude.abs() < 0.5 * height) {
                return Err(CaseError::invalid(
                    format!("{field}.surface.amplitude"),
                    amplitude,
                    format!("a finite amplitude below half the block's height, {} m", 0.5 * height),
                ));
            }
            positive(&format!("{field}.surface.wavelength"), wavelength)?;
            if self.max[d - 1] + amplitude.abs() > g.tank_max[d - 1] + eps {
                return Err(CaseError::invalid(
                    format!("{field}.surface.amplitude"),
                    amplitude,
                    "crests inside the tank: max + |amplitude| <= geometry.tank_max",
                ));
            }
        }
        for k in 0..d {
            if self.max[k] - self.min[k] < case.dp - eps {
                return Err(CaseError::invalid(
                    format!("{field}.max[{k}]"),
                    self.max[k],
                    "at least dp above the block's min",
                ));
            }
            if self.min[k] < g.tank_min[k] - eps {
                return Err(CaseError::invalid(
                    format!("{field}.min[{k}]"),
                    self.min[k],
                    "fluid inside the tank: >= geometry.tank_min",
                ));
            }
            if self.max[k] > g.tank_max[k] + eps {
                return Err(CaseError::invalid(
                    format!("{field}.max[{k}]"),
                    self.max[k],
                    "fluid inside the tank: <= geometry.tank_max",
                ));
            }
        }
        Ok(())
    }
}

impl Validate for OpenBoundaryConfig {
    fn validate(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        self.validate_beside(case, field, &[])
    }
}

impl OpenBoundaryConfig {
    /// Checks the zone, given the zones listed before it in the case (`earlier`).
    fn validate_beside(
        &self,
        case: &Case,
        field: &str,
        earlier: &[OpenBoundaryConfig],
    ) -> Result<(), CaseError> {
        let d = case.dimension;
        let f = |name: &str| format!("{field}.{name}");
        vector(&f("point"), &self.point, d)?;
        vector(&f("normal"), &self.normal, d)?;
        let nonzero: Vec<usize> = (0..d).filter(|&k| self.normal[k] != 0.0).collect();
        if nonzero.len() != 1 || nonzero[0] == d - 1 || self.normal[nonzero[0]].abs() != 1.0 {
            return Err(CaseError::invalid(
                f("normal"),
                format!("{:?}", self.normal),
                "a horizontal axis direction pointing into the fluid, e.g. [1.0, 0.0] or [-1.0, 0.0]",
            ));
        }
        let a = nonzero[0];
        if case.is_periodic(a) {
            return Err(CaseError::invalid(
                f("normal"),
                format!("{:?}", self.normal),
                "an axis that is not periodic",
            ));
        }
        self.validate_slab(case, field, a)?;
        self.validate_pairs(field, a, earlier)?;
        self.validate_state(field, a)?;
        self.validate_fluid_side(case, a)
    }

    /// One zone per tank end, all on one axis: a zone claims everything behind its plane, so
    /// two half-spaces must not overlap (the earlier zones are valid).
    fn validate_pairs(&self, field: &str, a: usize, earlier: &[OpenBoundaryConfig]) -> Result<(), CaseError> {
        for (o, other) in earlier.iter().enumerate() {
            if Case::open_axis(other) != a || other.normal[a] == self.normal[a] {
                return Err(CaseError::invalid(
                    format!("{field}.normal"),
                    format!("{:?}", self.normal),
                    format!(
                        "the opposite direction to open_boundaries[{o}] on the same axis (one zone \
                         per tank end, all on one axis)"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Layers, plane and level: the slab lies inside the tank, behind the plane.
    fn validate_slab(&self, case: &Case, field: &str, a: usize) -> Result<(), CaseError> {
        let g = &case.geometry;
        let up = case.dimension - 1;
        let layers = case.open_layers(self);
        let thickness = layers as Real * case.dp;
        if layers < 2 || thickness < case.kernel.support() * case.h() - 1e-9 * case.dp {
            return Err(CaseError::invalid(
                format!("{field}.layers"),
                layers,
                "at least 2, and layers * dp at least the kernel support kappa h",
            ));
        }
        let (lo, hi) = (g.tank_min[a], g.tank_max[a]);
        let p = self.point[a];
        let back = p - self.normal[a] * thickness;
        let eps = 1e-9 * case.dp;
        if !(p > lo + eps && p < hi - eps && back >= lo - eps && back <= hi + eps) {
            return Err(CaseError::invalid(
                format!("{field}.point"),
                format!("{:?}", self.point),
                "a plane inside the tank with the zone (layers * dp behind it) inside too",
            ));
        }
        if !(self.level.is_finite() && self.level >= g.tank_min[up] + case.dp) {
            return Err(CaseError::invalid(
                format!("{field}.level"),
                self.level,
                "a finite height at least dp above the tank floor (m)",
            ));
        }
        if !(self.pressure.is_finite() && self.pressure >= 0.0) {
            return Err(CaseError::invalid(
                format!("{field}.pressure"),
                self.pressure,
                "a finite pressure >= 0 (Pa)",
            ));
        }
        Ok(())
    }

    /// Velocity, density and ramp of the buffer particles.
    fn validate_state(&self, field: &str, a: usize) -> Result<(), CaseError> {
        let f = |name: &str| format!("{field}.{name}");
        let inlet = self.kind == OpenKind::Inlet;
        match &self.velocity {
            BufferVelocityConfig::Uniform(v) => {
                vector(&f("velocity"), v, self.normal.len())?;
                // Buffer particles move with this velocity while their columns are refilled
                // along the normal, so it must be normal to the plane, through the zone (into
                // the domain at an inlet, out of it at an outlet).
                let through = if inlet { v[a] * self.normal[a] > 0.0 } else { v[a] * self.normal[a] < 0.0 };
                if !through || (0..v.len()).any(|k| k != a && v[k] != 0.0) {
                    return Err(CaseError::invalid(
                        f("velocity"),
                        format!("{v:?}"),
                        "a velocity along the normal only, into the domain at an inlet and out of it \
                         at an outlet",
                    ));
                }
            }
            BufferVelocityConfig::Profile(points) => {
                let increasing = points.windows(2).all(|w| w[1].0 > w[0].0);
                let finite = points.iter().all(|(z, u)| z.is_finite() && u.is_finite());
                let through = points.iter().all(|(_, u)| *u > 0.0);
                if points.is_empty() || !increasing || !finite || !through {
                    return Err(CaseError::invalid(
                        f("velocity"),
                        format!("Profile({points:?})"),
                        "(z, speed) pairs with increasing z, finite, and speeds > 0 (the speed of \
                         the flow through the zone)",
                    ));
                }
            }
            BufferVelocityConfig::Extrapolated if inlet => {
                return Err(CaseError::invalid(
                    f("velocity"),
                    "Extrapolated",
                    "Uniform or Profile at an inlet (only an outlet extrapolates)",
                ));
            }
            BufferVelocityConfig::Extrapolated => {}
        }
        if !inlet && self.density == ZoneDensity::Extrapolated {
            return Err(CaseError::invalid(
                f("density"),
                "Extrapolated",
                "Hydrostatic at an outlet (an outlet prescribes its pressure)",
            ));
        }
        if !(self.ramp_time.is_finite() && self.ramp_time >= 0.0) || (!inlet && self.ramp_time != 0.0) {
            return Err(CaseError::invalid(
                f("ramp_time"),
                self.ramp_time,
                "a finite time >= 0 (s) at an inlet; left out at an outlet",
            ));
        }
        Ok(())
    }

    /// Fluid starts on the domain side of the plane (the zones fill themselves).
    fn validate_fluid_side(&self, case: &Case, a: usize) -> Result<(), CaseError> {
        let (d, p, eps) = (case.dimension, self.point[a], 1e-9 * case.dp);
        for (b, block) in case.geometry.fluid.iter().enumerate() {
            if block.min.len() != d || block.max.len() != d {
                continue; // reported by the fluid-block checks
            }
            let inside = if self.normal[a] > 0.0 { block.min[a] >= p - eps } else { block.max[a] <= p + eps };
            if !inside {
                return Err(CaseError::invalid(
                    format!("geometry.fluid[{b}]"),
                    format!("{:?} .. {:?}", block.min, block.max),
                    "fluid on the domain side of every open-boundary plane (the zones fill \
                     themselves)",
                ));
            }
        }
        Ok(())
    }
}

impl Validate for Gauge {
    fn validate(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        vector(&format!("{field}.position"), &self.position, case.dimension - 1)?;
        if let Some(step) = self.step {
            if !(step.is_finite() && step > 0.0 && step <= case.dp) {
                return Err(CaseError::invalid(format!("{field}.step"), step, "a step in (0, dp] (m)"));
            }
        }
        if self.name.is_empty() || self.name.contains(',') {
            return Err(CaseError::invalid(
                format!("{field}.name"),
                format!("{:?}", self.name),
                "a non-empty name without commas",
            ));
        }
        Ok(())
    }
}

impl Validate for Validation {
    fn validate(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        match self {
            Validation::Hydrostatic => Ok(()),
            Validation::DamBreakFront { column_width, t_range, .. } => {
                positive(&format!("{field}.column_width"), *column_width)?;
                if !(t_range.0 >= 0.0 && t_range.1 > t_range.0) {
                    return Err(CaseError::invalid(
                        format!("{field}.t_range"),
                        format!("{t_range:?}"),
                        "(start, end) with 0 <= start < end",
                    ));
                }
                if case.front.is_none() {
                    return Err(CaseError::invalid("front", "None", "a front is required by DamBreakFront"));
                }
                Ok(())
            }
            Validation::WaveTrain { .. } => self.validate_wave_train(case, field),
        }
    }
}

impl Validation {
    fn validate_wave_train(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        let Validation::WaveTrain { level, steady_from, x_range, waves_from, paths, .. } = self else {
            return Ok(());
        };
        let (d, g) = (case.dimension, &case.geometry);
        for (k, start) in paths.iter().enumerate() {
            vector(&format!("{field}.paths[{k}]"), start, 2)?;
            if start[0] < g.tank_min[0]
                || start[0] > g.tank_max[0]
                || start[1] < g.tank_min[d - 1]
                || start[1] > g.tank_max[d - 1]
            {
                return Err(CaseError::invalid(
                    format!("{field}.paths[{k}]"),
                    format!("{start:?}"),
                    "a start position inside the tank (m)",
                ));
            }
        }
        if d != 2 {
            return Err(CaseError::invalid(field, "WaveTrain", "2D cases only"));
        }
        if !(level.is_finite() && *level > g.tank_min[1]) {
            return Err(CaseError::invalid(
                format!("{field}.level"),
                level,
                "a height above the tank floor (m)",
            ));
        }
        if !(*steady_from >= 0.0 && *steady_from < case.end_time) {
            return Err(CaseError::invalid(
                format!("{field}.steady_from"),
                steady_from,
                "a time >= 0 and below end_time (s)",
            ));
        }
        if !(x_range.0.is_finite() && x_range.1 > x_range.0 + 2.0 * case.dp) {
            return Err(CaseError::invalid(
                format!("{field}.x_range"),
                format!("{x_range:?}"),
                "(start, end) with end at least 2 dp beyond start (m)",
            ));
        }
        if !(*waves_from >= x_range.0 && *waves_from < x_range.1) {
            return Err(CaseError::invalid(
                format!("{field}.waves_from"),
                waves_from,
                "inside validation.x_range (m)",
            ));
        }
        if g.bodies.is_empty() {
            return Err(CaseError::invalid("geometry.bodies", "[]", "a body, whose lift WaveTrain reports"));
        }
        Ok(())
    }
}

/// A finite number > 0.
pub(crate) fn positive(field: &str, v: Real) -> Result<(), CaseError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(CaseError::invalid(field, format_real(v), "a finite number > 0"))
    }
}

fn non_negative(field: &str, v: Real) -> Result<(), CaseError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(CaseError::invalid(field, format_real(v), "a finite number >= 0"))
    }
}

fn unit(field: &str, v: Real, allowed: &'static str) -> Result<(), CaseError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(CaseError::invalid(field, format_real(v), allowed))
    }
}

/// `len` finite components.
pub(crate) fn vector(field: &str, v: &[Real], len: usize) -> Result<(), CaseError> {
    if v.len() != len {
        let allowed = match len {
            1 => "1 component",
            2 => "2 components",
            _ => "3 components",
        };
        return Err(CaseError::invalid(field.to_string(), format!("{v:?}"), allowed));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(CaseError::invalid(field, format_real(*x), "finite components"));
    }
    Ok(())
}

impl Validate for RefinementConfig {
    fn validate(&self, case: &Case, field: &str) -> Result<(), CaseError> {
        let d = case.dimension;
        let dim = match self.pattern {
            PatternName::Hexagon | PatternName::Square => 2,
            PatternName::Icosahedron | PatternName::KitsionasWhitworth => 3,
        };
        if dim != d {
            let allowed =
                if d == 2 { "Hexagon or Square (2D)" } else { "Icosahedron or KitsionasWhitworth (3D)" };
            return Err(CaseError::invalid(
                format!("{field}.pattern"),
                format!("{:?}", self.pattern),
                allowed,
            ));
        }
        if self.every == 0 {
            return Err(CaseError::invalid(format!("{field}.every"), 0, "at least 1 step"));
        }
        if let StencilConfig::Given { eps, alpha, lambda_centre } = self.stencil {
            if !(eps > 0.0 && eps <= 2.0) {
                return Err(CaseError::invalid(format!("{field}.stencil.eps"), eps, "a number in (0, 2]"));
            }
            if !(alpha > 0.0 && alpha <= 1.5) {
                return Err(CaseError::invalid(
                    format!("{field}.stencil.alpha"),
                    alpha,
                    "a number in (0, 1.5]",
                ));
            }
            if let Some(l) = lambda_centre {
                if self.pattern == PatternName::Square || !(0.0..1.0).contains(&l) {
                    return Err(CaseError::invalid(
                        format!("{field}.stencil.lambda_centre"),
                        l,
                        "in [0, 1), and only for a pattern with a centre daughter (not Square)",
                    ));
                }
            }
        }
        if self.regions.is_empty() {
            return Err(CaseError::invalid(format!("{field}.regions"), "[]", "at least one region"));
        }
        for (k, r) in self.regions.iter().enumerate() {
            let f = format!("{field}.regions[{k}]");
            let level = match r {
                RegionConfig::Box { min, max, level } => {
                    vector(&format!("{f}.min"), min, d)?;
                    vector(&format!("{f}.max"), max, d)?;
                    if let Some(a) = (0..d).find(|&a| min[a] >= max[a]) {
                        return Err(CaseError::invalid(
                            format!("{f}.max"),
                            format!("{:?}", max),
                            format!("above min ({:?}) on every axis (axis {a} is not)", min),
                        ));
                    }
                    *level
                }
                RegionConfig::Band { body, width, level } => {
                    if *body >= case.geometry.bodies.len() {
                        return Err(CaseError::invalid(
                            format!("{f}.body"),
                            body,
                            format!(
                                "the index of a body in geometry.bodies (there are {})",
                                case.geometry.bodies.len()
                            ),
                        ));
                    }
                    positive(&format!("{f}.width"), *width)?;
                    *level
                }
            };
            if !(1..=4).contains(&level) {
                return Err(CaseError::invalid(format!("{f}.level"), level, "1 to 4"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::MAX_LIST;
    use crate::case::Case;

    fn dam_break() -> String {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/dam_break_2d.ron");
        std::fs::read_to_string(path).unwrap()
    }

    #[test]
    fn pressure_scales_that_overflow_or_underflow_are_refused_naming_the_field() {
        // Issue 20's fuzzer: rho0 = 1e308 passed the range checks and the build then found
        // NaN densities (rho0 c0^2 and rho0 g H = inf).
        let text = dam_break().replace("rho0: 1000.0,", "rho0: 1e308,");
        let e = Case::from_ron(&text).unwrap_err().to_string();
        assert!(e.contains("`eos.sound_speed`") && e.contains("rho0 = 1e308") && e.contains("finite"), "{e}");
        // Gravity so strong that rho0 |g| H overflows while rho0 c0^2 does not.
        let text = dam_break()
            .replace("gravity: [0.0, -9.81]", "gravity: [0.0, -1e306]")
            .replace("TimesGravitySpeed(10.0, 0.2286)", "Fixed(20.0)");
        let e = Case::from_ron(&text).unwrap_err().to_string();
        assert!(e.contains("`rho0`") && e.contains("rho0 |g| H"), "{e}");
        let text = dam_break().replace("rho0: 1000.0,", "rho0: 1e306,");
        let e = Case::from_ron(&text).unwrap_err().to_string();
        assert!(
            e.contains("`eos.sound_speed`") && e.contains("rho0 = 1e306") && e.contains("rho0 c0^2"),
            "{e}"
        );
        // A sound speed whose square underflows to 0: B = 0 and 0/0 densities (the fuzzer's
        // TimesGravitySpeed(10.0, 1e-320)).
        let text = dam_break().replace("TimesGravitySpeed(10.0, 0.2286)", "TimesGravitySpeed(10.0, 1e-320)");
        let e = Case::from_ron(&text).unwrap_err().to_string();
        assert!(e.contains("`eos.sound_speed`") && e.contains("B = ") && e.contains("hydrostatic"), "{e}");
        let text = dam_break().replace("TimesGravitySpeed(10.0, 0.2286)", "Fixed(1e-200)");
        let e = Case::from_ron(&text).unwrap_err().to_string();
        assert!(e.contains("`eos.sound_speed`") && e.contains("B = 0") && e.contains("> 0"), "{e}");
        Case::from_ron(&dam_break().replace("rho0: 1000.0,", "rho0: 13546.0,")).unwrap();
    }

    #[test]
    fn lists_of_blocks_beyond_the_bound_are_refused_naming_the_list() {
        // 10^5 fluid blocks side by side, none overlapping: the pairwise overlap check alone
        // would take 5e9 comparisons.
        let blocks: Vec<String> = (0..100_000)
            .map(|k| {
                let x = 0.4572 * k as f64 / 100_000.0;
                format!("FluidBlock(min: [{x}, 0.0], max: [{}, 0.1143])", x + 0.4572 / 100_000.0)
            })
            .collect();
        let text = dam_break().replace(
            "fluid: [FluidBlock(min: [0.0, 0.0], max: [0.05715, 0.1143])]",
            &format!("fluid: [{}]", blocks.join(", ")),
        );
        assert_ne!(text, dam_break());
        let e = Case::from_ron(&text).unwrap_err().to_string();
        assert!(
            e.contains("`geometry.fluid`")
                && e.contains("100000")
                && e.contains(&format!("at most {MAX_LIST}")),
            "{e}"
        );
    }
}
