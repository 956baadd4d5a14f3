//! Construction errors of the shapes; every variant names the offending field (or point) and says why it was rejected; the checks shared by the shapes built from point lists.

use crate::math::Vec2;

/// Why a shape constructor rejected its input. Each message names the field and the reason.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ShapeError {
    /// A length that must be strictly positive is zero or negative.
    #[error("{field}: must be > 0, got {value}")]
    NotPositive {
        /// The offending field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A value that must be zero or positive is negative.
    #[error("{field}: must be >= 0, got {value}")]
    Negative {
        /// The offending field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A scalar input is NaN or infinite.
    #[error("{field}: must be finite, got {value}")]
    NotFinite {
        /// The offending field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A scalar input exceeds the largest value the geometry allows.
    #[error("{field}: must be < {max}, got {value}")]
    TooLarge {
        /// The offending field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The (exclusive) upper bound, in the field's unit.
        max: f64,
    },
    /// A point of a point list has a NaN or infinite coordinate.
    #[error("{field}[{index}]: coordinates must be finite")]
    NotFinitePoint {
        /// The offending list.
        field: &'static str,
        /// Index of the offending point.
        index: usize,
    },
    /// A point list is too short.
    #[error("{field}: needs at least {needed} points, got {got}")]
    TooFewPoints {
        /// The offending list.
        field: &'static str,
        /// The minimum number of points.
        needed: usize,
        /// The number given.
        got: usize,
    },
    /// Two lists that must have one entry per vertex differ in length.
    #[error("{field}: needs one entry per vertex ({expected}), got {got}")]
    LengthMismatch {
        /// The offending list.
        field: &'static str,
        /// The expected length.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A point coincides with the next one (the last point's next one is the first).
    #[error("{field}[{index}]: repeats the next point (consecutive points must differ)")]
    RepeatedPoint {
        /// The offending list.
        field: &'static str,
        /// Index of the first of the two coinciding points.
        index: usize,
    },
    /// The points are given clockwise (negative signed area).
    #[error(
        "{field}: points are in clockwise order (signed area < 0); give them counter-clockwise"
    )]
    Clockwise {
        /// The offending list.
        field: &'static str,
    },
    /// A polygon vertex is not a strict left turn (reflex or collinear).
    #[error("{field}[{vertex}]: the polygon is not strictly convex at this vertex (no left turn)")]
    NonConvex {
        /// The offending list.
        field: &'static str,
        /// Index of the offending vertex.
        vertex: usize,
    },
    /// The interpolating spline's curvature becomes negative (or its tangent vanishes) in a span.
    #[error(
        "{field}: the spline's curvature becomes negative in span {span} (from point {span} to the next); the curve is not convex"
    )]
    NegativeCurvature {
        /// The offending list.
        field: &'static str,
        /// Index of the span (it starts at the point with this index).
        span: usize,
    },
    /// The boundary turns by more than one full turn: it winds around more than once.
    #[error(
        "{field}: the boundary turns by {turning_rad} rad instead of 2π; it is self-intersecting"
    )]
    SelfIntersecting {
        /// The offending list.
        field: &'static str,
        /// The total turning of the tangent (rad).
        turning_rad: f64,
    },
    /// The points' convex hull has fewer than three vertices: they lie on one line (or
    /// coincide), enclosing no area.
    #[error("{field}: the points lie on one line; their hull encloses no area")]
    Collinear {
        /// The offending list.
        field: &'static str,
    },
    /// A fillet radius is negative or not finite.
    #[error("{field}[{vertex}]: must be finite and >= 0, got {value}")]
    InvalidFillet {
        /// The offending list.
        field: &'static str,
        /// Index of the vertex.
        vertex: usize,
        /// The value given.
        value: f64,
    },
    /// A fillet does not fit on the edges adjacent to its vertex.
    #[error(
        "fillet_radii_m[{vertex}]: {fillet_radius_m} m does not fit on the adjacent edges, must be < {max_m} m"
    )]
    FilletTooLarge {
        /// Index of the vertex.
        vertex: usize,
        /// The fillet radius given (m).
        fillet_radius_m: f64,
        /// The largest fillet radius that fits, given the neighbouring fillets (m, exclusive).
        max_m: f64,
    },
    /// The superellipse exponent is below 2 (the curve would not be smooth and convex).
    #[error("exponent: must be >= 2, got {got}")]
    ExponentTooSmall {
        /// The exponent given.
        got: f64,
    },
    /// The highest harmonic of a random convex shape is outside `2..=max`.
    #[error("harmonics: must be 2 to {max}, got {got}")]
    HarmonicsOutOfRange {
        /// The number given.
        got: usize,
        /// The largest accepted.
        max: usize,
    },
}

/// Checks a closed point list `field`: at least `needed` points, every coordinate finite.
///
/// # Errors
/// [`ShapeError::TooFewPoints`], then [`ShapeError::NotFinitePoint`] naming the first bad point.
pub(crate) fn check_point_list(
    field: &'static str,
    points: &[Vec2],
    needed: usize,
) -> Result<(), ShapeError> {
    if points.len() < needed {
        return Err(ShapeError::TooFewPoints {
            field,
            needed,
            got: points.len(),
        });
    }
    match points.iter().position(|p| !p.is_finite()) {
        Some(index) => Err(ShapeError::NotFinitePoint { field, index }),
        None => Ok(()),
    }
}

/// Checks that the closed point list `field` runs counter-clockwise (signed area >= 0).
///
/// # Errors
/// [`ShapeError::Clockwise`].
pub(crate) fn check_counter_clockwise(
    field: &'static str,
    points: &[Vec2],
) -> Result<(), ShapeError> {
    let n = points.len();
    let at = |i: usize| points.get(i % n).copied().unwrap_or(Vec2::ZERO);
    let twice_area: f64 = (0..n).map(|i| at(i).cross(at(i + 1))).sum();
    if twice_area < 0.0 {
        Err(ShapeError::Clockwise { field })
    } else {
        Ok(())
    }
}
