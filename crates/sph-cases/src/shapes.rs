//! Bodies made of fixed wall particles (2D): a circular cylinder and a NACA 4-digit section.
//!
//! A body is described by its closed outline through the [`Shape2`] trait: signed distance
//! (negative inside), nearest surface point, surface samples with outward normals, a thickness
//! for the effective-thickness measure and measurement bins. [`body_particles`] turns a shape
//! into layers of wall particles that follow the surface, each with its mirror vector (from the
//! particle to its mirror image across the surface, pointing out of the body into the fluid).
//!
//! All lengths are in metres, angles in degrees where the name says so.
//!
//! The NACA 4-digit geometry follows Abbott, I. H. & von Doenhoff, A. E. (1959), *Theory of
//! Wing Sections*, Dover, New York, ch. 6 (NACA four-digit sections), with the closed-trailing-edge
//! thickness coefficient -0.1036 in place of -0.1015 so that the thickness vanishes at x = c.

use sph_core::{Real, Vector};
use std::collections::HashMap;

/// A closed 2D body outline.
pub trait Shape2: std::fmt::Debug + Send + Sync {
    /// Signed distance from x to the surface, m: negative inside the body, positive outside.
    fn signed_distance(&self, x: &Vector<2>) -> Real;
    /// The point of the surface nearest to x, m.
    fn closest_point(&self, x: &Vector<2>) -> Vector<2>;
    /// Points along the surface at arc-length spacing close to `spacing` (the count is rounded so the
    /// spacing is uniform per closed outline), each with its outward unit normal and the arc-length
    /// coordinate s in [0, perimeter).
    fn surface_samples(&self, spacing: Real) -> Vec<SurfaceSample>;
    /// Thickness used for the effective-thickness measure t_eff = t + 2 G h, m (cylinder: diameter;
    /// NACA: max thickness = t/100 * chord for code 00tt).
    fn thickness(&self) -> Real;
    /// Axis-aligned bounding box (min, max), m.
    fn bounds(&self) -> (Vector<2>, Vector<2>);
    /// A short label for tables, e.g. "cylinder D=0.050 m" or "NACA 0012 c=0.203 m, 5.0 deg".
    fn label(&self) -> String;
    /// Which measurement bin a surface point belongs to (an index < bin_names().len()).
    fn bin_of(&self, x: &Vector<2>) -> usize;
    /// Names of the measurement bins.
    fn bin_names(&self) -> Vec<String>;
    /// Points on the medial line of the parts of the body too thin to hold a wall layer at
    /// depth dp/2 (a sharp trailing edge), spaced dp; [`body_particles`] adds them so the thin
    /// part is not bare. None by default.
    fn thin_core(&self, _dp: Real) -> Vec<Vector<2>> {
        Vec::new()
    }
}

/// A point on a body surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceSample {
    /// Position on the surface, m.
    pub point: Vector<2>,
    /// Outward unit normal (out of the body, into the fluid).
    pub normal: Vector<2>,
    /// Arc-length coordinate along the outline, m, in [0, perimeter); increases counter-clockwise.
    pub arc_length: Real,
}

/// Number of uniformly spaced samples on a closed outline of length `perimeter` at a spacing
/// close to `spacing` (at least 3).
///
/// # Panics
/// If `spacing` is not finite and positive.
fn sample_count(perimeter: Real, spacing: Real) -> usize {
    assert!(
        spacing.is_finite() && spacing > 0.0,
        "surface sample spacing must be finite and > 0, got {spacing}"
    );
    ((perimeter / spacing).round() as usize).max(3)
}

// ------------------------------------------------------------------------------------------------
// Circle
// ------------------------------------------------------------------------------------------------

/// Names of the eight 45-degree sectors of a [`Circle`], counter-clockwise from east.
const COMPASS: [&str; 8] = ["E", "NE", "N", "NW", "W", "SW", "S", "SE"];

/// A circle (the section of a circular cylinder).
///
/// Arc length starts at the east point (angle 0) and runs counter-clockwise. Measurement bins
/// are eight sectors of 45 deg named by direction: "E" covers angles [-22.5, 22.5) deg, "NE"
/// [22.5, 67.5) deg, then "N", "NW", "W", "SW", "S", "SE".
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre, m.
    pub centre: Vector<2>,
    /// Radius, m (> 0).
    pub radius: Real,
}

impl Circle {
    /// A circle of radius `radius` (m) about `centre` (m); errors (naming the parameter) for a
    /// radius that is not finite and positive or a centre that is not finite.
    pub fn new(centre: Vector<2>, radius: Real) -> Result<Self, String> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(format!("radius = {radius} m is invalid: it must be finite and > 0"));
        }
        if !(centre.x.is_finite() && centre.y.is_finite()) {
            return Err(format!("centre = ({}, {}) m is invalid: it must be finite", centre.x, centre.y));
        }
        Ok(Self { centre, radius })
    }
}

impl Shape2 for Circle {
    fn signed_distance(&self, x: &Vector<2>) -> Real {
        (x - self.centre).norm() - self.radius
    }

    fn closest_point(&self, x: &Vector<2>) -> Vector<2> {
        let r = x - self.centre;
        let n = r.norm();
        if n > 0.0 {
            self.centre + r * (self.radius / n)
        } else {
            // Every surface point is nearest to the centre; pick the east point.
            self.centre + Vector::<2>::new(self.radius, 0.0)
        }
    }

    fn surface_samples(&self, spacing: Real) -> Vec<SurfaceSample> {
        let perimeter = std::f64::consts::TAU * self.radius;
        let n = sample_count(perimeter, spacing);
        (0..n)
            .map(|i| {
                let theta = std::f64::consts::TAU * i as Real / n as Real;
                let normal = Vector::<2>::new(theta.cos(), theta.sin());
                SurfaceSample {
                    point: self.centre + normal * self.radius,
                    normal,
                    arc_length: self.radius * theta,
                }
            })
            .collect()
    }

    fn thickness(&self) -> Real {
        2.0 * self.radius
    }

    fn bounds(&self) -> (Vector<2>, Vector<2>) {
        let r = Vector::<2>::new(self.radius, self.radius);
        (self.centre - r, self.centre + r)
    }

    fn label(&self) -> String {
        format!("cylinder D={:.3} m", 2.0 * self.radius)
    }

    fn bin_of(&self, x: &Vector<2>) -> usize {
        let r = x - self.centre;
        let angle = r.y.atan2(r.x).to_degrees(); // (-180, 180]
        let sector = ((angle + 22.5) / 45.0).floor() as i64;
        sector.rem_euclid(8) as usize
    }

    fn bin_names(&self) -> Vec<String> {
        COMPASS.iter().map(|s| s.to_string()).collect()
    }
}

// ------------------------------------------------------------------------------------------------
// Polygons
// ------------------------------------------------------------------------------------------------

/// Squared distance from x to the segment [a, b] and the nearest point of the segment.
#[inline]
fn segment_closest(a: &Vector<2>, b: &Vector<2>, x: &Vector<2>) -> (Real, Vector<2>) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 { ((x - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let q = a + ab * t;
    ((x - q).norm_squared(), q)
}

/// Whether the ray from x towards +x crosses the segment [a, b] (half-open rule, so a vertex on
/// the ray is counted once).
#[inline]
fn ray_crosses(a: &Vector<2>, b: &Vector<2>, x: &Vector<2>) -> bool {
    if (a.y > x.y) != (b.y > x.y) {
        let x_cross = a.x + (x.y - a.y) * (b.x - a.x) / (b.y - a.y);
        x.x < x_cross
    } else {
        false
    }
}

/// Signed distance (m) from x to a closed simple polygon and the nearest point of the polygon.
///
/// `poly` lists the vertices once (the closing edge from the last vertex back to the first is
/// implied); either orientation works. The distance is the exact Euclidean distance to the
/// nearest edge; the sign comes from an even-odd crossing test: negative inside, positive outside
/// (a point on the boundary gets a distance of zero, of either sign). A polygon with fewer than
/// three vertices has no inside: the distance is then the unsigned distance to its points, and
/// infinite (with x returned) for an empty slice.
pub fn polygon_signed_distance(poly: &[Vector<2>], x: &Vector<2>) -> (Real, Vector<2>) {
    let n = poly.len();
    if n == 0 {
        return (Real::INFINITY, *x);
    }
    let mut best = (Real::INFINITY, poly[0]);
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (&poly[i], &poly[(i + 1) % n]);
        let (d2, q) = segment_closest(a, b, x);
        if d2 < best.0 {
            best = (d2, q);
        }
        if n >= 3 && ray_crosses(a, b, x) {
            inside = !inside;
        }
    }
    let d = best.0.sqrt();
    (if inside { -d } else { d }, best.1)
}

/// Twice the signed area of a closed polygon, m^2 (positive when counter-clockwise).
fn twice_signed_area(poly: &[Vector<2>]) -> Real {
    let n = poly.len();
    (0..n).map(|i| poly[i].perp(&poly[(i + 1) % n])).sum()
}

/// Segments per chunk of a [`PolygonIndex`].
const CHUNK: usize = 16;

/// A closed polygon with the bounding boxes of chunks of consecutive edges, so that distance
/// queries far from most of the outline skip whole chunks. Gives exactly the distance and sign of
/// [`polygon_signed_distance`] (same per-edge arithmetic; only edges that cannot be nearest or
/// cannot cross the test ray are skipped).
#[derive(Debug, Clone, PartialEq)]
struct PolygonIndex {
    vertices: Vec<Vector<2>>,
    /// (min, max) of the edges CHUNK*j .. CHUNK*(j+1) (edge i runs from vertex i to vertex i+1).
    boxes: Vec<(Vector<2>, Vector<2>)>,
}

impl PolygonIndex {
    fn new(vertices: Vec<Vector<2>>) -> Self {
        let n = vertices.len();
        let boxes = (0..n.div_ceil(CHUNK))
            .map(|j| {
                let mut lo = Vector::<2>::repeat(Real::INFINITY);
                let mut hi = Vector::<2>::repeat(Real::NEG_INFINITY);
                for i in CHUNK * j..(CHUNK * (j + 1)).min(n) {
                    for v in [&vertices[i], &vertices[(i + 1) % n]] {
                        lo = lo.inf(v);
                        hi = hi.sup(v);
                    }
                }
                (lo, hi)
            })
            .collect();
        Self { vertices, boxes }
    }

    fn signed_distance(&self, x: &Vector<2>) -> (Real, Vector<2>) {
        let n = self.vertices.len();
        if n < 3 {
            return polygon_signed_distance(&self.vertices, x);
        }
        let mut best = (Real::INFINITY, self.vertices[0]);
        let mut inside = false;
        for (j, (lo, hi)) in self.boxes.iter().enumerate() {
            let dx = (lo.x - x.x).max(x.x - hi.x).max(0.0);
            let dy = (lo.y - x.y).max(x.y - hi.y).max(0.0);
            let near = dx * dx + dy * dy < best.0;
            // A crossing needs min y <= x.y < max y of the edge and x.x < the crossing abscissa.
            let may_cross = x.y >= lo.y && x.y < hi.y && x.x < hi.x;
            if !(near || may_cross) {
                continue;
            }
            for i in CHUNK * j..(CHUNK * (j + 1)).min(n) {
                let (a, b) = (&self.vertices[i], &self.vertices[(i + 1) % n]);
                if near {
                    let (d2, q) = segment_closest(a, b, x);
                    if d2 < best.0 {
                        best = (d2, q);
                    }
                }
                if may_cross && ray_crosses(a, b, x) {
                    inside = !inside;
                }
            }
        }
        let d = best.0.sqrt();
        (if inside { -d } else { d }, best.1)
    }

    /// Samples at uniform arc-length spacing close to `spacing`, starting at vertex 0; normals are
    /// interpolated linearly between vertex normals (the normalised sum of the two adjacent edge
    /// normals), so they turn smoothly along a fine polygon.
    fn surface_samples(&self, spacing: Real) -> Vec<SurfaceSample> {
        let v = &self.vertices;
        let n = v.len();
        let orientation = if twice_signed_area(v) >= 0.0 { 1.0 } else { -1.0 };
        let lengths: Vec<Real> = (0..n).map(|i| (v[(i + 1) % n] - v[i]).norm()).collect();
        let edge_normal: Vec<Vector<2>> = (0..n)
            .map(|i| {
                let t = v[(i + 1) % n] - v[i];
                let len = lengths[i];
                if len > 0.0 {
                    Vector::<2>::new(t.y, -t.x) * (orientation / len)
                } else {
                    Vector::<2>::zeros()
                }
            })
            .collect();
        let vertex_normal: Vec<Vector<2>> =
            (0..n).map(|i| (edge_normal[(i + n - 1) % n] + edge_normal[i]).normalize()).collect();
        let perimeter: Real = lengths.iter().sum();
        let count = sample_count(perimeter, spacing);
        let step = perimeter / count as Real;
        let mut out = Vec::with_capacity(count);
        let (mut edge, mut start) = (0usize, 0.0);
        for k in 0..count {
            let s = k as Real * step;
            while edge + 1 < n && s >= start + lengths[edge] {
                start += lengths[edge];
                edge += 1;
            }
            let u = if lengths[edge] > 0.0 { ((s - start) / lengths[edge]).clamp(0.0, 1.0) } else { 0.0 };
            let (a, b) = (v[edge], v[(edge + 1) % n]);
            let normal = (vertex_normal[edge] * (1.0 - u) + vertex_normal[(edge + 1) % n] * u).normalize();
            out.push(SurfaceSample { point: a + (b - a) * u, normal, arc_length: s });
        }
        out
    }
}

// ------------------------------------------------------------------------------------------------
// NACA 4-digit sections
// ------------------------------------------------------------------------------------------------

/// Points per side (upper, lower) of a [`Naca4`] outline, cosine-spaced in x/c. With cosine
/// spacing the largest gap between polygon and true surface is at the leading edge, about
/// 4e-6 c for any thickness (it scales as 1 / N^2).
const NACA_POINTS_PER_SIDE: usize = 400;

/// Chord-wise bin edges (x/c) of a [`Naca4`] and their names; see [`Naca4`] for the rule.
const NACA_CHORD_BINS: [&str; 5] = ["leading edge", "forward", "mid", "aft", "trailing edge"];

/// A NACA 4-digit section (hydrofoil), closed trailing edge, rotated by an angle of attack.
///
/// Foil frame: the leading edge at the origin, the chord along +x to the trailing edge at (c, 0),
/// the upper side towards +y; the flow comes from -x. The world position is
/// `pivot + R(-alpha) (xi - (f c, 0))`, with f the pivot chord fraction: a positive angle of
/// attack rotates clockwise, raising the leading edge.
///
/// Geometry (Abbott & von Doenhoff 1959, ch. 6), with m = first digit / 100, p = second digit / 10,
/// t = last two digits / 100 and X = x / c:
/// * thickness y_t = 5 t c (0.2969 sqrt(X) - 0.1260 X - 0.3516 X^2 + 0.2843 X^3 - 0.1036 X^4)
///   (closed trailing edge: -0.1036 instead of -0.1015);
/// * camber y_c = m c / p^2 (2 p X - X^2) for X < p, m c / (1 - p)^2 ((1 - 2p) + 2 p X - X^2) after;
/// * upper surface (x - y_t sin theta, y_c + y_t cos theta), lower (x + y_t sin theta,
///   y_c - y_t cos theta), theta = atan(dy_c / dx).
///
/// The outline is a polygon of cosine-spaced points (400 per side); arc length starts at the
/// trailing edge and runs forward along the upper side, round the leading edge and back along the
/// lower side (counter-clockwise in the foil frame).
///
/// Measurement bins: by the chord-wise coordinate X of the point in the foil frame, "leading edge"
/// X < 0.1, "forward" 0.1 <= X <= 0.3 (holds the maximum thickness near X = 0.3), "mid"
/// 0.3 < X <= 0.7, "aft" 0.7 < X <= 0.9, "trailing edge" X > 0.9 (the closed ends with a tolerance
/// of 1e-9 for rounding); each split into "upper" (on or
/// above the camber line) and "lower": indices 0..5 are "upper leading edge" .. "upper trailing
/// edge", 5..10 the same for "lower".
#[derive(Debug, Clone, PartialEq)]
pub struct Naca4 {
    code: String,
    chord: Real,
    /// Maximum camber m, fraction of chord.
    camber: Real,
    /// Position p of the maximum camber, fraction of chord.
    camber_position: Real,
    /// Maximum thickness t, fraction of chord.
    thickness_ratio: Real,
    angle_of_attack_deg: Real,
    pivot: Vector<2>,
    pivot_chord_fraction: Real,
    /// (cos alpha, sin alpha).
    rotation: (Real, Real),
    polygon: PolygonIndex,
    bounds: (Vector<2>, Vector<2>),
}

impl Naca4 {
    /// NACA 4-digit section `code` (e.g. "0012"; also cambered like "2412"), chord c (m), closed trailing edge
    /// (the closed-TE thickness coefficient -0.1036 instead of -0.1015), rotated by `angle_of_attack_deg`
    /// about `pivot` (world position, m, of the point at chord fraction `pivot_chord_fraction` on the chord
    /// line). The unrotated chord runs along +x from the leading edge to the trailing edge (flow comes from
    /// -x); a positive angle of attack raises the leading edge (rotation by -alpha, clockwise).
    ///
    /// Errors (a String naming the parameter, the value and what is allowed) for a code that is not
    /// 4 digits, thickness digits 00, a non-zero camber with camber position digit 0, a chord that is
    /// not finite and > 0, |angle| >= 45 deg or non-finite, a pivot fraction outside [0, 1] and a
    /// non-finite pivot.
    pub fn new(
        code: &str,
        chord: Real,
        angle_of_attack_deg: Real,
        pivot: Vector<2>,
        pivot_chord_fraction: Real,
    ) -> Result<Self, String> {
        let digits: Vec<u32> = code.chars().filter_map(|ch| ch.to_digit(10)).collect();
        if code.chars().count() != 4 || digits.len() != 4 {
            return Err(format!(
                "code = \"{code}\" is invalid: a NACA 4-digit code has exactly 4 digits, e.g. \"0012\" or \"2412\""
            ));
        }
        let camber = digits[0] as Real / 100.0;
        let camber_position = digits[1] as Real / 10.0;
        let thickness_digits = digits[2] * 10 + digits[3];
        if thickness_digits == 0 {
            return Err(format!(
                "code = \"{code}\" is invalid: thickness digits 00 give no body; the last two digits \
                 (thickness, % chord) must be 01..99"
            ));
        }
        if camber > 0.0 && digits[1] == 0 {
            return Err(format!(
                "code = \"{code}\" is invalid: camber position digit (second) is 0 with a non-zero camber; \
                 it must be 1..9 when the first digit is not 0"
            ));
        }
        if !(chord.is_finite() && chord > 0.0) {
            return Err(format!("chord = {chord} m is invalid: it must be finite and > 0"));
        }
        if !(angle_of_attack_deg.is_finite() && angle_of_attack_deg.abs() < 45.0) {
            return Err(format!(
                "angle_of_attack_deg = {angle_of_attack_deg} deg is invalid: |angle| must be < 45 deg"
            ));
        }
        if !(0.0..=1.0).contains(&pivot_chord_fraction) {
            return Err(format!(
                "pivot_chord_fraction = {pivot_chord_fraction} is invalid: it must be in [0, 1]"
            ));
        }
        if !(pivot.x.is_finite() && pivot.y.is_finite()) {
            return Err(format!("pivot = ({}, {}) m is invalid: it must be finite", pivot.x, pivot.y));
        }
        let alpha = angle_of_attack_deg.to_radians();
        let mut foil = Self {
            code: code.to_string(),
            chord,
            camber,
            camber_position,
            thickness_ratio: thickness_digits as Real / 100.0,
            angle_of_attack_deg,
            pivot,
            pivot_chord_fraction,
            rotation: (alpha.cos(), alpha.sin()),
            polygon: PolygonIndex::new(Vec::new()),
            bounds: (Vector::<2>::zeros(), Vector::<2>::zeros()),
        };
        let outline: Vec<Vector<2>> =
            foil.foil_outline(NACA_POINTS_PER_SIDE).iter().map(|xi| foil.to_world(xi)).collect();
        let lo = outline.iter().fold(Vector::<2>::repeat(Real::INFINITY), |a, v| a.inf(v));
        let hi = outline.iter().fold(Vector::<2>::repeat(Real::NEG_INFINITY), |a, v| a.sup(v));
        foil.bounds = (lo, hi);
        foil.polygon = PolygonIndex::new(outline);
        Ok(foil)
    }

    /// Outline as a closed polygon (world coordinates, m; the closing edge back to the first vertex is
    /// implied): vertex 0 is the trailing edge, then the upper side to the leading edge and the lower side
    /// back, cosine-spaced in x/c with 400 points per side, so the polygon is within about 4e-6 c of the
    /// true surface.
    pub fn outline(&self) -> &[Vector<2>] {
        &self.polygon.vertices
    }

    /// The NACA code, e.g. "0012".
    pub fn code(&self) -> &str {
        &self.code
    }

    /// Chord c, m.
    pub fn chord(&self) -> Real {
        self.chord
    }

    /// Angle of attack, deg (positive raises the leading edge).
    pub fn angle_of_attack_deg(&self) -> Real {
        self.angle_of_attack_deg
    }

    /// World position of the leading edge (chord fraction 0), m.
    pub fn leading_edge(&self) -> Vector<2> {
        self.to_world(&Vector::<2>::zeros())
    }

    /// World position of the trailing edge (chord fraction 1), m.
    pub fn trailing_edge(&self) -> Vector<2> {
        self.to_world(&Vector::<2>::new(self.chord, 0.0))
    }

    /// A world point (m) in the foil frame (m): leading edge at the origin, chord along +x.
    pub fn to_foil_frame(&self, x: &Vector<2>) -> Vector<2> {
        let (c, s) = self.rotation;
        let r = x - self.pivot;
        // R(+alpha) undoes the clockwise rotation R(-alpha).
        Vector::<2>::new(c * r.x - s * r.y + self.pivot_chord_fraction * self.chord, s * r.x + c * r.y)
    }

    /// A foil-frame point (m) in world coordinates (m).
    pub fn to_world(&self, xi: &Vector<2>) -> Vector<2> {
        let (c, s) = self.rotation;
        let r = Vector::<2>::new(xi.x - self.pivot_chord_fraction * self.chord, xi.y);
        // R(-alpha) = [[cos, sin], [-sin, cos]].
        self.pivot + Vector::<2>::new(c * r.x + s * r.y, -s * r.x + c * r.y)
    }

    /// Half thickness y_t / c at X = x / c (closed trailing edge).
    fn half_thickness(&self, xc: Real) -> Real {
        let x = xc.clamp(0.0, 1.0);
        5.0 * self.thickness_ratio
            * (0.2969 * x.sqrt() - 0.1260 * x - 0.3516 * x * x + 0.2843 * x * x * x - 0.1036 * x * x * x * x)
    }

    /// Camber line y_c / c and its slope dy_c / dx at X = x / c.
    fn camber_line(&self, xc: Real) -> (Real, Real) {
        let (m, p) = (self.camber, self.camber_position);
        if m == 0.0 {
            return (0.0, 0.0);
        }
        let x = xc.clamp(0.0, 1.0);
        if x < p {
            (m / (p * p) * (2.0 * p * x - x * x), 2.0 * m / (p * p) * (p - x))
        } else {
            let q = (1.0 - p) * (1.0 - p);
            (m / q * ((1.0 - 2.0 * p) + 2.0 * p * x - x * x), 2.0 * m / q * (p - x))
        }
    }

    /// The upper (or lower) surface point at chord station X = x / c, foil frame, m.
    fn surface_point(&self, xc: Real, upper: bool) -> Vector<2> {
        let yt = self.half_thickness(xc);
        let (yc, slope) = self.camber_line(xc);
        let theta = slope.atan();
        let sign = if upper { 1.0 } else { -1.0 };
        Vector::<2>::new(xc - sign * yt * theta.sin(), yc + sign * yt * theta.cos()) * self.chord
    }

    /// The outline in the foil frame with `per_side` cosine-spaced intervals per side: trailing edge,
    /// upper side to the leading edge, lower side back (2 per_side vertices, each edge point once).
    fn foil_outline(&self, per_side: usize) -> Vec<Vector<2>> {
        let station = |j: usize| 0.5 * (1.0 - (std::f64::consts::PI * j as Real / per_side as Real).cos());
        let upper = (0..=per_side).rev().map(|j| self.surface_point(station(j), true));
        let lower = (1..per_side).map(|j| self.surface_point(station(j), false));
        upper.chain(lower).collect()
    }
}

impl Shape2 for Naca4 {
    fn thin_core(&self, dp: Real) -> Vec<Vector<2>> {
        let c = self.chord();
        // Chord-wise points aft of the station where the half thickness falls below dp/2.
        let mut out = Vec::new();
        let mut xc = 1.0 - 0.5 * dp / c;
        while xc > 0.5 && self.half_thickness(xc) * c < 0.5 * dp {
            let (yc, _) = self.camber_line(xc);
            out.push(self.to_world(&Vector::<2>::new(xc * c, yc * c)));
            xc -= dp / c;
        }
        out
    }

    fn signed_distance(&self, x: &Vector<2>) -> Real {
        self.polygon.signed_distance(x).0
    }

    fn closest_point(&self, x: &Vector<2>) -> Vector<2> {
        self.polygon.signed_distance(x).1
    }

    fn surface_samples(&self, spacing: Real) -> Vec<SurfaceSample> {
        self.polygon.surface_samples(spacing)
    }

    fn thickness(&self) -> Real {
        self.thickness_ratio * self.chord
    }

    fn bounds(&self) -> (Vector<2>, Vector<2>) {
        self.bounds
    }

    fn label(&self) -> String {
        format!("NACA {} c={:.3} m, {:.1} deg", self.code, self.chord, self.angle_of_attack_deg)
    }

    fn bin_of(&self, x: &Vector<2>) -> usize {
        let xi = self.to_foil_frame(x);
        let xc = xi.x / self.chord;
        // The closed ends of the bins get a tolerance so that a station given as exactly 0.1, 0.3, 0.7 or
        // 0.9 stays in its bin after the rotation to world coordinates and back.
        let tol = 1e-9;
        let chord_bin = if xc < 0.1 - tol {
            0
        } else if xc <= 0.3 + tol {
            1
        } else if xc <= 0.7 + tol {
            2
        } else if xc <= 0.9 + tol {
            3
        } else {
            4
        };
        let upper = xi.y >= self.camber_line(xc).0 * self.chord;
        if upper {
            chord_bin
        } else {
            NACA_CHORD_BINS.len() + chord_bin
        }
    }

    fn bin_names(&self) -> Vec<String> {
        ["upper", "lower"]
            .iter()
            .flat_map(|side| NACA_CHORD_BINS.iter().map(move |bin| format!("{side} {bin}")))
            .collect()
    }
}

// ------------------------------------------------------------------------------------------------
// Wall particles
// ------------------------------------------------------------------------------------------------

/// Resamples a chain of points (a polyline; `closed` adds the edge from the last point back to the
/// first) at uniform arc-length spacing close to `dp`. An open chain keeps both ends; one shorter
/// than dp/2 gives its midpoint.
fn resample_chain(chain: &[Vector<2>], closed: bool, dp: Real) -> Vec<Vector<2>> {
    let n = chain.len();
    let edges = if closed { n } else { n - 1 };
    let lengths: Vec<Real> = (0..edges).map(|i| (chain[(i + 1) % n] - chain[i]).norm()).collect();
    let total: Real = lengths.iter().sum();
    let targets: Vec<Real> = if closed {
        let count = ((total / dp).round() as usize).max(1);
        (0..count).map(|j| total * j as Real / count as Real).collect()
    } else {
        let intervals = (total / dp).round() as usize;
        if intervals == 0 {
            vec![0.5 * total]
        } else {
            (0..=intervals).map(|j| total * j as Real / intervals as Real).collect()
        }
    };
    let mut out = Vec::with_capacity(targets.len());
    let (mut edge, mut start) = (0usize, 0.0);
    for s in targets {
        while edge + 1 < edges && s > start + lengths[edge] {
            start += lengths[edge];
            edge += 1;
        }
        if edges == 0 {
            out.push(chain[0]);
            continue;
        }
        let u = if lengths[edge] > 0.0 { ((s - start) / lengths[edge]).clamp(0.0, 1.0) } else { 0.0 };
        out.push(chain[edge] + (chain[(edge + 1) % n] - chain[edge]) * u);
    }
    out
}

/// Whether a particle already kept lies closer than `crowd` to `x` (whose grid cell of edge
/// `crowd` is `cell`).
fn crowded(
    grid: &HashMap<(i64, i64), Vec<usize>>,
    kept: &[(Vector<2>, Vector<2>)],
    x: &Vector<2>,
    crowd: Real,
    cell: (i64, i64),
) -> bool {
    let (i, j) = cell;
    (i - 1..=i + 1).any(|a| {
        (j - 1..=j + 1).any(|b| {
            grid.get(&(a, b)).is_some_and(|ids| ids.iter().any(|&id| (kept[id].0 - x).norm() < crowd))
        })
    })
}

/// Wall particles of a body: `layers` layers conforming to the surface, spacing about dp (m) along
/// each layer and dp between layers.
///
/// Layer k (k = 0..layers) lies at depth d_k = (k + 1/2) dp inside the surface. For each layer the
/// surface is sampled finely (spacing dp/8) and each sample is moved inward along its normal by
/// d_k; an offset point is kept only if it is inside and its true signed distance is within dp/4 of
/// -d_k (this drops folded offsets near a thin trailing edge or tight curvature). The runs of kept
/// points form the offset curve, which is resampled at uniform arc-length spacing close to dp, so
/// that the spacing along a deep layer is still dp (moving the dp-spaced surface samples themselves
/// inward would crowd them by the factor (R - d) / R on a circle). Each resampled point is set to
/// depth d_k exactly along the line from its nearest surface point; a point is then dropped if it
/// is not inside, if its signed distance is more than dp/4 from -d_k, or if it lies closer than
/// 0.6 dp to a particle already kept (layers are built outermost first). Only the layers are
/// built; the body core deeper than the last layer stays empty. Last, the points of
/// [`Shape2::thin_core`] (the medial line of parts too thin for a layer) are added where no
/// particle lies within 0.6 dp.
///
/// Returns, for each particle, its position (m) and its mirror vector m = 2 (closest_point(x) - x)
/// (m; points out of the body, |m| = 2 x depth).
///
/// # Panics
/// If `dp` is not finite and positive.
pub fn body_particles(shape: &dyn Shape2, dp: Real, layers: usize) -> Vec<(Vector<2>, Vector<2>)> {
    assert!(dp.is_finite() && dp > 0.0, "particle spacing dp must be finite and > 0, got {dp}");
    let crowd = 0.6 * dp;
    let key = |x: &Vector<2>| ((x.x / crowd).floor() as i64, (x.y / crowd).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    let mut out: Vec<(Vector<2>, Vector<2>)> = Vec::new();
    if layers == 0 {
        return out;
    }
    let samples = shape.surface_samples(dp / 8.0);
    let at_depth = |x: &Vector<2>, depth: Real| {
        let sd = shape.signed_distance(x);
        sd < 0.0 && (sd + depth).abs() <= 0.25 * dp
    };
    for k in 0..layers {
        let depth = (k as Real + 0.5) * dp;
        let offset: Vec<Vector<2>> = samples.iter().map(|s| s.point - s.normal * depth).collect();
        let valid: Vec<bool> = offset.iter().map(|x| at_depth(x, depth)).collect();
        let n = offset.len();
        let mut chains: Vec<(Vec<Vector<2>>, bool)> = Vec::new();
        if valid.iter().all(|&v| v) {
            chains.push((offset.clone(), true));
        } else if let Some(gap) = valid.iter().position(|&v| !v) {
            let mut run: Vec<Vector<2>> = Vec::new();
            for i in 1..=n {
                let idx = (gap + i) % n;
                if valid[idx] {
                    run.push(offset[idx]);
                } else if !run.is_empty() {
                    chains.push((std::mem::take(&mut run), false));
                }
            }
        }
        for (chain, closed) in &chains {
            for y in resample_chain(chain, *closed, dp) {
                let cp = shape.closest_point(&y);
                let inward = y - cp;
                let dist = inward.norm();
                if dist <= 1e-12 * dp {
                    continue;
                }
                let x = cp + inward * (depth / dist);
                if !at_depth(&x, depth) {
                    continue;
                }
                let (i, j) = key(&x);
                if crowded(&grid, &out, &x, crowd, (i, j)) {
                    continue;
                }
                let mirror = (shape.closest_point(&x) - x) * 2.0;
                grid.entry((i, j)).or_default().push(out.len());
                out.push((x, mirror));
            }
        }
    }
    for x in shape.thin_core(dp) {
        let (i, j) = key(&x);
        if crowded(&grid, &out, &x, crowd, (i, j)) || shape.signed_distance(&x) >= 0.0 {
            continue;
        }
        grid.entry((i, j)).or_default().push(out.len());
        out.push((x, (shape.closest_point(&x) - x) * 2.0));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn v(x: Real, y: Real) -> Vector<2> {
        Vector::<2>::new(x, y)
    }

    /// Layer index and depth of a wall particle from its mirror vector.
    fn layer_of(m: &Vector<2>, dp: Real) -> (usize, Real) {
        let depth = 0.5 * m.norm();
        ((depth / dp - 0.5).round().max(0.0) as usize, depth)
    }

    fn min_pair_distance(p: &[(Vector<2>, Vector<2>)]) -> Real {
        let mut best = Real::INFINITY;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                best = best.min((p[i].0 - p[j].0).norm());
            }
        }
        best
    }

    fn foil(code: &str, chord: Real, alpha: Real) -> Naca4 {
        Naca4::new(code, chord, alpha, v(1.0, 0.0), 0.5).unwrap()
    }

    // --- circle -------------------------------------------------------------------------------

    #[test]
    fn circle_samples_lie_on_the_surface() {
        let c = Circle::new(v(0.3, -0.2), 0.025).unwrap();
        let spacing = c.radius / 10.0;
        let s = c.surface_samples(spacing);
        assert_eq!(s.len(), (TAU * 10.0).round() as usize);
        for (i, p) in s.iter().enumerate() {
            assert!(c.signed_distance(&p.point).abs() < 1e-12 * c.radius);
            assert!((p.normal.norm() - 1.0).abs() < 1e-12);
            let radial = (p.point - c.centre) / c.radius;
            assert!((radial - p.normal).norm() < 1e-12, "normal not radial");
            let expected_s = TAU * c.radius * i as Real / s.len() as Real;
            assert!((p.arc_length - expected_s).abs() < 1e-12);
            assert!(p.arc_length < TAU * c.radius);
        }
        let gap = (s[1].point - s[0].point).norm();
        assert!((gap - spacing).abs() < 0.02 * spacing);
        assert!((c.signed_distance(&c.centre) + c.radius).abs() < 1e-15);
        assert!((c.signed_distance(&v(0.3, -0.2 + 0.075)) - 0.05).abs() < 1e-12);
        assert!((c.closest_point(&v(0.4, -0.2)) - v(0.325, -0.2)).norm() < 1e-12);
        assert!((c.thickness() - 0.05).abs() < 1e-15);
        let (lo, hi) = c.bounds();
        assert!((lo - v(0.275, -0.225)).norm() < 1e-15 && (hi - v(0.325, -0.175)).norm() < 1e-15);
        assert_eq!(c.label(), "cylinder D=0.050 m");
        assert!(Circle::new(v(0.0, 0.0), 0.0).unwrap_err().contains("radius"));
    }

    #[test]
    fn circle_wall_layers_at_depth_with_uniform_spacing() {
        let c = Circle { centre: v(0.5, 0.2), radius: 0.025 };
        let dp = c.radius / 10.0;
        let layers = 4;
        let p = body_particles(&c, dp, layers);
        let mut by_layer: Vec<Vec<Vector<2>>> = vec![Vec::new(); layers];
        for (x, m) in &p {
            let (k, depth) = layer_of(m, dp);
            assert!(k < layers, "particle deeper than the last layer");
            assert!((depth - (k as Real + 0.5) * dp).abs() < 1e-9, "layer {k} depth {depth}");
            assert!((c.signed_distance(x) + depth).abs() < 1e-9);
            let r = (x - c.centre).normalize();
            assert!(m.normalize().dot(&r) > 1.0 - 1e-12, "mirror not radial outwards");
            by_layer[k].push(*x);
        }
        for (k, pts) in by_layer.iter().enumerate() {
            let radius = c.radius - (k as Real + 0.5) * dp;
            let expected = (TAU * radius / dp).round() as usize;
            assert!(
                pts.len().abs_diff(expected) <= 1,
                "layer {k}: {} particles, {expected} expected",
                pts.len()
            );
            let mut angles: Vec<Real> =
                pts.iter().map(|x| (x.y - c.centre.y).atan2(x.x - c.centre.x)).collect();
            angles.sort_by(|a, b| a.partial_cmp(b).unwrap());
            for i in 0..angles.len() {
                let next = if i + 1 < angles.len() { angles[i + 1] } else { angles[0] + TAU };
                let gap = (next - angles[i]) * radius;
                assert!((gap - dp).abs() <= 0.1 * dp, "layer {k}: spacing {} dp", gap / dp);
            }
        }
    }

    #[test]
    fn circle_bins_are_compass_sectors() {
        let c = Circle { centre: v(1.0, 2.0), radius: 0.5 };
        let names = c.bin_names();
        assert_eq!(names, ["E", "NE", "N", "NW", "W", "SW", "S", "SE"]);
        let at = |deg: Real| {
            let a = deg.to_radians();
            names[c.bin_of(&(c.centre + v(a.cos(), a.sin()) * c.radius))].as_str()
        };
        assert_eq!(at(0.0), "E");
        assert_eq!(at(22.4), "E");
        assert_eq!(at(-22.4), "E");
        assert_eq!(at(22.6), "NE");
        assert_eq!(at(90.0), "N");
        assert_eq!(at(135.0), "NW");
        assert_eq!(at(180.0), "W");
        assert_eq!(at(-170.0), "W");
        assert_eq!(at(-135.0), "SW");
        assert_eq!(at(-90.0), "S");
        assert_eq!(at(-45.0), "SE");
        assert_eq!(at(-22.6), "SE");
    }

    // --- polygons -------------------------------------------------------------------------------

    #[test]
    fn polygon_distance_to_unit_square() {
        let ccw = [v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)];
        let cw: Vec<Vector<2>> = ccw.iter().rev().copied().collect();
        let cases = [
            (v(0.5, 0.5), -0.5, None),
            (v(0.25, 0.5), -0.25, Some(v(0.0, 0.5))),
            (v(0.5, 0.9), -0.1, Some(v(0.5, 1.0))),
            (v(2.0, 0.5), 1.0, Some(v(1.0, 0.5))),
            (v(2.0, 2.0), Real::sqrt(2.0), Some(v(1.0, 1.0))),
            (v(-0.3, -0.4), 0.5, Some(v(0.0, 0.0))),
            (v(0.5, -0.2), 0.2, Some(v(0.5, 0.0))),
            (v(1.0, 0.3), 0.0, Some(v(1.0, 0.3))),
            // On the level of a vertex (the half-open crossing rule must not count it twice).
            (v(-1.0, 1.0), 1.0, Some(v(0.0, 1.0))),
            (v(-1.0, 0.0), 1.0, Some(v(0.0, 0.0))),
        ];
        for poly in [&ccw[..], &cw[..]] {
            for (x, sd, cp) in &cases {
                let (d, q) = polygon_signed_distance(poly, x);
                assert!((d - sd).abs() < 1e-12, "x = {x:?}: {d} instead of {sd}");
                if let Some(cp) = cp {
                    assert!((q - cp).norm() < 1e-12, "x = {x:?}: closest {q:?}");
                }
                assert!(((q - x).norm() - d.abs()).abs() < 1e-12);
            }
        }
        // A non-convex L shape: the notch is outside.
        let l = [v(0.0, 0.0), v(2.0, 0.0), v(2.0, 1.0), v(1.0, 1.0), v(1.0, 2.0), v(0.0, 2.0)];
        assert!((polygon_signed_distance(&l, &v(1.5, 1.5)).0 - 0.5).abs() < 1e-12);
        assert!((polygon_signed_distance(&l, &v(0.5, 1.5)).0 + 0.5).abs() < 1e-12);
        assert!((polygon_signed_distance(&l, &v(1.5, 0.5)).0 + 0.5).abs() < 1e-12);
    }

    #[test]
    fn indexed_polygon_matches_brute_force() {
        let f = foil("2412", 0.2, 7.0);
        let poly = f.outline();
        let (lo, hi) = f.bounds();
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as Real / (1u64 << 53) as Real
        };
        for _ in 0..3000 {
            let x = v(lo.x - 0.05 + (hi.x - lo.x + 0.1) * rnd(), lo.y - 0.05 + (hi.y - lo.y + 0.1) * rnd());
            let (d0, q0) = polygon_signed_distance(poly, &x);
            let (d1, q1) = f.polygon.signed_distance(&x);
            assert_eq!(d0, d1, "x = {x:?}");
            assert!((q0 - q1).norm() <= 1e-15);
        }
        for x in poly {
            assert_eq!(f.signed_distance(x), 0.0);
        }
    }

    // --- NACA -------------------------------------------------------------------------------------

    #[test]
    fn naca0012_thickness_and_its_position() {
        let c = 0.203;
        let f = Naca4::new("0012", c, 0.0, v(0.0, 0.0), 0.0).unwrap();
        assert!((f.thickness() - 0.12 * c).abs() < 1e-15);
        // From the outline: symmetric, so thickness = max y - min y.
        let top = f.outline().iter().max_by(|a, b| a.y.partial_cmp(&b.y).unwrap()).unwrap();
        let bottom = f.outline().iter().min_by(|a, b| a.y.partial_cmp(&b.y).unwrap()).unwrap();
        let t = top.y - bottom.y;
        assert!((t / (0.12 * c) - 1.0).abs() < 1e-3, "max thickness {} c", t / c);
        assert!((top.x / c - 0.30).abs() < 0.01 && (bottom.x / c - 0.30).abs() < 0.01);
        // From the formula, finely.
        let (xmax, ymax) = (0..=100_000)
            .map(|i| i as Real / 100_000.0)
            .map(|x| (x, f.half_thickness(x)))
            .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        assert!((2.0 * ymax / 0.12 - 1.0).abs() < 1e-3, "2 y_t max = {}", 2.0 * ymax);
        assert!((xmax - 0.30).abs() < 0.005, "max thickness at x/c = {xmax}");
    }

    #[test]
    fn naca_trailing_edge_is_closed() {
        for code in ["0012", "2412", "4415"] {
            let f = Naca4::new(code, 1.0, 0.0, v(0.0, 0.0), 0.0).unwrap();
            let (up, low) = (f.surface_point(1.0, true), f.surface_point(1.0, false));
            assert!((up - low).norm() < 1e-12, "{code}: TE gap {}", (up - low).norm());
            assert!((up - v(1.0, 0.0)).norm() < 1e-12);
            assert!((f.outline()[0] - v(1.0, 0.0)).norm() < 1e-12);
            // Both sides start at the leading edge.
            assert!(f.surface_point(0.0, true).norm() < 1e-15 && f.surface_point(0.0, false).norm() < 1e-15);
        }
    }

    #[test]
    fn naca0012_area_matches_the_closed_te_coefficient() {
        let c = 0.203;
        let t = 0.12;
        let f = Naca4::new("0012", c, 5.0, v(1.0, 0.0), 0.5).unwrap();
        let area = 0.5 * twice_signed_area(f.outline());
        assert!(area > 0.0, "outline must be counter-clockwise");
        // Integral of 2 y_t / (t c) dx/c = 10 (0.2969 2/3 - 0.1260/2 - 0.3516/3 + 0.2843/4 - a4/5).
        let coeff =
            |a4: Real| 10.0 * (0.2969 * 2.0 / 3.0 - 0.1260 / 2.0 - 0.3516 / 3.0 + 0.2843 / 4.0 - a4 / 5.0);
        let closed = coeff(0.1036);
        assert!((closed - 0.68088).abs() < 1e-5);
        assert!((coeff(0.1015) - 0.6851).abs() < 1e-4);
        let ratio = area / (t * c * c);
        assert!((ratio / closed - 1.0).abs() < 1e-4, "area = {ratio} t c^2, {closed} expected");
        assert!((ratio / 0.6851 - 1.0).abs() < 0.01);
    }

    #[test]
    fn naca_pivot_and_rotation() {
        let c = 0.203;
        let f = foil("0012", c, 5.0);
        let a = 5.0_f64.to_radians();
        let le = v(1.0 - 0.5 * c * a.cos(), 0.5 * c * a.sin());
        let te = v(1.0 + 0.5 * c * a.cos(), -0.5 * c * a.sin());
        let nearest =
            |p: &Vector<2>| f.outline().iter().map(|q| (q - p).norm()).fold(Real::INFINITY, Real::min);
        assert!(nearest(&le) < 1e-9, "no outline vertex at the leading edge");
        assert!(nearest(&te) < 1e-9, "no outline vertex at the trailing edge");
        assert!((f.leading_edge() - le).norm() < 1e-12 && (f.trailing_edge() - te).norm() < 1e-12);
        // The outline vertex furthest upstream is the leading edge, the first vertex the trailing edge.
        assert!((f.outline()[0] - te).norm() < 1e-9);
        assert!((f.outline()[NACA_POINTS_PER_SIDE] - le).norm() < 1e-9);
        // Frames are inverse to each other.
        let x = v(0.93, 0.017);
        assert!((f.to_world(&f.to_foil_frame(&x)) - x).norm() < 1e-15);
        assert_eq!(f.label(), "NACA 0012 c=0.203 m, 5.0 deg");
        let (lo, hi) = f.bounds();
        assert!(f.outline().iter().all(|p| p.x >= lo.x && p.y >= lo.y && p.x <= hi.x && p.y <= hi.y));
        assert!((lo.x - le.x).abs() < 1e-4 && (hi.x - te.x).abs() < 1e-9);
    }

    #[test]
    fn naca_signed_distance() {
        let c = 0.203;
        let f = foil("0012", c, 5.0);
        let poly = f.outline();
        let area2 = twice_signed_area(poly);
        let n = poly.len();
        let centroid = (0..n)
            .map(|i| (poly[i] + poly[(i + 1) % n]) * poly[i].perp(&poly[(i + 1) % n]))
            .fold(Vector::<2>::zeros(), |a, b| a + b)
            / (3.0 * area2);
        assert!(f.signed_distance(&centroid) < -0.01 * c);
        for p in poly {
            assert!(f.signed_distance(p).abs() < 1e-12);
        }
        for s in f.surface_samples(c / 50.0) {
            assert!(f.signed_distance(&s.point).abs() < 1e-12 * c);
            let out = s.point + s.normal * 1e-3;
            let sd = f.signed_distance(&out);
            assert!(sd > 0.0, "1 mm outside at {:?}: {sd}", s.point);
            if f.to_foil_frame(&s.point).x > 0.05 * c && f.to_foil_frame(&s.point).x < 0.95 * c {
                assert!((sd - 1e-3).abs() < 1e-6, "1 mm outside: {sd}");
                assert!(f.signed_distance(&(s.point - s.normal * 1e-3)) < 0.0);
            }
        }
        // Far away and upstream.
        assert!((f.signed_distance(&(f.leading_edge() - v(1.0, 0.0))) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn naca_polygon_is_close_to_the_true_surface() {
        for code in ["0012", "0030", "2412"] {
            let f = Naca4::new(code, 1.0, 0.0, v(0.0, 0.0), 0.0).unwrap();
            let fine = f.foil_outline(10 * NACA_POINTS_PER_SIDE);
            let mut worst: Real = 0.0;
            for p in &fine {
                worst = worst.max(f.signed_distance(p).abs());
            }
            assert!(worst < 1e-5, "{code}: polygon off the surface by {worst} c");
        }
    }

    #[test]
    fn naca_surface_samples() {
        let c = 0.203;
        let f = foil("0012", c, 5.0);
        let spacing = c / 100.0;
        let s = f.surface_samples(spacing);
        let perimeter: Real = (0..f.outline().len())
            .map(|i| (f.outline()[(i + 1) % f.outline().len()] - f.outline()[i]).norm())
            .sum();
        assert_eq!(s.len(), (perimeter / spacing).round() as usize);
        let step = perimeter / s.len() as Real;
        for (i, p) in s.iter().enumerate() {
            assert!((p.arc_length - i as Real * step).abs() < 1e-12);
            assert!((p.normal.norm() - 1.0).abs() < 1e-12);
        }
        // Normal at the leading edge points upstream (rotated by the angle of attack).
        let le = s.iter().min_by(|a, b| {
            (a.point - f.leading_edge()).norm().total_cmp(&(b.point - f.leading_edge()).norm())
        });
        let le = le.unwrap();
        let a = 5.0_f64.to_radians();
        assert!(le.normal.dot(&v(-a.cos(), a.sin())) > 0.99);
        // Mid-chord upper normal is about "up" in the foil frame.
        let mid = s.iter().find(|p| {
            let xi = f.to_foil_frame(&p.point);
            xi.y > 0.0 && (xi.x / c - 0.5).abs() < 0.01
        });
        let n = mid.unwrap().normal;
        let n_foil = f.to_foil_frame(&(f.pivot + n)) - f.to_foil_frame(&f.pivot);
        assert!(n_foil.y > 0.99, "upper normal {n_foil:?}");
    }

    #[test]
    fn naca_wall_particles() {
        let c = 0.203;
        let dp = c / 40.0;
        for (code, alpha) in [("0012", 5.0), ("0012", 0.0), ("2412", -8.0)] {
            let f = foil(code, c, alpha);
            let layers = 4;
            let p = body_particles(&f, dp, layers);
            let mut per_layer = vec![0usize; layers + 1];
            for (x, m) in &p {
                let sd = f.signed_distance(x);
                assert!(sd < 0.0, "{code}: particle outside at {x:?}");
                let mid = x + m * 0.5;
                assert!(f.signed_distance(&mid).abs() < 1e-6 * c, "{code}: mirror midpoint off the surface");
                assert!((m.norm() * 0.5 + sd).abs() < 1e-12, "{code}: |m|/2 is not the depth");
                // Only the thin core of the trailing edge sits shallower than dp/4.
                if f.to_foil_frame(x).x < 0.85 * c {
                    assert!((m.norm() * 0.5 - dp / 2.0) > -0.25 * dp - 1e-12, "{code}: too shallow");
                }
                let (k, _) = layer_of(m, dp);
                per_layer[k.min(layers)] += 1;
            }
            assert!(min_pair_distance(&p) >= 0.6 * dp * (1.0 - 1e-12), "{code}: particles crowd");
            // The first layer follows the whole outline (about perimeter / dp particles).
            let expected = 2.03 * c / dp;
            assert!(per_layer[0] as Real > 0.85 * expected, "{code}: layer 0 has {}", per_layer[0]);
            assert!(per_layer[1] > 0, "{code}: no second layer");
            // The thin trailing edge is not bare: particles reach to within dp of its tip.
            let aft = p.iter().map(|(x, _)| f.to_foil_frame(x).x).fold(0.0, Real::max);
            assert!(aft > c - dp, "{code}: the last particle is at x/c = {}", aft / c);
        }
    }

    #[test]
    fn naca_bins_cover_the_surface() {
        let c = 0.203;
        for (code, alpha) in [("0012", 5.0), ("2412", -3.0)] {
            let f = foil(code, c, alpha);
            let names = f.bin_names();
            assert_eq!(names.len(), 10);
            assert_eq!(names[0], "upper leading edge");
            assert_eq!(names[9], "lower trailing edge");
            let mut seen = vec![0usize; names.len()];
            for s in f.surface_samples(c / 200.0) {
                let b = f.bin_of(&s.point);
                assert!(b < names.len());
                seen[b] += 1;
                let xi = f.to_foil_frame(&s.point);
                let side = if xi.y > f.camber_line(xi.x / c).0 * c + 1e-9 { "upper" } else { "lower" };
                if (xi.x / c - 0.5).abs() < 0.1 {
                    assert_eq!(names[b], format!("{side} mid"));
                }
            }
            assert!(seen.iter().all(|&n| n > 0), "{code}: empty bins {seen:?}");
        }
        let f = foil("0012", c, 0.0);
        let point = |xc: Real, upper: bool| f.to_world(&f.surface_point(xc, upper));
        assert_eq!(f.bin_names()[f.bin_of(&point(0.05, true))], "upper leading edge");
        assert_eq!(f.bin_names()[f.bin_of(&point(0.3, true))], "upper forward");
        assert_eq!(f.bin_names()[f.bin_of(&point(0.31, true))], "upper mid");
        assert_eq!(f.bin_names()[f.bin_of(&point(0.1, false))], "lower forward");
        assert_eq!(f.bin_names()[f.bin_of(&point(0.8, false))], "lower aft");
        assert_eq!(f.bin_names()[f.bin_of(&point(0.95, false))], "lower trailing edge");
    }

    #[test]
    fn naca_cambered_section() {
        let f = Naca4::new("2412", 1.0, 0.0, v(0.0, 0.0), 0.0).unwrap();
        // Maximum camber 0.02 c at 0.4 c; the camber line point is inside.
        let (yc, slope) = f.camber_line(0.4);
        assert!((yc - 0.02).abs() < 1e-15 && slope.abs() < 1e-15);
        assert!(f.signed_distance(&v(0.4, 0.02)) < -0.05);
        // Upper and lower are symmetric about the camber line: their midpoint (at equal parameter) is on it.
        let (up, low) = (f.surface_point(0.7, true), f.surface_point(0.7, false));
        assert!(((up + low) * 0.5 - v(0.7, f.camber_line(0.7).0)).norm() < 1e-15);
        assert!(twice_signed_area(f.outline()) > 0.0);
        assert!((f.thickness() - 0.12).abs() < 1e-15);
    }

    #[test]
    fn naca_constructor_errors_name_the_parameter() {
        let p = v(0.0, 0.0);
        let err = |code: &str, chord: Real, alpha: Real, frac: Real| {
            Naca4::new(code, chord, alpha, p, frac).unwrap_err()
        };
        let e = err("12", 0.2, 0.0, 0.5);
        assert!(e.contains("code") && e.contains("\"12\"") && e.contains("4 digits"), "{e}");
        let e = err("00a2", 0.2, 0.0, 0.5);
        assert!(e.contains("code") && e.contains("00a2"), "{e}");
        let e = err("00123", 0.2, 0.0, 0.5);
        assert!(e.contains("code"), "{e}");
        let e = err("0000", 0.2, 0.0, 0.5);
        assert!(e.contains("code") && e.contains("thickness"), "{e}");
        let e = err("2012", 0.2, 0.0, 0.5);
        assert!(e.contains("camber position"), "{e}");
        let e = err("0012", -1.0, 0.0, 0.5);
        assert!(e.contains("chord") && e.contains("-1") && e.contains("> 0"), "{e}");
        let e = err("0012", Real::NAN, 0.0, 0.5);
        assert!(e.contains("chord"), "{e}");
        let e = err("0012", 0.2, 45.0, 0.5);
        assert!(e.contains("angle_of_attack_deg") && e.contains("45"), "{e}");
        let e = err("0012", 0.2, -50.0, 0.5);
        assert!(e.contains("angle_of_attack_deg"), "{e}");
        let e = err("0012", 0.2, 0.0, 1.5);
        assert!(e.contains("pivot_chord_fraction") && e.contains("1.5") && e.contains("[0, 1]"), "{e}");
        let e = err("0012", 0.2, 0.0, -0.1);
        assert!(e.contains("pivot_chord_fraction"), "{e}");
        let e = Naca4::new("0012", 0.2, 0.0, v(Real::NAN, 0.0), 0.5).unwrap_err();
        assert!(e.contains("pivot"), "{e}");
        assert!(Naca4::new("0412", 0.2, 44.9, p, 0.0).is_ok());
        assert!(Naca4::new("0012", 0.2, 0.0, p, 1.0).is_ok());
    }

    #[test]
    fn body_particles_of_nothing() {
        let c = Circle { centre: v(0.0, 0.0), radius: 1.0 };
        assert!(body_particles(&c, 0.1, 0).is_empty());
        // A body thinner than the first layer has no particles at depth dp/2.
        let c = Circle { centre: v(0.0, 0.0), radius: 0.02 };
        assert!(body_particles(&c, 0.1, 2).is_empty());
    }
}
