//! Area, centroid and polar second moment of the region a boundary encloses, by Green's theorem over the boundary (16-point Gauss–Legendre panels): what a uniform density gives as mass and moment of inertia.
//!
//! With `c × dc = x dy − y dx` along the counter-clockwise boundary, the divergence theorem
//! gives `A = ½ ∮ c × dc`, `∫ c dA = ⅓ ∮ c (c × dc)` and `∫ |c|² dA = ¼ ∮ |c|² (c × dc)`
//! (the fields `c/2`, `x c/3`, `y c/3` and `|c|² c/4` have divergence 1, `x`, `y` and `|c|²`).

use super::support::gauss_legendre_16_nodes;
use crate::math::Vec2;

/// The area moments of the region enclosed by a shape's boundary, in the object frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaMoments {
    /// Area `A` (m²).
    pub area_m2: f64,
    /// Centroid `∫ c dA / A` (m), in the object frame.
    pub centroid_m: Vec2,
    /// Polar second moment of area about the centroid, `∫ |c − centroid|² dA` (m⁴).
    pub polar_moment_m4: f64,
}

impl AreaMoments {
    /// The mass of the region at the areal density `density_kg_per_m2` (kg/m²): `ρ A` (kg).
    pub fn mass_kg(&self, density_kg_per_m2: f64) -> f64 {
        density_kg_per_m2 * self.area_m2
    }

    /// The moment of inertia about the centroid at the areal density `density_kg_per_m2`
    /// (kg/m²): `ρ ∫ |c − centroid|² dA` (kg·m²).
    pub fn inertia_kg_m2(&self, density_kg_per_m2: f64) -> f64 {
        density_kg_per_m2 * self.polar_moment_m4
    }
}

/// Running sums of the three boundary integrals (without their factors ½, ⅓, ¼).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct GreenSums {
    area: f64,
    first: Vec2,
    polar: f64,
}

impl GreenSums {
    /// Adds `∫_a^b` of the integrands along `curve(u) = (c(u), c'(u))` by one 16-point
    /// Gauss–Legendre rule on each of `panels` equal panels.
    pub(crate) fn add(
        &mut self,
        a: f64,
        b: f64,
        panels: u32,
        curve: &impl Fn(f64) -> (Vec2, Vec2),
    ) {
        let width = (b - a) / f64::from(panels);
        for j in 0..panels {
            let lo = a + width * f64::from(j);
            let hi = if j + 1 == panels { b } else { lo + width };
            for (u, w) in gauss_legendre_16_nodes(lo, hi) {
                let (c, dc) = curve(u);
                let cross = c.cross(dc) * w;
                self.area += cross;
                self.first += c * cross;
                self.polar += c.norm_squared() * cross;
            }
        }
    }

    /// The moments, with the polar moment moved from the origin to the centroid.
    pub(crate) fn finish(self) -> AreaMoments {
        let area_m2 = 0.5 * self.area;
        let centroid_m = self.first / (3.0 * area_m2);
        let polar_origin = 0.25 * self.polar;
        AreaMoments {
            area_m2,
            centroid_m,
            polar_moment_m4: polar_origin - area_m2 * centroid_m.norm_squared(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{
        Circle, ConvexShape, Ellipse, HalfDisk, RoundedPolygon, Shape, SmoothCurve, Superellipse,
    };
    use crate::math::PI;

    fn close(got: f64, want: f64, rel: f64, what: &str) {
        assert!(
            (got - want).abs() <= rel * want.abs(),
            "{what}: {got} vs {want} (rel {:e})",
            (got - want).abs() / want.abs()
        );
    }

    #[test]
    fn circle_and_ellipse_are_analytic() {
        let r = 0.02;
        let m = Circle::new(r).unwrap().area_moments();
        close(m.area_m2, PI * r * r, 1e-14, "circle area");
        close(
            m.polar_moment_m4,
            0.5 * PI * (r * r * r * r),
            1e-14,
            "circle polar",
        );
        assert_eq!(m.centroid_m, Vec2::ZERO);
        let (a, b) = (0.05, 0.03);
        let m = Ellipse::new(a, b).unwrap().area_moments();
        close(m.area_m2, PI * a * b, 1e-13, "ellipse area");
        close(
            m.polar_moment_m4,
            0.25 * PI * a * b * (a * a + b * b),
            1e-13,
            "ellipse polar",
        );
        assert!(m.centroid_m.norm() <= 1e-16, "{:?}", m.centroid_m);
        // The superellipse of exponent 2 is the same ellipse through a different curve.
        let s = Superellipse::new(a, b, 2.0).unwrap().area_moments();
        close(s.area_m2, PI * a * b, 1e-12, "superellipse n=2 area");
        close(
            s.polar_moment_m4,
            m.polar_moment_m4,
            1e-12,
            "superellipse n=2 polar",
        );
    }

    #[test]
    fn half_disk_centroid_is_four_r_over_three_pi() {
        let r = 0.0197;
        let m = HalfDisk::new(r, 0.0).unwrap().area_moments();
        close(m.area_m2, 0.5 * PI * r * r, 1e-14, "half disk area");
        // The arc bulges toward −x from the flat face on the y axis.
        close(
            m.centroid_m.x,
            -4.0 * r / (3.0 * PI),
            1e-13,
            "half disk centroid",
        );
        assert!(m.centroid_m.y.abs() <= 1e-16 * r);
        // About the centroid: πR⁴/4 − A (4R/3π)².
        let want =
            0.25 * PI * (r * r * r * r) - 0.5 * PI * r * r * (16.0 * r * r / (9.0 * PI * PI));
        close(m.polar_moment_m4, want, 1e-12, "half disk polar");
    }

    #[test]
    fn rounded_polygon_by_hand() {
        // A 0.04 × 0.02 rectangle with corner (0, 0): A = 8e-4, centroid (0.02, 0.01),
        // J = A (w² + h²) / 12.
        let (w, h) = (0.04, 0.02);
        let v = [[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]].map(|[x, y]| Vec2::new(x, y));
        let m = RoundedPolygon::new(&v, &[0.0; 4]).unwrap().area_moments();
        close(m.area_m2, w * h, 1e-14, "rectangle area");
        close(m.centroid_m.x, 0.5 * w, 1e-14, "rectangle x");
        close(m.centroid_m.y, 0.5 * h, 1e-14, "rectangle y");
        close(
            m.polar_moment_m4,
            w * h * (w * w + h * h) / 12.0,
            1e-13,
            "rectangle polar",
        );
        // Rounding every corner with radius f removes (4 − π) f² of area: each corner loses a
        // square f × f less a quarter disk.
        let f = 0.005;
        let m = RoundedPolygon::new(&v, &[f; 4]).unwrap().area_moments();
        close(m.area_m2, w * h - (4.0 - PI) * f * f, 1e-14, "rounded area");
        close(m.centroid_m.x, 0.5 * w, 1e-13, "rounded x");
        // Polar moment: the rectangle's minus four corner pieces, each a square f × f less a
        // quarter disk, whose own moments about the corner point follow from the integrals
        // over the square (2f⁴/3, centroid f/2) and the quarter disk about its centre.
        let corner_polar_about_pole = |d: Vec2| {
            // The piece between the square [0, f]² (corner at the origin) and the quarter disk
            // of radius f centred at (f, f); d is the vector from the rectangle's centroid to
            // the square's corner, pointing outward.
            let sq_area = f * f;
            let sq_polar_c = sq_area * (2.0 * f * f) / 12.0;
            let qd_area = 0.25 * PI * f * f;
            let qd_centroid_from_centre = 4.0 * f / (3.0 * PI);
            let qd_polar_centre = 0.125 * PI * (f * f * f * f);
            let qd_polar_c =
                qd_polar_centre - qd_area * 2.0 * qd_centroid_from_centre * qd_centroid_from_centre;
            let dir = Vec2::new(d.x.signum(), d.y.signum());
            // Square centroid: corner − dir f/2; quarter disk centroid: corner − dir (f − g).
            let sq_c = d - dir * (0.5 * f);
            let qd_c = d - dir * (f - qd_centroid_from_centre);
            (sq_polar_c + sq_area * sq_c.norm_squared())
                - (qd_polar_c + qd_area * qd_c.norm_squared())
        };
        let centre = Vec2::new(0.5 * w, 0.5 * h);
        let removed: f64 = v.iter().map(|&p| corner_polar_about_pole(p - centre)).sum();
        close(
            m.polar_moment_m4,
            w * h * (w * w + h * h) / 12.0 - removed,
            1e-12,
            "rounded polar",
        );
    }

    #[test]
    fn shape_moments_do_not_depend_on_the_start_point() {
        // The same closed spline with its points rotated: the same region to rounding.
        let pts: Vec<Vec2> = (0..9)
            .map(|k| {
                let t = 2.0 * PI * f64::from(k) / 9.0;
                Vec2::new(0.03 * libm::cos(t) + 0.01, 0.02 * libm::sin(t) - 0.004)
            })
            .collect();
        let a = SmoothCurve::new(&pts).unwrap().area_moments();
        let mut rotated = pts.clone();
        rotated.rotate_left(4);
        let b = Shape::from(SmoothCurve::new(&rotated).unwrap()).area_moments();
        close(b.area_m2, a.area_m2, 1e-13, "area");
        close(b.polar_moment_m4, a.polar_moment_m4, 1e-12, "polar");
        assert!((b.centroid_m - a.centroid_m).norm() <= 1e-15);
        assert!((a.centroid_m - Vec2::new(0.01, -0.004)).norm() <= 1e-4);
    }
}
