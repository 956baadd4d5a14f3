//! The server's messages (`started`, `frame`, `ack`, `event`, `ended`, `error`): one tagged
//! enum, [`ServerMessage`], serialized to JSON text in one place ([`ServerMessage::to_text`]).

use serde::Serialize;
use sim_core::live::LawParameters;
use sim_core::math::rad_to_deg;
use sim_core::observe::Observables;

use super::protocol::Speed;
use crate::outputs::summary::{Adjustment, EventEntry, Summary};
use crate::service::error::{ApiError, ErrorBody};

/// A message of the server, tagged by `"type"`.
#[derive(Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub(super) enum ServerMessage<'a> {
    /// A run started: its scenario, law and pacing.
    Started(StartedMessage<'a>),
    /// One frame: state and observables.
    Frame(FrameMessage<'a>),
    /// A control message was carried out.
    Ack(AckMessage),
    /// A health event of the run.
    Event(EventMessage),
    /// The run ended.
    Ended(EndedMessage<'a>),
    /// A message was refused (the body of [`ApiError`]).
    Error(ErrorBody),
}

impl ServerMessage<'_> {
    /// The JSON text of the message.
    pub(super) fn to_text(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// `started`: sent once per `start`, before frame 0.
#[derive(Serialize)]
pub(super) struct StartedMessage<'a> {
    pub(super) scenario: &'a str,
    pub(super) law: LawParameters,
    pub(super) n_joints: [usize; 2],
    pub(super) duration_secs: f64,
    pub(super) rate_hz: f64,
    pub(super) speed: Speed,
    /// `null` at speed `max`.
    pub(super) frame_period_secs: Option<f64>,
    pub(super) frame_sim_secs: f64,
    pub(super) tip_radius_m: f64,
    pub(super) initial_adjustment: Adjustment,
}

/// `ack`: `of` the command, at simulated time `t`; `set` adds the law's parameters.
#[derive(Serialize)]
pub(super) struct AckMessage {
    pub(super) of: &'static str,
    pub(super) t: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) parameters: Option<LawParameters>,
}

/// `ended`: the status, the time and the run's summary.
#[derive(Serialize)]
pub(super) struct EndedMessage<'a> {
    pub(super) status: &'a str,
    pub(super) t: f64,
    pub(super) summary: Summary,
}

/// One frame: the observables of a state, with its place in the stream.
#[derive(Clone, Debug)]
pub(super) struct Frame {
    pub(super) seq: u64,
    pub(super) dropped: u64,
    pub(super) n_joints: [usize; 2],
    pub(super) obs: Observables,
}

/// `frame`: the state and observables at `t`, with its place in the stream.
#[derive(Serialize)]
pub(super) struct FrameMessage<'a> {
    pub(super) seq: u64,
    pub(super) t: f64,
    pub(super) dropped: u64,
    pub(super) state: FrameState<'a>,
    pub(super) observables: FrameObservables,
}

#[derive(Serialize)]
pub(super) struct FrameState<'a> {
    pub(super) q_rad: [&'a [f64]; 2],
    pub(super) qdot_rad_per_s: [&'a [f64]; 2],
    pub(super) object: ObjectState,
}

#[derive(Serialize)]
pub(super) struct ObjectState {
    pub(super) x_m: f64,
    pub(super) y_m: f64,
    pub(super) theta_rad: f64,
    pub(super) vx_m_per_s: f64,
    pub(super) vy_m_per_s: f64,
    pub(super) omega_rad_per_s: f64,
}

/// The observables of record/summary, named as there with their units; NaN (a quantity the law
/// does not define) is `null`.
#[derive(Serialize)]
pub(super) struct FrameObservables {
    pub(super) f_c_n: [f64; 2],
    pub(super) f_n: [f64; 2],
    pub(super) lambda_n: [f64; 2],
    pub(super) delta_f_n: [f64; 2],
    pub(super) delta_lambda_n: [f64; 2],
    pub(super) delta_n_n: [f64; 2],
    pub(super) s_n_nm: f64,
    pub(super) alpha_deg: f64,
    pub(super) phi0_deg: f64,
    pub(super) phi_deg: f64,
    pub(super) gamma_s_deg: f64,
    pub(super) phi2_minus_phi1_deg: f64,
    pub(super) force_angle_deg: [f64; 2],
    pub(super) force_angle_geometric_deg: [f64; 2],
    pub(super) line_angle_deg: f64,
    pub(super) contact_angle_deg: [f64; 2],
    pub(super) interaction_length_m: f64,
    pub(super) tip_distance_m: f64,
    pub(super) tip_m: [[f64; 2]; 2],
    pub(super) contact_point_m: [[f64; 2]; 2],
    pub(super) v_j: f64,
    pub(super) w_w: f64,
    pub(super) kinetic_j: f64,
    pub(super) dissipated_j: f64,
    pub(super) actuator_work_j: f64,
    pub(super) friction_needed: [f64; 2],
    pub(super) max_position_residual_m: f64,
}

impl Frame {
    pub(super) fn to_json(&self) -> String {
        let o = &self.obs;
        let deg = rad_to_deg;
        let [n0, n1] = self.n_joints;
        let message = FrameMessage {
            seq: self.seq,
            t: o.t_secs,
            dropped: self.dropped,
            state: FrameState {
                q_rad: [&o.q_rad[0][..n0], &o.q_rad[1][..n1]],
                qdot_rad_per_s: [&o.qdot_rad_per_s[0][..n0], &o.qdot_rad_per_s[1][..n1]],
                object: ObjectState {
                    x_m: o.object_pose[0],
                    y_m: o.object_pose[1],
                    theta_rad: o.object_pose[2],
                    vx_m_per_s: o.object_velocity[0],
                    vy_m_per_s: o.object_velocity[1],
                    omega_rad_per_s: o.object_velocity[2],
                },
            },
            observables: FrameObservables {
                f_c_n: o.contact_force_n,
                f_n: o.normal_force_n,
                lambda_n: o.tangential_force_n,
                delta_f_n: o.delta_f_n,
                delta_lambda_n: o.delta_lambda_n,
                delta_n_n: o.delta_n_n,
                s_n_nm: o.s_n_n_m,
                alpha_deg: deg(o.alpha_rad),
                phi0_deg: deg(o.phi0_rad),
                phi_deg: deg(o.phi_rad),
                gamma_s_deg: deg(o.gamma_s_rad),
                phi2_minus_phi1_deg: deg(o.finger_angle_diff_rad),
                force_angle_deg: o.force_angle_rad.map(deg),
                force_angle_geometric_deg: o.force_angle_geometric_rad.map(deg),
                line_angle_deg: deg(o.line_angle_rad),
                contact_angle_deg: o.contact_angle_rad.map(deg),
                interaction_length_m: o.interaction_length_m,
                tip_distance_m: o.tip_distance_m,
                tip_m: o.tip_m.map(|p| [p.x, p.y]),
                contact_point_m: o.contact_point_m.map(|p| [p.x, p.y]),
                v_j: o.lyapunov_v_j,
                w_w: o.dissipation_w,
                kinetic_j: o.kinetic_energy_j,
                dissipated_j: o.dissipated_j,
                actuator_work_j: o.actuator_work_j,
                friction_needed: o.friction_needed,
                max_position_residual_m: o.max_position_residual_m,
            },
        };
        ServerMessage::Frame(message).to_text()
    }
}

/// The `error` message of `e`.
pub(super) fn error_message(e: &ApiError) -> String {
    tracing::debug!(code = e.code(), message = %e, "live message refused");
    ServerMessage::Error(e.body()).to_text()
}

/// The `ack` message of the command `of` at `t`.
pub(super) fn ack(of: &'static str, t: f64, parameters: Option<LawParameters>) -> String {
    ServerMessage::Ack(AckMessage { of, t, parameters }).to_text()
}

/// `{"type":"event","t","event":{"kind","finger","corner","time_secs","action"}}`: a health
/// event of the run, sent before the first frame at or after its time.
#[derive(Serialize)]
pub(super) struct EventMessage {
    /// The simulated time of the frame it precedes (s).
    pub(super) t: f64,
    pub(super) event: EventEntry,
}

#[cfg(test)]
mod tests {
    use serde_json::Value;
    use sim_core::live::LiveSimulation;
    use sim_core::scenario::presets;

    use super::*;

    #[test]
    fn frames_serialize_with_named_fields_and_null_for_undefined_quantities() {
        let mut sc = presets::get("fig4_tactile").expect("preset");
        sc.duration_secs = 0.01;
        let sim = LiveSimulation::start(sc.build().expect("build")).expect("start");
        let frame = Frame {
            seq: 3,
            dropped: 1,
            n_joints: [3, 3],
            obs: sim.observables(),
        };
        let v: Value = serde_json::from_str(&frame.to_json()).expect("json");
        assert_eq!(v["type"], "frame");
        assert_eq!(v["seq"], 3);
        assert_eq!(v["dropped"], 1);
        assert_eq!(v["state"]["q_rad"][0].as_array().map(Vec::len), Some(3));
        assert!(v["observables"]["f_c_n"][1].is_f64());
        assert!(v["observables"]["phi_deg"].is_null());
        assert!(v["observables"]["gamma_s_deg"].is_null());
    }
}
