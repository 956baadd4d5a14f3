//! The JSON summary of a run (`grasplab run --json`, `summary.json`, the REST API): stable keys, angles in degrees, lengths in metres, forces in newtons.

use std::collections::BTreeMap;

use serde::Serialize;
use sim_core::health::{EventKind, EventLog, TimedEvent};
use sim_core::initial::InitialAdjustment;
use sim_core::math::rad_to_deg;
use sim_core::observe::{EquilibriumCheck, EquilibriumReport, Observables};
use sim_core::simulation::Status;

use crate::record::RunRecord;

/// The summary of one run. Key names are part of the public interface: add, never rename.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// The scenario's name.
    pub scenario: String,
    /// `finished`, or the kind of the event that stopped the run: `contact_lost`, `slipping`,
    /// `left_smooth_region`, `contact_off_fingertip`, `fingertips_collide`,
    /// `finger_singular` (when a scenario makes it stop), `singular` or `diverged`.
    pub status: &'static str,
    /// Details of an early stop.
    pub stop: Option<Stop>,
    /// Every health event in time order: the recorded ones (at most
    /// `sim_core::health::MAX_RECORDED_PER_KIND` of a kind) and the stop.
    pub events: Vec<EventEntry>,
    /// Recorded events of a kind beyond the kept ones, by kind (only kinds with some).
    pub events_suppressed: BTreeMap<&'static str, u64>,
    /// Simulated time at the end (s).
    pub end_time_secs: f64,
    /// What the initial projection changed.
    pub initial_adjustment: Adjustment,
    /// The state at the end.
    #[serde(rename = "final")]
    pub final_state: Final,
    /// The equilibrium report (section III-A), for laws the theory covers.
    pub equilibrium: Vec<Check>,
    /// Numerical health.
    pub checks: Checks,
    /// Number of samples.
    pub samples: usize,
    /// sim-core's trajectory hash of every sample (16 hex digits; the same for the same
    /// scenario on every target and however the run was advanced), when all were seen.
    pub trajectory_hash: Option<String>,
}

/// Why and where a run stopped early.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stop {
    /// The status key again.
    pub reason: &'static str,
    /// The finger (1 or 2) when one finger is the cause.
    pub finger: Option<usize>,
    /// The sharp corner reached, for `left_smooth_region`.
    pub corner: Option<usize>,
    /// When (s), located to within the event tolerance.
    pub time_secs: f64,
}

/// One health event of the run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EventEntry {
    /// The kind: `finger_singular`, `contact_lost`, … (the status keys).
    pub kind: &'static str,
    /// The finger (1 or 2) when one finger is concerned.
    pub finger: Option<usize>,
    /// The sharp corner reached, for `left_smooth_region`.
    pub corner: Option<usize>,
    /// When (s), located to within the event tolerance.
    pub time_secs: f64,
    /// What the run did: `stop` or `record`.
    pub action: &'static str,
}

impl EventEntry {
    /// The entry of one event.
    pub fn of(e: &TimedEvent) -> Self {
        Self {
            kind: e.event.key(),
            finger: e.event.finger(),
            corner: e.event.corner(),
            time_secs: e.time_secs,
            action: e.action.key(),
        }
    }

    /// Every event of a log, and the counts of those it did not keep.
    pub fn all_of(log: &EventLog) -> (Vec<Self>, BTreeMap<&'static str, u64>) {
        let suppressed = EventKind::ALL
            .into_iter()
            .zip(log.suppressed())
            .filter(|(_, n)| **n > 0)
            .map(|(k, n)| (k.key(), *n))
            .collect();
        (log.events().iter().map(Self::of).collect(), suppressed)
    }
}

/// The initial projection.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Adjustment {
    /// Gap `d_i − r` of each fingertip before (m).
    pub gap_before_m: [f64; 2],
    /// Object shift `[Δx, Δy]` (m).
    pub object_shift_m: [f64; 2],
    /// Object rotation (deg).
    pub object_rotation_deg: f64,
    /// The largest joint change (deg).
    pub max_joint_change_deg: f64,
}

/// The state at the end of the run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Final {
    /// Time (s).
    pub time_secs: f64,
    /// `[f_c1, f_c2]` (N).
    pub contact_force_n: [f64; 2],
    /// `[f_1, f_2]`, the normal forces (N).
    pub normal_force_n: [f64; 2],
    /// `[λ_1, λ_2]`, the tangential forces (N).
    pub tangential_force_n: [f64; 2],
    /// `α` (deg).
    pub alpha_deg: f64,
    /// `φ0` (deg).
    pub phi0_deg: f64,
    /// `φ = φ2 − φ1 − γs` (deg); null for laws without γs.
    pub phi_deg: Option<f64>,
    /// `γs` (deg); null for laws without it.
    pub gamma_s_deg: Option<f64>,
    /// `φ2 − φ1` (deg).
    pub finger_angle_diff_deg: f64,
    /// `[φ_t1, φ_t2]` (deg).
    pub contact_angle_deg: [f64; 2],
    /// Force angles `atan(λ_i/f_i)` (deg).
    pub force_angle_deg: [f64; 2],
    /// `‖p_t2 − p_t1‖` (m).
    pub tip_distance_m: f64,
    /// `l = ‖p_c2 − p_c1‖` (m).
    pub interaction_length_m: f64,
    /// Object pose.
    pub object_pose: ObjectPose,
}

/// A planar pose.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObjectPose {
    /// `x_o` (m).
    pub x_m: f64,
    /// `y_o` (m).
    pub y_m: f64,
    /// `θ_o` (deg).
    pub theta_deg: f64,
}

/// One statement of the equilibrium report, with whether it holds: in JSON, the keys of
/// sim-core's `EquilibriumCheck` (`statement`, `unit`, `measured`, `predicted`, `difference`,
/// `tolerance`, `settled_at_secs`) and `holds`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// The statement and its values.
    #[serde(flatten)]
    pub check: EquilibriumCheck,
    /// Whether the difference is within the band at the end.
    pub holds: bool,
}

/// Numerical health.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Checks {
    /// See `sim_core::observe::RunChecks`.
    pub energy_balance_rel_err: f64,
    /// The largest constraint position residual (m).
    pub max_constraint_residual_m: f64,
}

impl Adjustment {
    /// What the initial projection changed, angles in degrees.
    pub fn of(a: &InitialAdjustment) -> Self {
        let max_joint_change = a
            .joint_change_rad
            .iter()
            .flatten()
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        Self {
            gap_before_m: a.gap_before_m,
            object_shift_m: [a.object_shift_m.x, a.object_shift_m.y],
            object_rotation_deg: rad_to_deg(a.object_rotation_rad),
            max_joint_change_deg: rad_to_deg(max_joint_change),
        }
    }
}

impl Final {
    /// The final values of a sample (NaN, or null, without one).
    pub fn of(last: Option<&Observables>) -> Self {
        let deg = rad_to_deg;
        let get = |f: fn(&Observables) -> f64| last.map_or(f64::NAN, f);
        let pair = |f: fn(&Observables) -> [f64; 2]| last.map_or([f64::NAN; 2], f);
        Self {
            time_secs: get(|o| o.t_secs),
            contact_force_n: pair(|o| o.contact_force_n),
            normal_force_n: pair(|o| o.normal_force_n),
            tangential_force_n: pair(|o| o.tangential_force_n),
            alpha_deg: deg(get(|o| o.alpha_rad)),
            phi0_deg: deg(get(|o| o.phi0_rad)),
            phi_deg: finite_or_none(deg(get(|o| o.phi_rad))),
            gamma_s_deg: finite_or_none(deg(get(|o| o.gamma_s_rad))),
            finger_angle_diff_deg: deg(get(|o| o.finger_angle_diff_rad)),
            contact_angle_deg: pair(|o| o.contact_angle_rad).map(deg),
            force_angle_deg: pair(|o| o.force_angle_rad).map(deg),
            tip_distance_m: get(|o| o.tip_distance_m),
            interaction_length_m: get(|o| o.interaction_length_m),
            object_pose: ObjectPose {
                x_m: get(|o| o.object_pose[0]),
                y_m: get(|o| o.object_pose[1]),
                theta_deg: deg(get(|o| o.object_pose[2])),
            },
        }
    }
}

impl Check {
    /// Every statement of an equilibrium report, angles in degrees (the run summary's units).
    pub fn all_of(report: &EquilibriumReport) -> Vec<Self> {
        Self::all_in(report, rad_to_deg(1.0), "deg")
    }

    /// Every statement of an equilibrium report in sim-core's SI units (`N`, `rad`, `m`).
    pub fn all_si(report: &EquilibriumReport) -> Vec<Self> {
        Self::all_in(report, 1.0, "rad")
    }

    /// Every statement, angles multiplied by `angle_scale` and named `angle_unit`.
    fn all_in(report: &EquilibriumReport, angle_scale: f64, angle_unit: &'static str) -> Vec<Self> {
        report
            .checks
            .iter()
            .map(|c| {
                let (scale, unit) = if c.unit == "rad" {
                    (angle_scale, angle_unit)
                } else {
                    (1.0, c.unit)
                };
                Check {
                    check: EquilibriumCheck {
                        statement: c.statement.clone(),
                        unit,
                        measured: c.measured * scale,
                        predicted: c.predicted * scale,
                        difference: c.difference * scale,
                        tolerance: c.tolerance * scale,
                        settled_at_secs: c.settled_at_secs,
                    },
                    holds: c.holds(),
                }
            })
            .collect()
    }
}

fn finite_or_none(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn stop_of(status: Status) -> Option<Stop> {
    let Status::Stopped { reason, time_secs } = status else {
        return None;
    };
    Some(Stop {
        reason: reason.key(),
        finger: reason.finger(),
        corner: reason.corner(),
        time_secs,
    })
}

impl Summary {
    /// The summary of a record.
    pub fn of(record: &RunRecord) -> Self {
        let last = record.last();
        let (events, events_suppressed) = EventEntry::all_of(&record.events);
        Self {
            scenario: record.name.clone(),
            status: record.status.key(),
            stop: stop_of(record.status),
            events,
            events_suppressed,
            end_time_secs: last.map_or(f64::NAN, |o| o.t_secs),
            initial_adjustment: Adjustment::of(&record.adjustment),
            final_state: Final::of(last),
            equilibrium: record.report.as_ref().map_or_else(Vec::new, Check::all_of),
            checks: Checks {
                energy_balance_rel_err: record.checks.energy_balance_rel_err,
                max_constraint_residual_m: record.checks.max_position_residual_m,
            },
            samples: record.samples.len(),
            trajectory_hash: record.trajectory_hash.map(|h| format!("{h:016x}")),
        }
    }

    /// A human-readable account: status, the final state and the equilibrium report.
    pub fn to_text(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        let f = &self.final_state;
        let _ = writeln!(
            out,
            "scenario {}: {} at t = {:.4} s",
            self.scenario, self.status, self.end_time_secs
        );
        if let Some(stop) = &self.stop {
            let finger = stop
                .finger
                .map_or(String::new(), |k| format!(" (finger {k})"));
            let _ = writeln!(
                out,
                "  stopped: {}{finger} at t = {:.9} s",
                stop.reason, stop.time_secs
            );
        }
        for e in self.events.iter().filter(|e| e.action == "record") {
            let finger = e.finger.map_or(String::new(), |k| format!(" (finger {k})"));
            let _ = writeln!(
                out,
                "  recorded: {}{finger} at t = {:.9} s",
                e.kind, e.time_secs
            );
        }
        for (kind, n) in &self.events_suppressed {
            let _ = writeln!(out, "  recorded: {n} more {kind} not listed");
        }
        let _ = writeln!(
            out,
            "  f_c = [{:.6}, {:.6}] N   α = {:.4}°   φ0 = {:.4}°   φ2 − φ1 = {:.4}°",
            f.contact_force_n[0],
            f.contact_force_n[1],
            f.alpha_deg,
            f.phi0_deg,
            f.finger_angle_diff_deg
        );
        let _ = writeln!(
            out,
            "  object at ({:.6} m, {:.6} m, {:.4}°)   tips {:.6} m apart   l = {:.6} m",
            f.object_pose.x_m,
            f.object_pose.y_m,
            f.object_pose.theta_deg,
            f.tip_distance_m,
            f.interaction_length_m
        );
        if !self.equilibrium.is_empty() {
            let _ = writeln!(out, "  equilibrium (section III-A):");
            for Check { check: c, holds } in &self.equilibrium {
                let settled = c
                    .settled_at_secs
                    .map_or("not settled".to_owned(), |t| format!("settled at {t:.3} s"));
                let _ = writeln!(
                    out,
                    "    {:<34} measured {:>14.8} {:<3} predicted {:>14.8}  diff {:>10.2e}  {} ({settled})",
                    c.statement,
                    c.measured,
                    c.unit,
                    c.predicted,
                    c.difference,
                    if *holds { "holds" } else { "OFF" }
                );
            }
        }
        let _ = writeln!(
            out,
            "  checks: energy balance {:.2e} (relative), max constraint residual {:.2e} m",
            self.checks.energy_balance_rel_err, self.checks.max_constraint_residual_m
        );
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::tests::paper_record;

    #[test]
    fn the_json_summary_has_the_stable_keys() {
        let summary = Summary::of(&paper_record(90.0, 0.5));
        let v = serde_json::to_value(&summary).expect("json");
        for key in [
            "status",
            "end_time_secs",
            "initial_adjustment",
            "final",
            "checks",
            "equilibrium",
        ] {
            assert!(v.get(key).is_some(), "missing key {key}");
        }
        assert_eq!(v["status"], "finished");
        let f = &v["final"];
        for key in [
            "time_secs",
            "contact_force_n",
            "alpha_deg",
            "phi0_deg",
            "phi_deg",
            "finger_angle_diff_deg",
            "tip_distance_m",
            "interaction_length_m",
            "object_pose",
        ] {
            assert!(f.get(key).is_some(), "missing key final.{key}");
        }
        assert_eq!(f["contact_force_n"].as_array().map(Vec::len), Some(2));
        for key in ["x_m", "y_m", "theta_deg"] {
            assert!(f["object_pose"][key].is_f64(), "final.object_pose.{key}");
        }
        for key in ["energy_balance_rel_err", "max_constraint_residual_m"] {
            assert!(v["checks"][key].is_f64(), "checks.{key}");
        }
        assert!(
            v["checks"]["max_constraint_residual_m"]
                .as_f64()
                .expect("f64")
                < 1e-8
        );
        assert_eq!(v["end_time_secs"].as_f64(), Some(0.5));
    }

    #[test]
    fn the_text_summary_names_the_status_and_every_equilibrium_statement() {
        let summary = Summary::of(&paper_record(90.0, 0.5));
        let text = summary.to_text();
        assert!(text.contains("finished"), "{text}");
        for c in &summary.equilibrium {
            assert!(text.contains(&c.check.statement), "{text}");
        }
        assert_eq!(summary.equilibrium.len(), 7);
    }
}
