//! Tests of sweeps: runs are made as specified (grid order, reproducible random draws), any
//! JSON value can be swept (a law, a shape, the preset), errors name the sweep field or the run
//! and parameter, and plans stay lazy.

use serde_json::{Value, json};

use super::*;
use crate::scenario::{ControllerConfig, ShapeConfig};

const SWEEP_FILE: &str = include_str!("../../../../scenarios/sweeps/fig7_gamma_s.json");

fn fig7_value() -> Value {
    json::to_value(&presets::get("fig7_shaping_90").unwrap())
}

fn sweep(text: &str) -> Sweep {
    Sweep::from_json(text).unwrap()
}

/// Every run of a sweep, made from the plan one index at a time.
fn runs_of(text: &str) -> Vec<SweepRun> {
    let plan = sweep(text).plan().unwrap();
    (0..plan.len()).map(|i| plan.run(i).unwrap()).collect()
}

#[test]
fn a_grid_sweep_gives_every_combination_at_its_paths() {
    let runs = runs_of(
        r#"{"preset": "fig7_shaping_90", "parameters": [
            {"path": "controller.gamma_s_deg", "values": [0, 90]},
            {"path": "hand.fingers[0].links[2].length_m", "from": 0.02, "to": 0.03, "steps": 3}
        ]}"#,
    );
    assert_eq!(runs.len(), 6);
    let mut seen = Vec::new();
    for (k, run) in runs.iter().enumerate() {
        assert_eq!(run.index, k);
        let ControllerConfig::Shaping(c) = &run.scenario.controller else {
            panic!("shaping")
        };
        let gamma = c.gamma_s_deg.unwrap();
        let length = run.scenario.hand.fingers[0].links[2].length_m;
        assert_eq!(
            run.parameters,
            vec![
                ("controller.gamma_s_deg".to_owned(), path::number(gamma)),
                (
                    "hand.fingers[0].links[2].length_m".to_owned(),
                    path::number(length)
                )
            ]
        );
        // Nothing else changed.
        let mut back = run.scenario.clone();
        back.controller = presets::get("fig7_shaping_90").unwrap().controller;
        back.hand.fingers[0].links[2].length_m = 0.02;
        assert_eq!(back, presets::get("fig7_shaping_90").unwrap());
        seen.push((gamma, length));
    }
    assert_eq!(
        seen,
        vec![
            (0.0, 0.02),
            (0.0, 0.025),
            (0.0, 0.03),
            (90.0, 0.02),
            (90.0, 0.025),
            (90.0, 0.03)
        ]
    );
}

#[test]
fn a_random_sweep_is_reproducible_and_within_bounds() {
    let text = |seed: u64| {
        format!(
            r#"{{"preset": "fig14_tactile_error_5deg", "mode": {{"random": {{"count": 200, "seed": {seed}}}}},
            "parameters": [
                {{"path": "controller.sensor.angle_error_deg[0]", "from": -2, "to": 3}},
                {{"path": "initial.object.y_m", "from": 0.054, "to": 0.056}},
                {{"path": "controller.sensor.seed", "values": [1, 2, 3]}}
            ]}}"#
        )
    };
    let a = runs_of(&text(7));
    let b = runs_of(&text(7));
    let c = runs_of(&text(8));
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(a.len(), 200);
    let mut seeds = std::collections::BTreeSet::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for run in &a {
        let ControllerConfig::Tactile(t) = &run.scenario.controller else {
            panic!("tactile")
        };
        let e = t.sensor.angle_error_deg[0];
        assert!((-2.0..=3.0).contains(&e), "{e}");
        assert_eq!(t.sensor.angle_error_deg[1], -5.0);
        let y = run.scenario.initial.object.y_m;
        assert!((0.054..=0.056).contains(&y), "{y}");
        seeds.insert(t.sensor.seed);
        lo = lo.min(e);
        hi = hi.max(e);
        assert_eq!(run.parameters[0].1, json!(e));
        run.scenario.build().unwrap();
    }
    assert_eq!(seeds.into_iter().collect::<Vec<_>>(), vec![1, 2, 3]);
    assert!(lo < -1.9 && hi > 2.9, "spread {lo}..{hi}");
}

#[test]
fn bad_sweeps_are_refused_with_their_path() {
    let cases = [
        (
            r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "controller.gama_s_deg", "values": [1]}]}"#,
            "parameters[0].path",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "contoller.kv", "values": [1]}]}"#,
            "parameters[0].path",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "name", "values": [1]}]}"#,
            "parameters[0].values[0]",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "hand.fingers[2].base_m[0]", "values": [1]}]}"#,
            "parameters[0].path",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "hand.fingers", "values": [1]}]}"#,
            "parameters[0].values[0]",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "duration_secs[0]", "values": [1]}]}"#,
            "parameters[0].path",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "hand..x", "values": [1]}]}"#,
            "parameters[0].path",
        ),
        (
            r#"{"preset": "fig8", "parameters": [{"path": "duration_secs", "values": [1]}]}"#,
            "preset",
        ),
        (
            r#"{"parameters": [{"path": "duration_secs", "values": [1]}]}"#,
            "base",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "parameters": []}"#,
            "parameters",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "duration_secs", "from": 1, "to": 2}]}"#,
            "parameters[0].steps",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "duration_secs", "values": []}]}"#,
            "parameters[0].values",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "duration_secs", "from": 1, "to": 2, "steps": 100000},
                {"path": "initial.object.x_m", "from": 1, "to": 2, "steps": 100000}]}"#,
            "parameters",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "mode": {"random": {"count": 1000000001, "seed": 0}},
                "parameters": [{"path": "duration_secs", "from": 1, "to": 2}]}"#,
            "parameters",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "preset", "values": ["fig4_tactile"]}]}"#,
            "parameters[0].path",
        ),
        (
            r#"{"parameters": [{"path": "preset", "values": ["fig4_tactile", "fig8"]}]}"#,
            "parameters[0].values[1]",
        ),
        (
            r#"{"parameters": [{"path": "preset", "from": 1, "to": 2, "steps": 2}]}"#,
            "parameters[0].values",
        ),
        (
            r#"{"preset": "fig7_shaping_90", "mode": {"random": {"count": 0, "seed": 0}},
                "parameters": [{"path": "duration_secs", "from": 1, "to": 2}]}"#,
            "mode.random.count",
        ),
    ];
    for (text, path) in cases {
        let e = Sweep::from_json(text)
            .and_then(|s| s.plan())
            .expect_err(text);
        assert!(e.field().contains(path), "{text}: {e}");
    }
    // A value run 0 refuses is named in the sweep file; the scenario's field in the message.
    let e = Sweep::from_json(
        r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "controller.gamma_s_deg", "values": ["0", 45]}]}"#,
    )
    .and_then(|s| s.plan())
    .expect_err("a string for a number");
    assert_eq!(e.field(), "parameters[0].values[0]", "{e}");
    assert!(e.to_string().contains("controller.gamma_s_deg"), "{e}");
    // Parse errors inside the inline base carry the full path.
    let mut base = fig7_value();
    base["object"]["shape"]["radius_m"] = "big".into();
    let text = format!(
        r#"{{"base": {base}, "parameters": [{{"path": "duration_secs", "values": [1]}}]}}"#
    );
    assert_eq!(
        Sweep::from_json(&text).unwrap_err().field(),
        "base.object.shape.radius_m"
    );
    let text = r#"{"preset": "fig7_shaping_90", "mode": {"random": {"count": 1, "seed": 0, "x": 1}}, "parameters": []}"#;
    assert!(
        Sweep::from_json(text)
            .unwrap_err()
            .field()
            .starts_with("mode")
    );
    // An optional field absent from the base may be swept; the value is then range-checked
    // by build.
    let runs = runs_of(
        r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "friction_coefficient", "values": [0.5, 0]}]}"#,
    );
    assert_eq!(runs[0].scenario.friction_coefficient, Some(0.5));
    assert_eq!(
        runs[1].scenario.build().unwrap_err().field(),
        "friction_coefficient"
    );
}

#[test]
fn the_example_sweep_file_expands() {
    let runs = runs_of(SWEEP_FILE);
    assert_eq!(runs.len(), 12);
    for run in &runs {
        run.scenario.build().unwrap();
    }
}

#[test]
fn any_json_value_can_be_swept_a_law_a_shape_a_preset() {
    let controller = |name: &str| json::to_value(&presets::get(name).unwrap().controller);
    let laws = [
        controller("fig7_shaping_90"),
        controller("fig4_tactile"),
        controller("fig5_estimator"),
    ];
    let text = json!({
        "preset": "fig7_shaping_90",
        "parameters": [
            {"path": "controller", "values": laws},
            {"path": "object.shape", "values": [
                {"type": "circle", "radius_m": 0.02},
                {"type": "ellipse", "semi_axis_x_m": 0.025, "semi_axis_y_m": 0.02}
            ]},
            {"path": "name", "values": ["a", "b"]}
        ]
    })
    .to_string();
    let runs = runs_of(&text);
    assert_eq!(runs.len(), 12);
    for run in &runs {
        let (law, shape, name) = (run.index / 4, run.index / 2 % 2, run.index % 2);
        assert_eq!(json::to_value(&run.scenario.controller), laws[law]);
        assert_eq!(run.parameters[0].1, laws[law]);
        match (&run.scenario.object.shape, shape) {
            (ShapeConfig::Circle(c), 0) => assert_eq!(c.radius_m, 0.02),
            (ShapeConfig::Ellipse(_), 1) => {}
            (other, _) => panic!("run {}: {other:?}", run.index),
        }
        assert_eq!(run.scenario.name, ["a", "b"][name]);
        run.scenario.build().unwrap();
    }
    // The three laws, in turn.
    let kinds: Vec<_> = runs
        .iter()
        .step_by(4)
        .map(|r| match r.scenario.controller {
            ControllerConfig::Shaping(_) => "shaping",
            ControllerConfig::Tactile(_) => "tactile",
            ControllerConfig::Estimator(_) => "estimator",
        })
        .collect();
    assert_eq!(kinds, ["shaping", "tactile", "estimator"]);

    // The preset itself, with the other parameters applied on top of each.
    let runs = runs_of(
        r#"{"parameters": [
            {"path": "preset", "values": ["fig3_shaping_140", "fig4_tactile"]},
            {"path": "duration_secs", "values": [0.5, 1]}
        ]}"#,
    );
    assert_eq!(runs.len(), 4);
    for run in &runs {
        let preset = ["fig3_shaping_140", "fig4_tactile"][run.index / 2];
        let mut expected = presets::get(preset).unwrap();
        expected.duration_secs = [0.5, 1.0][run.index % 2];
        assert_eq!(run.scenario, expected);
        assert_eq!(run.parameters[0].1, json!(preset));
    }
}

#[test]
fn a_listed_value_that_breaks_the_scenario_names_the_value_and_its_first_run() {
    let text = json!({
        "preset": "fig7_shaping_90",
        "parameters": [
            {"path": "controller", "values": [
                json::to_value(&presets::get("fig7_shaping_90").unwrap().controller),
                {"law": "magic", "kv": 0.006}
            ]},
            {"path": "duration_secs", "values": [1, 2, 3]}
        ]
    })
    .to_string();
    let e = sweep(&text).plan().unwrap_err();
    assert_eq!(e.field(), "parameters[0].values[1]", "{e}");
    let message = e.to_string();
    assert!(
        message.contains("run 3") && message.contains("controller.law"),
        "{message}"
    );
}

#[test]
fn a_run_whose_value_does_not_parse_names_the_run_and_the_parameter() {
    // 0, 0.5, 1 for an integer field: runs 0 and 2 parse, run 1 does not.
    let plan = sweep(
        r#"{"preset": "fig4_tactile", "parameters": [
            {"path": "controller.sensor.seed", "from": 0, "to": 1, "steps": 3}
        ]}"#,
    )
    .plan()
    .unwrap();
    assert!(plan.run(0).is_ok() && plan.run(2).is_ok());
    let e = plan.run(1).unwrap_err();
    assert_eq!(e.field(), "controller.sensor.seed");
    let message = e.to_string();
    assert!(
        message.contains("sweep run 1") && message.contains("parameters[0]"),
        "{message}"
    );
    assert_eq!(plan.run(3).unwrap_err().field(), "index");
}

#[test]
fn a_plan_is_lazy_and_its_shards_partition_it() {
    // 10^9 runs: planned at once, any run made from its index.
    let plan = sweep(
        r#"{"preset": "fig7_shaping_90", "parameters": [
            {"path": "controller.gamma_s_deg", "from": 0, "to": 140, "steps": 1000},
            {"path": "initial.object.x_m", "from": 0.0174, "to": 0.0177, "steps": 1000},
            {"path": "duration_secs", "from": 1, "to": 2, "steps": 1000}
        ]}"#,
    )
    .plan()
    .unwrap();
    assert_eq!(plan.len(), MAX_RUNS);
    let last = plan.run(MAX_RUNS - 1).unwrap();
    assert_eq!(
        last.parameters
            .iter()
            .map(|(_, v)| v.as_f64().unwrap())
            .collect::<Vec<_>>(),
        vec![140.0, 0.0177, 2.0]
    );
    assert_eq!(plan.shard_len(0, 1000), 1_000_000);
    for (runs, shards) in [(12usize, 5usize), (3, 7), (1, 1), (10, 10)] {
        let text = format!(
            r#"{{"preset": "fig7_shaping_90", "parameters": [
                {{"path": "duration_secs", "from": 1, "to": 2, "steps": {runs}}}]}}"#
        );
        let plan = sweep(&text).plan().unwrap();
        let lens: Vec<usize> = (0..shards).map(|k| plan.shard_len(k, shards)).collect();
        for (k, len) in lens.iter().enumerate() {
            assert_eq!(*len, (0..runs).filter(|i| i % shards == k).count());
        }
        assert_eq!(lens.iter().sum::<usize>(), runs);
        assert_eq!(plan.shard_len(shards, shards), 0);
    }
}

#[test]
fn the_resolved_sweep_is_the_same_for_a_preset_and_its_inline_base() {
    let parameters = r#"[{"path": "controller.gamma_s_deg", "values": [0, 90]}]"#;
    let by_name = sweep(&format!(
        r#"{{"preset": "fig7_shaping_90", "parameters": {parameters}}}"#
    ));
    let inline = sweep(&format!(
        r#"{{"base": {}, "parameters": {parameters}}}"#,
        fig7_value()
    ));
    let other = sweep(&format!(
        r#"{{"preset": "fig6_shaping_0", "parameters": {parameters}}}"#
    ));
    let resolved = |s: &Sweep| s.plan().unwrap().resolved_json().to_owned();
    assert_eq!(resolved(&by_name), resolved(&inline));
    assert_ne!(resolved(&by_name), resolved(&other));
}
