//! Unknown objects: random convex shapes (`object.shape.type = "random_convex"`) with their
//! mass from a density and the fingers placed automatically, under the paper's hand and the
//! proposed controller.

#![expect(
    clippy::expect_used,
    reason = "test code: a failed expectation is a failed test, with its message"
)]
#![expect(
    clippy::disallowed_macros,
    reason = "the tests print what they measured (`--nocapture`), for the record"
)]

use serde_json::{Value, json};
use sim_core::contact::RollingAnchors;
use sim_core::model::MAX_DOF;
use sim_core::pipeline::{Data, kinematics_and_contact};
use sim_core::scenario::{BuiltScenario, Scenario};

/// The example sweep: the random shape of seed and roughness swept, the rest fixed.
const SWEEP: &str = include_str!("../../scenarios/sweeps/random_shapes.json");

/// The sweep file as JSON (read as plain JSON, so that the test does not depend on how the
/// sweep module expands it).
fn sweep_json() -> Value {
    serde_json::from_str(SWEEP).expect("the sweep file")
}

/// The sweep's base scenario with the random shape `seed` of `roughness`, run for
/// `duration_secs`: fig3's hand and controller (γs = 140°), the mass from a density of
/// 80 kg/m², the object midway between the fingers, the fingers placed from Table II's angles.
fn random_scenario(seed: u64, roughness: f64, duration_secs: f64) -> Scenario {
    let mut base = sweep_json()["base"].clone();
    assert_eq!(base["object"]["shape"]["type"], "random_convex");
    base["object"]["shape"]["seed"] = json!(seed);
    base["object"]["shape"]["roughness"] = json!(roughness);
    base["duration_secs"] = json!(duration_secs);
    Scenario::from_json(&base.to_string()).expect("scenario")
}

/// The largest `|d_i − r|` at the built (not yet projected) initial state.
fn largest_gap(built: &BuiltScenario) -> f64 {
    let mut data = Data::default();
    let m = &built.model;
    kinematics_and_contact(
        m,
        &built.initial.x[..m.n_dof()],
        &[0.0; MAX_DOF],
        &RollingAnchors::default(),
        &mut data,
    );
    let r = m.tip_radius_m();
    (0..2)
        .map(|i| (data.contact.frames[i].center_distance_m - r).abs())
        .fold(0.0, f64::max)
}

#[test]
fn auto_placement_closes_both_gaps_for_many_seeds() {
    let mut worst = 0.0_f64;
    let mut worst_shift = 0.0_f64;
    for seed in 0..40 {
        for roughness in [0.0, 0.3, 0.6, 0.9] {
            let built = random_scenario(seed, roughness, 0.01)
                .build()
                .expect("placement succeeds");
            let gap = largest_gap(&built);
            assert!(gap <= 1e-12, "seed {seed} ρ {roughness}: gap {gap:e} m");
            worst = worst.max(gap);
            // The projection of `start` then has nothing left to do.
            let sim = built.start().expect("start");
            let a = sim.initial_adjustment();
            let shift = a.object_shift_m.norm() + a.object_rotation_rad.abs() * 0.02;
            assert!(
                shift <= 1e-12,
                "seed {seed}: the projection moves by {shift:e} m"
            );
            worst_shift = worst_shift.max(shift);
            // The normal constraints' residuals after the projection.
            let e = sim.data().contact.position_residual_m;
            assert!(e[0].abs().max(e[1].abs()) <= 1e-12, "seed {seed}: {e:?}");
        }
    }
    println!("largest gap after placement {worst:e} m, largest projection {worst_shift:e} m");
}

#[test]
fn placement_centres_the_contacts_on_the_tips() {
    // Both equations are solved, not only the gap: φ_ti = 0 leaves ±90° of rolling room.
    for seed in 0..10 {
        let sim = random_scenario(seed, 0.5, 0.01)
            .build()
            .and_then(BuiltScenario::start)
            .expect("start");
        for f in sim.data().contact.frames {
            assert!(
                f.phi_t_rad.abs() <= 1e-12,
                "seed {seed}: φ_t {}",
                f.phi_t_rad
            );
        }
    }
}

/// The status of a 5 s run of the random shape `seed`.
fn shaping_status(seed: u64, roughness: f64) -> String {
    let mut sim = random_scenario(seed, roughness, 5.0)
        .build()
        .and_then(BuiltScenario::start)
        .expect("start");
    sim.advance(f64::INFINITY, &mut |_| {}).key().to_owned()
}

#[test]
fn shaping_controller_holds_random_shapes() {
    // Over 30 seeds, measured 30 held at roughness 0.1 and 26 at 0.3 (the other 4 roll a
    // contact off its fingertip while the controller settles); at least 28 and 24 must.
    for (roughness, at_least) in [(0.1, 28), (0.3, 24)] {
        let held: Vec<u64> = (0..30)
            .filter(|&seed| shaping_status(seed, roughness) == "finished")
            .collect();
        println!("roughness {roughness}: held {} of 30: {held:?}", held.len());
        assert!(
            held.len() >= at_least,
            "roughness {roughness}: held {held:?}"
        );
    }
}

#[test]
fn the_example_sweep_mostly_holds() {
    // Every run of `scenarios/sweeps/random_shapes.json` (seeds 0–9 × roughness 0.1, 0.3,
    // 0.5), as `grasplab sweep` runs them: measured 26 of 30 held (seeds 1 and 4 at roughness
    // 0.3 and 0.5 roll a contact off its fingertip); at least 24 must.
    let v = sweep_json();
    let [seeds, roughness] = [&v["parameters"][0], &v["parameters"][1]];
    assert_eq!(
        (&seeds["path"], &roughness["path"], &v["mode"]),
        (
            &json!("object.shape.seed"),
            &json!("object.shape.roughness"),
            &json!("grid")
        )
    );
    let (from, to) = (seeds["from"].as_u64(), seeds["to"].as_u64());
    let (from, to) = (from.expect("from"), to.expect("to"));
    assert_eq!(seeds["steps"].as_u64(), Some(to - from + 1), "whole seeds");
    let roughness: Vec<f64> = roughness["values"]
        .as_array()
        .expect("values")
        .iter()
        .map(|r| r.as_f64().expect("a number"))
        .collect();
    let duration_secs = v["base"]["duration_secs"].as_f64().expect("duration");
    let mut failed = Vec::new();
    for seed in from..=to {
        for &r in &roughness {
            let mut sim = random_scenario(seed, r, duration_secs)
                .build()
                .and_then(BuiltScenario::start)
                .expect("start");
            let status = sim.advance(f64::INFINITY, &mut |_| {});
            if status.key() != "finished" {
                failed.push((seed, r, status.key()));
            }
        }
    }
    let runs = roughness.len() * usize::try_from(to - from + 1).expect("few seeds");
    assert_eq!(runs, 30);
    println!("{} of {runs} did not hold: {failed:?}", failed.len());
    assert!(failed.len() <= 6, "{failed:?}");
}
