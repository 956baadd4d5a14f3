//! Stage 3, control: joint torques from what a controller's sensors give; the shaping controller of the paper (eqs. 9–10) reads only joint data, the fingers' forward kinematics and `r`.

use crate::kinematics::FingerKinematics;
use crate::math::{Vec2, sin_cos};
use crate::model::MAX_LINKS;

/// What joint encoders and the hand's own kinematic model give: no contact information.
#[derive(Clone, Copy, Debug)]
pub struct JointSensors<'a> {
    /// Simulation time (s).
    pub t_secs: f64,
    /// Joint rates `q̇_i` per finger (rad/s).
    pub qdot: [&'a [f64]; 2],
    /// Forward kinematics and Jacobians per finger.
    pub fingers: &'a [FingerKinematics; 2],
    /// Fingertip radius `r` (m).
    pub tip_radius_m: f64,
}

/// What stage 3 produces.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlOutput {
    /// Joint torques `u_i` of both fingers (N·m).
    pub torques: [[f64; MAX_LINKS]; 2],
    /// The power the law's joint damping dissipates, `W = Σ k_vi ‖q̇_i‖²` (W, eq. 31).
    pub dissipation_w: f64,
}

/// A control law: joint torques from its sensors.
pub trait Controller {
    /// Writes the joint torques and the damping power into `out`.
    fn control(&self, sensors: &JointSensors<'_>, out: &mut ControlOutput);

    /// The law's artificial potential (J), for laws that have one: for the shaping controller
    /// `f_d ‖p_t1 − p_t2‖ + f_d r (1 − cos φ)`, so that eq. 30's `V` is the kinetic energy plus
    /// this.
    fn potential_j(&self, sensors: &JointSensors<'_>) -> Option<f64>;
}

/// `W = Σ k_vi ‖q̇_i‖²` (W).
fn damping_power_w(kv: [f64; 2], qdot: [&[f64]; 2]) -> f64 {
    let mut w = 0.0;
    for (i, q) in qdot.iter().enumerate() {
        w += kv[i] * q.iter().map(|v| v * v).sum::<f64>();
    }
    w
}

/// The paper's controller, eq. 9: `u_i = −k_vi q̇_i − (−1)^i f_d J_viᵀ (p_t2 − p_t1)/‖p_t2 − p_t1‖
/// − (−1)^i r f_d sin φ J_ωiᵀ`, with `φ = φ2 − φ1 − γ_s` (eq. 10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapingController {
    /// Joint damping `k_vi` per finger (N·m·s/rad).
    pub kv: [f64; 2],
    /// Desired grasping force `f_d` (N).
    pub f_d_n: f64,
    /// Desired finger shaping `γ_s` (rad).
    pub gamma_s_rad: f64,
}

impl ShapingController {
    /// `φ = φ2 − φ1 − γ_s` (eq. 10), in rad.
    pub fn phi_rad(&self, fingers: &[FingerKinematics; 2]) -> f64 {
        fingers[1].phi_rad - fingers[0].phi_rad - self.gamma_s_rad
    }
}

/// Unit vector from fingertip 1 to fingertip 2 and the distance between the tips.
fn tip_line(fingers: &[FingerKinematics; 2]) -> (Vec2, f64) {
    let d = fingers[1].tip_m() - fingers[0].tip_m();
    let len = d.norm();
    (d / len, len)
}

impl Controller for ShapingController {
    fn control(&self, sensors: &JointSensors<'_>, out: &mut ControlOutput) {
        let (e, _) = tip_line(sensors.fingers);
        let (sin_phi, _) = sin_cos(self.phi_rad(sensors.fingers));
        for (i, kin) in sensors.fingers.iter().enumerate() {
            // (−1)^i with the paper's 1-based i: finger 1 → −1, finger 2 → +1.
            let sign = if i == 0 { -1.0 } else { 1.0 };
            for k in 0..kin.n {
                out.torques[i][k] = -self.kv[i] * sensors.qdot[i][k]
                    - sign * self.f_d_n * kin.jv[k].dot(e)
                    - sign * sensors.tip_radius_m * self.f_d_n * sin_phi;
            }
        }
        out.dissipation_w = damping_power_w(self.kv, sensors.qdot);
    }

    fn potential_j(&self, sensors: &JointSensors<'_>) -> Option<f64> {
        let (_, distance) = tip_line(sensors.fingers);
        let (_, cos_phi) = sin_cos(self.phi_rad(sensors.fingers));
        Some(self.f_d_n * distance + self.f_d_n * sensors.tip_radius_m * (1.0 - cos_phi))
    }
}
