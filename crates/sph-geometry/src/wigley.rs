//! The Wigley parabolic hull, y(x, z) = (B/2) (1 - (2x/L)^2) (1 - (z/T)^2) for |x| <= L/2 and
//! -T <= z <= 0, closed above the waterline by wall sides of the waterline's breadth up to a
//! flat deck.

use crate::solid::Shape3;
use crate::GeometryError;
use sph_core::{Real, Vector};

/// A Wigley hull of length L, beam B and draft T, its midship on the centre plane at the
/// design waterline at `midship`, its bow towards -x (the stem at x = midship.x - L/2) and its
/// keel at z = midship.z - T; wall-sided above the waterline up to the deck at
/// midship.z + `freeboard`.
#[derive(Debug, Clone, PartialEq)]
pub struct Wigley {
    length: Real,
    beam: Real,
    draft: Real,
    freeboard: Real,
    midship: Vector<3>,
}

/// Where on the surface a closest point was found, in the hull's own coordinates (u along x
/// from midship, w up from the waterline).
#[derive(Debug, Clone, Copy)]
struct SheetPoint {
    u: Real,
    w: Real,
    distance2: Real,
}

impl Wigley {
    /// A Wigley hull; every dimension must be finite and positive (the freeboard may be 0),
    /// the midship finite. The error names the parameter, its value and what is allowed.
    pub fn new(
        length: Real,
        beam: Real,
        draft: Real,
        freeboard: Real,
        midship: Vector<3>,
    ) -> Result<Self, GeometryError> {
        for (name, v) in [("length", length), ("beam", beam), ("draft", draft)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(GeometryError::InvalidShape(format!(
                    "Wigley {name} {v} m: a finite length > 0 expected"
                )));
            }
        }
        if !(freeboard.is_finite() && freeboard >= 0.0) {
            return Err(GeometryError::InvalidShape(format!(
                "Wigley freeboard {freeboard} m: a finite height >= 0 expected"
            )));
        }
        if !midship.iter().all(|c| c.is_finite()) {
            return Err(GeometryError::InvalidShape(format!(
                "Wigley midship {midship:?}: finite coordinates expected"
            )));
        }
        Ok(Self { length, beam, draft, freeboard, midship })
    }

    /// The half-breadth at (u, w) in hull coordinates (0 outside the hull's length or below
    /// the keel; above the waterline, the waterline's), m.
    pub fn half_breadth(&self, u: Real, w: Real) -> Real {
        let (a, b) = (2.0 * u / self.length, w.min(0.0) / self.draft);
        if a.abs() > 1.0 || b < -1.0 {
            return 0.0;
        }
        0.5 * self.beam * (1.0 - a * a) * (1.0 - b * b)
    }

    /// The half-breadth and its first and second derivatives (Y, Y_u, Y_w, Y_uu, Y_ww, Y_uw)
    /// inside the parameter box.
    fn derivatives(&self, u: Real, w: Real) -> [Real; 6] {
        let (l2, t2, half) = (self.length * self.length, self.draft * self.draft, 0.5 * self.beam);
        let fx = 1.0 - 4.0 * u * u / l2;
        let (fx_u, fx_uu) = (-8.0 * u / l2, -8.0 / l2);
        let (fz, fz_w, fz_ww) =
            if w < 0.0 { (1.0 - w * w / t2, -2.0 * w / t2, -2.0 / t2) } else { (1.0, 0.0, 0.0) };
        [
            half * fx * fz,
            half * fx_u * fz,
            half * fx * fz_w,
            half * fx_uu * fz,
            half * fx * fz_ww,
            half * fx_u * fz_w,
        ]
    }

    /// The nearest point of the side sheet y = +Y(u, w) (hull coordinates, with q[1] >= 0) by
    /// a projected Newton iteration over (u, w) in [-L/2, L/2] x [-T, freeboard], from
    /// (q_u, q_w) clamped. The box's edges are the stem, stern post and keel (Y = 0 there).
    fn nearest_on_sheet(&self, q: &Vector<3>) -> SheetPoint {
        let (ul, wl, wh) = (0.5 * self.length, -self.draft, self.freeboard);
        let clamp = |u: Real, w: Real| (u.clamp(-ul, ul), w.clamp(wl, wh));
        let dist2 = |u: Real, w: Real| {
            let y = self.half_breadth(u, w);
            (q.x - u).powi(2) + (q.y - y).powi(2) + (q.z - w).powi(2)
        };
        let (mut u, mut w) = clamp(q.x, q.z);
        let mut f = dist2(u, w);
        for _ in 0..60 {
            let [y, yu, yw, yuu, yww, yuw] = self.derivatives(u, w);
            let ry = q.y - y;
            let g = [(u - q.x) - ry * yu, (w - q.z) - ry * yw];
            let (huu, hww, huw) = (1.0 + yu * yu - ry * yuu, 1.0 + yw * yw - ry * yww, yu * yw - ry * yuw);
            let det = huu * hww - huw * huw;
            // Newton where the Hessian is positive definite, then steepest descent where the
            // clamped Newton step does not descend (a bound is active).
            let newton = (huu > 0.0 && det > 0.0)
                .then(|| [-(hww * g[0] - huw * g[1]) / det, -(huu * g[1] - huw * g[0]) / det]);
            let mut moved = false;
            for start in newton.into_iter().chain([[-g[0], -g[1]]]) {
                let mut step = start;
                for _ in 0..40 {
                    let (nu, nw) = clamp(u + step[0], w + step[1]);
                    let nf = dist2(nu, nw);
                    if nf < f {
                        moved = (nu - u).abs() + (nw - w).abs() > 1e-14 * self.length;
                        (u, w, f) = (nu, nw, nf);
                        break;
                    }
                    step = [0.5 * step[0], 0.5 * step[1]];
                }
                if moved {
                    break;
                }
            }
            if !moved {
                break;
            }
        }
        SheetPoint { u, w, distance2: f }
    }

    /// The nearest point of the deck (z = freeboard, |y| <= Y(u, 0)) in hull coordinates,
    /// with q[1] >= 0: exact over the deck, the clamped projection beyond its outline.
    fn nearest_on_deck(&self, q: &Vector<3>) -> Vector<3> {
        let u = q.x.clamp(-0.5 * self.length, 0.5 * self.length);
        Vector::<3>::new(u, q.y.min(self.half_breadth(u, 0.0)), self.freeboard)
    }

    /// Whether the hull-coordinate point q (q[1] >= 0) is inside.
    fn inside_local(&self, q: &Vector<3>) -> bool {
        q.z > -self.draft
            && q.z < self.freeboard
            && q.x.abs() < 0.5 * self.length
            && q.y < self.half_breadth(q.x, q.z)
    }

    /// The nearest surface point and whether x is inside, in world coordinates.
    fn nearest(&self, x: &Vector<3>) -> (Vector<3>, bool) {
        let mut q = x - self.midship;
        let side = if q.y < 0.0 { -1.0 } else { 1.0 };
        q.y *= side;
        let s = self.nearest_on_sheet(&q);
        let mut p = Vector::<3>::new(s.u, self.half_breadth(s.u, s.w), s.w);
        let deck = self.nearest_on_deck(&q);
        if (deck - q).norm_squared() < s.distance2 {
            p = deck;
        }
        let inside = self.inside_local(&q);
        p.y *= side;
        (p + self.midship, inside)
    }
}

impl Shape3 for Wigley {
    fn signed_distance(&self, x: &Vector<3>) -> Real {
        let (p, inside) = self.nearest(x);
        let d = (p - x).norm();
        if inside {
            -d
        } else {
            d
        }
    }

    fn closest_point(&self, x: &Vector<3>) -> Vector<3> {
        self.nearest(x).0
    }

    fn bounds(&self) -> (Vector<3>, Vector<3>) {
        let half = Vector::<3>::new(0.5 * self.length, 0.5 * self.beam, 0.0);
        let (mut lo, mut hi) = (self.midship - half, self.midship + half);
        lo.z = self.midship.z - self.draft;
        hi.z = self.midship.z + self.freeboard;
        (lo, hi)
    }

    /// The displacement below the waterline, C_B L B T with C_B = 4/9, and the wall-sided
    /// part above it, C_WP L B freeboard with C_WP = 2/3.
    fn volume(&self) -> Real {
        self.displacement() + 2.0 / 3.0 * self.length * self.beam * self.freeboard
    }

    fn label(&self) -> String {
        format!("Wigley L={:.3} B={:.3} T={:.3} m", self.length, self.beam, self.draft)
    }
}

impl Wigley {
    /// The displaced volume below the design waterline, C_B L B T with C_B = 4/9, m^3.
    pub fn displacement(&self) -> Real {
        4.0 / 9.0 * self.length * self.beam * self.draft
    }

    /// The wetted surface below the design waterline, both sides, m^2:
    /// S = 2 int int sqrt(1 + Y_u^2 + Y_w^2) dw du over -L/2 <= u <= L/2, -T <= w <= 0, by the
    /// midpoint rule on 1000 x 500 cells (the integrand is smooth; against 4000 x 2000 cells the
    /// rule's error is 1.1e-7 relative). For L : B : T = 1 : 0.1 : 0.0625 it is 0.14879 L^2. The reference area
    /// of the resistance coefficient C_T = R / (rho U^2 S / 2).
    pub fn wetted_surface(&self) -> Real {
        let (nu, nw) = (1000usize, 500usize);
        let (du, dw) = (self.length / nu as Real, self.draft / nw as Real);
        let mut sum = 0.0;
        for a in 0..nu {
            let u = -0.5 * self.length + (a as Real + 0.5) * du;
            for b in 0..nw {
                let w = -(b as Real + 0.5) * dw;
                let d = self.derivatives(u, w);
                sum += (1.0 + d[1] * d[1] + d[2] * d[2]).sqrt();
            }
        }
        2.0 * sum * du * dw
    }

    /// Length, beam and draft, m.
    pub fn dimensions(&self) -> (Real, Real, Real) {
        (self.length, self.beam, self.draft)
    }
}

impl Wigley {
    /// A closed triangulation of the hull (vertices in m, triangles counter-clockwise seen from
    /// outside): both sides on a grid of `nu` intervals along the length and `nw` below the
    /// waterline (and as many above it as keep the vertical spacing, at least one), joined
    /// along the stem, stern post and keel where the half-breadth vanishes, and closed by the
    /// deck. The vertices lie on the surface, so the chord error is the sag of the grid, about
    /// B / (2 nu^2) along the length and B / (8 nw^2) down the section.
    pub fn triangulate(&self, nu: usize, nw: usize) -> (Vec<[Real; 3]>, Vec<[u32; 3]>) {
        let (nu, nw) = (nu.max(2), nw.max(1));
        let above = ((self.freeboard / (self.draft / nw as Real)).ceil() as usize).max(1);
        let ws: Vec<Real> = (0..=nw)
            .map(|k| -self.draft + self.draft * k as Real / nw as Real)
            .chain((1..=above).map(|k| self.freeboard * k as Real / above as Real))
            .collect();
        let us: Vec<Real> =
            (0..=nu).map(|i| -0.5 * self.length + self.length * i as Real / nu as Real).collect();
        let rows = ws.len();
        let mut vertices: Vec<[Real; 3]> = Vec::new();
        let m = self.midship;
        // The starboard (+y) side; then the port side, whose vertices on the stem, stern post
        // and keel are the starboard ones.
        for &u in &us {
            for &w in &ws {
                vertices.push([m.x + u, m.y + self.half_breadth(u, w), m.z + w]);
            }
        }
        let plus = |i: usize, k: usize| (i * rows + k) as u32;
        let mut port = vec![0u32; us.len() * rows];
        for (i, &u) in us.iter().enumerate() {
            for (k, &w) in ws.iter().enumerate() {
                port[i * rows + k] = if i == 0 || i == nu || k == 0 {
                    plus(i, k)
                } else {
                    vertices.push([m.x + u, m.y - self.half_breadth(u, w), m.z + w]);
                    (vertices.len() - 1) as u32
                };
            }
        }
        let minus = |i: usize, k: usize| port[i * rows + k];
        // A triangle whose corners all lie on the centre plane (the corner cells where the
        // stem or stern post meets the keel) would be a fin of zero thickness, the same
        // triangle on both sides: it is left out, and the diagonal closes the corner.
        let on_plane = |i: usize, k: usize| i == 0 || i == nu || k == 0;
        let mut triangles = Vec::new();
        let mut push = |t: [u32; 3], corners: [(usize, usize); 3]| {
            let distinct = t[0] != t[1] && t[1] != t[2] && t[0] != t[2];
            if distinct && !corners.iter().all(|&(i, k)| on_plane(i, k)) {
                triangles.push(t);
            }
        };
        for i in 0..nu {
            for k in 0..rows - 1 {
                let (a, b, c, d) = ((i, k), (i, k + 1), (i + 1, k), (i + 1, k + 1));
                push([plus(i, k), plus(i, k + 1), plus(i + 1, k)], [a, b, c]);
                push([plus(i + 1, k), plus(i, k + 1), plus(i + 1, k + 1)], [c, b, d]);
                push([minus(i, k), minus(i + 1, k), minus(i, k + 1)], [a, c, b]);
                push([minus(i + 1, k), minus(i + 1, k + 1), minus(i, k + 1)], [c, d, b]);
            }
            let top = rows - 1;
            let deck = [(usize::MAX, usize::MAX); 3];
            push([plus(i, top), minus(i + 1, top), plus(i + 1, top)], deck);
            push([plus(i, top), minus(i, top), minus(i + 1, top)], deck);
        }
        (vertices, triangles)
    }
}
