//! The forward pipeline: `State` (what evolves), `Data` (what is derived) and `forward`, which runs the stages in order — 1 kinematics → 2 contact → 3 control → 4 dynamics; stage 5, integration, lives in `simulation`.

use crate::contact::{ContactData, RollingAnchors, contact_stage};
use crate::control::{ControlInputs, ControlOutput, Controller, ControllerMemory, JointSensors};
use crate::dynamics::{DynamicsData, DynamicsError, dynamics_stage};
use crate::kinematics::{FingerKinematics, finger_kinematics};
use crate::model::{MAX_DOF, Model};

/// The evolving state: positions, velocities, time, the rolling anchors fixed at the start, and
/// two energy integrals kept for the audits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// Simulation time (s).
    pub t_secs: f64,
    /// `x = [q1ᵀ q2ᵀ x_o y_o θ_o]ᵀ` (rad, m); the first `n_dof` entries are used.
    pub x: [f64; MAX_DOF],
    /// `ẋ` (rad/s, m/s).
    pub xdot: [f64; MAX_DOF],
    /// Where the rolling constraints were anchored.
    pub anchors: RollingAnchors,
    /// `∫ Σ u_iᵀ q̇_i dt`: work done by the joint torques since the start (J).
    pub actuator_work_j: f64,
    /// `∫ W dt` (eq. 31): energy dissipated by the controller's damping since the start (J).
    pub dissipated_j: f64,
    /// What the controller remembers from the start.
    pub memory: ControllerMemory,
}

impl State {
    /// A state at rest at `x` (the first `n_dof` entries), at time 0, anchors unset.
    pub fn at_rest(x: &[f64]) -> Self {
        let mut s = Self {
            t_secs: 0.0,
            x: [0.0; MAX_DOF],
            xdot: [0.0; MAX_DOF],
            anchors: RollingAnchors::default(),
            actuator_work_j: 0.0,
            dissipated_j: 0.0,
            memory: ControllerMemory::default(),
        };
        s.x[..x.len()].copy_from_slice(x);
        s
    }
}

/// Scratch data derived from a state by [`forward`]; every field belongs to one stage.
#[derive(Clone, Copy, Debug, Default)]
pub struct Data {
    /// Stage 1: kinematics of each finger.
    pub fingers: [FingerKinematics; 2],
    /// Stage 2: contact frames, constraint rows, bias and residuals.
    pub contact: ContactData,
    /// Stage 3: joint torques `u_i` and the damping power.
    pub control: ControlOutput,
    /// Stage 4: accelerations and contact forces.
    pub dynamics: DynamicsData,
    /// Warm starts of the closest-point searches (the previous contact parameters).
    pub hints: [Option<f64>; 2],
}

impl Data {
    /// Kinetic energy of the whole system `½ ẋᵀ M_s ẋ` (J), from stage 1 and the object twist.
    pub fn kinetic_energy_j(&self, model: &Model, xdot: &[f64]) -> f64 {
        let mut e = 0.0;
        for (i, kin) in self.fingers.iter().enumerate() {
            let off = model.joint_offset(i);
            e += kin.kinetic_energy_j(&xdot[off..off + kin.n]);
        }
        let o = model.object_offset();
        let object = model.object();
        e + 0.5 * object.mass_kg * (xdot[o] * xdot[o] + xdot[o + 1] * xdot[o + 1])
            + 0.5 * object.inertia_kg_m2 * xdot[o + 2] * xdot[o + 2]
    }

    /// Power of the joint torques `Σ u_iᵀ q̇_i` (W).
    pub fn actuator_power_w(&self, model: &Model, xdot: &[f64]) -> f64 {
        let mut p = 0.0;
        for (i, kin) in self.fingers.iter().enumerate() {
            let off = model.joint_offset(i);
            for k in 0..kin.n {
                p += self.control.torques[i][k] * xdot[off + k];
            }
        }
        p
    }
}

/// Stages 1 and 2 only: kinematics and contact geometry of a configuration.
pub fn kinematics_and_contact(
    model: &Model,
    x: &[f64],
    xdot: &[f64],
    anchors: &RollingAnchors,
    data: &mut Data,
) {
    for i in 0..2 {
        let off = model.joint_offset(i);
        let n = model.fingers()[i].n_joints();
        finger_kinematics(
            &model.fingers()[i],
            &x[off..off + n],
            &xdot[off..off + n],
            &mut data.fingers[i],
        );
    }
    contact_stage(
        model,
        x,
        xdot,
        &data.fingers,
        anchors,
        &mut data.hints,
        &mut data.contact,
    );
}

/// What joint encoders and the hand model give a controller at `(t, ẋ)`, from stage 1.
pub fn joint_sensors<'a>(
    model: &Model,
    t_secs: f64,
    xdot: &'a [f64],
    data: &'a Data,
) -> JointSensors<'a> {
    let off2 = model.joint_offset(1);
    let n2 = model.fingers()[1].n_joints();
    JointSensors {
        t_secs,
        qdot: [&xdot[..off2], &xdot[off2..off2 + n2]],
        fingers: &data.fingers,
        tip_radius_m: model.tip_radius_m(),
    }
}

/// Everything a controller may be given at `(t, ẋ)`, from stages 1 and 2 and the memory.
pub fn control_inputs<'a>(
    model: &Model,
    t_secs: f64,
    xdot: &'a [f64],
    memory: &'a ControllerMemory,
    data: &'a Data,
) -> ControlInputs<'a> {
    ControlInputs {
        joints: joint_sensors(model, t_secs, xdot, data),
        contact: &data.contact,
        memory,
    }
}

/// Runs stages 1–4 at `(t, x, ẋ)`.
///
/// # Errors
/// [`DynamicsError`] from stage 4.
pub fn forward(
    model: &Model,
    controller: &dyn Controller,
    t_secs: f64,
    x: &[f64],
    xdot: &[f64],
    anchors: &RollingAnchors,
    memory: &ControllerMemory,
    data: &mut Data,
) -> Result<(), DynamicsError> {
    // 1 kinematics, 2 contact
    kinematics_and_contact(model, x, xdot, anchors, data);
    // 3 control
    let mut control = ControlOutput::default();
    controller.control(
        &control_inputs(model, t_secs, xdot, memory, data),
        &mut control,
    );
    data.control = control;
    // 4 dynamics
    dynamics_stage(
        model,
        &data.fingers,
        &data.contact,
        &data.control.torques,
        &mut data.dynamics,
    )
}
