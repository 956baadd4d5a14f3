//! The comparison bindings called natively (the API JS calls): the three scenarios are
//! sim-core's comparison of the scenario given, they start as `Sim`s and give the hashes of the
//! paper's presets with the same controllers; the sweep file's runs are those scenarios; bad
//! options name their field under `comparison`.
#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

use grasplab_wasm::{Sim, compared_laws, comparison_scenarios, comparison_sweep, preset_json};
use sim_core::scenario::{ComparisonConfig, Scenario, Sweep};

fn run_hash(text: &str) -> (String, String) {
    let mut sim = Sim::new(text).expect("the scenario starts");
    sim.run_to_end();
    (sim.status(), sim.trajectory_hash())
}

#[test]
fn the_three_scenarios_are_sim_cores_and_run_as_the_presets_with_their_controllers() {
    let fig14 = preset_json("fig14_tactile_error_5deg").expect("preset");
    let texts = comparison_scenarios(&fig14, "{}").expect("the comparison");
    assert_eq!(compared_laws(), ["shaping", "tactile", "estimator"]);
    let base = Scenario::from_json(&fig14).expect("parse");
    let core = base
        .comparison_scenarios(&ComparisonConfig::default())
        .expect("sim-core's comparison");
    for (text, scenario) in texts.iter().zip(&core) {
        assert_eq!(&Scenario::from_json(text).expect("parse"), scenario);
    }
    // Only the controller differs from the base, so each run is the preset of its law — fig7
    // (γs = 90°), fig14 itself (±5°, stops) and fig5 (γ_i = 0.001) — with the base's integrator
    // (the presets choose theirs: docs/performance.md).
    for (text, preset) in texts.iter().zip([
        "fig7_shaping_90",
        "fig14_tactile_error_5deg",
        "fig5_estimator",
    ]) {
        let (status, hash) = run_hash(text);
        let mut same = Scenario::from_json(&preset_json(preset).expect("preset")).expect("parse");
        same.integrator = base.integrator.clone();
        assert_eq!((status, hash), run_hash(&same.to_json_pretty()), "{preset}");
    }
}

#[test]
fn the_sweep_file_runs_the_same_three_scenarios() {
    let fig7 = preset_json("fig7_shaping_90").expect("preset");
    let config = r#"{"gamma_s_deg": 45, "sensor_error_deg": [1, -1]}"#;
    let sweep = Sweep::from_json(&comparison_sweep(&fig7, config).expect("sweep")).expect("parse");
    let plan = sweep.plan().expect("plan");
    let texts = comparison_scenarios(&fig7, config).expect("scenarios");
    assert_eq!(plan.len(), 3);
    for (i, text) in texts.iter().enumerate() {
        let run = plan.run(i).expect("run").scenario;
        assert_eq!(run, Scenario::from_json(text).expect("parse"), "run {i}");
    }
}

#[test]
fn bad_options_name_their_field() {
    let fig7 = preset_json("fig7_shaping_90").expect("preset");
    let e = comparison_scenarios(&fig7, r#"{"gamma_s_deg": "x"}"#).expect_err("refused");
    assert!(e.0.starts_with("comparison.gamma_s_deg"), "{e}");
    let e = comparison_sweep(&fig7, r#"{"sensor_error_deg": [0, 400]}"#).expect_err("refused");
    assert!(e.0.starts_with("controller.sensor.angle_error_deg"), "{e}");
    let e = comparison_scenarios("{", "{}").expect_err("refused");
    assert!(e.0.starts_with('.'), "{e}");
}
