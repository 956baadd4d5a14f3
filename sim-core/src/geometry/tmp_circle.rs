//! Temporary circle until the shapes land.
#![allow(missing_docs)]
use super::{BoundaryPoint, ClosestPoint, ConvexShape};
use crate::math::{PI, Vec2};

#[derive(Clone, Debug)]
pub enum Shape {
    Circle { radius_m: f64 },
}

impl ConvexShape for Shape {
    fn period(&self) -> f64 {
        let Shape::Circle { radius_m } = self;
        2.0 * PI * radius_m
    }
    fn eval(&self, param: f64) -> BoundaryPoint {
        let Shape::Circle { radius_m } = self;
        let a = param / radius_m;
        let u = Vec2::from_angle(a);
        BoundaryPoint {
            point: *radius_m * u,
            tangent: u.perp(),
            inward_normal: -u,
            curvature_per_m: 1.0 / radius_m,
        }
    }
    fn arc_length(&self, param: f64) -> f64 {
        param
    }
    fn perimeter_m(&self) -> f64 {
        self.period()
    }
    fn closest_point(&self, query: Vec2, _hint: Option<f64>) -> ClosestPoint {
        let Shape::Circle { radius_m } = self;
        let mut a = query.angle();
        if a < 0.0 {
            a += 2.0 * PI;
        }
        let param = a * radius_m;
        ClosestPoint {
            param,
            boundary: self.eval(param),
            signed_distance_m: query.norm() - radius_m,
            corner: None,
        }
    }
    fn bounding_radius_m(&self) -> f64 {
        let Shape::Circle { radius_m } = self;
        *radius_m
    }
}
