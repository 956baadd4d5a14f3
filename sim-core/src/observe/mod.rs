//! The quantities the paper plots, per sample (force errors eqs. 14–17, force angles eqs. 1 and 21, α, φ0, φ, l, V and W of eqs. 30–31, …), and the equilibrium report that checks each statement of section III-A against the end of a run.

use crate::contact::ContactData;
use crate::control::{Controller, phi0_from_angles, tip_line};
use crate::math::{Vec2, wrap_angle};
use crate::model::{MAX_LINKS, Model};
use crate::simulation::SampleView;

mod checks;
mod report;
mod run_end;
mod scene;

pub use checks::{CheckValues, ChecksTracker, RunChecks};
pub use report::{EquilibriumCheck, EquilibriumReport, SettleBands};
pub use run_end::RunEnd;
pub use scene::{MAX_CONTOUR_POINTS, Scene};

/// Everything the paper plots, at one sample. Angles in rad, lengths in m, forces in N.
/// Quantities a law does not define (φ and ΔN without γs, V without a potential) are NaN.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observables {
    /// Time (s).
    pub t_secs: f64,
    /// Joint angles per finger (rad); the first `n_i` entries are used.
    pub q_rad: [[f64; MAX_LINKS]; 2],
    /// Joint rates per finger (rad/s).
    pub qdot_rad_per_s: [[f64; MAX_LINKS]; 2],
    /// Object pose `[x_o, y_o, θ_o]` (m, m, rad).
    pub object_pose: [f64; 3],
    /// Object velocity `[ẋ_o, ẏ_o, θ̇_o]` (m/s, m/s, rad/s).
    pub object_velocity: [f64; 3],
    /// Normal forces `f_i` (N), positive when pushing into the object.
    pub normal_force_n: [f64; 2],
    /// Tangential forces `λ_i` (N).
    pub tangential_force_n: [f64; 2],
    /// Contact force magnitudes `f_ci = √(f_i² + λ_i²)` (N).
    pub contact_force_n: [f64; 2],
    /// The law's desired grasping force `f_d` (N).
    pub desired_force_n: f64,
    /// `Δf_i` (eq. 14, N).
    pub delta_f_n: [f64; 2],
    /// `Δλ_i` (eq. 15, N).
    pub delta_lambda_n: [f64; 2],
    /// `ΔN_i` (eq. 16, N); NaN for laws without γs.
    pub delta_n_n: [f64; 2],
    /// `S_N` (eq. 17, N·m).
    pub s_n_n_m: f64,
    /// Force angles `atan(λ_i / f_i)` (eq. 21, rad).
    pub force_angle_rad: [f64; 2],
    /// Force angles from the geometry, `φ_f1 = α + φ0`, `φ_f2 = α − φ0` (eq. 1, rad).
    pub force_angle_geometric_rad: [f64; 2],
    /// `α`: orientation of the interaction line relative to the bisector frame {δ} (rad).
    pub alpha_rad: f64,
    /// `φ0`: half the angle between the tangents at the contacts (eq. 2, rad).
    pub phi0_rad: f64,
    /// `φ = φ2 − φ1 − γs` (eq. 10, rad); NaN for laws without γs.
    pub phi_rad: f64,
    /// `γs` (rad); NaN for laws without it.
    pub gamma_s_rad: f64,
    /// `φ2 − φ1`: the finger shaping (rad).
    pub finger_angle_diff_rad: f64,
    /// `φ0 + γs`: where eq. 27 drives `φ2 − φ1` (rad); NaN for laws without γs.
    pub phi0_plus_gamma_s_rad: f64,
    /// Contact angles `φ_ti` (rad).
    pub contact_angle_rad: [f64; 2],
    /// Interaction length `l = ‖p_c2 − p_c1‖` (m).
    pub interaction_length_m: f64,
    /// Fingertip distance `‖p_t2 − p_t1‖` (m).
    pub tip_distance_m: f64,
    /// Angle between the fingertip line `t1t2` and the interaction line `c1c2` (rad).
    pub line_angle_rad: f64,
    /// Fingertip centres (m).
    pub tip_m: [Vec2; 2],
    /// Contact points on the object (m).
    pub contact_point_m: [Vec2; 2],
    /// `V` (eq. 30, J); NaN for laws without a potential.
    pub lyapunov_v_j: f64,
    /// `W` (eq. 31, W), with Remark 1's `γ̇s` term while γs moves.
    pub dissipation_w: f64,
    /// `∫₀ᵗ W dt` (J).
    pub dissipated_j: f64,
    /// Kinetic energy `½ ẋᵀ M_s ẋ` (J).
    pub kinetic_energy_j: f64,
    /// `∫₀ᵗ uᵀq̇ dt`: work of the joint torques (J).
    pub actuator_work_j: f64,
    /// Friction needed, `|λ_i| / f_i`.
    pub friction_needed: [f64; 2],
    /// Largest position residual of the four constraints (m).
    pub max_position_residual_m: f64,
    /// Largest velocity residual `|Aᵀẋ|` (m/s).
    pub max_velocity_residual_m_per_s: f64,
}

/// `φ0`, `α` and the interaction line from the contact geometry (eqs. 1–2).
fn bisector_angles(
    fingers: &[crate::kinematics::FingerKinematics; 2],
    contact: &ContactData,
) -> (f64, f64, Vec2) {
    let phi_t = [contact.frames[0].phi_t_rad, contact.frames[1].phi_t_rad];
    let phi0 = phi0_from_angles(fingers, phi_t);
    let c1c2 = contact.frames[1].point_m - contact.frames[0].point_m;
    // {δ}'s x axis is n_c1 turned by φ0 (R_c1δ = R(φ0)); {L}'s x axis is c1c2.
    let alpha = wrap_angle(c1c2.angle() - contact.frames[0].normal.angle() - phi0);
    (phi0, alpha, c1c2)
}

impl Observables {
    /// The observables of a sample.
    pub fn from_view(view: &SampleView<'_>) -> Self {
        let model: &Model = view.model;
        let (state, data) = (view.state, view.data);
        let controller: &dyn Controller = view.controller;
        let fingers = &data.fingers;
        let contact = &data.contact;
        let lambda = data.dynamics.multipliers_n;
        let f_d = controller.desired_force_n();
        let (e, tip_distance_m) = tip_line(fingers);
        let (phi0, alpha, c1c2) = bisector_angles(fingers, contact);
        let gamma = controller.gamma_s_rad(state.t_secs).unwrap_or(f64::NAN);
        let finger_angle_diff = fingers[1].phi_rad - fingers[0].phi_rad;
        let phi = wrap_angle(finger_angle_diff - gamma);
        let sin_phi = libm::sin(phi);
        let checks = CheckValues::from_view(view);
        let mut out = Self {
            t_secs: state.t_secs,
            q_rad: [[0.0; MAX_LINKS]; 2],
            qdot_rad_per_s: [[0.0; MAX_LINKS]; 2],
            object_pose: [0.0; 3],
            object_velocity: [0.0; 3],
            normal_force_n: [lambda[0], lambda[1]],
            tangential_force_n: [lambda[2], lambda[3]],
            contact_force_n: [
                libm::hypot(lambda[0], lambda[2]),
                libm::hypot(lambda[1], lambda[3]),
            ],
            desired_force_n: f_d,
            delta_f_n: [0.0; 2],
            delta_lambda_n: [0.0; 2],
            delta_n_n: [0.0; 2],
            s_n_n_m: (contact.frames[0].object_to_contact_m.hat()
                - contact.frames[1].object_to_contact_m.hat())
            .dot(e)
                * f_d,
            force_angle_rad: [
                crate::inline_libm::atan2(lambda[2], lambda[0]),
                crate::inline_libm::atan2(lambda[3], lambda[1]),
            ],
            force_angle_geometric_rad: [alpha + phi0, alpha - phi0],
            alpha_rad: alpha,
            phi0_rad: phi0,
            phi_rad: phi,
            gamma_s_rad: gamma,
            finger_angle_diff_rad: wrap_angle(finger_angle_diff),
            phi0_plus_gamma_s_rad: phi0 + gamma,
            contact_angle_rad: [contact.frames[0].phi_t_rad, contact.frames[1].phi_t_rad],
            interaction_length_m: c1c2.norm(),
            tip_distance_m,
            line_angle_rad: libm::asin((e.cross(c1c2) / c1c2.norm()).clamp(-1.0, 1.0)),
            tip_m: [fingers[0].tip_m(), fingers[1].tip_m()],
            contact_point_m: [contact.frames[0].point_m, contact.frames[1].point_m],
            lyapunov_v_j: checks.lyapunov_v_j,
            dissipation_w: data.control.dissipation_w,
            dissipated_j: checks.dissipated_j,
            kinetic_energy_j: checks.kinetic_energy_j,
            actuator_work_j: checks.actuator_work_j,
            friction_needed: [(lambda[2] / lambda[0]).abs(), (lambda[3] / lambda[1]).abs()],
            max_position_residual_m: checks.max_position_residual_m,
            max_velocity_residual_m_per_s: checks.max_velocity_residual_m_per_s,
        };
        for i in 0..2 {
            let off = model.joint_offset(i);
            for k in 0..fingers[i].n {
                out.q_rad[i][k] = state.x[off + k];
                out.qdot_rad_per_s[i][k] = state.xdot[off + k];
            }
            // (−1)^{i+1}: finger 1 → +1, finger 2 → −1.
            let sign = if i == 0 { 1.0 } else { -1.0 };
            let (n, t) = (contact.frames[i].normal, contact.frames[i].tangent);
            out.delta_f_n[i] = lambda[i] - sign * f_d * n.dot(e);
            out.delta_lambda_n[i] = lambda[2 + i] - sign * f_d * t.dot(e);
            out.delta_n_n[i] = sign * f_d * t.dot(e) - sign * f_d * sin_phi;
        }
        let o = model.object_offset();
        out.object_pose.copy_from_slice(&state.x[o..o + 3]);
        out.object_velocity.copy_from_slice(&state.xdot[o..o + 3]);
        out
    }
}

#[cfg(test)]
mod tests;
