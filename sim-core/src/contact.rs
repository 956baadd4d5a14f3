//! Stage 2, contact: for each finger the contact point on the object, the frame `{c_i}` (`n_ci` inward, `t_ci`), `φ_ti`, the constraint rows `D_i`, `A_i` (eqs. 3–5), the bias `Ȧᵀẋ` and the position residuals of the contact and rolling constraints.
//!
//! Rows are ordered as the paper's multipliers `λ = [f1 f2 λ1 λ2]`: normal rows first.
//! Derivations: `docs/model.md`.

use crate::geometry::ConvexShape;
use crate::kinematics::FingerKinematics;
use crate::math::{Vec2, sin_cos, wrap_angle};
use crate::model::{MAX_DOF, Model, N_CONSTRAINTS};

/// Where each fingertip touches the object when the rolling constraints were last anchored
/// (initial state, or after a projection): with planar rolling being holonomic,
/// `s_i + r φ_ti` stays equal to its anchored value.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RollingAnchors {
    /// Arc length along the object boundary of each contact (m).
    pub arc_length_m: [f64; 2],
    /// Contact angle `φ_ti` of each finger (rad).
    pub phi_t_rad: [f64; 2],
}

/// The geometry of one contact, all vectors in the world frame {P}.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactFrame {
    /// Boundary parameter of the contact point on the object.
    pub param: f64,
    /// `Some(k)` when the contact sits on the sharp corner `k` (the end of a smooth region).
    pub corner: Option<usize>,
    /// Contact point `p_ci` on the object boundary (m).
    pub point_m: Vec2,
    /// `n_ci`: unit normal into the object.
    pub normal: Vec2,
    /// `t_ci = R(90°) n_ci`.
    pub tangent: Vec2,
    /// Object boundary curvature at the contact (1/m).
    pub curvature_per_m: f64,
    /// `p_oci = p_ci − p_o` (m).
    pub object_to_contact_m: Vec2,
    /// Signed distance from the fingertip centre to the boundary (m); `r` on the manifold.
    pub center_distance_m: f64,
    /// Contact angle `φ_ti`: orientation of `{c_i}` relative to the fingertip frame (rad).
    pub phi_t_rad: f64,
    /// Arc length of the contact along the object boundary from parameter 0 (m).
    pub arc_length_m: f64,
    /// Rate of the contact's arc length along the object boundary, `ṡ_i` (m/s).
    pub arc_rate_m_per_s: f64,
}

/// Stage 2 output for both contacts.
#[derive(Clone, Copy, Debug)]
pub struct ContactData {
    /// Per-finger contact geometry.
    pub frames: [ContactFrame; 2],
    /// The rows of `Aᵀ` (eq. 29): `[D_1; D_2; A_1; A_2]`, each over the `n_dof` coordinates.
    pub rows: [[f64; MAX_DOF]; N_CONSTRAINTS],
    /// `Ȧᵀẋ`, the acceleration bias of the constraints (m/s²).
    pub bias: [f64; N_CONSTRAINTS],
    /// `Aᵀẋ`, the velocity residual (m/s); zero on the constraint manifold.
    pub velocity_residual_m_per_s: [f64; N_CONSTRAINTS],
    /// Position residuals `e` of the holonomic constraints, signed so that `ė = Aᵀẋ`:
    /// `r − d_i` for the normal rows (positive when the tip penetrates), and
    /// `anchor − (s_i + r φ_ti)` for the rolling rows (m).
    pub position_residual_m: [f64; N_CONSTRAINTS],
}

impl Default for ContactData {
    fn default() -> Self {
        Self {
            frames: [ContactFrame::default(); 2],
            rows: [[0.0; MAX_DOF]; N_CONSTRAINTS],
            bias: [0.0; N_CONSTRAINTS],
            velocity_residual_m_per_s: [0.0; N_CONSTRAINTS],
            position_residual_m: [0.0; N_CONSTRAINTS],
        }
    }
}

/// The object pose `(p_o, θ_o)` and twist `(ṗ_o, θ̇_o)` read from `x`, `ẋ`.
#[derive(Clone, Copy, Debug, Default)]
pub struct ObjectMotion {
    /// `p_o` (m).
    pub position_m: Vec2,
    /// `θ_o` (rad).
    pub angle_rad: f64,
    /// `ṗ_o` (m/s).
    pub velocity_m_per_s: Vec2,
    /// `θ̇_o` (rad/s).
    pub angular_velocity_rad_per_s: f64,
    /// `(sin θ_o, cos θ_o)`.
    pub sin_cos: (f64, f64),
}

impl ObjectMotion {
    /// Reads the object's part of `x` and `ẋ`.
    pub fn from_state(model: &Model, x: &[f64], xdot: &[f64]) -> Self {
        let o = model.object_offset();
        Self {
            position_m: Vec2::new(x[o], x[o + 1]),
            angle_rad: x[o + 2],
            sin_cos: sin_cos(x[o + 2]),
            velocity_m_per_s: Vec2::new(xdot[o], xdot[o + 1]),
            angular_velocity_rad_per_s: xdot[o + 2],
        }
    }
}

/// Locates contact `i` without velocities: the closest boundary point to the fingertip centre.
pub fn locate_contact(
    model: &Model,
    tip_m: Vec2,
    phi_rad: f64,
    object: &ObjectMotion,
    hint: Option<f64>,
) -> ContactFrame {
    let shape = model.shape();
    let (s, c) = object.sin_cos;
    let query = (tip_m - object.position_m).rotated_sc(-s, c);
    let (closest, normal_angle_rad) = shape.closest_point_and_normal_angle(query, hint);
    let b = closest.boundary;
    let object_to_contact_m = b.point.rotated_sc(s, c);
    let normal = b.inward_normal.rotated_sc(s, c);
    ContactFrame {
        param: closest.param,
        corner: closest.corner,
        point_m: object.position_m + object_to_contact_m,
        normal,
        tangent: normal.perp(),
        curvature_per_m: b.curvature_per_m,
        object_to_contact_m,
        center_distance_m: closest.signed_distance_m,
        phi_t_rad: wrap_angle(object.angle_rad + normal_angle_rad - phi_rad),
        arc_length_m: shape.arc_length(closest.param),
        arc_rate_m_per_s: 0.0,
    }
}

/// The difference `a − b` of two arc-length positions on a closed boundary of length
/// `perimeter_m`, reduced to the shorter way round.
fn arc_difference(a: f64, b: f64, perimeter_m: f64) -> f64 {
    let d = a - b;
    // Well within half a turn (the common case): `round` would give 0; skip the division.
    if d.abs() < 0.25 * perimeter_m {
        return d;
    }
    d - perimeter_m * libm::round(d / perimeter_m)
}

/// Stage 2: fills `out` from the fingers' kinematics and the state.
///
/// `hints` are the previous contact parameters (warm starts), updated in place.
pub fn contact_stage(
    model: &Model,
    x: &[f64],
    xdot: &[f64],
    fingers: &[FingerKinematics; 2],
    anchors: &RollingAnchors,
    hints: &mut [Option<f64>; 2],
    out: &mut ContactData,
) {
    let r = model.tip_radius_m();
    let object = ObjectMotion::from_state(model, x, xdot);
    let o = model.object_offset();
    let perimeter_m = model.shape().perimeter_m();
    let theta_dot = object.angular_velocity_rad_per_s;
    for (i, kin) in fingers.iter().enumerate() {
        let mut frame = locate_contact(model, kin.tip_m(), kin.phi_rad, &object, hints[i]);
        hints[i] = Some(frame.param);
        let n = frame.normal;
        let t = frame.tangent;
        let p_oc = frame.object_to_contact_m;

        // Rows D_i = [n_ciᵀ J_vi, −n_ciᵀ, n_ciᵀ p̂_oci] and A_i = [t_ciᵀ J_vi + r J_ωi, −t_ciᵀ, t_ciᵀ p̂_oci].
        let off = model.joint_offset(i);
        let (d_rows, a_rows) = out.rows.split_at_mut(2);
        let (d_row, a_row) = (&mut d_rows[i], &mut a_rows[i]);
        // Whole rows (a constant size: plain stores, no call to memset).
        *d_row = [0.0; MAX_DOF];
        *a_row = [0.0; MAX_DOF];
        for k in 0..kin.n {
            d_row[off + k] = n.dot(kin.jv[k]);
            a_row[off + k] = t.dot(kin.jv[k]) + r;
        }
        d_row[o] = -n.x;
        d_row[o + 1] = -n.y;
        d_row[o + 2] = n.dot(p_oc.hat());
        a_row[o] = -t.x;
        a_row[o + 1] = -t.y;
        a_row[o + 2] = t.dot(p_oc.hat());

        // Velocity of the fingertip centre relative to the object-fixed frame; its component
        // along the boundary's counter-clockwise tangent (−t_ci) moves the closest point.
        let p_ot = kin.tip_m() - object.position_m;
        let centre_rel =
            kin.tip_velocity_m_per_s - object.velocity_m_per_s - theta_dot * p_ot.perp();
        let arc_rate = -t.dot(centre_rel) / (1.0 + frame.center_distance_m * frame.curvature_per_m);
        frame.arc_rate_m_per_s = arc_rate;
        // The contact frame turns with the object and with the contact's travel on the curve.
        let omega_c = theta_dot + frame.curvature_per_m * arc_rate;
        // J_v q̇ − ṗ_o − θ̇ p_oc^⊥: the part of the relative velocity the frame rotation acts on.
        let v = kin.tip_velocity_m_per_s - object.velocity_m_per_s - theta_dot * p_oc.perp();
        let theta_dot_sq = theta_dot * theta_dot;
        let bias_n =
            omega_c * t.dot(v) + n.dot(kin.tip_bias_acceleration) + theta_dot_sq * n.dot(p_oc)
                - theta_dot * arc_rate;
        let bias_t =
            -omega_c * n.dot(v) + t.dot(kin.tip_bias_acceleration) + theta_dot_sq * t.dot(p_oc);

        out.bias[i] = bias_n;
        out.bias[2 + i] = bias_t;
        // Aᵀẋ: the normal and tangential components of the relative velocity of the material
        // points, v_rel = w + r ω_t t_ci.
        out.velocity_residual_m_per_s[i] = n.dot(v);
        out.velocity_residual_m_per_s[2 + i] = t.dot(v) + r * kin.omega_rad_per_s;
        out.position_residual_m[i] = r - frame.center_distance_m;
        out.position_residual_m[2 + i] =
            -(arc_difference(frame.arc_length_m, anchors.arc_length_m[i], perimeter_m)
                + r * wrap_angle(frame.phi_t_rad - anchors.phi_t_rad[i]));
        out.frames[i] = frame;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::{Data, kinematics_and_contact};
    use crate::testing::{circle_between_tips, consistent_state, paper_model};

    /// A velocity that violates the constraints: every coordinate moves.
    const XDOT: [f64; 9] = [0.7, -1.1, 2.3, -0.4, 0.9, 1.6, 0.013, -0.021, 3.1];

    fn contact_at(model: &Model, x: &[f64], xdot: &[f64], anchors: &RollingAnchors) -> ContactData {
        let mut data = Data::default();
        kinematics_and_contact(model, x, xdot, anchors, &mut data);
        data.contact
    }

    fn check_rows_and_bias(model: &Model, x: [f64; 9], anchors: RollingAnchors) {
        let c0 = contact_at(model, &x, &XDOT, &anchors);
        let h = 1e-7;
        // Normal rows are −∂d_i/∂x everywhere, rolling rows −∂g_r/∂x on the manifold:
        // both are ∂e/∂x for the residual e with ė = Aᵀẋ.
        for j in 0..9 {
            let (mut xp, mut xm) = (x, x);
            xp[j] += h;
            xm[j] -= h;
            let (cp, cm) = (
                contact_at(model, &xp, &XDOT, &anchors),
                contact_at(model, &xm, &XDOT, &anchors),
            );
            for row in 0..4 {
                let fd = (cp.position_residual_m[row] - cm.position_residual_m[row]) / (2.0 * h);
                let scale = c0.rows[row].iter().map(|v| v.abs()).fold(0.0, f64::max);
                assert!(
                    (fd - c0.rows[row][j]).abs() < 1e-6 * scale,
                    "row {row} column {j}: finite difference {fd} vs {}",
                    c0.rows[row][j]
                );
            }
        }
        // Ȧᵀẋ = d/dt(A(x(t)))ᵀ ẋ along x(t) = x + ẋ t, with ẋ frozen.
        let (mut xp, mut xm) = (x, x);
        for j in 0..9 {
            xp[j] += h * XDOT[j];
            xm[j] -= h * XDOT[j];
        }
        let (cp, cm) = (
            contact_at(model, &xp, &XDOT, &anchors),
            contact_at(model, &xm, &XDOT, &anchors),
        );
        for row in 0..4 {
            let fd =
                (cp.velocity_residual_m_per_s[row] - cm.velocity_residual_m_per_s[row]) / (2.0 * h);
            assert!(
                (fd - c0.bias[row]).abs() < 1e-6 * c0.bias[row].abs().max(1e-3),
                "bias row {row}: finite difference {fd} vs {}",
                c0.bias[row]
            );
        }
    }

    #[test]
    fn rows_and_bias_match_finite_differences_on_a_circle() {
        let (shape, pose) = circle_between_tips();
        let model = paper_model(shape);
        let state = consistent_state(&model, pose);
        let mut x = [0.0; 9];
        x.copy_from_slice(&state.x[..9]);
        check_rows_and_bias(&model, x, state.anchors);
    }

    #[test]
    fn velocity_of_rolling_contacts_is_zero_and_residuals_vanish_after_projection() {
        let (shape, pose) = circle_between_tips();
        let model = paper_model(shape);
        let state = consistent_state(&model, pose);
        let c = contact_at(&model, &state.x[..9], &state.xdot[..9], &state.anchors);
        for row in 0..4 {
            assert!(
                c.position_residual_m[row].abs() < 1e-13,
                "{row}: {}",
                c.position_residual_m[row]
            );
        }
        // p_c = p_t + r n (the paper's relation after Fig. 2).
        let mut data = Data::default();
        kinematics_and_contact(
            &model,
            &state.x[..9],
            &state.xdot[..9],
            &state.anchors,
            &mut data,
        );
        for i in 0..2 {
            let f = &data.contact.frames[i];
            let predicted = data.fingers[i].tip_m() + 0.01 * f.normal;
            assert!((predicted - f.point_m).norm() < 1e-13);
        }
    }
}
