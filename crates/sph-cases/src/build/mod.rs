//! From a validated [`Case`] to particles and a ready [`Solver`]: the one place where the
//! concrete kernel, viscosity, density diffusion, boundary model and integrator are chosen.
//! [`size`] counts the particles first and refuses a case the machine cannot hold.

pub mod refine;
mod shell;
pub mod size;

use crate::case::{to_vector, WallSlipName};
use crate::case::{
    BodyConfig, BoundaryName, Case, DiffusionConfig, EosConfig, HydrostaticName, IntegratorConfig,
    KernelName, OpenBoundaryConfig, ShiftingConfig, ViscosityConfig,
};
use crate::case::{BufferVelocityConfig, OpenKind, ZoneDensity};
use crate::CaseError;
use sph_boundary::open::{
    BufferInlet, BufferOutlet, BufferVelocity, Hydrostatic, InletDensity, OpenBoundaries, OpenBoundary,
    OutletVelocity, Slab, Zones,
};
use sph_boundary::{
    Adami2012, BoundaryModel, DalrympleKnio2001, English2022, Mirror, MonaghanKos1999, WallSlip, BODY,
    WALL_NORMAL,
};
use sph_core::{EquationOfState, LinearEos, NewParticle, ParticleKind, ParticleSet, Real, Tait, Vector};
use sph_geometry::{
    body_particles, box_body, conforming_solid_particles, fill_box, solid_particles, tank_walls, DomainFace,
    Shape2, Shape3,
};
use sph_kernels::{CubicSpline, Kernel, QuinticSpline, WendlandC2};
use sph_solver::diffusion::{
    DensityDiffusion, Fourtakas2019, HydrostaticReference, MolteniColagrossi2009, NoDiffusion,
};
use sph_solver::integrator::{Integrator, Symplectic, Verlet};
use sph_solver::shifting::DeltaPlus2017;
use sph_solver::viscosity::{LoShao2002, Monaghan1992, Morris1997, Viscosity};
use sph_solver::{ForceModel, Limits, PhysicsParams, Solver, SolverParts, Wcsph};

/// Facts about a built case, for the log and the notes.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildInfo {
    /// Fluid particles (after the initial refinement).
    pub fluid: usize,
    /// Wall particles.
    pub boundary: usize,
    /// Wall layers of the tank walls (and of every body at the case's dp), at spacing dp.
    pub wall_layers: usize,
    /// For each body whose walls a refined region holds: its index, its wall layers and their
    /// spacing (m), finer than dp, with as many layers as keep the wall as thick.
    pub refined_body_walls: Vec<(usize, usize, Real)>,
    /// Smoothing length, m.
    pub h: Real,
    /// Speed of sound, m/s.
    pub c0: Real,
    /// Kinematic viscosity the viscosity model amounts to, m^2/s.
    pub nu_equivalent: Real,
    /// A symmetry plane's mirror images at the start, and how far past the plane they reach
    /// (m); `None` without a plane.
    pub images: Option<(usize, Real)>,
}

/// The equation of state of the case.
pub fn eos(case: &Case) -> Result<Box<dyn EquationOfState>, CaseError> {
    let c0 = case.sound_speed();
    let e: Box<dyn EquationOfState> = match case.eos {
        EosConfig::Tait { gamma, .. } => Box::new(
            Tait::new(case.rho0, c0, gamma)
                .map_err(|e| CaseError::invalid("eos", e, "valid Tait parameters"))?,
        ),
        EosConfig::Linear { .. } => Box::new(
            LinearEos::new(case.rho0, c0)
                .map_err(|e| CaseError::invalid("eos", e, "valid linear EOS parameters"))?,
        ),
    };
    Ok(e)
}

/// Lays out the particles of the case: fluid blocks at rest with hydrostatic density under
/// their own top (less the lattice points within dp/2 of a body), tank walls and bodies
/// (hydrostatic under a block, rho0 elsewhere), with the mirror vectors of every wall particle
/// in the field [`sph_boundary::WALL_NORMAL`].
pub fn particles<const D: usize>(
    case: &Case,
    eos: &dyn EquationOfState,
) -> Result<ParticleSet<D>, CaseError> {
    check_dimension::<D>(case)?;
    let dp = case.dp;
    let h = case.h();
    // Hydrostatic start-up under the downward component of gravity only (a channel driven by
    // a horizontal body force starts at uniform density).
    let g = (-case.gravity[D - 1]).max(0.0);
    let volume = dp.powi(D as i32);
    let geo = &case.geometry;
    let layers = case.wall_layers();
    let mut set = ParticleSet::<D>::new();
    let normals = set.add_vector_field(WALL_NORMAL).map_err(|e| CaseError::invalid("geometry", e, "-"))?;
    let body_ids = if geo.bodies.is_empty() {
        None
    } else {
        Some(set.add_scalar_field(BODY).map_err(|e| CaseError::invalid("geometry", e, "-"))?)
    };
    let up = D - 1;
    // Outlines in 2D; boxes (lower and upper corners) in 3D.
    let shapes = if D == 2 { case.body_shapes()? } else { Vec::new() };
    let boxes = box_corners::<D>(case);
    let solids = curved_solids(case)?;
    let in_body = |x: &Vector<D>| in_a_body(case, &shapes, &boxes, &solids, x);
    // The conforming solids at the case's spacing, and the volume of the lattice cells each
    // takes from the fluid ([`shell::match_shell_masses`]).
    let conforming: Vec<&dyn Shape3> =
        solids.iter().filter(|s| s.conforming && s.spacing == dp).map(|s| &*s.shape).collect();
    let mut taken = vec![0.0; conforming.len()];
    for block in &geo.fluid {
        let (lo, hi) = (to_vector::<D>(&block.min), to_vector::<D>(&block.max));
        let velocity = block.velocity.as_deref().map_or(Vector::<D>::zeros(), to_vector::<D>);
        // A shaped surface stretches each column of the lattice to reach it (the particles'
        // volumes follow the stretch), so an amplitude below dp is laid out smoothly.
        let (floor, flat) = (lo[up], hi[up]);
        let stretch = |x: &Vector<D>| {
            let top = flat + block.surface.map_or(0.0, |s| s.offset(x[0], lo[0]));
            (top, (top - floor) / (flat - floor))
        };
        for mut x in fill_box(&lo, &hi, dp) {
            let (top, scale) = stretch(&x);
            if block.surface.is_some() {
                x[up] = floor + (x[up] - floor) * scale;
            }
            if in_body(&x) {
                if !conforming.is_empty() {
                    let x3 = Vector::<3>::from_fn(|k, _| x[k.min(D - 1)]);
                    for (v, shape) in taken.iter_mut().zip(&conforming) {
                        if shape.signed_distance(&x3) < 0.0 {
                            *v += volume * scale;
                        }
                    }
                }
                continue;
            }
            let p = block.pressure + case.rho0 * g * (top - x[up]);
            let rho = eos.density(p);
            set.push(NewParticle {
                position: x,
                velocity,
                // The particle fills its lattice cell at its hydrostatic density: m/rho = dp^D
                // (times the stretch of a shaped surface's column).
                mass: rho * volume * scale,
                density: rho,
                pressure: p,
                smoothing_length: h,
                kind: ParticleKind::Fluid,
            });
        }
    }
    shell::match_shell_masses(case, &conforming, &taken, &mut set);
    let (tmin, tmax) = (to_vector::<D>(&geo.tank_min), to_vector::<D>(&geo.tank_max));
    let reach = layers as Real * dp;
    let hydrostatic = |x: &Vector<D>| {
        let mut p: Real = 0.0;
        for block in &geo.fluid {
            let under = (0..up).all(|k| x[k] >= block.min[k] - reach && x[k] <= block.max[k] + reach);
            if under && x[up] < block.max[up] {
                p = p.max(block.pressure + case.rho0 * g * (block.max[up] - x[up]));
            }
        }
        p
    };
    // Tank walls belong to no body (0), the particles of body b to b + 1.
    let mut walls: Vec<_> = tank_walls(&tmin, &tmax, dp, layers, geo.closed_top, case.open_ends::<D>())
        .into_iter()
        .map(|(x, m)| (x, m, 0.0, dp, volume))
        .collect();
    walls.extend(body_walls::<D>(case, &shapes, &boxes));
    walls.extend(solid_walls::<D>(case, &solids));
    for (x, mirror, body, s, v) in walls {
        let p = hydrostatic(&x);
        // A body inside a refined region has walls at that region's spacing (the same mass
        // per volume and h per spacing as the tank's).
        let (mass, h) = (case.rho0 * v, case.h_over_dp * s);
        set.push(NewParticle {
            position: x,
            velocity: Vector::<D>::zeros(),
            mass,
            density: eos.density(p),
            pressure: p,
            smoothing_length: h,
            kind: ParticleKind::Boundary,
        });
        let last = set.len() - 1;
        set.vector_mut(normals)[last] = mirror;
        if let Some(ids) = body_ids {
            set.scalar_mut(ids)[last] = body;
        }
    }
    Ok(set)
}

/// The lower and upper corners of every Box body of a 3D case, with its index in
/// `geometry.bodies` (none in 2D).
fn box_corners<const D: usize>(case: &Case) -> Vec<(usize, Vector<D>, Vector<D>)> {
    case.geometry
        .bodies
        .iter()
        .enumerate()
        .filter_map(|(b, body)| match body {
            BodyConfig::Box { min, max } if D == 3 => Some((b, to_vector::<D>(min), to_vector::<D>(max))),
            _ => None,
        })
        .collect()
}

/// Whether the fluid's lattice point `x` is taken by a body: within dp/2 of a 2D outline or a
/// box, or inside a curved solid. A curved solid's walls are the lattice points inside it
/// ([`solid_walls`]): a fluid point of the same lattice outside it is at least dp from every
/// one, and the two partition the lattice, so the fluid keeps every point outside (a clearance
/// of dp/2 would leave a shell half a cell thick empty and make the body look larger). Beside
/// conforming layers (`solid_walls: Conforming`, whose first layer lies dp/2 under the
/// surface) the fluid also keeps every point outside, and the fluid within dp of the body takes
/// the mass of the true body's outside ([`shell::match_shell_masses`]). Off that lattice, or
/// beside a finer lattice wall, the clearance is dp/2.
fn in_a_body<const D: usize>(
    case: &Case,
    shapes: &[Box<dyn Shape2>],
    boxes: &[(usize, Vector<D>, Vector<D>)],
    solids: &[Solid],
    x: &Vector<D>,
) -> bool {
    let dp = case.dp;
    if D == 2 {
        let x2 = Vector::<2>::new(x[0], x[1]);
        return shapes.iter().any(|s| s.signed_distance(&x2) < 0.5 * dp);
    }
    if boxes.iter().any(|(_, lo, hi)| (0..D).all(|k| x[k] > lo[k] - 0.5 * dp && x[k] < hi[k] + 0.5 * dp)) {
        return true;
    }
    if solids.is_empty() {
        return false;
    }
    let on_lattice = (0..D).all(|k| {
        let f = (x[k] - case.geometry.tank_min[k]) / dp - 0.5;
        (f - f.round()).abs() < 1e-6
    });
    let x3 = Vector::<3>::from_fn(|k, _| x[k]);
    solids.iter().any(|s| {
        let clearance = if (on_lattice && s.spacing == dp) || s.conforming { 0.0 } else { 0.5 * dp };
        s.shape.signed_distance(&x3) < clearance
    })
}

/// A curved 3D body: its index in `geometry.bodies`, its shape and the spacing of its walls
/// ([`refine::body_wall_spacings`]).
struct Solid {
    body: usize,
    shape: Box<dyn Shape3>,
    spacing: Real,
    /// Whether its walls are conforming layers (`geometry.solid_walls`) rather than lattice points.
    conforming: bool,
}

/// The curved 3D bodies of a case (Sphere, Wigley, Stl) with their index in `geometry.bodies`
/// (none in 2D; a Box has its own walls, [`box_body`]).
fn curved_solids(case: &Case) -> Result<Vec<Solid>, CaseError> {
    let mut out = Vec::new();
    let spacings = refine::body_wall_spacings(case);
    for (b, body) in case.geometry.bodies.iter().enumerate() {
        if case.dimension == 3 && body.is_solid() && !matches!(body, BodyConfig::Box { .. }) {
            let shape = body.solid().map_err(|e| {
                CaseError::invalid(format!("geometry.bodies[{b}]"), body.kind_name(), e.to_string())
            })?;
            let conforming = case.geometry.solid_walls == Some(crate::case::SolidWalls::Conforming);
            out.push(Solid { body: b, shape, spacing: spacings[b], conforming });
        }
    }
    Ok(out)
}

/// The wall particles of the curved 3D bodies ([`solid_particles`] on the tank's lattice at
/// the body's spacing, or [`conforming_solid_particles`]), as [`body_walls`] gives them.
/// Points behind a tank wall are left to that wall: a half hull whose centre plane is the
/// tank's side wall keeps the half in the water. Conforming layers also keep half their
/// exclusion distance from every face of a non-periodic axis (a wall or the symmetry plane).
fn solid_walls<const D: usize>(
    case: &Case,
    solids: &[Solid],
) -> Vec<(Vector<D>, Vector<D>, Real, Real, Real)> {
    let geo = &case.geometry;
    if D != 3 || solids.is_empty() {
        return Vec::new();
    }
    let (lo, hi) = (to_vector::<3>(&geo.tank_min), to_vector::<3>(&geo.tank_max));
    let open_top = !geo.closed_top;
    let inside = size::inside_tank(case);
    let mut faces = Vec::new();
    for k in (0..3).filter(|&k| !case.is_periodic(k)) {
        faces.push(DomainFace { axis: k, at: lo[k], side: 1.0 });
        if k < 2 || !open_top {
            faces.push(DomainFace { axis: k, at: hi[k], side: -1.0 });
        }
    }
    let mut walls = Vec::new();
    for solid in solids {
        let s = solid.spacing;
        let layers = refine::body_wall_layers(case, s);
        let particles = if solid.conforming {
            conforming_solid_particles(&*solid.shape, s, layers, &faces)
        } else {
            solid_particles(&*solid.shape, &lo, s, layers)
        };
        for (x, m) in particles {
            if inside(&x) {
                walls.push((
                    Vector::<D>::from_fn(|k, _| x[k]),
                    Vector::<D>::from_fn(|k, _| m[k]),
                    (solid.body + 1) as Real,
                    s,
                    s.powi(3),
                ));
            }
        }
    }
    walls
}

/// The wall particles of the bodies, each with its mirror vector, its body value b + 1, its
/// spacing and its volume: the layers of the 2D outlines `shapes`, or of the 3D `boxes`. A
/// body in a refined region has the region's spacing ([`refine::body_wall_spacings`]) and as
/// many more layers as keep the wall as thick as at dp ([`refine::body_wall_layers`]).
fn body_walls<const D: usize>(
    case: &Case,
    shapes: &[Box<dyn Shape2>],
    boxes: &[(usize, Vector<D>, Vector<D>)],
) -> Vec<(Vector<D>, Vector<D>, Real, Real, Real)> {
    let spacings = refine::body_wall_spacings(case);
    let mut walls = Vec::new();
    if D == 3 {
        // The tank's top is no wall when it is open: a box's top face above it stays wetted.
        let (tmin, top) = size::tank_box::<D>(case);
        for (b, lo, hi) in boxes {
            let s = spacings[*b];
            if s == case.dp {
                for (x, m) in box_body(lo, hi, &tmin, &top, s, refine::body_wall_layers(case, s)) {
                    walls.push((x, m, (b + 1) as Real, s, s.powi(D as i32)));
                }
                continue;
            }
            // A refined box: the box's sides are not whole multiples of the fine spacing, and a
            // lattice from its lower corner would leave the upper faces' first layer up to a
            // spacing deep. Each axis gets the spacing nearest s that divides the side, laid
            // out at s in a frame stretched by that ratio and mapped back.
            let ratio = Vector::<D>::from_fn(|k, _| {
                let side = hi[k] - lo[k];
                side / (side / s).round().max(1.0) / s
            });
            let to_frame = |x: &Vector<D>| Vector::<D>::from_fn(|k, _| lo[k] + (x[k] - lo[k]) / ratio[k]);
            let volume = s.powi(D as i32) * ratio.iter().product::<Real>();
            for (x, m) in box_body(
                lo,
                &to_frame(hi),
                &to_frame(&tmin),
                &to_frame(&top),
                s,
                refine::body_wall_layers(case, s),
            ) {
                let back = Vector::<D>::from_fn(|k, _| lo[k] + (x[k] - lo[k]) * ratio[k]);
                walls.push((back, m.component_mul(&ratio), (b + 1) as Real, s, volume));
            }
        }
    }
    if D == 2 {
        for (b, shape) in shapes.iter().enumerate() {
            let s = spacings[b];
            for (x, m) in body_particles(&**shape, s, refine::body_wall_layers(case, s)) {
                walls.push((
                    Vector::<D>::from_fn(|k, _| x[k]),
                    Vector::<D>::from_fn(|k, _| m[k]),
                    (b + 1) as Real,
                    s,
                    s.powi(D as i32),
                ));
            }
        }
    }
    walls
}

/// The domain a healthy run stays in: the tank and its walls, with `geometry.headroom` above
/// an open top for splashes (default: the tank height again).
pub fn limits<const D: usize>(case: &Case) -> Limits<D> {
    let geo = &case.geometry;
    let margin = (case.wall_layers() + 1) as Real * case.dp;
    let mut lo = to_vector::<D>(&geo.tank_min);
    let mut hi = to_vector::<D>(&geo.tank_max);
    let height = hi[D - 1] - lo[D - 1];
    for k in 0..D {
        lo[k] -= margin;
        hi[k] += margin;
    }
    if !geo.closed_top {
        hi[D - 1] += geo.headroom.unwrap_or(height);
    }
    Limits {
        domain_min: lo,
        domain_max: hi,
        density_min: case.density_band.0 * case.rho0,
        density_max: case.density_band.1 * case.rho0,
    }
}

/// Refuses a case of another dimension than the build's.
fn check_dimension<const D: usize>(case: &Case) -> Result<(), CaseError> {
    if case.dimension == D {
        Ok(())
    } else {
        Err(CaseError::invalid(
            "dimension",
            case.dimension,
            format!("{D} for a {D}D build (build::solver::<{D}>)"),
        ))
    }
}

/// Builds the solver of a validated case; also returns facts for the log. The case must be
/// of dimension D, and its particles must fit the machine ([`size::check`]).
pub fn solver<const D: usize>(case: &Case) -> Result<(Solver<D>, BuildInfo), CaseError> {
    check_dimension::<D>(case)?;
    size::check::<D>(case, None)?;
    let eos = eos(case)?;
    let particles = particles::<D>(case, &*eos)?;
    let params = PhysicsParams {
        gravity: to_vector::<D>(&case.gravity),
        xsph_epsilon: case.xsph_epsilon,
        cfl: case.cfl,
        periodicity: case.periodicity::<D>(),
    };
    let c0 = case.sound_speed();
    let Physics { model, open, refine, nu_equivalent } = with_kernel::<D>(case, eos, params)?;
    let integrator: Box<dyn Integrator<D>> = match case.integrator {
        IntegratorConfig::Verlet { corrector_every } => Box::new(Verlet::new(corrector_every)?),
        IntegratorConfig::Symplectic => Box::new(Symplectic::new()),
    };
    let limits = limits::<D>(case);
    let symmetry = mirror::<D>(case, &particles)?;
    let solver = Solver::new(SolverParts {
        particles,
        model,
        open,
        integrator,
        limits,
        reorder_every: case.reorder_every,
        refine,
        symmetry,
    })?;
    // Counted after the solver's start, which made the initial refinement (a symmetry
    // plane's images are not counted).
    let own = solver.own_particles();
    let info = BuildInfo {
        fluid: own.count(ParticleKind::Fluid),
        boundary: own.count(ParticleKind::Boundary),
        wall_layers: case.wall_layers(),
        refined_body_walls: refine::body_wall_spacings(case)
            .into_iter()
            .enumerate()
            .filter(|&(_, s)| s < case.dp)
            .map(|(b, s)| (b, refine::body_wall_layers(case, s), s))
            .collect(),
        h: case.h(),
        c0,
        nu_equivalent,
        images: solver.symmetry().map(|m| (m.image_count(), m.reach())),
    };
    drop(own);
    Ok((solver, info))
}

/// The mirror images of a case's symmetry plane: reaching as far past it as the pair sums
/// need ([`Case::pair_reach_without_mirrors`]: one to three supports), and
/// for mDBC as far again as a wall particle's ghost node lies toward the plane from the wall
/// (a wall image within the support of the fluid reads the fluid around its node), laid
/// afresh when a particle has moved half a skin of a quarter support.
fn mirror<const D: usize>(case: &Case, particles: &ParticleSet<D>) -> Result<Option<Mirror<D>>, CaseError> {
    let Some(plane) = case.symmetry_plane() else { return Ok(None) };
    let support = case.kernel.support() * case.h();
    let reach = case.pair_reach_without_mirrors();
    let toward = match (case.boundary, particles.vector_field(WALL_NORMAL)) {
        (BoundaryName::Mdbc, Some(h)) => (0..particles.len())
            .filter(|&i| plane.depth(&particles.positions()[i]) < reach)
            .map(|i| {
                let node = particles.positions()[i] + particles.vector(h)[i];
                (plane.depth(&particles.positions()[i]) - plane.depth(&node)).max(0.0)
            })
            .fold(0.0, Real::max),
        _ => 0.0,
    };
    Mirror::new(plane, reach + toward, 0.25 * support).map(Some).map_err(|e| {
        CaseError::invalid(
            "geometry.symmetry_plane",
            format!("{:?}", case.geometry.symmetry_plane),
            e.to_string(),
        )
    })
}

/// The physics of a case with its kernel chosen: the force model, the open boundaries, and
/// the kinematic viscosity the viscosity model amounts to (m^2/s).
struct Physics<const D: usize> {
    model: Box<dyn ForceModel<D>>,
    open: Box<dyn OpenBoundaries<D>>,
    refine: Box<dyn sph_refine::Refiner<D>>,
    nu_equivalent: Real,
}

fn with_kernel<const D: usize>(
    case: &Case,
    eos: Box<dyn EquationOfState>,
    params: PhysicsParams<D>,
) -> Result<Physics<D>, CaseError> {
    match case.kernel {
        KernelName::CubicSpline => with_viscosity(case, CubicSpline, eos, params),
        KernelName::WendlandC2 => with_viscosity(case, WendlandC2, eos, params),
        KernelName::QuinticSpline => with_viscosity(case, QuinticSpline, eos, params),
    }
}

fn with_viscosity<const D: usize, K: Kernel<D>>(
    case: &Case,
    k: K,
    eos: Box<dyn EquationOfState>,
    params: PhysicsParams<D>,
) -> Result<Physics<D>, CaseError> {
    match case.viscosity {
        ViscosityConfig::Artificial { alpha, beta } => {
            with_diffusion(case, k, Monaghan1992 { alpha, beta }, eos, params)
        }
        ViscosityConfig::LoShao { nu } => with_diffusion(case, k, LoShao2002 { nu }, eos, params),
        ViscosityConfig::Morris { nu } => with_diffusion(case, k, Morris1997 { nu }, eos, params),
    }
}

fn with_diffusion<const D: usize, K: Kernel<D>, V: Viscosity<D>>(
    case: &Case,
    k: K,
    v: V,
    eos: Box<dyn EquationOfState>,
    params: PhysicsParams<D>,
) -> Result<Physics<D>, CaseError> {
    let c0 = case.sound_speed();
    match case.density_diffusion {
        DiffusionConfig::None => finish(case, k, v, NoDiffusion, eos, params),
        DiffusionConfig::Molteni { delta } => {
            finish(case, k, v, MolteniColagrossi2009 { delta, c0 }, eos, params)
        }
        DiffusionConfig::Fourtakas { delta, hydrostatic } => {
            let tait = Tait::new(case.rho0, c0, case.fourtakas_gamma()?)
                .map_err(|e| CaseError::invalid("eos", e, "valid Tait parameters"))?;
            let reference = match hydrostatic {
                HydrostaticName::Local => HydrostaticReference::Local,
                HydrostaticName::Surface => HydrostaticReference::Surface,
            };
            let dd = Fourtakas2019::new(delta, &tait, params.gravity, reference);
            finish(case, k, v, dd, eos, params)
        }
    }
}

fn finish<const D: usize, K: Kernel<D>, V: Viscosity<D>, Dd: DensityDiffusion<D>>(
    case: &Case,
    k: K,
    v: V,
    dd: Dd,
    eos: Box<dyn EquationOfState>,
    params: PhysicsParams<D>,
) -> Result<Physics<D>, CaseError> {
    let slip = match case.wall_slip {
        None | Some(WallSlipName::NoSlip) => WallSlip::NoSlip,
        Some(WallSlipName::FreeSlip) => WallSlip::FreeSlip,
    };
    let boundary: Box<dyn BoundaryModel<D, K>> = match case.boundary {
        BoundaryName::Dynamic => Box::new(DalrympleKnio2001),
        BoundaryName::Monaghan => Box::new(MonaghanKos1999::new()),
        BoundaryName::Mdbc => Box::new(English2022::new(slip)),
        BoundaryName::Adami => Box::new(Adami2012::new(slip)),
    };
    let nu = v.equivalent_kinematic_viscosity(case.h(), case.sound_speed());
    let mut model = Wcsph::new(k, v, dd, eos, boundary, params)?.with_bodies(body_references::<D>(case));
    if let Some(ShiftingConfig::DeltaPlus { speed }) = case.shifting {
        model = model.with_shifting(Box::new(DeltaPlus2017::new(speed)));
    }
    let open = Box::new(Zones::new(k, open_boundaries::<D, K>(case)?));
    let refine = refine::refiner::<D, K>(case, k)?;
    Ok(Physics { model: Box::new(model), open, refine, nu_equivalent: nu })
}

/// The point about which each body's moment is taken: a cylinder's centre, a foil's pivot, a
/// box's centre.
pub fn body_references<const D: usize>(case: &Case) -> Vec<Vector<D>> {
    case.geometry.bodies.iter().map(|b| to_vector::<D>(&b.reference_point())).collect()
}

/// The lattice points of an open boundary's opening, on its plane: across the tank on the
/// other horizontal axes, and from the floor up to the zone's level (or the tank top).
pub fn opening<const D: usize>(case: &Case, zone: &OpenBoundaryConfig) -> Vec<Vector<D>> {
    let geo = &case.geometry;
    let a = Case::open_axis(zone);
    let mut lo = to_vector::<D>(&geo.tank_min);
    let mut hi = to_vector::<D>(&geo.tank_max);
    hi[D - 1] = hi[D - 1].min(zone.level);
    // One lattice layer on the plane: fill a dp-thick slice and move it onto the plane.
    lo[a] = zone.point[a];
    hi[a] = zone.point[a] + case.dp;
    fill_box(&lo, &hi, case.dp)
        .into_iter()
        .map(|mut x| {
            x[a] = zone.point[a];
            x
        })
        .collect()
}

/// The open boundaries of the case, for kernel `K`.
pub fn open_boundaries<const D: usize, K: Kernel<D>>(
    case: &Case,
) -> Result<Vec<Box<dyn OpenBoundary<D, K>>>, CaseError> {
    let g = (-case.gravity[D - 1]).max(0.0);
    let mut out: Vec<Box<dyn OpenBoundary<D, K>>> = Vec::new();
    for (z, zone) in case.geometry.open_boundaries.iter().enumerate() {
        let field = format!("geometry.open_boundaries[{z}]");
        let slab = Slab {
            point: to_vector::<D>(&zone.point),
            normal: to_vector::<D>(&zone.normal),
            layers: case.open_layers(zone),
            dp: case.dp,
            h: case.h(),
            opening: opening::<D>(case, zone),
        };
        let hydrostatic =
            Hydrostatic { level: zone.level, pressure: zone.pressure, gravity: g, rho0: case.rho0 };
        let prescribed = match &zone.velocity {
            BufferVelocityConfig::Uniform(v) => Some(BufferVelocity::Uniform(to_vector::<D>(v))),
            BufferVelocityConfig::Profile(p) => Some(BufferVelocity::Profile(p.clone())),
            BufferVelocityConfig::Extrapolated => None,
        };
        let fail = |e: sph_boundary::BoundaryError| CaseError::invalid(field.clone(), "-", e.to_string());
        out.push(match (zone.kind, prescribed) {
            (OpenKind::Inlet, Some(v)) => {
                let density = match zone.density {
                    ZoneDensity::Hydrostatic => InletDensity::Hydrostatic,
                    ZoneDensity::Extrapolated => InletDensity::Extrapolated,
                };
                Box::new(
                    BufferInlet::new(slab, v, hydrostatic, zone.ramp_time)
                        .map_err(fail)?
                        .with_density(density),
                )
            }
            (OpenKind::Inlet, None) => {
                return Err(CaseError::invalid(
                    format!("{field}.velocity"),
                    "Extrapolated",
                    "Uniform or Profile",
                ))
            }
            (OpenKind::Outlet, v) => {
                let v = v.map_or(OutletVelocity::Extrapolated, OutletVelocity::Prescribed);
                Box::new(BufferOutlet::new(slab, v, hydrostatic).map_err(fail)?)
            }
        });
    }
    Ok(out)
}
