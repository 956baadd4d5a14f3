//! Stage 3, control: joint torques from what each law's sensors give — the shaping controller of the paper (eqs. 9–10) and the estimator law \[23\] read joint data and forward kinematics only; the tactile law \[24\] also reads contact frames through a sensor model with angular error and noise.

use crate::contact::ContactData;
use crate::kinematics::FingerKinematics;
use crate::math::{PI, Vec2, sin_cos, wrap_angle};
use crate::model::MAX_LINKS;
use crate::rng::splitmix64;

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

/// Controller memory, part of the state: what a law remembers from the start of the run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerMemory {
    /// `φ_i(0)`, the fingertip orientations at the start (rad): the estimator \[23\] integrates
    /// `J_ωi q̇_i` from there, `∫₀ᵗ J_ωi q̇_i dτ = φ_i(t) − φ_i(0)`.
    pub phi_start_rad: [f64; 2],
}

/// Everything stage 3 may be given. Each law passes on only what its sensors see: the shaping
/// and estimator laws use `joints` (and `memory`); only the tactile law reads `contact`, and
/// only through its [`TactileSensor`].
#[derive(Clone, Copy, Debug)]
pub struct ControlInputs<'a> {
    /// Joint encoders and forward kinematics.
    pub joints: JointSensors<'a>,
    /// The true contact geometry of stage 2 (what a perfect tactile sensor would see).
    pub contact: &'a ContactData,
    /// Controller memory.
    pub memory: &'a ControllerMemory,
}

/// What stage 3 produces.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlOutput {
    /// Joint torques `u_i` of both fingers (N·m).
    pub torques: [[f64; MAX_LINKS]; 2],
    /// The power that leaves the closed loop's energy `V`: the joint damping
    /// `W = Σ k_vi ‖q̇_i‖²` (eq. 31), plus `f_d r γ̇_s sin φ` while γs moves (Remark 1) (W).
    pub dissipation_w: f64,
}

/// A control law.
pub trait Controller {
    /// Writes the joint torques and the dissipated power into `out`.
    fn control(&self, inputs: &ControlInputs<'_>, out: &mut ControlOutput);

    /// The law's artificial potential (J), for laws that have one, so that eq. 30's `V` is the
    /// kinetic energy plus this: for the shaping controller `f_d ‖p_t1 − p_t2‖ + f_d r (1 − cos φ)`.
    /// `None` (the default) for a law without one.
    fn potential_j(&self, inputs: &ControlInputs<'_>) -> Option<f64> {
        let _ = inputs;
        None
    }

    /// The desired grasping force `f_d` (N).
    fn desired_force_n(&self) -> f64;

    /// The finger shaping `γ_s(t)` (rad), for laws that have one; `None` (the default) for a
    /// law without γs.
    fn gamma_s_rad(&self, t_secs: f64) -> Option<f64> {
        let _ = t_secs;
        None
    }

    /// What the theory predicts at equilibrium, for laws it covers.
    fn equilibrium_theory(&self) -> Option<EquilibriumTheory> {
        None
    }
}

/// What the report needs to know of the law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EquilibriumTheory {
    /// The shaping controller: `f_ci = f_d`, `α = 0`, `φ = φ0`, `φ2 − φ1 = φ0 + γs`, …
    Shaping {
        /// `f_d` (N).
        f_d_n: f64,
    },
    /// A law that settles with `f_ci = f_d` and `α = 0` but has no γs (the tactile law \[24\]).
    ForceAlongInteractionLine {
        /// `f_d` (N).
        f_d_n: f64,
    },
    /// The estimator law \[23\]: `f_ci = f_d/(2r)(l + 2r cos φ0)`.
    Estimator {
        /// `f_d` (N).
        f_d_n: f64,
    },
}

/// How γs evolves (Remark 1 allows a time-varying γs between an initial and a final value).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GammaSchedule {
    /// `γs` fixed.
    Constant {
        /// The value (rad).
        value_rad: f64,
    },
    /// `γs` jumps from `initial_rad` to `final_rad` at `at_secs`.
    Step {
        /// Before (rad).
        initial_rad: f64,
        /// After (rad).
        final_rad: f64,
        /// When (s).
        at_secs: f64,
    },
    /// Linear from `initial_rad` at `start_secs` to `final_rad` `duration_secs` later.
    LinearRamp {
        /// Before (rad).
        initial_rad: f64,
        /// After (rad).
        final_rad: f64,
        /// Start (s).
        start_secs: f64,
        /// Length (s), > 0.
        duration_secs: f64,
    },
    /// The smooth (C¹, cosine) ramp from `initial_rad` to `final_rad`: zero rate at both ends.
    SmoothRamp {
        /// Before (rad).
        initial_rad: f64,
        /// After (rad).
        final_rad: f64,
        /// Start (s).
        start_secs: f64,
        /// Length (s), > 0.
        duration_secs: f64,
    },
}

impl GammaSchedule {
    /// `(γs(t), γ̇s(t))` in rad and rad/s.
    pub fn at(&self, t_secs: f64) -> (f64, f64) {
        match *self {
            Self::Constant { value_rad } => (value_rad, 0.0),
            Self::Step {
                initial_rad,
                final_rad,
                at_secs,
            } => (
                if t_secs < at_secs {
                    initial_rad
                } else {
                    final_rad
                },
                0.0,
            ),
            Self::LinearRamp {
                initial_rad,
                final_rad,
                start_secs,
                duration_secs,
            }
            | Self::SmoothRamp {
                initial_rad,
                final_rad,
                start_secs,
                duration_secs,
            } => {
                let u = (t_secs - start_secs) / duration_secs;
                if u <= 0.0 {
                    (initial_rad, 0.0)
                } else if u >= 1.0 {
                    (final_rad, 0.0)
                } else {
                    let delta = final_rad - initial_rad;
                    if matches!(self, Self::LinearRamp { .. }) {
                        (initial_rad + delta * u, delta / duration_secs)
                    } else {
                        let (s, c) = sin_cos(PI * u);
                        (
                            initial_rad + 0.5 * delta * (1.0 - c),
                            0.5 * delta * PI * s / duration_secs,
                        )
                    }
                }
            }
        }
    }

    /// The value the schedule ends at (rad).
    pub fn final_rad(&self) -> f64 {
        match *self {
            Self::Constant { value_rad } => value_rad,
            Self::Step { final_rad, .. }
            | Self::LinearRamp { final_rad, .. }
            | Self::SmoothRamp { final_rad, .. } => final_rad,
        }
    }

    /// The last time at which γs changes (s); `None` for a constant.
    pub fn settles_at_secs(&self) -> Option<f64> {
        match *self {
            Self::Constant { .. } => None,
            Self::Step { at_secs, .. } => Some(at_secs),
            Self::LinearRamp {
                start_secs,
                duration_secs,
                ..
            }
            | Self::SmoothRamp {
                start_secs,
                duration_secs,
                ..
            } => Some(start_secs + duration_secs),
        }
    }
}

/// Unit vector from fingertip 1 to fingertip 2 and the distance between the tips.
pub fn tip_line(fingers: &[FingerKinematics; 2]) -> (Vec2, f64) {
    let d = fingers[1].tip_m() - fingers[0].tip_m();
    let len = d.norm();
    (d / len, len)
}

/// `W = Σ k_vi ‖q̇_i‖²` (W).
fn damping_power_w(kv: [f64; 2], qdot: [&[f64]; 2]) -> f64 {
    let mut w = 0.0;
    for (i, q) in qdot.iter().enumerate() {
        w += kv[i] * q.iter().map(|v| v * v).sum::<f64>();
    }
    w
}

/// `(−1)^i` with the paper's 1-based finger number: finger 1 (index 0) → −1, finger 2 → +1.
fn paper_sign(index: usize) -> f64 {
    if index == 0 { -1.0 } else { 1.0 }
}

/// The paper's controller, eq. 9: `u_i = −k_vi q̇_i − (−1)^i f_d J_viᵀ (p_t2 − p_t1)/‖p_t2 − p_t1‖
/// − (−1)^i r f_d sin φ J_ωiᵀ`, with `φ = φ2 − φ1 − γ_s` (eq. 10). Needs no contact information.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapingController {
    /// Joint damping `k_vi` per finger (N·m·s/rad).
    pub kv: [f64; 2],
    /// Desired grasping force `f_d` (N).
    pub f_d_n: f64,
    /// Desired finger shaping `γ_s(t)`.
    pub gamma_s: GammaSchedule,
}

impl ShapingController {
    /// A shaping controller with constant `γ_s` (rad).
    pub fn constant(kv: [f64; 2], f_d_n: f64, gamma_s_rad: f64) -> Self {
        Self {
            kv,
            f_d_n,
            gamma_s: GammaSchedule::Constant {
                value_rad: gamma_s_rad,
            },
        }
    }

    /// `φ = φ2 − φ1 − γ_s` (eq. 10), in rad, for a given `γ_s`.
    pub fn phi_rad(fingers: &[FingerKinematics; 2], gamma_s_rad: f64) -> f64 {
        fingers[1].phi_rad - fingers[0].phi_rad - gamma_s_rad
    }

    /// Eq. 9 from joint data alone.
    pub fn torques(&self, joints: &JointSensors<'_>, out: &mut ControlOutput) {
        let (e, _) = tip_line(joints.fingers);
        let (gamma, gamma_rate) = self.gamma_s.at(joints.t_secs);
        let (sin_phi, _) = sin_cos(Self::phi_rad(joints.fingers, gamma));
        let r = joints.tip_radius_m;
        for (i, kin) in joints.fingers.iter().enumerate() {
            let sign = paper_sign(i);
            for k in 0..kin.n {
                out.torques[i][k] = -self.kv[i] * joints.qdot[i][k]
                    - sign * self.f_d_n * kin.jv[k].dot(e)
                    - sign * r * self.f_d_n * sin_phi;
            }
        }
        out.dissipation_w =
            damping_power_w(self.kv, joints.qdot) + self.f_d_n * r * gamma_rate * sin_phi;
    }
}

impl Controller for ShapingController {
    fn control(&self, inputs: &ControlInputs<'_>, out: &mut ControlOutput) {
        self.torques(&inputs.joints, out);
    }

    fn potential_j(&self, inputs: &ControlInputs<'_>) -> Option<f64> {
        let joints = &inputs.joints;
        let (_, distance) = tip_line(joints.fingers);
        let (gamma, _) = self.gamma_s.at(joints.t_secs);
        let (_, cos_phi) = sin_cos(Self::phi_rad(joints.fingers, gamma));
        Some(self.f_d_n * distance + self.f_d_n * joints.tip_radius_m * (1.0 - cos_phi))
    }

    fn desired_force_n(&self) -> f64 {
        self.f_d_n
    }

    fn gamma_s_rad(&self, t_secs: f64) -> Option<f64> {
        Some(self.gamma_s.at(t_secs).0)
    }

    fn equilibrium_theory(&self) -> Option<EquilibriumTheory> {
        Some(EquilibriumTheory::Shaping { f_d_n: self.f_d_n })
    }
}

/// A tactile sensor's reading of one contact: the frame `{c_i}` as measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TactileReading {
    /// Measured `n_ci`.
    pub normal: [Vec2; 2],
    /// Measured `t_ci`.
    pub tangent: [Vec2; 2],
    /// `φ0` from eq. 2 with the measured contact angles (rad).
    pub phi0_rad: f64,
}

/// How a tactile sensor errs: a fixed angular error per finger on `R_ci = R(φ_i + φ_ti)` (the
/// paper uses +5° and −5°, and 1°), plus optional zero-mean Gaussian noise, sampled and held at
/// `noise_rate_hz` from a seeded generator so that a run is reproducible.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TactileSensor {
    /// Fixed error added to each measured contact-frame angle (rad).
    pub angle_error_rad: [f64; 2],
    /// Standard deviation of the noise on each contact-frame angle (rad); 0 = none.
    pub noise_std_rad: f64,
    /// Rate at which a new noise value is drawn (Hz), > 0.
    pub noise_rate_hz: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl TactileSensor {
    /// A perfect sensor.
    pub const PERFECT: Self = Self {
        angle_error_rad: [0.0; 2],
        noise_std_rad: 0.0,
        noise_rate_hz: 1000.0,
        seed: 0,
    };

    /// The error on finger `i`'s contact-frame angle at time `t` (rad).
    pub fn error_rad(&self, finger: usize, t_secs: f64) -> f64 {
        let mut e = self.angle_error_rad[finger];
        if self.noise_std_rad > 0.0 {
            #[expect(
                clippy::cast_possible_truncation,
                clippy::cast_sign_loss,
                reason = "the sample index of a non-negative time; saturates, never wraps"
            )]
            let k = libm::floor(t_secs.max(0.0) * self.noise_rate_hz) as u64;
            e += self.noise_std_rad * gaussian(self.seed, k, finger as u64);
        }
        e
    }

    /// Reads the contact frames of stage 2 with this sensor's errors.
    pub fn read(
        &self,
        t_secs: f64,
        fingers: &[FingerKinematics; 2],
        contact: &ContactData,
    ) -> TactileReading {
        let mut normal = [Vec2::ZERO; 2];
        let mut tangent = [Vec2::ZERO; 2];
        let mut phi_t = [0.0; 2];
        for i in 0..2 {
            let error = self.error_rad(i, t_secs);
            let n = contact.frames[i].normal.rotated(error);
            normal[i] = n;
            tangent[i] = n.perp();
            phi_t[i] = contact.frames[i].phi_t_rad + error;
        }
        TactileReading {
            normal,
            tangent,
            phi0_rad: phi0_from_angles(fingers, phi_t),
        }
    }
}

/// `φ0` from eq. 2, `2φ0 + π = φ2 − φ1 + φ_t2 − φ_t1`, reduced to (−π/2, π/2] (rad).
pub fn phi0_from_angles(fingers: &[FingerKinematics; 2], phi_t_rad: [f64; 2]) -> f64 {
    0.5 * wrap_angle(fingers[1].phi_rad - fingers[0].phi_rad + phi_t_rad[1] - phi_t_rad[0] - PI)
}

/// A standard normal value determined by `(seed, k, stream)` (Box–Muller on two `SplitMix64` draws).
fn gaussian(seed: u64, k: u64, stream: u64) -> f64 {
    let base = splitmix64(seed ^ splitmix64(k.wrapping_mul(2).wrapping_add(stream << 48)));
    let unit = |bits: u64| ((bits >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u1 = unit(base);
    let u2 = unit(splitmix64(base));
    libm::sqrt(-2.0 * libm::log(u1)) * sin_cos(2.0 * PI * u2).1
}

/// The tactile controller of \[24\] (section IV): `u_i = −k_vi q̇_i + f_d (D_iiᵀ cos φ0 +
/// (−1)^{i+1} A_iiᵀ sin φ0)`, with `n_ci`, `t_ci` and `φ0` as its tactile sensor measures them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TactileController {
    /// Joint damping `k_vi` per finger (N·m·s/rad).
    pub kv: [f64; 2],
    /// Desired grasping force `f_d` (N).
    pub f_d_n: f64,
    /// The sensor.
    pub sensor: TactileSensor,
}

impl TactileController {
    /// The law from joint data and a tactile reading.
    pub fn torques(
        &self,
        joints: &JointSensors<'_>,
        touch: &TactileReading,
        out: &mut ControlOutput,
    ) {
        let (sin_phi0, cos_phi0) = sin_cos(touch.phi0_rad);
        let r = joints.tip_radius_m;
        for (i, kin) in joints.fingers.iter().enumerate() {
            // (−1)^{i+1}: finger 1 → +1, finger 2 → −1.
            let sign = -paper_sign(i);
            let (n, t) = (touch.normal[i], touch.tangent[i]);
            for k in 0..kin.n {
                let d = n.dot(kin.jv[k]);
                let a = t.dot(kin.jv[k]) + r;
                out.torques[i][k] = -self.kv[i] * joints.qdot[i][k]
                    + self.f_d_n * (d * cos_phi0 + sign * a * sin_phi0);
            }
        }
        out.dissipation_w = damping_power_w(self.kv, joints.qdot);
    }
}

impl Controller for TactileController {
    fn control(&self, inputs: &ControlInputs<'_>, out: &mut ControlOutput) {
        let touch = self
            .sensor
            .read(inputs.joints.t_secs, inputs.joints.fingers, inputs.contact);
        self.torques(&inputs.joints, &touch, out);
    }

    fn desired_force_n(&self) -> f64 {
        self.f_d_n
    }

    fn equilibrium_theory(&self) -> Option<EquilibriumTheory> {
        Some(EquilibriumTheory::ForceAlongInteractionLine { f_d_n: self.f_d_n })
    }
}

/// The sensorless controller of \[23\] with its tangential-force estimator (section IV):
/// `u_i = −k_vi q̇_i + (−1)^i f_d/(2r) J_viᵀ (p_t1 − p_t2) − J_ωiᵀ r N̂_i`,
/// `N̂_i = (r/γ_i) ∫₀ᵗ J_ωi q̇_i dτ = (r/γ_i)(φ_i(t) − φ_i(0))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorController {
    /// Joint damping `k_vi` per finger (N·m·s/rad).
    pub kv: [f64; 2],
    /// The force constant `f_d` (N); the grasp settles at `f_d/(2r)(l + 2r cos φ0)`.
    pub f_d_n: f64,
    /// Estimator gains `γ_i` per finger, > 0.
    pub gain: [f64; 2],
}

impl EstimatorController {
    /// The estimates `N̂_i` (N) from joint data and the controller memory.
    pub fn estimates_n(&self, joints: &JointSensors<'_>, memory: &ControllerMemory) -> [f64; 2] {
        let r = joints.tip_radius_m;
        [0, 1].map(|i| r / self.gain[i] * (joints.fingers[i].phi_rad - memory.phi_start_rad[i]))
    }

    /// The law from joint data and its memory.
    pub fn torques(
        &self,
        joints: &JointSensors<'_>,
        memory: &ControllerMemory,
        out: &mut ControlOutput,
    ) {
        let r = joints.tip_radius_m;
        let n_hat = self.estimates_n(joints, memory);
        let p1_minus_p2 = joints.fingers[0].tip_m() - joints.fingers[1].tip_m();
        for (i, kin) in joints.fingers.iter().enumerate() {
            let sign = paper_sign(i);
            for k in 0..kin.n {
                out.torques[i][k] = -self.kv[i] * joints.qdot[i][k]
                    + sign * self.f_d_n / (2.0 * r) * kin.jv[k].dot(p1_minus_p2)
                    - r * n_hat[i];
            }
        }
        out.dissipation_w = damping_power_w(self.kv, joints.qdot);
    }
}

impl Controller for EstimatorController {
    fn control(&self, inputs: &ControlInputs<'_>, out: &mut ControlOutput) {
        self.torques(&inputs.joints, inputs.memory, out);
    }

    fn desired_force_n(&self) -> f64 {
        self.f_d_n
    }

    fn equilibrium_theory(&self) -> Option<EquilibriumTheory> {
        Some(EquilibriumTheory::Estimator { f_d_n: self.f_d_n })
    }
}

/// The three laws of the paper behind one type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControlLaw {
    /// The paper's shaping controller (eqs. 9–10).
    Shaping(ShapingController),
    /// The tactile controller \[24\].
    Tactile(TactileController),
    /// The estimator controller \[23\].
    Estimator(EstimatorController),
}

impl ControlLaw {
    /// The law as a trait object.
    pub fn as_controller(&self) -> &dyn Controller {
        match self {
            Self::Shaping(c) => c,
            Self::Tactile(c) => c,
            Self::Estimator(c) => c,
        }
    }
}

impl Controller for ControlLaw {
    fn control(&self, inputs: &ControlInputs<'_>, out: &mut ControlOutput) {
        self.as_controller().control(inputs, out);
    }

    fn potential_j(&self, inputs: &ControlInputs<'_>) -> Option<f64> {
        self.as_controller().potential_j(inputs)
    }

    fn desired_force_n(&self) -> f64 {
        self.as_controller().desired_force_n()
    }

    fn gamma_s_rad(&self, t_secs: f64) -> Option<f64> {
        self.as_controller().gamma_s_rad(t_secs)
    }

    fn equilibrium_theory(&self) -> Option<EquilibriumTheory> {
        self.as_controller().equilibrium_theory()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_start_and_end_where_they_say_and_their_rate_is_the_derivative() {
        let schedules = [
            GammaSchedule::LinearRamp {
                initial_rad: 0.2,
                final_rad: 1.4,
                start_secs: 0.5,
                duration_secs: 2.0,
            },
            GammaSchedule::SmoothRamp {
                initial_rad: 0.2,
                final_rad: 1.4,
                start_secs: 0.5,
                duration_secs: 2.0,
            },
        ];
        for s in schedules {
            assert_eq!(s.at(0.0), (0.2, 0.0));
            assert_eq!(s.at(3.0), (1.4, 0.0));
            for k in 1..20 {
                let t = 0.5 + 0.1 * f64::from(k);
                let h = 1e-6;
                let fd = (s.at(t + h).0 - s.at(t - h).0) / (2.0 * h);
                assert!(
                    (fd - s.at(t).1).abs() < 1e-6,
                    "{s:?} at {t}: {fd} vs {}",
                    s.at(t).1
                );
            }
        }
        let step = GammaSchedule::Step {
            initial_rad: 0.0,
            final_rad: 1.0,
            at_secs: 1.0,
        };
        assert_eq!(step.at(0.999).0, 0.0);
        assert_eq!(step.at(1.0).0, 1.0);
    }

    #[test]
    fn sensor_noise_is_reproducible_zero_mean_and_of_the_given_spread() {
        let sensor = TactileSensor {
            noise_std_rad: 0.01,
            seed: 7,
            ..TactileSensor::PERFECT
        };
        let n = 20_000;
        let samples: Vec<f64> = (0..n)
            .map(|k| sensor.error_rad(0, f64::from(k) * 1e-3))
            .collect();
        let again: Vec<f64> = (0..n)
            .map(|k| sensor.error_rad(0, f64::from(k) * 1e-3))
            .collect();
        assert_eq!(samples, again);
        let mean = samples.iter().sum::<f64>() / f64::from(n);
        let var = samples.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / f64::from(n);
        // Standard error of the mean: 0.01/√20000 ≈ 7e-5.
        assert!(mean.abs() < 3e-4, "mean {mean}");
        assert!(
            (libm::sqrt(var) - 0.01).abs() < 3e-4,
            "std {}",
            libm::sqrt(var)
        );
        // Held within a sample period, and the fingers draw independent values.
        assert_eq!(sensor.error_rad(0, 0.0101), sensor.error_rad(0, 0.0109));
        assert_ne!(sensor.error_rad(0, 0.0101), sensor.error_rad(1, 0.0101));
    }
}
