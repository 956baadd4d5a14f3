//! A seeded random smooth convex shape: the polar curve `r(θ) = R (1 + Σ_{k=2}^{K} a_k cos(kθ + φ_k))` whose coefficients are drawn from a seed and scaled so that the curve is provably strictly convex, recentred so that its centroid is the frame origin.
//!
//! Convexity. The curvature of a polar curve has the sign of `N = r² + 2r'² − r r''`. With
//! `r = R (1 + p)`, `N / R² = (1 + p)(1 + p − p'') + 2p'²`. Since `|p| ≤ Σ|a_k|` and
//! `|p − p''| = |Σ a_k (1 + k²) cos(kθ + φ_k)| ≤ Σ (1 + k²)|a_k|`, the bound
//! `ρ = Σ (1 + k²)|a_k| < 1` gives `N ≥ R² (1 − ρ)² > 0` everywhere. The coefficients are
//! drawn as `a_k ∝ u_k / (1 + k²)` (`u_k` uniform in `[0, 1)`, `φ_k` uniform in `[0, 2π)`)
//! and scaled so that `ρ` equals the requested roughness, in `[0, 1)`: roughness 0 is the
//! circle, roughness near 1 approaches a flat spot.
//!
//! The first harmonic is left out: to first order it is a translation, and the frame is
//! recentred on the centroid anyway.

use super::ShapeError;
use super::circle::positive;
use super::support::{
    ArcTable, Samples, SmoothParam, max_radius, smooth_convex_shape, uniform_arc_table,
};
use crate::math::{PI, Vec2, sin_cos};
use crate::rng::splitmix64;

/// Largest highest harmonic `K` accepted.
pub const MAX_HARMONICS: usize = 32;
/// Number of initial intervals of the arc-length table.
const ARC_INTERVALS: usize = 64;
/// Points of the trapezoid rule of the centroid: exact for trigonometric polynomials of degree
/// below it, and `r³ cos θ` has degree `3K + 1 ≤ 97`.
const CENTROID_POINTS: u32 = 512;

/// The polar curve, with its centroid moved to the origin.
#[derive(Clone, Debug, PartialEq)]
struct PolarCurve {
    mean_radius_m: f64,
    /// `(k, A_k, B_k)`: `p(θ) = Σ A_k cos kθ + B_k sin kθ`.
    terms: Vec<(f64, f64, f64)>,
    /// The centroid of the polar curve (about its pole), subtracted from every point.
    centroid_m: Vec2,
}

impl PolarCurve {
    /// `(r, r', r'')` at polar angle `theta`, by the angle-addition recurrence for `kθ`.
    fn radius(&self, theta: f64) -> (f64, f64, f64) {
        let (s1, c1) = sin_cos(theta);
        let (mut p, mut p1, mut p2) = (0.0, 0.0, 0.0);
        // (cos kθ, sin kθ) for k = 1, 2, …; the terms hold increasing k from 2.
        let (mut ck, mut sk) = (c1, s1);
        let mut k_now = 1.0;
        for &(k, a, b) in &self.terms {
            while k_now < k {
                (ck, sk) = (ck * c1 - sk * s1, sk * c1 + ck * s1);
                k_now += 1.0;
            }
            let value = a * ck + b * sk;
            p += value;
            p1 += k * (b * ck - a * sk);
            p2 -= k * k * value;
        }
        let r = self.mean_radius_m;
        (r * (1.0 + p), r * p1, r * p2)
    }
}

impl SmoothParam for PolarCurve {
    fn period(&self) -> f64 {
        2.0 * PI
    }

    fn derivs(&self, theta: f64) -> (Vec2, Vec2, Vec2) {
        let (r, r1, r2) = self.radius(theta);
        let u = Vec2::from_angle(theta);
        let w = u.perp();
        (
            u * r - self.centroid_m,
            u * r1 + w * r,
            u * (r2 - r) + w * (2.0 * r1),
        )
    }

    fn speed(&self, theta: f64) -> f64 {
        let (r, r1, _) = self.radius(theta);
        libm::sqrt(r * r + r1 * r1)
    }
}

/// A random smooth, strictly convex shape drawn from `seed` (see the module docs).
///
/// Parameter: the polar angle θ in `[0, 2π)` about the curve's pole, which lies at
/// [`pole_m`](Self::pole_m) in the object frame; the frame origin is the enclosed region's
/// centroid. Invariant: `R > 0`, `0 ≤ ρ < 1`, `2 ≤ K ≤` [`MAX_HARMONICS`]; the curvature is
/// at least `(1 − ρ)² R² / max(r² + r'²)^{3/2}` everywhere.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomConvex {
    seed: u64,
    roughness: f64,
    curve: PolarCurve,
    arc: ArcTable,
    samples: Samples,
    bounding_radius_m: f64,
}

/// A uniform number in `[0, 1)` from the stream `stream` of harmonic `k` of `seed`.
fn unit(seed: u64, k: usize, stream: u64) -> f64 {
    let bits = splitmix64(seed ^ splitmix64(((k as u64) << 8) | stream));
    (bits >> 11) as f64 / (1u64 << 53) as f64
}

impl RandomConvex {
    /// The shape of `seed` with mean radius `mean_radius_m` (m, finite, > 0), roughness
    /// `roughness` (finite, `0 ≤ ρ < 1`: the fraction of the convexity bound
    /// `Σ (1 + k²)|a_k| < 1` used) and harmonics `2 ..= harmonics`
    /// (`2 ≤ harmonics ≤` [`MAX_HARMONICS`]).
    ///
    /// # Errors
    /// [`ShapeError::NotFinite`] / [`ShapeError::NotPositive`] for `mean_radius_m`;
    /// [`ShapeError::NotFinite`], [`ShapeError::Negative`] or [`ShapeError::TooLarge`] for
    /// `roughness`; [`ShapeError::HarmonicsOutOfRange`] for `harmonics`.
    pub fn new(
        seed: u64,
        mean_radius_m: f64,
        roughness: f64,
        harmonics: usize,
    ) -> Result<Self, ShapeError> {
        let radius = positive("mean_radius_m", mean_radius_m)?;
        let field = "roughness";
        if !roughness.is_finite() {
            return Err(ShapeError::NotFinite {
                field,
                value: roughness,
            });
        }
        if roughness < 0.0 {
            return Err(ShapeError::Negative {
                field,
                value: roughness,
            });
        }
        if roughness >= 1.0 {
            return Err(ShapeError::TooLarge {
                field,
                value: roughness,
                max: 1.0,
            });
        }
        if !(2..=MAX_HARMONICS).contains(&harmonics) {
            return Err(ShapeError::HarmonicsOutOfRange {
                got: harmonics,
                max: MAX_HARMONICS,
            });
        }
        let draws: Vec<(f64, f64)> = (2..=harmonics)
            .map(|k| (unit(seed, k, 0), 2.0 * PI * unit(seed, k, 1)))
            .collect();
        let total: f64 = draws.iter().map(|d| d.0).sum();
        // Σ u_k is 0 only if every draw is exactly 0; then the circle is what is left.
        let scale = if total > 0.0 { roughness / total } else { 0.0 };
        let terms = draws
            .iter()
            .zip(2_u32..)
            .map(|(&(u, phase), k)| {
                let k = f64::from(k);
                let a = scale * u / (1.0 + k * k);
                let (s, c) = sin_cos(phase);
                // a cos(kθ + φ) = a cos φ cos kθ − a sin φ sin kθ.
                (k, a * c, -a * s)
            })
            .collect();
        let mut curve = PolarCurve {
            mean_radius_m: radius,
            terms,
            centroid_m: Vec2::ZERO,
        };
        curve.centroid_m = polar_centroid(&curve);
        let arc = uniform_arc_table(&curve, ARC_INTERVALS);
        let samples = Samples::uniform(&curve, 256.max(16 * harmonics));
        let bounding_radius_m = max_radius(&curve, &samples);
        Ok(Self {
            seed,
            roughness,
            curve,
            arc,
            samples,
            bounding_radius_m,
        })
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The mean radius `R` (m): the mean of `r(θ)` over the polar angle.
    pub fn mean_radius_m(&self) -> f64 {
        self.curve.mean_radius_m
    }

    /// The roughness `ρ = Σ (1 + k²)|a_k|`.
    pub fn roughness(&self) -> f64 {
        self.roughness
    }

    /// The pole of the polar curve in the object frame (m): minus the polar curve's centroid.
    pub fn pole_m(&self) -> Vec2 {
        -self.curve.centroid_m
    }

    /// The relative amplitudes `a_k` of harmonics `k = 2, 3, …`.
    pub fn amplitudes(&self) -> Vec<f64> {
        self.curve
            .terms
            .iter()
            .map(|&(_, a, b)| libm::sqrt(a * a + b * b))
            .collect()
    }

    /// The lower bound `(1 − ρ)² R²` of the curvature numerator `r² + 2r'² − r r''` (m²).
    pub fn convexity_margin_m2(&self) -> f64 {
        let r = self.curve.mean_radius_m;
        (1.0 - self.roughness) * (1.0 - self.roughness) * r * r
    }
}

/// The centroid of the region inside the polar curve (about its pole): `(1/3A) ∮ r³ (cos θ,
/// sin θ) dθ` with `A = ½ ∮ r² dθ`, by the trapezoid rule (exact here, see
/// [`CENTROID_POINTS`]).
fn polar_centroid(curve: &PolarCurve) -> Vec2 {
    let (mut area, mut moment) = (0.0, Vec2::ZERO);
    for i in 0..CENTROID_POINTS {
        let theta = 2.0 * PI * f64::from(i) / f64::from(CENTROID_POINTS);
        let r = curve.radius(theta).0;
        area += r * r;
        moment += Vec2::from_angle(theta) * (r * r * r);
    }
    // Both sums carry the same factor 2π / N: A = ½ h Σ r², M = ⅓ h Σ r³ u.
    moment * (2.0 / (3.0 * area))
}

smooth_convex_shape!(RandomConvex, |s| s.bounding_radius_m);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::tests_common as common;
    use crate::geometry::{Circle, ConvexShape};

    #[test]
    fn generic_properties() {
        for (seed, rough, k) in [(1, 0.3, 6), (7, 0.9, 6), (42, 0.6, 12), (3, 0.99, 3)] {
            common::check_all(&RandomConvex::new(seed, 0.02, rough, k).unwrap(), &[]);
        }
    }

    #[test]
    fn curvature_numerator_respects_the_bound() {
        // N = r² + 2r'² − r r'' ≥ (1 − ρ)² R² at every angle, for many seeds; the bound is
        // nearly reached for some seed.
        let mut tightest = f64::INFINITY;
        for seed in 0..200_u32 {
            let rough = 0.05 + 0.9 * f64::from(seed % 20) / 19.0;
            let harmonics = 2 + (seed % 10) as usize;
            let s = RandomConvex::new(seed.into(), 0.02, rough, harmonics).unwrap();
            let margin = s.convexity_margin_m2();
            for i in 0..2000 {
                let (r, r1, r2) = s.curve.radius(2.0 * PI * f64::from(i) / 2000.0);
                let n = r * r + 2.0 * r1 * r1 - r * r2;
                assert!(n >= margin * (1.0 - 1e-12), "seed {seed}: {n} < {margin}");
                tightest = tightest.min(n / margin);
            }
            let rho: f64 = s
                .amplitudes()
                .iter()
                .zip(2..)
                .map(|(a, k)| (1.0 + f64::from(k * k)) * a)
                .sum();
            assert!((rho - rough).abs() <= 1e-14, "seed {seed}: ρ {rho}");
        }
        // Measured 1.04 (seed 180: one harmonic, roughness 0.05).
        assert!(tightest < 1.1, "the bound is far from tight: {tightest}");
    }

    #[test]
    fn deterministic_and_seed_dependent() {
        let a = RandomConvex::new(5, 0.02, 0.5, 6).unwrap();
        assert_eq!(a, RandomConvex::new(5, 0.02, 0.5, 6).unwrap());
        let b = RandomConvex::new(6, 0.02, 0.5, 6).unwrap();
        assert!((a.eval(1.0).point - b.eval(1.0).point).norm() > 1e-5);
        // The mean of r(θ) is R exactly.
        let mean: f64 = (0..720)
            .map(|i| a.curve.radius(2.0 * PI * f64::from(i) / 720.0).0)
            .sum::<f64>()
            / 720.0;
        assert!((mean - 0.02).abs() <= 1e-16, "{mean}");
    }

    #[test]
    fn zero_roughness_is_the_circle() {
        let s = RandomConvex::new(9, 0.02, 0.0, 6).unwrap();
        let c = Circle::new(0.02).unwrap();
        assert!((s.perimeter_m() - c.perimeter_m()).abs() <= 1e-15);
        assert!(s.pole_m().norm() <= 1e-18);
        for i in 0..50 {
            let b = s.eval(f64::from(i) * 0.13);
            assert!((b.curvature_per_m - 50.0).abs() <= 1e-11);
        }
    }

    #[test]
    fn centroid_is_the_origin() {
        // ∮ x (x dy − y dx) = 3 ∫ x dA: zero when the centroid is at the origin; checked by
        // an independent fine trapezoid rule on the parameter.
        for seed in [1, 2, 3] {
            let s = RandomConvex::new(seed, 0.02, 0.8, 8).unwrap();
            // The pole is off the centroid (second order in the amplitudes), far above the tolerance.
            assert!(s.pole_m().norm() > 1e-9, "seed {seed}: {:?}", s.pole_m());
            let n = 4000;
            let (mut first, mut area) = (Vec2::ZERO, 0.0);
            for i in 0..n {
                let (c, d1, _) = s.curve.derivs(2.0 * PI * f64::from(i) / f64::from(n));
                let cross = c.cross(d1);
                first += c * cross;
                area += cross;
            }
            assert!(
                first.norm() <= 1e-13 * area * 0.02,
                "seed {seed}: {first:?}"
            );
        }
    }

    #[test]
    fn constructor_errors_name_the_field() {
        let cases = [
            (
                RandomConvex::new(1, 0.0, 0.3, 6),
                "mean_radius_m: must be > 0",
            ),
            (
                RandomConvex::new(1, 0.02, -0.1, 6),
                "roughness: must be >= 0",
            ),
            (RandomConvex::new(1, 0.02, 1.0, 6), "roughness: must be < 1"),
            (
                RandomConvex::new(1, 0.02, f64::NAN, 6),
                "roughness: must be finite",
            ),
            (
                RandomConvex::new(1, 0.02, 0.3, 1),
                "harmonics: must be 2 to 32",
            ),
            (
                RandomConvex::new(1, 0.02, 0.3, 33),
                "harmonics: must be 2 to 32",
            ),
        ];
        for (result, says) in cases {
            let e = result.unwrap_err();
            assert!(e.to_string().starts_with(says), "{e}");
        }
    }
}
