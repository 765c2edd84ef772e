//! Periodic axes of the domain: which axes wrap, where the period starts and how long it is.
//!
//! One value of [`Periodicity`] is shared by the neighbour search (wrapped cell stencils), the
//! physics (minimum-image pair vectors) and the solver (positions folded back into the period),
//! so the three can never disagree about the domain.

use crate::{Real, Vector};

/// Periodicity of each axis. On a periodic axis `d` a particle at `x` is the same as one at
/// `x + k * length[d]` for every integer `k`; positions are kept in
/// `[origin[d], origin[d] + length[d])` by [`Periodicity::wrap`], and pair vectors are taken to
/// the nearest image by [`Periodicity::minimum_image`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periodicity<const D: usize> {
    /// Start of the period on each axis, m (ignored on non-periodic axes).
    pub origin: [Real; D],
    /// Period length on each axis, m, or `None` where the axis does not wrap.
    pub length: [Option<Real>; D],
}

impl<const D: usize> Default for Periodicity<D> {
    fn default() -> Self {
        Self::none()
    }
}

impl<const D: usize> Periodicity<D> {
    /// No periodic axis.
    pub const fn none() -> Self {
        Self { origin: [0.0; D], length: [None; D] }
    }

    /// Makes axis `axis` periodic over `[origin, origin + length)`. The length is checked by
    /// [`Periodicity::validate`].
    pub fn with_axis(mut self, axis: usize, origin: Real, length: Real) -> Self {
        self.origin[axis] = origin;
        self.length[axis] = Some(length);
        self
    }

    /// Whether any axis is periodic.
    #[inline]
    pub fn is_periodic(&self) -> bool {
        self.length.iter().any(Option::is_some)
    }

    /// Whether axis `axis` is periodic.
    #[inline]
    pub fn is_axis_periodic(&self, axis: usize) -> bool {
        self.length[axis].is_some()
    }

    /// Checks that every period is positive and finite and every origin finite; the message
    /// names the axis and the value.
    pub fn validate(&self) -> Result<(), String> {
        for d in 0..D {
            if let Some(l) = self.length[d] {
                if !(l.is_finite() && l > 0.0) {
                    return Err(format!("period of axis {d} is {l} m; it must be finite and > 0"));
                }
                if !self.origin[d].is_finite() {
                    return Err(format!(
                        "period origin of axis {d} is {}; it must be finite",
                        self.origin[d]
                    ));
                }
            }
        }
        Ok(())
    }

    /// The nearest image of the pair vector `r = x_i - x_j` (m): on every periodic axis the
    /// component is shifted by a whole number of periods into `[-L/2, L/2]`. For positions
    /// inside one period (or a little outside, as between two folds) a single shift suffices.
    #[inline(always)]
    pub fn minimum_image(&self, mut r: Vector<D>) -> Vector<D> {
        for d in 0..D {
            if let Some(l) = self.length[d] {
                let half = 0.5 * l;
                if r[d] > half {
                    r[d] -= l;
                    if r[d] > half {
                        r[d] -= l * ((r[d] + half) / l).floor();
                    }
                } else if r[d] < -half {
                    r[d] += l;
                    if r[d] < -half {
                        r[d] -= l * ((r[d] + half) / l).floor();
                    }
                }
            }
        }
        r
    }

    /// `x` folded into the period on every periodic axis, m.
    #[inline]
    pub fn wrap(&self, mut x: Vector<D>) -> Vector<D> {
        for d in 0..D {
            if let Some(l) = self.length[d] {
                let o = self.origin[d];
                if x[d] < o || x[d] >= o + l {
                    let mut y = o + (x[d] - o).rem_euclid(l);
                    // rem_euclid can round up to exactly l for tiny negative offsets.
                    if y >= o + l {
                        y = o;
                    }
                    x[d] = y;
                }
            }
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_image_takes_the_nearest_copy() {
        let p = Periodicity::<2>::none().with_axis(0, -1.0, 2.0);
        let r = p.minimum_image(Vector::<2>::new(1.9, 5.0));
        assert!((r[0] - (-0.1)).abs() < 1e-12 && r[1] == 5.0);
        let r = p.minimum_image(Vector::<2>::new(-1.5, 0.0));
        assert!((r[0] - 0.5).abs() < 1e-12);
        let r = p.minimum_image(Vector::<2>::new(7.3, 0.0));
        assert!((r[0] - (-0.7)).abs() < 1e-12, "{r:?}");
        let r = p.minimum_image(Vector::<2>::new(0.3, 0.0));
        assert_eq!(r[0], 0.3);
    }

    #[test]
    fn wrap_folds_into_the_period() {
        let p = Periodicity::<3>::none().with_axis(2, 0.0, 1.0);
        let x = p.wrap(Vector::<3>::new(5.0, -3.0, 1.25));
        assert_eq!((x[0], x[1]), (5.0, -3.0));
        assert!((x[2] - 0.25).abs() < 1e-12);
        let x = p.wrap(Vector::<3>::new(0.0, 0.0, -1e-18));
        assert!(x[2] >= 0.0 && x[2] < 1.0);
        assert_eq!(p.wrap(Vector::<3>::new(0.0, 0.0, 1.0))[2], 0.0);
    }

    #[test]
    fn validate_names_the_axis() {
        let p = Periodicity::<2>::none().with_axis(1, 0.0, -1.0);
        assert!(p.validate().unwrap_err().contains("axis 1"));
        assert!(Periodicity::<2>::none().validate().is_ok());
    }
}
