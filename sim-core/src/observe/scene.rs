//! The drawable [`Scene`] of one sample, in the world frame: joints, tip circles, the object's contour, contact points and forces.

use crate::math::Vec2;
use crate::simulation::SampleView;

/// What a viewer draws at one sample, in the world frame (m): the fingers' joints (base to tip
/// centre), the tip circles, the object's contour, the contact points and the contact forces.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Time (s).
    pub t_secs: f64,
    /// Joint positions of each finger, base first, ending at the fingertip centre.
    pub finger_joints_m: [Vec<Vec2>; 2],
    /// Fingertip radius `r`.
    pub tip_radius_m: f64,
    /// The object's contour, counter-clockwise, closed by joining the last point to the first.
    pub contour_m: Vec<Vec2>,
    /// The object's centre of mass `p_o`.
    pub object_position_m: Vec2,
    /// Contact points `p_ci` on the object.
    pub contact_points_m: [Vec2; 2],
    /// Contact forces on the object, `n_ci f_i + t_ci λ_i` (N).
    pub contact_forces_n: [Vec2; 2],
    /// Inward normals `n_ci`.
    pub normals: [Vec2; 2],
}

/// Most contour points a [`Scene`] has: a caller's larger count (a viewer's argument, e.g.
/// `usize::MAX`) is cut to this, rather than filling memory.
pub const MAX_CONTOUR_POINTS: usize = 65_536;

impl Scene {
    /// The scene of a sample, with the contour sampled at `contour_points` boundary parameters
    /// (at least 3, at most [`MAX_CONTOUR_POINTS`]).
    pub fn from_view(view: &SampleView<'_>, contour_points: usize) -> Self {
        use crate::geometry::ConvexShape;
        let model = view.model;
        let data = view.data;
        let o = model.object_offset();
        let p_o = Vec2::new(view.state.x[o], view.state.x[o + 1]);
        let theta = view.state.x[o + 2];
        let shape = model.shape();
        let period = shape.period();
        let n = contour_points.clamp(3, MAX_CONTOUR_POINTS);
        let contour_m = (0..n)
            .map(|k| {
                p_o + shape
                    .eval(period * k as f64 / n as f64)
                    .point
                    .rotated(theta)
            })
            .collect();
        let lambda = data.dynamics.multipliers_n;
        let frames = &data.contact.frames;
        Self {
            t_secs: view.state.t_secs,
            finger_joints_m: [0, 1]
                .map(|i| data.fingers[i].joints_m[..=data.fingers[i].n].to_vec()),
            tip_radius_m: model.tip_radius_m(),
            contour_m,
            object_position_m: p_o,
            contact_points_m: [frames[0].point_m, frames[1].point_m],
            contact_forces_n: [0, 1]
                .map(|i| frames[i].normal * lambda[i] + frames[i].tangent * lambda[2 + i]),
            normals: [frames[0].normal, frames[1].normal],
        }
    }
}
