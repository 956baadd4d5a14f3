//! Health events end to end: a finger passing through a kinematic singularity is recorded and
//! the run goes on with the model's balances intact; the event names the right finger; a
//! scenario's `"health"` map overrides the defaults; recording never changes the trajectory.

#![expect(
    clippy::expect_used,
    clippy::panic,
    reason = "tests: a failed expectation is a failed test, with its message"
)]

use sim_core::hash::TrajectoryHash;
use sim_core::health::{Action, Event, EventKind, TimedEvent};
use sim_core::scenario::{Scenario, presets};
use sim_core::simulation::{Simulation, Status};

const FINGER_1: &str = include_str!("data/ellipse_finger1_through_q2_zero.json");
const FINGER_2: &str = include_str!("data/ellipse_finger2_through_q2_zero.json");

/// When finger 1's middle joint enters the singular band in `FINGER_1` (s), from a run of the
/// fixture; its mirror image gives the same time for finger 2.
const T_SINGULAR_SECS: f64 = 0.121_167_61;

/// `|sin q2|` at which a three-joint finger of the paper counts as singular:
/// `1e-4 · reach² / (l1 l2)` with reach 0.09 m and `l1 l2 = 1.2e-3 m²`.
const SINGULAR_SIN_Q2: f64 = 1e-4 * 0.09 * 0.09 / (0.04 * 0.03);

fn scenario(json: &str) -> Scenario {
    Scenario::from_json(json).expect("fixture")
}

fn start(sc: &Scenario) -> Simulation {
    sc.build()
        .and_then(sim_core::scenario::BuiltScenario::start)
        .expect("start")
}

/// What a sample shows of the balances: time, `V + ∫W`, the largest position residual, and
/// finger 1's and finger 2's middle joint.
struct Audit {
    t: f64,
    v_plus_dissipated_j: f64,
    residual_m: f64,
    q2_rad: [f64; 2],
}

fn run_audited(sc: &Scenario) -> (Simulation, Status, Vec<Audit>) {
    let mut sim = start(sc);
    let (status, samples) = sim.run_to_end(|v| Audit {
        t: v.state.t_secs,
        v_plus_dissipated_j: v.lyapunov_v_j().expect("shaping law has V") + v.state.dissipated_j,
        residual_m: v
            .data
            .contact
            .position_residual_m
            .iter()
            .fold(0.0, |m, r| m.max(r.abs())),
        q2_rad: [v.state.x[1], v.state.x[4]],
    });
    (sim, status, samples)
}

/// The run goes through the singularity with energy balance and constraint residuals at the
/// tolerances of the paper's runs (1e-8 of V(0), 1e-9 m), and records one event for `finger`.
fn passes_through(json: &str, finger: usize) -> TimedEvent {
    let sc = scenario(json);
    let (sim, status, samples) = run_audited(&sc);
    assert_eq!(status, Status::Finished, "{status:?}");
    assert_eq!(samples.last().map(|s| s.t), Some(sc.duration_secs));
    let v0 = samples[0].v_plus_dissipated_j;
    for s in &samples {
        let balance = (s.v_plus_dissipated_j - v0) / v0;
        assert!(
            balance.abs() < 1e-8,
            "t = {}: V + ∫W − V(0) = {balance:e} V(0)",
            s.t
        );
        assert!(
            s.residual_m < 1e-9,
            "t = {}: residual {:e} m",
            s.t,
            s.residual_m
        );
    }
    // The middle joint really changes sign.
    let q2 = |s: &Audit| s.q2_rad[finger - 1];
    assert!(q2(&samples[0]) * q2(samples.last().expect("samples")) < 0.0);
    let events = sim.events().events();
    assert_eq!(events.len(), 1, "{events:?}");
    let e = events[0];
    assert_eq!(e.event, Event::FingerSingular { finger });
    assert_eq!(e.action, Action::Record);
    // The samples around the event straddle the edge of the singular band.
    let after = samples
        .iter()
        .position(|s| s.t > e.time_secs)
        .expect("later");
    let edge = -libm::asin(SINGULAR_SIN_Q2) * libm::copysign(1.0, -q2(&samples[0]));
    assert!(
        (q2(&samples[after - 1]) - edge) * (q2(&samples[after]) - edge) <= 0.0,
        "q2 {} .. {} around the event, band edge {edge}",
        q2(&samples[after - 1]),
        q2(&samples[after])
    );
    e
}

#[test]
fn finger_1_passes_its_singularity_and_the_run_goes_on() {
    let e = passes_through(FINGER_1, 1);
    assert!(
        (e.time_secs - T_SINGULAR_SECS).abs() < 1e-6,
        "{}",
        e.time_secs
    );
}

#[test]
fn finger_2_passes_its_singularity_in_the_mirror_image_at_the_same_time() {
    let e = passes_through(FINGER_2, 2);
    assert!(
        (e.time_secs - T_SINGULAR_SECS).abs() < 1e-6,
        "{}",
        e.time_secs
    );
}

#[test]
fn the_event_is_located_at_the_edge_of_the_singular_band() {
    // Run to the located time: there finger 1's |sin q2| equals the band's edge.
    let t_event = passes_through(FINGER_1, 1).time_secs;
    let mut sc = scenario(FINGER_1);
    sc.duration_secs = t_event;
    let mut sim = start(&sc);
    assert_eq!(sim.advance(t_event, &mut |_| ()), Status::Finished);
    let q2 = sim.state().x[1];
    assert!(
        (libm::fabs(libm::sin(q2)) - SINGULAR_SIN_Q2).abs() < 1e-6,
        "|sin q2| = {} at the event, band edge {SINGULAR_SIN_Q2}",
        libm::fabs(libm::sin(q2))
    );
}

#[test]
fn a_scenario_can_make_finger_singular_stop_the_run() {
    for (json, finger) in [(FINGER_1, 1), (FINGER_2, 2)] {
        let mut sc = scenario(json);
        sc.health.insert(EventKind::FingerSingular, Action::Stop);
        let mut sim = start(&sc);
        let status = sim.advance(f64::INFINITY, &mut |_| ());
        let Status::Stopped { reason, time_secs } = status else {
            panic!("expected a stop, got {status:?}");
        };
        assert_eq!(reason, Event::FingerSingular { finger });
        assert_eq!(status.key(), "finger_singular");
        assert!((time_secs - T_SINGULAR_SECS).abs() < 1e-6, "{time_secs}");
        let events = sim.events().events();
        assert_eq!(events.len(), 1);
        assert_eq!(events[0].action, Action::Stop);
        assert_eq!(events[0].time_secs, time_secs);
    }
}

/// The Fig. 7 preset with a friction coefficient that its forces exceed from the start.
fn fig7_with_friction(mu: f64) -> Scenario {
    let mut sc = presets::get("fig7_shaping_90").expect("preset");
    sc.friction_coefficient = Some(mu);
    sc
}

fn hash_of(sc: &Scenario) -> (Status, u64, Simulation) {
    let mut sim = start(sc);
    let mut hash = TrajectoryHash::new();
    let status = sim.advance(f64::INFINITY, &mut |v| hash.add_sample(v));
    (status, hash.finish(), sim)
}

#[test]
fn slipping_stops_by_default_and_a_recorded_slip_leaves_the_trajectory_as_it_was() {
    let (status, _, _) = hash_of(&fig7_with_friction(0.05));
    assert!(
        matches!(
            status,
            Status::Stopped {
                reason: Event::Slipping { .. },
                ..
            }
        ),
        "{status:?}"
    );
    let mut recorded = fig7_with_friction(0.05);
    recorded.health.insert(EventKind::Slipping, Action::Record);
    let (status, hash, sim) = hash_of(&recorded);
    assert_eq!(status, Status::Finished);
    let (_, frictionless, _) = hash_of(&presets::get("fig7_shaping_90").expect("preset"));
    assert_eq!(hash, frictionless, "recording changed the trajectory");
    let events = sim.events().events();
    assert!(events.len() >= 2, "{events:?}");
    assert!(
        events
            .iter()
            .all(|e| e.event.kind() == EventKind::Slipping && e.action == Action::Record)
    );
    assert!(events.windows(2).all(|w| w[0].time_secs <= w[1].time_secs));
    assert_eq!(sim.events().warnings(), events.len() as u64);
}

#[test]
fn a_recorded_event_fires_again_only_after_its_condition_cleared_by_the_margin() {
    // Slipping of fig7 at μ = 0.05, sampled finely: between two events of one finger, the
    // friction margin μ f − |λ| rose above the re-arm margin (1 mN) at some sample.
    let mu = 0.05;
    let mut sc = fig7_with_friction(mu);
    sc.health.insert(EventKind::Slipping, Action::Record);
    sc.duration_secs = 0.5;
    sc.sample_interval_secs = 1e-5;
    let mut sim = start(&sc);
    let (_, margins) = sim.run_to_end(|v| {
        let f = v.data.dynamics.multipliers_n;
        (v.state.t_secs, [0, 1].map(|i| mu * f[i] - f[2 + i].abs()))
    });
    let margin = EventKind::Slipping.rearm_margin();
    let mut repeated = 0;
    for finger in [1, 2] {
        let times: Vec<f64> = sim
            .events()
            .events()
            .iter()
            .filter(|e| e.event.finger() == Some(finger))
            .map(|e| e.time_secs)
            .collect();
        for w in times.windows(2) {
            repeated += 1;
            let cleared = margins
                .iter()
                .filter(|(t, _)| *t > w[0] && *t < w[1])
                .any(|(_, m)| m[finger - 1] > margin);
            assert!(
                cleared,
                "finger {finger}: events at {} and {} s",
                w[0], w[1]
            );
        }
    }
    assert!(repeated >= 1, "no repeated event to check");
}

#[test]
fn the_health_map_refuses_unknown_kinds_and_actions_and_recording_what_cannot_go_on() {
    let with_health = |health: &str| {
        let mut v: serde_json::Value = serde_json::from_str(FINGER_1).expect("fixture");
        v["health"] = serde_json::from_str(health).expect("health JSON");
        v.to_string()
    };
    let err = Scenario::from_json(&with_health(r#"{"finger_singularity": "stop"}"#))
        .expect_err("unknown kind");
    assert_eq!(err.field(), "health", "{err}");
    assert!(err.to_string().contains("finger_singular"), "{err}");
    let err =
        Scenario::from_json(&with_health(r#"{"slipping": "ignore"}"#)).expect_err("unknown action");
    assert_eq!(err.field(), "health.slipping", "{err}");
    for kind in ["singular", "diverged"] {
        let sc = Scenario::from_json(&with_health(&format!(r#"{{"{kind}": "record"}}"#)))
            .expect("parses");
        let err = sc.build().expect_err("cannot go on");
        assert_eq!(err.field(), format!("health.{kind}"), "{err}");
        assert!(err.to_string().contains("must be \"stop\""), "{err}");
    }
    // A scenario with a map round-trips through its JSON.
    let sc = Scenario::from_json(&with_health(
        r#"{"finger_singular": "stop", "slipping": "record"}"#,
    ))
    .expect("valid");
    assert_eq!(sc.health.len(), 2);
    assert_eq!(
        Scenario::from_json(&sc.to_json_pretty()).expect("round trip"),
        sc
    );
}
