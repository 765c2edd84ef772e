//! Tests of the 3D bodies and their wall layers.

use crate::*;

/// A reproducible stream of numbers in [0, 1) (a 64-bit LCG; the tests need no statistics).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> Real {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as Real / (1u64 << 53) as Real
    }
}

/// Points on the unit sphere, spread evenly (Fibonacci lattice).
fn sphere_directions(n: usize) -> Vec<Vector<3>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as Real + 0.5) / n as Real;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as Real;
            Vector::<3>::new(r * a.cos(), r * a.sin(), z)
        })
        .collect()
}

#[test]
fn box_distance_is_signed_and_euclidean() {
    let (lo, hi) = (Vector::<3>::new(0.0, 0.0, 0.0), Vector::<3>::new(2.0, 1.0, 1.0));
    let d = |x: [f64; 3]| box_signed_distance(&lo, &hi, &Vector::<3>::new(x[0], x[1], x[2]));
    // Inside: the nearest face.
    assert!((d([1.0, 0.5, 0.5]) + 0.5).abs() < 1e-15);
    assert!((d([0.1, 0.5, 0.5]) + 0.1).abs() < 1e-15);
    // On a face, beyond a face, beyond an edge and beyond a corner.
    assert!(d([2.0, 0.5, 0.5]).abs() < 1e-15);
    assert!((d([2.5, 0.5, 0.5]) - 0.5).abs() < 1e-15);
    assert!((d([2.3, 1.4, 0.5]) - 0.5).abs() < 1e-15);
    assert!((d([-1.0, -2.0, 3.0]) - 3.0).abs() < 1e-15);
    // The Cuboid body is the same distance.
    let c = Cuboid { min: lo, max: hi };
    assert_eq!(c.signed_distance(&Vector::<3>::new(2.3, 1.4, 0.5)), d([2.3, 1.4, 0.5]));
}

#[test]
fn a_sphere_has_the_exact_distance_and_closest_point() {
    let c = Vector::<3>::new(0.3, -0.2, 0.5);
    let s = Sphere::new(c, 0.1).unwrap();
    for d in sphere_directions(50) {
        for r in [0.0, 0.05, 0.1, 0.3] {
            let x = c + d * r;
            assert!((s.signed_distance(&x) - (r - 0.1)).abs() < 1e-14);
            if r > 0.0 {
                assert!((s.closest_point(&x) - (c + d * 0.1)).norm() < 1e-14);
            }
        }
    }
    assert!((s.volume() - 4.0 / 3.0 * std::f64::consts::PI * 1e-3).abs() < 1e-15);
    assert!(Sphere::new(c, 0.0).is_err() && Sphere::new(c, Real::NAN).is_err());
}

/// The wall layers of a sphere R = 10 dp, 3 layers: every particle inside within 3 dp of the
/// surface with |m| = 2 x depth along the outward radius; as many particles as the shell's
/// volume holds lattice cells (the lattice count of a shell this size is within 2%); and no
/// surface point further than sqrt(3) dp from a particle (the lattice point nearest the point
/// sqrt(3)/2 dp under the surface is inside and within that distance).
#[test]
fn a_sphere_gets_full_wall_layers_with_radial_mirrors() {
    let (dp, layers, r) = (0.01, 3, 0.1);
    let c = Vector::<3>::new(0.5, 0.5, 0.5);
    let s = Sphere::new(c, r).unwrap();
    let walls = solid_particles(&s, &Vector::<3>::zeros(), dp, layers);
    for (x, m) in &walls {
        let depth = r - (x - c).norm();
        assert!(depth > 0.0 && depth <= 3.0 * dp + 1e-12, "particle at depth {depth}");
        assert!((m.norm() - 2.0 * depth).abs() < 1e-12);
        assert!((m.normalize() - (x - c).normalize()).norm() < 1e-12, "mirror not radial");
        // On the lattice (k + 1/2) dp.
        for k in 0..3 {
            let f = x[k] / dp - 0.5;
            assert!((f - f.round()).abs() < 1e-9);
        }
    }
    let pi = std::f64::consts::PI;
    let shell = 4.0 / 3.0 * pi * (r.powi(3) - (r - 3.0 * dp).powi(3)) / dp.powi(3);
    let n = walls.len() as Real;
    assert!((n / shell - 1.0).abs() < 0.02, "{n} particles against {shell:.0} lattice cells of the shell");
    for d in sphere_directions(400) {
        let p = c + d * r;
        let near = walls.iter().map(|(x, _)| (x - p).norm()).fold(Real::INFINITY, Real::min);
        assert!(near < 3f64.sqrt() * dp, "surface point {p:?} is {near} m from the nearest wall particle");
    }
    assert!(solid_particle_bound(&s, dp, None).unwrap() >= walls.len() as u64);
}

fn wigley() -> Wigley {
    Wigley::new(2.5, 0.25, 0.15625, 0.1, Vector::<3>::new(3.0, 0.0, 0.6)).unwrap()
}

#[test]
fn the_wigley_surface_is_the_formula() {
    let hull = wigley();
    let (l, b, t) = hull.dimensions();
    let m = Vector::<3>::new(3.0, 0.0, 0.6);
    let mut rng = Lcg(7);
    for _ in 0..500 {
        let (u, w) = ((rng.next() - 0.5) * 0.98 * l, -t * 0.98 * rng.next());
        let y = 0.5 * b * (1.0 - (2.0 * u / l).powi(2)) * (1.0 - (w / t).powi(2));
        assert!((hull.half_breadth(u, w) - y).abs() < 1e-15);
        for side in [1.0, -1.0] {
            let on = m + Vector::<3>::new(u, side * y, w);
            assert!(hull.signed_distance(&on).abs() < 1e-9, "surface point {on:?}");
            // A little inside the section and a little outside.
            let inner = m + Vector::<3>::new(u, side * 0.9 * y, w);
            let outer = m + Vector::<3>::new(u, side * (1.1 * y + 1e-3), w);
            assert!(hull.signed_distance(&inner) < 0.0 && hull.signed_distance(&outer) > 0.0);
        }
    }
    // The keel, stem and deck.
    assert!(hull.signed_distance(&(m + Vector::<3>::new(0.0, 0.0, -t - 0.01))) > 0.0);
    assert!((hull.signed_distance(&(m + Vector::<3>::new(0.0, 0.0, -t - 0.01))) - 0.01).abs() < 1e-9);
    assert!((hull.signed_distance(&(m + Vector::<3>::new(-0.5 * l - 0.02, 0.0, -0.05))) - 0.02).abs() < 1e-9);
    assert!((hull.signed_distance(&(m + Vector::<3>::new(0.0, 0.0, 0.05))) + 0.05).abs() < 1e-9);
}

/// The projected Newton search finds the nearest point of the hull for points all around it:
/// never further than the nearest of a dense sample of the surface (both sides, deck
/// included), and no nearer than that sample less its resolution; the returned point lies on
/// the surface.
#[test]
fn the_wigley_distance_is_the_nearest_of_all_surface_points() {
    let hull = wigley();
    let (l, _, t) = hull.dimensions();
    let f = 0.1;
    let m = Vector::<3>::new(3.0, 0.0, 0.6);
    let (nu, nw) = (400, 100);
    let mut samples = Vec::new();
    for i in 0..=nu {
        let u = -0.5 * l + l * i as Real / nu as Real;
        for k in 0..=nw {
            let w = -t + (t + f) * k as Real / nw as Real;
            let y = hull.half_breadth(u, w);
            samples.push(m + Vector::<3>::new(u, y, w));
            samples.push(m + Vector::<3>::new(u, -y, w));
        }
        for k in 0..=20 {
            let y = hull.half_breadth(u, 0.0) * (2.0 * k as Real / 20.0 - 1.0);
            samples.push(m + Vector::<3>::new(u, y, f));
        }
    }
    // The sample is no coarser than half a cell's diagonal on the surface (slopes up to 1.6).
    let resolution = 0.5 * ((l / nu as Real).powi(2) + ((t + f) / nw as Real * 1.9).powi(2)).sqrt();
    let (lo, hi) = hull.bounds();
    let mut rng = Lcg(11);
    for _ in 0..200 {
        let x = Vector::<3>::from_fn(|k, _| lo[k] - 0.05 + (hi[k] - lo[k] + 0.1) * rng.next());
        let d = hull.signed_distance(&x).abs();
        let brute = samples.iter().map(|s| (s - x).norm()).fold(Real::INFINITY, Real::min);
        assert!(d <= brute + 1e-12, "{x:?}: Newton {d} m, but a surface sample is {brute} m away");
        assert!(d >= brute - resolution, "{x:?}: Newton {d} m below the sample's {brute} - {resolution}");
        let p = hull.closest_point(&x) - m;
        let on_side = (p.y.abs() - hull.half_breadth(p.x, p.z)).abs() < 1e-12;
        let on_deck = (p.z - f).abs() < 1e-12 && p.y.abs() <= hull.half_breadth(p.x, 0.0) + 1e-12;
        assert!(on_side || on_deck, "closest point {p:?} is not on the surface");
    }
}

/// The lattice points inside the hull fill its volume, C_B L B T (C_B = 4/9) below the
/// waterline and C_WP L B F (C_WP = 2/3) above: at dp = L/200 the count is within 2% (the
/// surface cells of a hull this size are about 10% of the count, and their errors cancel);
/// a wrong block coefficient (2/3 instead of 4/9) would miss by 20%.
#[test]
fn the_wigley_hull_holds_its_volume_on_the_lattice() {
    let hull = wigley();
    let (l, b, t) = hull.dimensions();
    let dp = l / 200.0;
    let walls = solid_particles(&hull, &Vector::<3>::new(0.0, -1.0, 0.0), dp, 1000);
    let volume = walls.len() as Real * dp.powi(3);
    let expected = l * b * (4.0 / 9.0 * t + 2.0 / 3.0 * 0.1);
    assert!((hull.volume() - expected).abs() < 1e-15);
    assert!((volume / expected - 1.0).abs() < 0.02, "lattice volume {volume} against {expected}");
    assert!((hull.displacement() - 4.0 / 9.0 * l * b * t).abs() < 1e-15);
    for (x, mirror) in walls.iter().step_by(37) {
        assert!((mirror.norm() + 2.0 * hull.signed_distance(x)).abs() < 1e-12);
        // The mirror image lies outside, as far out as the particle is in.
        assert!((hull.signed_distance(&(x + mirror)) + hull.signed_distance(x)).abs() < 1e-6 * l);
    }
}

/// The triangulated Wigley hull as a [`MeshSolid`] (parry's distance and inside test) is the
/// analytic hull to the triangulation's sag: its volume within 0.1%, and for points around the
/// hull the same sign and a distance within 1e-4 L (the sag of a 200 x 40 grid is below 2e-5 m
/// at this size; parry's projection is exact for the triangles), but near the two corners of
/// the keel, where the triangulation cuts the corner cell. A surface turned inside out or left
/// open is refused.
#[test]
fn the_triangulated_wigley_hull_is_the_analytic_one() {
    let hull = wigley();
    let (l, _, _) = hull.dimensions();
    let (vertices, triangles) = hull.triangulate(200, 40);
    let mesh = MeshSolid::new(&vertices, &triangles, "wigley.stl").unwrap();
    assert!((mesh.volume() / hull.volume() - 1.0).abs() < 1e-3, "{} vs {}", mesh.volume(), hull.volume());
    let (lo, hi) = hull.bounds();
    let mut rng = Lcg(3);
    for _ in 0..400 {
        let x = Vector::<3>::from_fn(|k, _| lo[k] - 0.03 + (hi[k] - lo[k] + 0.06) * rng.next());
        let (a, b) = (hull.signed_distance(&x), mesh.signed_distance(&x));
        // Where the stem or the stern post meets the keel the corner cell's diagonal cuts the
        // corner (a cell is L/200 long): there the bound is the cell's length.
        let near_corner = (x.x - 3.0).abs() > 0.5 * l - 0.05 && x.z < 0.6 - 0.15625 + 0.05;
        let bound = if near_corner { l / 200.0 } else { 1e-4 * l };
        assert!(a.signum() == b.signum() && (a - b).abs() < bound, "{x:?}: analytic {a}, mesh {b}");
    }
    let flipped: Vec<[u32; 3]> = triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
    assert!(MeshSolid::new(&vertices, &flipped, "inside-out").unwrap_err().to_string().contains("volume"));
    let open = &triangles[..triangles.len() - 10];
    assert!(MeshSolid::new(&vertices, open, "open").is_err());
}

/// The wetted surface by its own quadrature against two independent figures:
/// - the area of the hull's triangulation below the waterline (`Wigley::triangulate`, whose
///   flat triangles fall short of the curved sheet by the square of the grid's sag: 1.3e-5
///   here, found): within 1e-4. The slopes add 16% to the flat sides' 2 L T, so a slope 5% wrong
///   moves S by about 1.6%;
/// - a thin hull (B = L/1000), where S = 2 L T + (32/45) B^2 T / L + (8/45) B^2 L / T to
///   fourth order in B (the expansion of sqrt(1 + Y_u^2 + Y_w^2)): within 1e-8, when the B^2
///   terms are 2.3e-5 of S, so a 5% error in either is 50 times the bound.
#[test]
fn the_wigley_wetted_surface_matches_its_triangulation_and_the_thin_hull_expansion() {
    let hull = wigley();
    let s = hull.wetted_surface();
    let (vertices, triangles) = hull.triangulate(400, 100);
    let waterline = 0.6 + 1e-12;
    let area: f64 = triangles
        .iter()
        .map(|t| t.map(|k| Vector::<3>::from(vertices[k as usize])))
        .filter(|p| p.iter().all(|v| v[2] <= waterline))
        .map(|p| 0.5 * (p[1] - p[0]).cross(&(p[2] - p[0])).norm())
        .sum();
    println!("S = {s:.7} m^2, triangulation {area:.7} m^2 ({:+.2e})", area / s - 1.0);
    assert!((s / area - 1.0).abs() < 1e-4, "S = {s} m^2, triangulation {area} m^2");
    assert!((s / 2.5f64.powi(2) - 0.14879).abs() < 5e-6, "S / L^2 = {}", s / 6.25);
    let (l, b, t) = (2.5, 0.0025, 0.15625);
    let thin = Wigley::new(l, b, t, 0.1, Vector::<3>::new(3.0, 0.0, 0.6)).unwrap();
    let expansion = 2.0 * l * t + 32.0 / 45.0 * b * b * t / l + 8.0 / 45.0 * b * b * l / t;
    assert!(
        (thin.wetted_surface() / expansion - 1.0).abs() < 1e-8,
        "{} vs {expansion}",
        thin.wetted_surface()
    );
}

/// Conforming layers of a sphere R = 5 dp, 3 layers: every particle at depth (k + 1/2) dp
/// exactly (to round-off), with its mirror along the outward radius and |m| = 2 x depth; each
/// layer holds its sphere's area over dp^2 within 3% (the bisection aims at 1%, the area comes
/// from a lattice count within 2%), so that each particle stands for dp^3 of the shell; no two
/// particles of a layer closer than 0.6 dp; and every point of a layer's sphere within 1.2 dp of
/// a particle of that layer (the adsorption leaves no hole wider than r + dp/3). The layout does
/// not depend on where the centre sits against any lattice: moved by an arbitrary fraction of
/// dp, the counts stay within 3%.
#[test]
fn a_sphere_gets_conforming_layers_at_exact_depths() {
    let (dp, layers, r) = (0.01, 3, 0.05);
    let pi = std::f64::consts::PI;
    for c in [Vector::<3>::new(0.5, 0.5, 0.5), Vector::<3>::new(0.5037, 0.4981, 0.5052)] {
        let s = Sphere::new(c, r).unwrap();
        let walls = conforming_solid_particles(&s, dp, layers, &[]);
        let mut by_layer: Vec<Vec<Vector<3>>> = vec![Vec::new(); layers];
        for (x, m) in &walls {
            let depth = r - (x - c).norm();
            let k = (depth / dp - 0.5).round();
            assert!((0.0..layers as Real).contains(&k), "particle at depth {depth}");
            assert!((depth - (k + 0.5) * dp).abs() < 1e-12, "depth {depth} is not (k + 1/2) dp");
            assert!((m.norm() - 2.0 * depth).abs() < 1e-12);
            assert!((m.normalize() - (x - c).normalize()).norm() < 1e-9, "mirror not radial");
            by_layer[k as usize].push(*x);
        }
        for (k, layer) in by_layer.iter().enumerate() {
            let radius = r - (k as Real + 0.5) * dp;
            let expected = 4.0 * pi * radius * radius / (dp * dp);
            let n = layer.len() as Real;
            let nn: Vec<Real> = layer
                .iter()
                .map(|a| {
                    layer.iter().filter(|b| *b != a).map(|b| (a - b).norm()).fold(Real::INFINITY, Real::min)
                })
                .collect();
            eprintln!(
                "layer {k}: {n} particles against {expected:.1}; nearest neighbour {:.3} .. {:.3} dp, mean {:.3} dp",
                nn.iter().copied().fold(Real::INFINITY, Real::min) / dp,
                nn.iter().copied().fold(0.0, Real::max) / dp,
                nn.iter().sum::<Real>() / n / dp
            );
            assert!((n / expected - 1.0).abs() < 0.03, "layer {k}: {n} particles against {expected:.1}");
            for (i, a) in layer.iter().enumerate() {
                for b in &layer[i + 1..] {
                    assert!(
                        (a - b).norm() >= 0.6 * dp,
                        "layer {k}: two particles {} m apart",
                        (a - b).norm()
                    );
                }
            }
            for d in sphere_directions(300) {
                let p = c + d * radius;
                let near = layer.iter().map(|x| (x - p).norm()).fold(Real::INFINITY, Real::min);
                assert!(
                    near < 1.2 * dp,
                    "layer {k}: a point of its sphere {near} m from the nearest particle"
                );
            }
        }
    }
}

/// A sphere cut by a symmetry plane (the plane y = 0.5 through its centre, the domain above):
/// no particle below the plane or within r/2 >= 0.3 dp of it, so that a particle and any image
/// across the plane are at least 0.6 dp apart, and the half sphere holds half the particles of
/// the whole within 5% (the strip of width r/2 along the cut is left empty).
#[test]
fn conforming_layers_stay_on_the_domain_side_of_a_face() {
    let (dp, layers, r) = (0.01, 2, 0.05);
    let c = Vector::<3>::new(0.5, 0.5, 0.5);
    let s = Sphere::new(c, r).unwrap();
    let face = DomainFace { axis: 1, at: 0.5, side: 1.0 };
    let half = conforming_solid_particles(&s, dp, layers, &[face]);
    let whole = conforming_solid_particles(&s, dp, layers, &[]);
    for (x, _) in &half {
        assert!(x.y - 0.5 >= 0.3 * dp, "a particle {} m from the plane", x.y - 0.5);
    }
    for (a, _) in &half {
        for (b, _) in &half {
            let image = Vector::<3>::new(b.x, 1.0 - b.y, b.z);
            assert!((a - image).norm() >= 0.6 * dp);
        }
    }
    let ratio = half.len() as Real / whole.len() as Real;
    assert!((ratio - 0.5).abs() < 0.05 * 0.5, "{} of {} particles on the half", half.len(), whole.len());
}

/// The Wigley hull's conforming layers: every particle at its layer's depth within dp/4 of the
/// analytic distance (the candidates' check; folds near the stem are dropped), inside the hull,
/// and the layers' particles hold the hull's shell volume within 10%: the hull's shell of two
/// layers, counted on a lattice of dp/4 (a thin hull, 2.5 dp half-beam, whose layers fold near
/// the ends).
#[test]
fn the_wigley_hull_gets_conforming_layers() {
    let hull = wigley();
    let dp = 0.05;
    let walls = conforming_solid_particles(&hull, dp, 2, &[]);
    for (x, m) in &walls {
        let sd = hull.signed_distance(x);
        let k = (-sd / dp - 0.5).round();
        assert!((0.0..2.0).contains(&k) && (sd + (k + 0.5) * dp).abs() <= 0.25 * dp + 1e-12, "depth {}", -sd);
        assert!((m.norm() + 2.0 * sd).abs() < 1e-9);
    }
    let shell = solid_particles(&hull, &Vector::<3>::zeros(), dp / 4.0, 8).len() as Real * (dp / 4.0).powi(3);
    let volume = walls.len() as Real * dp.powi(3);
    assert!((volume / shell - 1.0).abs() < 0.1, "layers hold {volume} m^3 against the shell's {shell}");
}

/// The bound cut to a box holds every particle inside the box and no more than the cut
/// bounds' lattice: half a Wigley hull on its centre plane is bounded by half the whole's
/// bound (padding aside), not by the whole hull's; a box beside the hull gives 0.
#[test]
fn the_bound_cut_to_a_box_holds_the_particles_inside_it() {
    let hull = wigley();
    let dp = 0.02;
    let walls = solid_particles(&hull, &Vector::<3>::zeros(), dp, 8);
    let side = (Vector::<3>::new(-10.0, 0.0, -10.0), Vector::<3>::new(10.0, 10.0, 10.0));
    let kept = walls.iter().filter(|(x, _)| x[1] > 0.0).count() as u64;
    let (whole, half) = (
        solid_particle_bound(&hull, dp, None).unwrap(),
        solid_particle_bound(&hull, dp, Some(side)).unwrap(),
    );
    assert!(half >= kept, "{half} bound for {kept} particles on one side");
    assert!(2 * half < whole + 2 * whole / 10, "the half's bound {half} against the whole's {whole}");
    let beside = (Vector::<3>::new(-10.0, 1.0, -10.0), Vector::<3>::new(10.0, 10.0, 10.0));
    assert_eq!(solid_particle_bound(&hull, dp, Some(beside)), Some(0));
}
