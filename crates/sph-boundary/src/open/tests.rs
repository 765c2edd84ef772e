use super::*;
use crate::BoundaryContext;
use sph_core::Tait;
use sph_kernels::WendlandC2;
use sph_neighbours::{CellList, NeighbourSearch};

const DP: Real = 0.01;

fn slab(x: Real, nx: Real, layers: usize, depth: Real) -> Slab<2> {
    let rows = (depth / DP).round() as usize;
    Slab {
        point: Vector::<2>::new(x, 0.0),
        normal: Vector::<2>::new(nx, 0.0),
        layers,
        dp: DP,
        h: 1.5 * DP,
        opening: (0..rows).map(|k| Vector::<2>::new(x, (k as Real + 0.5) * DP)).collect(),
    }
}

fn hydro() -> Hydrostatic {
    Hydrostatic { level: 0.1, pressure: 0.0, gravity: 9.81, rho0: 1000.0 }
}

fn eos() -> Tait {
    Tait::new(1000.0, 20.0, 7.0).unwrap()
}

#[test]
fn ramp_is_smooth_and_reaches_one() {
    assert_eq!(ramp(0.0, 1.0), 0.0);
    assert!((ramp(0.5, 1.0) - 0.5).abs() < 1e-12);
    assert_eq!(ramp(1.0, 1.0), 1.0);
    assert_eq!(ramp(0.3, 0.0), 1.0);
}

#[test]
fn profile_interpolates_and_holds_its_ends() {
    let v = BufferVelocity::<2>::Profile(vec![(0.0, 0.0), (1.0, 2.0)]);
    let n = Vector::<2>::new(1.0, 0.0);
    assert!((v.at(&Vector::<2>::new(0.0, 0.25), &n).x - 0.5).abs() < 1e-12);
    assert_eq!(v.at(&Vector::<2>::new(0.0, 3.0), &n).x, 2.0);
    assert_eq!(v.at(&Vector::<2>::new(0.0, -1.0), &n).x, 0.0);
    assert!(BufferVelocity::<2>::Profile(vec![(1.0, 0.0), (0.5, 1.0)]).validate("inlet").is_err());
}

#[test]
fn bad_zones_are_refused() {
    let u = BufferVelocity::Uniform(Vector::<2>::new(1.0, 0.0));
    assert!(BufferInlet::new(slab(0.0, 1.0, 1, 0.1), u.clone(), hydro(), 0.0).is_err());
    let mut s = slab(0.0, 1.0, 4, 0.1);
    s.normal = Vector::<2>::new(2.0, 0.0);
    assert!(BufferInlet::new(s, u.clone(), hydro(), 0.0).is_err());
    // An inlet whose velocity leaves the domain.
    let out = BufferVelocity::Uniform(Vector::<2>::new(-1.0, 0.0));
    let e = BufferInlet::new(slab(0.0, 1.0, 4, 0.1), out, hydro(), 0.0).unwrap_err();
    assert!(e.to_string().contains("does not point into the domain"), "{e}");
    assert!(BufferInlet::new(slab(0.0, 1.0, 4, 0.1), u, hydro(), -1.0).is_err());
}

/// Steps an inlet alone with buffer particles moving at U: after n steps of dt, the particles
/// that became fluid are exactly those whose lattice position has crossed the plane, every new
/// particle sits one spacing behind the column, and ids only grow.
#[test]
fn inlet_keeps_its_slab_full_and_counts_what_crosses() {
    let (u, layers, depth) = (0.8, 4, 0.1);
    let mut inlet = BufferInlet::new(
        slab(0.0, 1.0, layers, depth),
        BufferVelocity::Uniform(Vector::<2>::new(u, 0.0)),
        hydro(),
        0.0,
    )
    .unwrap();
    let eos = eos();
    let mut p = ParticleSet::<2>::new();
    OpenBoundary::<2, WendlandC2>::initialise(&mut inlet, &mut p, &eos).unwrap();
    let rows = 10;
    assert_eq!(p.len(), rows * layers);
    assert_eq!(p.count(ParticleKind::Buffer), rows * layers);
    let z = 0.005;
    let bottom = p.positions().iter().position(|x| (x.y - z).abs() < 1e-12).unwrap();
    assert!((p.pressures()[bottom] - 1000.0 * 9.81 * (0.1 - z)).abs() < 1e-9);
    let dt = DP / u / 7.3;
    let mut total = Exchange::default();
    let steps = 100;
    for n in 1..=steps {
        total += OpenBoundary::<2, WendlandC2>::exchange(&mut inlet, &mut p, &eos, n as Real * dt, dt);
        // The slab stays full: every opening row has `layers` buffer particles behind the plane
        // until its first one crosses, and `layers - 1` from then until the new one comes.
        let b = p.count(ParticleKind::Buffer);
        assert!(b == rows * layers || b == rows * (layers - 1), "step {n}: {b}");
    }
    let travelled = steps as Real * dt * u;
    // Layer k starts at -(k + 1/2) dp and has crossed when (k + 1/2) dp <= travelled.
    let crossed_per_row = ((travelled / DP) - 0.5).floor() as usize + 1;
    assert_eq!(p.count(ParticleKind::Fluid), rows * crossed_per_row);
    // A column gets a new particle each time it has moved one spacing.
    assert_eq!(total.created as usize, rows * (travelled / DP).floor() as usize);
    assert_eq!(total.removed, 0);
    let m = p.masses()[0..rows * layers].iter().sum::<Real>() / layers as Real;
    assert!((total.mass_in - m * crossed_per_row as Real).abs() < 1e-9 * total.mass_in);
    // The lattice is kept: along a row the buffer particles are one spacing apart (the fluid
    // ones are not moved here, there is no integrator).
    let mut row: Vec<Real> = (0..p.len())
        .filter(|&i| p.kinds()[i] == ParticleKind::Buffer && (p.positions()[i].y - z).abs() < 1e-12)
        .map(|i| p.positions()[i].x)
        .collect();
    row.sort_by(Real::total_cmp);
    for w in row.windows(2) {
        assert!((w[1] - w[0] - DP).abs() < 1e-9, "{:?}", w);
    }
    let ids: Vec<u64> = p.ids().iter().map(|i| i.0).collect();
    assert!(ids.windows(2).all(|w| w[1] > w[0]));
}

/// Fluid entering the outlet becomes buffer; buffer past the outer face is removed; the
/// extrapolated velocity is the fluid's.
#[test]
fn outlet_takes_fluid_in_and_removes_it_at_the_far_face() {
    let eos = eos();
    let mut p = ParticleSet::<2>::new();
    // Fluid x in (0, 0.2) moving at 0.5 m/s, outlet plane at x = 0.2 facing -x.
    let v = Vector::<2>::new(0.5, 0.0);
    for i in 0..20 {
        for j in 0..10 {
            let x = Vector::<2>::new((i as Real + 0.5) * DP, (j as Real + 0.5) * DP);
            p.push(sph_core::NewParticle {
                position: x,
                velocity: v,
                mass: 0.1,
                density: 1000.0,
                pressure: 0.0,
                smoothing_length: 1.5 * DP,
                kind: ParticleKind::Fluid,
            });
        }
    }
    let mut outlet =
        BufferOutlet::new(slab(0.2, -1.0, 4, 0.1), OutletVelocity::Extrapolated, hydro()).unwrap();
    OpenBoundary::<2, WendlandC2>::initialise(&mut outlet, &mut p, &eos).unwrap();
    assert_eq!(p.count(ParticleKind::Buffer), 40);
    let mut cells = CellList::<2>::new();
    cells.update(p.positions(), 2.0 * 1.5 * DP * 1.1).unwrap();
    let ctx = BoundaryContext {
        kernel: WendlandC2,
        search: &cells,
        eos: &eos,
        gravity: Vector::<2>::new(0.0, -9.81),
        time: 0.0,
    };
    outlet.prepare(&mut p, &ctx);
    for i in 0..p.len() {
        if p.kinds()[i] == ParticleKind::Buffer {
            assert!((p.velocities()[i] - v).norm() < 1e-9, "{:?}", p.velocities()[i]);
        }
    }
    // Move everything by 1.6 dp: the fluid column nearest the plane crosses and becomes buffer,
    // the outermost buffer column leaves the slab.
    let dt = 1.6 * DP / 0.5;
    for i in 0..p.len() {
        if p.kinds()[i] == ParticleKind::Fluid {
            p.positions_mut()[i] += v * dt;
        }
    }
    // The same with the lower half of the rows halo copies (a distributed run): those are
    // left as they are, for their owner to move, turn and remove.
    let mut q = p.clone();
    let halo = q.add_scalar_field(sph_core::HALO_FIELD).unwrap();
    let lower: Vec<bool> = q.positions().iter().map(|x| x.y < 0.05).collect();
    for (f, &l) in q.scalar_mut(halo).iter_mut().zip(&lower) {
        *f = if l { 1.0 } else { 0.0 };
    }
    let before = q.clone();
    let mut twin = outlet.clone();
    let e = OpenBoundary::<2, WendlandC2>::exchange(&mut twin, &mut q, &eos, dt, dt);
    assert_eq!(e.removed, 5 * 2, "only the upper rows' outer layers go");
    assert!((e.mass_out - 0.1 * 10.0).abs() < 1e-12, "{}", e.mass_out);
    let kept: Vec<usize> = (0..before.len()).filter(|&i| lower[i]).collect();
    for &i in &kept {
        let k = q.ids().iter().position(|id| *id == before.ids()[i]).expect("a halo row stays");
        assert_eq!(q.positions()[k], before.positions()[i]);
        assert_eq!(q.kinds()[k], before.kinds()[i]);
    }
    let e = OpenBoundary::<2, WendlandC2>::exchange(&mut outlet, &mut p, &eos, dt, dt);
    assert_eq!(e.removed, 10 * 2, "the two outer layers moved past the far face");
    assert!((e.mass_out - 0.1 * 20.0).abs() < 1e-12, "two fluid columns crossed: {}", e.mass_out);
    assert_eq!(p.count(ParticleKind::Fluid), 180);
    assert_eq!(p.count(ParticleKind::Buffer), 40);
}
