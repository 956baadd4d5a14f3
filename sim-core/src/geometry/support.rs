//! Shared numerics of the shapes: parameter reduction, 16-point Gauss–Legendre arc-length tables and the safeguarded-Newton closest point of smooth parametric curves; no allocation after construction.

use super::{BoundaryPoint, ClosestPoint};
use crate::math::Vec2;

/// Positive nodes and weights of the 16-point Gauss–Legendre rule on `[-1, 1]` (the rule is
/// symmetric).
const GL16: [(f64, f64); 8] = [
    (0.989_400_934_991_649_9, 0.027_152_459_411_754_096),
    (0.944_575_023_073_232_6, 0.062_253_523_938_647_894),
    (0.865_631_202_387_831_8, 0.095_158_511_682_492_79),
    (0.755_404_408_355_003, 0.124_628_971_255_533_88),
    (0.617_876_244_402_643_8, 0.149_595_988_816_576_74),
    (0.458_016_777_657_227_37, 0.169_156_519_395_002_54),
    (0.281_603_550_779_258_9, 0.182_603_415_044_923_58),
    (0.095_012_509_837_637_44, 0.189_450_610_455_068_5),
];

/// Reduces `param` into `[0, period)`. Non-finite input gives NaN (never a panic downstream).
#[inline]
pub(crate) fn reduce(param: f64, period: f64) -> f64 {
    if (0.0..period).contains(&param) {
        return param;
    }
    let mut r = libm::fmod(param, period);
    if r < 0.0 {
        r += period;
    }
    if r >= period { 0.0 } else { r }
}

/// Cumulative arc length over the whole real line: `floor(param / period)` full turns plus the
/// arc length of the remainder, so that `arc_length(period) == perimeter` exactly.
#[inline]
pub(crate) fn unwrap_arc_length(
    param: f64,
    period: f64,
    perimeter_m: f64,
    within: impl Fn(f64) -> f64,
) -> f64 {
    // Within the first turn (closest-point parameters always are): no division.
    if (0.0..period).contains(&param) {
        return within(param);
    }
    if !param.is_finite() {
        return f64::NAN;
    }
    let turns = libm::floor(param / period);
    let mut rem = param - turns * period;
    let mut turns = turns;
    if rem >= period {
        rem -= period;
        turns += 1.0;
    }
    if rem < 0.0 {
        rem = 0.0;
    }
    if turns == 0.0 {
        within(rem)
    } else {
        turns * perimeter_m + within(rem)
    }
}

/// Index `j` of the interval `[breaks[j], breaks[j + 1])` holding `u`, clamped to valid
/// intervals (`breaks.len() >= 2`); NaN maps to interval 0.
#[inline]
pub(crate) fn interval_index(breaks: &[f64], u: f64) -> usize {
    let j = breaks.partition_point(|&b| b <= u).saturating_sub(1);
    j.min(breaks.len().saturating_sub(2))
}

/// 16-point Gauss–Legendre quadrature of `f` over `[a, b]`.
#[inline]
pub(crate) fn gauss_legendre_16(a: f64, b: f64, f: &impl Fn(f64) -> f64) -> f64 {
    let mid = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let mut sum = 0.0;
    for &(x, w) in &GL16 {
        sum += w * (f(mid - half * x) + f(mid + half * x));
    }
    sum * half
}

/// The 16 nodes and weights of the Gauss–Legendre rule on `[a, b]`, in increasing order.
pub(crate) fn gauss_legendre_16_nodes(a: f64, b: f64) -> [(f64, f64); 16] {
    let mid = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let mut nodes = [(0.0, 0.0); 16];
    for (k, &(x, w)) in GL16.iter().enumerate() {
        nodes[7 - k] = (mid - half * x, w * half);
        nodes[8 + k] = (mid + half * x, w * half);
    }
    nodes
}

/// A cumulative arc-length table: `cum_m[j]` is the arc length from parameter 0 to
/// `breaks[j]`; between breaks one 16-point Gauss–Legendre rule finishes the integral.
/// Invariant: `breaks` strictly increasing from 0 to the period, `cum_m.len() == breaks.len()`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ArcTable {
    breaks: Vec<f64>,
    cum_m: Vec<f64>,
}

/// Relative tolerance of one accepted interval of the arc-length table.
const ARC_TOL: f64 = 2e-15;
/// Largest bisection depth of one initial interval.
const ARC_MAX_DEPTH: u32 = 40;
/// Largest number of intervals of a table (a guard; smooth curves need far fewer).
const ARC_MAX_INTERVALS: usize = 1 << 16;

impl ArcTable {
    /// Builds the table for the speed `|c'(u)|`, starting from the strictly increasing
    /// `initial` breaks (first 0, last the period) and bisecting each interval until one
    /// 16-point rule agrees with two half rules to `ARC_TOL` relative.
    pub(crate) fn new(initial: &[f64], speed: &impl Fn(f64) -> f64) -> Self {
        let mut breaks = Vec::with_capacity(initial.len() * 2);
        let mut cum_m = Vec::with_capacity(initial.len() * 2);
        breaks.push(initial.first().copied().unwrap_or(0.0));
        cum_m.push(0.0);
        for w in initial.windows(2) {
            let whole = gauss_legendre_16(w[0], w[1], speed);
            Self::refine(w[0], w[1], whole, 0, speed, &mut breaks, &mut cum_m);
        }
        Self { breaks, cum_m }
    }

    fn refine(
        a: f64,
        b: f64,
        whole: f64,
        depth: u32,
        speed: &impl Fn(f64) -> f64,
        breaks: &mut Vec<f64>,
        cum_m: &mut Vec<f64>,
    ) {
        let m = 0.5 * (a + b);
        let left = gauss_legendre_16(a, m, speed);
        let right = gauss_legendre_16(m, b, speed);
        let halves = left + right;
        let converged = (whole - halves).abs() <= ARC_TOL * halves.abs();
        if converged || depth >= ARC_MAX_DEPTH || breaks.len() >= ARC_MAX_INTERVALS || m <= a {
            let last = cum_m.last().copied().unwrap_or(0.0);
            breaks.push(b);
            cum_m.push(last + halves);
        } else {
            Self::refine(a, m, left, depth + 1, speed, breaks, cum_m);
            Self::refine(m, b, right, depth + 1, speed, breaks, cum_m);
        }
    }

    /// The breaks of the table, from 0 to the period.
    pub(crate) fn breaks(&self) -> &[f64] {
        &self.breaks
    }

    /// Total length (m).
    pub(crate) fn total_m(&self) -> f64 {
        self.cum_m.last().copied().unwrap_or(0.0)
    }

    /// Arc length from 0 to `u` in `[0, period)`.
    pub(crate) fn at(&self, u: f64, speed: &impl Fn(f64) -> f64) -> f64 {
        let j = interval_index(&self.breaks, u);
        let (Some(&b), Some(&c)) = (self.breaks.get(j), self.cum_m.get(j)) else {
            return f64::NAN;
        };
        if u == b {
            c
        } else {
            c + gauss_legendre_16(b, u, speed)
        }
    }
}

/// A smooth, regular, closed parametric curve: point and first two derivatives at a reduced
/// parameter.
pub(crate) trait SmoothParam {
    /// The parameter period.
    fn period(&self) -> f64;
    /// `(c(u), c'(u), c''(u))` for `u` in `[0, period)`.
    fn derivs(&self, u: f64) -> (Vec2, Vec2, Vec2);
    /// The speed `|c'(u)|` for `u` in `[0, period)`, the integrand of the arc length; curves
    /// with a cheaper closed form override it.
    fn speed(&self, u: f64) -> f64 {
        self.derivs(u).1.norm()
    }
}

/// The arc-length table of `curve` from `intervals` equal initial parameter intervals.
pub(crate) fn uniform_arc_table(curve: &impl SmoothParam, intervals: usize) -> ArcTable {
    let period = curve.period();
    let breaks: Vec<f64> = (0..=intervals)
        .map(|i| period * (i as f64) / (intervals as f64))
        .collect();
    ArcTable::new(&breaks, &|t| curve.speed(t))
}

/// Implements [`ConvexShape`](super::ConvexShape) for a shape built on a smooth parametric
/// curve, from its fields `curve` (a [`SmoothParam`]), `arc` (the curve's [`ArcTable`]) and
/// `samples` (the coarse [`Samples`] of the global search): the curve's parameter, its
/// arc-length table, and the safeguarded-Newton closest point ([`closest_smooth`]).
/// `|s| radius` gives the bounding radius of the shape `s`.
macro_rules! smooth_convex_shape {
    ($shape:ty, |$s:ident| $radius:expr) => {
        const _: () = {
            use $crate::geometry::support::{
                SmoothParam, boundary_from, closest_smooth, reduce, unwrap_arc_length,
            };
            use $crate::geometry::{BoundaryPoint, ClosestPoint, ConvexShape};
            use $crate::math::Vec2;

            impl ConvexShape for $shape {
                fn period(&self) -> f64 {
                    self.curve.period()
                }

                fn eval(&self, param: f64) -> BoundaryPoint {
                    let (p, d1, d2) = self.curve.derivs(reduce(param, self.curve.period()));
                    boundary_from(p, d1, d2)
                }

                fn arc_length(&self, param: f64) -> f64 {
                    let within = |t| self.arc.at(t, &|u| self.curve.speed(u));
                    unwrap_arc_length(param, self.curve.period(), self.perimeter_m(), within)
                }

                fn perimeter_m(&self) -> f64 {
                    self.arc.total_m()
                }

                fn closest_point(&self, query: Vec2, hint: Option<f64>) -> ClosestPoint {
                    closest_smooth(&self.curve, &self.samples, query, hint)
                }

                fn bounding_radius_m(&self) -> f64 {
                    let $s = self;
                    $radius
                }

                fn area_moments(&self) -> $crate::geometry::AreaMoments {
                    let mut sums = $crate::geometry::moments::GreenSums::default();
                    for w in self.arc.breaks().windows(2) {
                        sums.add(w[0], w[1], 1, &|u| {
                            let (c, d1, _) = self.curve.derivs(u);
                            (c, d1)
                        });
                    }
                    sums.finish()
                }
            }
        };
    };
}
pub(crate) use smooth_convex_shape;

/// The boundary geometry from the point and its first two parameter derivatives.
#[inline]
pub(crate) fn boundary_from(point: Vec2, d1: Vec2, d2: Vec2) -> BoundaryPoint {
    let speed = d1.norm();
    let tangent = d1 / speed;
    let curvature = d1.cross(d2) / (speed * speed * speed);
    BoundaryPoint {
        point,
        tangent,
        inward_normal: tangent.perp(),
        // Convexity is validated at construction; clamp rounding-level negatives.
        curvature_per_m: if curvature > 0.0 { curvature } else { 0.0 },
    }
}

/// `(f, f')` of `f(u) = (c(u) − q)·c'(u)`, half the derivative of the squared distance.
#[inline]
fn foot_residual(curve: &impl SmoothParam, u: f64, query: Vec2) -> (f64, f64) {
    let (c, d1, d2) = curve.derivs(reduce(u, curve.period()));
    let r = c - query;
    (r.dot(d1), d1.dot(d1) + r.dot(d2))
}

/// Plain Newton from `u0` on the foot-point residual, with a step bound; `None` when it does not
/// converge cleanly.
fn newton_from(curve: &impl SmoothParam, u0: f64, query: Vec2) -> Option<f64> {
    let period = curve.period();
    let mut u = u0;
    for _ in 0..40 {
        let (f, fp) = foot_residual(curve, u, query);
        if fp.is_nan() || fp <= 0.0 || !f.is_finite() {
            return None;
        }
        let step = f / fp;
        if step.abs() > period / 16.0 {
            return None;
        }
        u -= step;
        if step.abs() <= 1e-9 * period {
            // Quadratic convergence: one more step reaches rounding level.
            let (f, fp) = foot_residual(curve, u, query);
            if fp > 0.0 && (f / fp).abs() <= 1e-9 * period {
                u -= f / fp;
            }
            return Some(u);
        }
    }
    None
}

/// Safeguarded Newton (Newton inside a bisection bracket) for the root of the residual in
/// `[lo, hi]`, where the residual is ≤ 0 at `lo` and ≥ 0 at `hi`.
fn bracketed_newton(
    curve: &impl SmoothParam,
    mut lo: f64,
    mut hi: f64,
    start: f64,
    q: Vec2,
) -> f64 {
    let period = curve.period();
    let mut u = start.clamp(lo, hi);
    let (mut f, mut fp) = foot_residual(curve, u, q);
    for _ in 0..100 {
        if f == 0.0 {
            return u;
        }
        if f < 0.0 {
            lo = u;
        } else {
            hi = u;
        }
        let newton = u - f / fp;
        let is_newton = fp > 0.0 && newton > lo && newton < hi;
        let next = if is_newton { newton } else { 0.5 * (lo + hi) };
        let step = (next - u).abs();
        u = next;
        (f, fp) = foot_residual(curve, u, q);
        if is_newton && step <= 1e-9 * period {
            // Quadratic convergence: one more step reaches rounding level.
            let polish = u - f / fp;
            if fp > 0.0 && polish >= lo && polish <= hi {
                u = polish;
            }
            break;
        }
        if hi - lo <= 1e-16 * period {
            break;
        }
    }
    u
}

/// Refines the coarse sample at `u_mid` (neighbours `u_lo < u_mid < u_hi`, unwrapped) into a
/// local minimiser of the distance.
fn refine_local(curve: &impl SmoothParam, u_lo: f64, u_mid: f64, u_hi: f64, q: Vec2) -> f64 {
    let mut lo = u_lo;
    let mut hi = u_hi;
    let width = u_hi - u_lo;
    // Widen until the residual changes sign (it does within one step for fine samples).
    for _ in 0..4 {
        if foot_residual(curve, lo, q).0 <= 0.0 {
            break;
        }
        lo -= width;
    }
    for _ in 0..4 {
        if foot_residual(curve, hi, q).0 >= 0.0 {
            break;
        }
        hi += width;
    }
    if foot_residual(curve, lo, q).0 > 0.0 || foot_residual(curve, hi, q).0 < 0.0 {
        return u_mid;
    }
    bracketed_newton(curve, lo, hi, u_mid, q)
}

/// The parameters of sample `i` and of its two neighbours, unwrapped around it
/// (`u_lo < u_mid < u_hi`): the neighbour before sample 0 is the last sample one period back,
/// the one after the last sample is the period itself (sample 0 one period on).
fn neighbourhood(samples: &[(f64, Vec2)], i: usize, period: f64) -> (f64, f64, f64) {
    let n = samples.len();
    let u_mid = samples.get(i).map_or(0.0, |s| s.0);
    let u_lo = if i == 0 {
        samples.get(n - 1).map_or(0.0, |s| s.0) - period
    } else {
        samples.get(i - 1).map_or(0.0, |s| s.0)
    };
    let u_hi = if i + 1 == n {
        period
    } else {
        samples.get(i + 1).map_or(period, |s| s.0)
    };
    (u_lo, u_mid, u_hi)
}

/// How many local minima of the sampled distance the global search refines.
const GLOBAL_CANDIDATES: usize = 3;

/// Global search: scan the coarse samples (sorted by parameter in `[0, period)`), refine the
/// best few local minima of the sampled distance and return the nearest.
///
/// `gap_m` bounds the distance from any boundary point to its nearest sample; a candidate whose
/// sampled distance exceeds the best sampled distance by more than that cannot win and is
/// skipped.
fn global_search(curve: &impl SmoothParam, samples: &[(f64, Vec2)], gap_m: f64, q: Vec2) -> f64 {
    let n = samples.len();
    let period = curve.period();
    if n < 3 {
        return 0.0;
    }
    let dist2 = |i: usize| {
        samples
            .get(i)
            .map_or(f64::INFINITY, |s| (s.1 - q).norm_squared())
    };
    let mut best: [(f64, usize); GLOBAL_CANDIDATES] = [(f64::INFINITY, 0); GLOBAL_CANDIDATES];
    for i in 0..n {
        let d = dist2(i);
        let prev = dist2((i + n - 1) % n);
        let next = dist2((i + 1) % n);
        if d <= prev && d <= next {
            // Insert into the sorted candidate list.
            let mut k = GLOBAL_CANDIDATES;
            while k > 0 && best.get(k - 1).is_some_and(|b| d < b.0) {
                k -= 1;
            }
            if k < GLOBAL_CANDIDATES {
                best.copy_within(k..GLOBAL_CANDIDATES - 1, k + 1);
                if let Some(slot) = best.get_mut(k) {
                    *slot = (d, i);
                }
            }
        }
    }
    let mut answer = (f64::INFINITY, samples.first().map_or(0.0, |s| s.0));
    let reach = libm::sqrt(best[0].0) + gap_m;
    for &(d, i) in &best {
        if !d.is_finite() || d > reach * reach {
            continue;
        }
        let (u_lo, u_mid, u_hi) = neighbourhood(samples, i, period);
        let u = refine_local(curve, u_lo, u_mid, u_hi, q);
        let (c, _, _) = curve.derivs(reduce(u, period));
        let dd = (c - q).norm_squared();
        if dd < answer.0 {
            answer = (dd, u);
        }
    }
    answer.1
}

/// The closest point of a smooth convex curve: Newton from the hint, accepted when the query is
/// on the outer side of the foot point (then it is the global minimiser by convexity); else a
/// global coarse search over `samples` followed by safeguarded Newton.
pub(crate) fn closest_smooth(
    curve: &impl SmoothParam,
    samples: &Samples,
    query: Vec2,
    hint: Option<f64>,
) -> ClosestPoint {
    let period = curve.period();
    let from_hint = hint.filter(|h| h.is_finite()).and_then(|h| {
        let u = reduce(newton_from(curve, reduce(h, period), query)?, period);
        let (c, d1, d2) = curve.derivs(u);
        let b = boundary_from(c, d1, d2);
        ((query - c).dot(b.inward_normal) <= 0.0).then_some((u, b))
    });
    let (param, boundary) = from_hint.unwrap_or_else(|| {
        let u = reduce(
            global_search(curve, &samples.points, samples.gap_m, query),
            period,
        );
        let (c, d1, d2) = curve.derivs(u);
        (u, boundary_from(c, d1, d2))
    });
    let offset = query - boundary.point;
    let distance = offset.norm();
    let inside = offset.dot(boundary.inward_normal) > 0.0;
    ClosestPoint {
        param,
        boundary,
        signed_distance_m: if inside { -distance } else { distance },
        corner: None,
    }
}

/// Coarse samples `(u, c(u))` of the global search, sorted by parameter in `[0, period)`, with
/// a bound on the distance from any boundary point to the nearest sample.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Samples {
    pub(crate) points: Vec<(f64, Vec2)>,
    pub(crate) gap_m: f64,
}

impl Samples {
    /// Wraps sorted samples; the gap bound is twice the longest chord between neighbours (the
    /// arc between two close samples of a smooth convex curve is barely longer than its chord).
    pub(crate) fn new(points: Vec<(f64, Vec2)>) -> Self {
        let n = points.len();
        let gap_m = (0..n)
            .map(|i| match (points.get(i), points.get((i + 1) % n)) {
                (Some(a), Some(b)) => (b.1 - a.1).norm(),
                _ => 0.0,
            })
            .fold(0.0, f64::max);
        Self {
            points,
            gap_m: 2.0 * gap_m,
        }
    }

    /// `count` samples uniform in the parameter.
    pub(crate) fn uniform(curve: &impl SmoothParam, count: usize) -> Self {
        let period = curve.period();
        Self::new(
            (0..count)
                .map(|i| {
                    let u = period * (i as f64) / (count as f64);
                    (u, curve.derivs(u).0)
                })
                .collect(),
        )
    }
}

/// The largest `|c(u)|`: the best of the samples refined by golden-section search on its
/// neighbourhood.
pub(crate) fn max_radius(curve: &impl SmoothParam, samples: &Samples) -> f64 {
    let samples = samples.points.as_slice();
    let period = curve.period();
    let Some((i, _)) = samples
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.1.norm_squared().total_cmp(&b.1.1.norm_squared()))
    else {
        return 0.0;
    };
    let (lo_u, u_mid, hi_u) = neighbourhood(samples, i, period);
    let r = |u: f64| curve.derivs(reduce(u, period)).0.norm();
    let golden = 0.5 * (libm::sqrt(5.0) - 1.0);
    let (mut a, mut b) = (lo_u, hi_u);
    let mut x1 = b - golden * (b - a);
    let mut x2 = a + golden * (b - a);
    let (mut f1, mut f2) = (r(x1), r(x2));
    for _ in 0..80 {
        if f1 < f2 {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + golden * (b - a);
            f2 = r(x2);
        } else {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - golden * (b - a);
            f1 = r(x1);
        }
    }
    f1.max(f2).max(r(u_mid))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_is_exact_for_degree_31() {
        let weights: f64 = GL16.iter().map(|&(_, w)| 2.0 * w).sum();
        assert!((weights - 2.0).abs() <= 1e-15);
        for k in 0..32_i32 {
            let got = gauss_legendre_16(0.0, 1.0, &|x: f64| libm::pow(x, f64::from(k)));
            let exact = 1.0 / f64::from(k + 1);
            assert!((got - exact).abs() <= 1e-15, "x^{k}: {got} vs {exact}");
        }
    }

    #[test]
    fn reduce_stays_in_the_period() {
        for &u in &[-1e-300, -7.5, -3.0, 0.0, 2.999_999_999_999_999_6, 3.0, 1e17] {
            let r = reduce(u, 3.0);
            assert!((0.0..3.0).contains(&r), "{u} -> {r}");
        }
        assert!(reduce(f64::NAN, 3.0).is_nan());
        assert_eq!(interval_index(&[0.0, 1.0, 2.0], f64::NAN), 0);
        assert_eq!(interval_index(&[0.0, 1.0, 2.0], 5.0), 1);
        assert_eq!(interval_index(&[0.0, 1.0, 2.0], 1.0), 1);
    }
}
