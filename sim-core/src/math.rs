//! Planar vectors and angle helpers; every transcendental goes through `libm` so results are bit-identical on every target.

use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// π, re-exported so call sites do not mix `core::f64::consts` and local names.
pub const PI: f64 = core::f64::consts::PI;

/// A vector (or point) in the plane, components in metres unless the name says otherwise.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec2 {
    /// First component.
    pub x: f64,
    /// Second component.
    pub y: f64,
}

impl Vec2 {
    /// The zero vector.
    pub const ZERO: Self = Self { x: 0.0, y: 0.0 };

    /// Creates a vector from its components.
    #[inline]
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// The unit vector at `angle_rad` from the x axis, counter-clockwise.
    #[inline]
    pub fn from_angle(angle_rad: f64) -> Self {
        let (s, c) = sin_cos(angle_rad);
        Self { x: c, y: s }
    }

    /// Dot product.
    #[inline]
    pub fn dot(self, other: Self) -> f64 {
        self.x * other.x + self.y * other.y
    }

    /// The scalar cross product `self × other` (z component of the 3-D cross product).
    #[inline]
    pub fn cross(self, other: Self) -> f64 {
        self.x * other.y - self.y * other.x
    }

    /// The vector rotated by +90°: `[-y, x]`. For a unit normal `n`, `n.perp()` is the paper's `t`.
    #[inline]
    pub fn perp(self) -> Self {
        Self {
            x: -self.y,
            y: self.x,
        }
    }

    /// The paper's hat operator (after eq. 5): for `p = [a, b]`, `p̂ = [b, -a]`.
    #[inline]
    pub fn hat(self) -> Self {
        Self {
            x: self.y,
            y: -self.x,
        }
    }

    /// Euclidean norm.
    #[inline]
    pub fn norm(self) -> f64 {
        libm::sqrt(self.x * self.x + self.y * self.y)
    }

    /// Squared Euclidean norm.
    #[inline]
    pub fn norm_squared(self) -> f64 {
        self.x * self.x + self.y * self.y
    }

    /// The angle of the vector from the x axis in (-π, π].
    #[inline]
    pub fn angle(self) -> f64 {
        crate::inline_libm::atan2(self.y, self.x)
    }

    /// The vector rotated counter-clockwise by the angle whose sine and cosine are given.
    #[inline]
    pub fn rotated_sc(self, sin: f64, cos: f64) -> Self {
        Self {
            x: cos * self.x - sin * self.y,
            y: sin * self.x + cos * self.y,
        }
    }

    /// The vector rotated counter-clockwise by `angle_rad`.
    #[inline]
    pub fn rotated(self, angle_rad: f64) -> Self {
        let (s, c) = sin_cos(angle_rad);
        self.rotated_sc(s, c)
    }

    /// Whether both components are finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl Add for Vec2 {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self {
            x: self.x + o.x,
            y: self.y + o.y,
        }
    }
}

impl AddAssign for Vec2 {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.x += o.x;
        self.y += o.y;
    }
}

impl Sub for Vec2 {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self {
            x: self.x - o.x,
            y: self.y - o.y,
        }
    }
}

impl SubAssign for Vec2 {
    #[inline]
    fn sub_assign(&mut self, o: Self) {
        self.x -= o.x;
        self.y -= o.y;
    }
}

impl Neg for Vec2 {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self {
            x: -self.x,
            y: -self.y,
        }
    }
}

impl Mul<f64> for Vec2 {
    type Output = Self;
    #[inline]
    fn mul(self, k: f64) -> Self {
        Self {
            x: self.x * k,
            y: self.y * k,
        }
    }
}

impl Mul<Vec2> for f64 {
    type Output = Vec2;
    #[inline]
    fn mul(self, v: Vec2) -> Vec2 {
        Vec2 {
            x: self * v.x,
            y: self * v.y,
        }
    }
}

impl Div<f64> for Vec2 {
    type Output = Self;
    #[inline]
    fn div(self, k: f64) -> Self {
        Self {
            x: self.x / k,
            y: self.y / k,
        }
    }
}

/// `(sin θ, cos θ)`, bit for bit `libm::sincos` (so bit-identical on every target), inlined
/// for the step's angles (`crate::inline_libm`).
#[inline]
pub fn sin_cos(angle_rad: f64) -> (f64, f64) {
    crate::inline_libm::sincos(angle_rad)
}

/// Wraps an angle to (-π, π].
#[inline]
pub fn wrap_angle(angle_rad: f64) -> f64 {
    // Already wrapped (the common case: contact angles stay well inside): no division.
    if angle_rad > -PI && angle_rad <= PI {
        return angle_rad;
    }
    let wrapped = angle_rad - 2.0 * PI * libm::floor((angle_rad + PI) / (2.0 * PI));
    if wrapped <= -PI {
        wrapped + 2.0 * PI
    } else {
        wrapped
    }
}

/// Degrees to radians (for the edges of the API only).
#[inline]
pub fn deg_to_rad(deg: f64) -> f64 {
    deg * (PI / 180.0)
}

/// Radians to degrees (for the edges of the API only).
#[inline]
pub fn rad_to_deg(rad: f64) -> f64 {
    rad * (180.0 / PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hat_is_the_papers_outer_product() {
        // p̂ᵀk = k × p for the paper's definition p̂ = [b, -a].
        let p = Vec2::new(0.3, -1.2);
        let k = Vec2::new(2.0, 0.7);
        assert!((p.hat().dot(k) - k.cross(p)).abs() < 1e-15);
    }

    #[test]
    fn wrap_angle_stays_in_half_open_interval() {
        for i in -50..=50 {
            let a = f64::from(i) * 0.37;
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} -> {w}");
            assert!((sin_cos(w).0 - sin_cos(a).0).abs() < 1e-12);
            assert!((sin_cos(w).1 - sin_cos(a).1).abs() < 1e-12);
        }
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
    }

    #[test]
    fn rotation_preserves_norm_and_composes() {
        let v = Vec2::new(0.2, 0.5);
        let r = v.rotated(0.4).rotated(0.3);
        let direct = v.rotated(0.7);
        assert!((r - direct).norm() < 1e-15);
        assert!((r.norm() - v.norm()).abs() < 1e-15);
        assert!((Vec2::new(1.0, 0.0).perp() - Vec2::new(0.0, 1.0)).norm() == 0.0);
    }
}
