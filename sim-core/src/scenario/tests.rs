//! Tests of scenario files and presets: the files equal the presets, errors name their paths, no input panics, and a built scenario runs. (Sweeps: `sweep/tests.rs`.)

use serde_json::Value;

use super::*;
use crate::control::{ControlLaw, Controller};
use crate::paper;
use crate::simulation::Status;

/// The preset files, by name.
const FILES: [(&str, &str); 7] = [
    (
        "fig3_shaping_140",
        include_str!("../../../scenarios/fig3_shaping_140.json"),
    ),
    (
        "fig4_tactile",
        include_str!("../../../scenarios/fig4_tactile.json"),
    ),
    (
        "fig5_estimator",
        include_str!("../../../scenarios/fig5_estimator.json"),
    ),
    (
        "fig6_shaping_0",
        include_str!("../../../scenarios/fig6_shaping_0.json"),
    ),
    (
        "fig7_shaping_90",
        include_str!("../../../scenarios/fig7_shaping_90.json"),
    ),
    (
        "fig14_tactile_error_5deg",
        include_str!("../../../scenarios/fig14_tactile_error_5deg.json"),
    ),
    (
        "tactile_error_1deg",
        include_str!("../../../scenarios/tactile_error_1deg.json"),
    ),
];

const SWEEP_FILE: &str = include_str!("../../../scenarios/sweeps/fig7_gamma_s.json");

fn fig7_text() -> &'static str {
    FILES[4].1
}

fn fig7_value() -> Value {
    serde_json::from_str(fig7_text()).unwrap()
}

/// Parses and builds `text`, returning the first error.
fn parse_and_build(text: &str) -> Result<BuiltScenario, ScenarioError> {
    Scenario::from_json(text)?.build()
}

fn error_of(value: &Value) -> ScenarioError {
    parse_and_build(&value.to_string()).expect_err("refused")
}

/// Every path of an object member in `v`, with `[i]` for array entries.
fn member_paths(v: &Value, at: &str, out: &mut Vec<String>) {
    match v {
        Value::Object(map) => {
            for (k, item) in map {
                let p = json::join_path(at, k);
                out.push(p.clone());
                member_paths(item, &p, out);
            }
        }
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                member_paths(item, &format!("{at}[{i}]"), out);
            }
        }
        _ => {}
    }
}

/// Every path of a number in `v`.
fn number_paths(v: &Value, at: &str, out: &mut Vec<String>) {
    match v {
        Value::Number(_) => out.push(at.to_owned()),
        Value::Object(map) => {
            for (k, item) in map {
                number_paths(item, &json::join_path(at, k), out);
            }
        }
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                number_paths(item, &format!("{at}[{i}]"), out);
            }
        }
        _ => {}
    }
}

/// The value at a path of [`member_paths`] / [`number_paths`], mutably.
fn at_path<'a>(root: &'a mut Value, path: &str) -> &'a mut Value {
    let mut v = root;
    for part in path.split('.') {
        let (key, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        v = &mut v[key];
        while let Some(close) = rest.find(']') {
            let i: usize = rest[1..close].parse().unwrap();
            v = &mut v[i];
            rest = &rest[close + 1..];
        }
    }
    v
}

fn remove_at(root: &mut Value, path: &str) {
    let (parent, key) = match path.rsplit_once('.') {
        Some((p, k)) => (Some(p), k),
        None => (None, path),
    };
    let obj = match parent {
        Some(p) => at_path(root, p),
        None => root,
    };
    obj.as_object_mut().unwrap().remove(key).unwrap();
}

#[test]
fn every_preset_file_parses_builds_and_equals_its_preset() {
    assert_eq!(
        FILES.map(|(n, _)| n).to_vec(),
        presets::names().to_vec(),
        "one file per preset"
    );
    for (name, text) in FILES {
        let preset = presets::get(name).unwrap();
        let parsed = Scenario::from_json(text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(parsed, preset, "{name}: the file differs from the preset");
        assert_eq!(parsed.name, name);
        let (a, b) = (parsed.build().unwrap(), preset.build().unwrap());
        assert_eq!(a.initial, b.initial);
        assert_eq!(a.law, b.law);
        assert_eq!(a.options, b.options);
        assert_eq!(format!("{:?}", a.model), format!("{:?}", b.model));
        // The file is what the generator writes (examples/write_scenarios.rs).
        assert_eq!(text, preset.to_json_pretty(), "{name}: regenerate the file");
    }
    assert!(presets::get("fig99").is_none());
}

#[test]
fn presets_are_the_papers_setup() {
    let built = presets::get("fig7_shaping_90").unwrap().build().unwrap();
    assert_eq!(
        format!("{:?}", built.model),
        format!("{:?}", paper::model().unwrap())
    );
    assert_eq!(built.initial, paper::table_ii_state());
    // The defaults but the integrator, which the study of docs/performance.md chose.
    assert_eq!(
        built.options,
        crate::simulation::RunOptions {
            integrator: crate::simulation::IntegratorSpec::Dopri5Rodas4(
                crate::integrate::Dopri5Options {
                    rtol: 1e-9,
                    atol: 1e-11,
                    ..crate::integrate::Dopri5Options::default()
                }
            ),
            ..crate::simulation::RunOptions::default()
        }
    );
    let ControlLaw::Shaping(c) = built.law else {
        panic!("shaping")
    };
    assert_eq!(c.kv, [paper::KV; 2]);
    assert_eq!(c.f_d_n, paper::F_D_N);
    assert_eq!(c.gamma_s_rad(0.0), Some(crate::math::deg_to_rad(90.0)));
    let expect = [
        ("fig3_shaping_140", 5.0),
        ("fig4_tactile", 5.0),
        ("fig5_estimator", 5.0),
        ("fig6_shaping_0", 5.0),
        ("fig7_shaping_90", 5.0),
        ("fig14_tactile_error_5deg", 5.0),
        ("tactile_error_1deg", 10.0),
    ];
    for (name, duration) in expect {
        let b = presets::get(name).unwrap().build().unwrap();
        assert_eq!(b.options.duration_secs, duration, "{name}");
        match (name, b.law) {
            ("fig14_tactile_error_5deg", ControlLaw::Tactile(t)) => {
                assert_eq!(
                    t.sensor.angle_error_rad,
                    [crate::math::deg_to_rad(5.0), crate::math::deg_to_rad(-5.0)]
                );
            }
            ("fig4_tactile", ControlLaw::Tactile(t)) => {
                assert_eq!(t.sensor, crate::control::TactileSensor::PERFECT);
            }
            ("fig5_estimator", ControlLaw::Estimator(e)) => {
                assert_eq!(e.gain, [paper::ESTIMATOR_GAIN; 2]);
            }
            _ => {}
        }
    }
}

#[test]
fn to_json_pretty_round_trips() {
    for name in presets::names() {
        let s = presets::get(name).unwrap();
        assert_eq!(Scenario::from_json(&s.to_json_pretty()).unwrap(), s);
    }
    // Every optional field and every variant, with awkward numbers.
    let mut s = presets::get("fig7_shaping_90").unwrap();
    s.description = Some("quotes \" and \\ and\nnewlines\t and ünïcode".into());
    s.hand.fingers[1].links[0].com_from_joint_m = Some(0.013_333_333_333_333_334);
    s.initial.fingers[0] = FingerStart {
        q_deg: None,
        q_rad: Some(vec![2.557_5, -1.056_3, -1.221_730_476_396_031]),
        qdot_rad_per_s: Some(vec![0.1, -0.0, 1e-300]),
    };
    s.initial.object.theta_deg = None;
    s.initial.object.theta_rad = Some(1e-17);
    s.initial.object.x_dot_m_per_s = Some(-2.5e-5);
    s.controller = ControllerConfig::Shaping(ShapingConfig {
        kv: PerFinger::Each([0.006, 0.007]),
        f_d_n: 4.5,
        gamma_s_deg: None,
        gamma_s: Some(GammaConfig::SmoothRamp(RampGamma {
            initial_deg: 140.0,
            final_deg: 90.0,
            start_secs: 0.5,
            duration_secs: 1.0,
        })),
    });
    s.integrator = IntegratorConfig::Dopri5(Dopri5Config {
        rtol: 1e-9,
        atol: 1e-12,
        h_init_secs: Some(1e-6),
        h_max_secs: Some(0.01),
        max_steps: Some(u64::MAX),
    });
    s.friction_coefficient = Some(0.8);
    s.max_initial_gap_m = Some(1e-3);
    s.stabilization_omega_rad_per_s = Some(0.0);
    s.object.shape = ShapeConfig::RoundedPolygon(RoundedPolygonConfig {
        vertices_m: vec![[0.02, -0.02], [0.02, 0.02], [-0.02, 0.0]],
        fillet_radii_m: Some(FilletRadii::Each(vec![0.001, 0.002, 0.0])),
    });
    assert_eq!(Scenario::from_json(&s.to_json_pretty()).unwrap(), s);
    s.controller = ControllerConfig::Tactile(TactileConfig {
        kv: PerFinger::Both(0.006),
        f_d_n: 4.0,
        sensor: SensorConfig {
            angle_error_deg: [1.0, -1.0],
            noise_std_deg: 0.5,
            noise_rate_hz: 250.0,
            seed: u64::MAX,
        },
    });
    s.integrator = IntegratorConfig::Rk4(Rk4Config { dt_secs: 1e-5 });
    s.object.shape = ShapeConfig::Superellipse(SuperellipseConfig {
        a_m: 0.02,
        b_m: 0.015,
        exponent: 4.0,
    });
    assert_eq!(Scenario::from_json(&s.to_json_pretty()).unwrap(), s);
    let sweep = Sweep::from_json(SWEEP_FILE).unwrap();
    assert_eq!(Sweep::from_json(&sweep.to_json_pretty()).unwrap(), sweep);
}

#[test]
fn every_required_field_missing_is_named() {
    let base = fig7_value();
    let mut paths = Vec::new();
    member_paths(&base, "", &mut paths);
    let optional = ["description"];
    let mut checked = 0;
    for path in &paths {
        let mut v = base.clone();
        remove_at(&mut v, path);
        match parse_and_build(&v.to_string()) {
            Ok(_) => assert!(optional.contains(&path.as_str()), "{path} is required"),
            Err(e) => {
                assert_eq!(e.field(), path, "removing {path}: {e}");
                assert!(e.to_string().starts_with(path.as_str()), "{e}");
                assert!(e.to_string().contains("missing"), "{e}");
                checked += 1;
            }
        }
    }
    assert!(checked > 40, "{checked} required fields");
}

#[test]
fn numbers_out_of_range_or_not_finite_are_refused_with_their_path_and_never_panic() {
    let base = fig7_value();
    let mut leaves = Vec::new();
    number_paths(&base, "", &mut leaves);
    assert!(leaves.len() > 35, "{leaves:?}");
    for path in &leaves {
        for replacement in ["-1", "0", "null", "1e999", "1e308", "-1e308", "1e-300"] {
            let mut v = base.clone();
            *at_path(&mut v, path) = Value::String("@@".into());
            let text = v.to_string().replace("\"@@\"", replacement);
            match parse_and_build(&text) {
                Err(e) => {
                    assert!(
                        e.field().starts_with(path.as_str()),
                        "{path} = {replacement}: error names {}: {e}",
                        e.field()
                    );
                    assert!(e.to_string().starts_with(path.as_str()), "{e}");
                }
                Ok(built) => {
                    assert!(
                        !matches!(replacement, "null" | "1e999" | "1e308" | "-1e308"),
                        "{path} = {replacement} accepted"
                    );
                    // Starting may still refuse the pose, under `initial`.
                    if let Err(e) = built.start() {
                        assert_eq!(e.field(), "initial", "{path} = {replacement}: {e}");
                    }
                }
            }
        }
    }
}

/// A change to a scenario.
type Mutation = fn(&mut Scenario);

#[test]
fn values_built_in_rust_are_checked_too() {
    let base = presets::get("fig7_shaping_90").unwrap();
    let cases: Vec<(Mutation, &str)> = vec![
        (|s| s.duration_secs = f64::NAN, "duration_secs"),
        (|s| s.duration_secs = f64::INFINITY, "duration_secs"),
        (|s| s.sample_interval_secs = -0.0, "sample_interval_secs"),
        (
            |s| s.hand.tip_radius_m = f64::NEG_INFINITY,
            "hand.tip_radius_m",
        ),
        (
            |s| s.initial.object.theta_deg = Some(f64::NAN),
            "initial.object.theta_deg",
        ),
        (
            |s| s.friction_coefficient = Some(0.0),
            "friction_coefficient",
        ),
        (|s| s.max_initial_gap_m = Some(-1e-3), "max_initial_gap_m"),
        (
            |s| s.stabilization_omega_rad_per_s = Some(f64::NAN),
            "stabilization_omega_rad_per_s",
        ),
        (|s| s.name = "  ".into(), "name"),
    ];
    for (mutate, path) in cases {
        let mut s = base.clone();
        mutate(&mut s);
        let e = s.build().expect_err(path);
        assert_eq!(e.field(), path, "{e}");
    }
}

#[test]
fn messages_name_the_path_the_reason_and_the_value() {
    let mut v = fig7_value();
    v["object"]["shape"]["radius_m"] = (-0.01).into();
    assert_eq!(
        error_of(&v).to_string(),
        "object.shape.radius_m: must be > 0, got -0.01"
    );
    let mut v = fig7_value();
    v["initial"]["fingers"][0]["q_deg"] = serde_json::json!([146.5335, -60.5216]);
    assert_eq!(
        error_of(&v).to_string(),
        "initial.fingers[0].q_deg: finger 1 has 3 links but 2 angles were given"
    );
    let mut v = fig7_value();
    v["controller"]["kv"] = serde_json::json!([0.006, 0]);
    assert_eq!(
        error_of(&v).to_string(),
        "controller.kv[1]: must be > 0, got 0"
    );
    let mut v = fig7_value();
    v["controller"]["kv"] = "x".into();
    let e = error_of(&v);
    assert_eq!(e.field(), "controller.kv");
    assert!(
        e.to_string().starts_with(
            "controller.kv: invalid type: string \"x\", expected a number or [finger 1, finger 2]"
        ),
        "{e}"
    );
    let mut v = fig7_value();
    v["controller"]["kv"] = serde_json::json!([0.006, 0.006, 0.006]);
    assert_eq!(error_of(&v).field(), "controller.kv");
    let mut v = fig7_value();
    v["controller"]["kv"] = serde_json::json!([0.006, "x"]);
    assert_eq!(error_of(&v).field(), "controller.kv[1]");
    let mut v = fig7_value();
    v["hand"]["fingers"][1]["links"][2]["com_from_joint_m"] = 0.05.into();
    assert_eq!(
        error_of(&v).to_string(),
        "hand.fingers[1].links[2].com_from_joint_m: must be <= 0.02, got 0.05"
    );
    let mut v = fig7_value();
    v["duration_secs"] = 1e4.into();
    v["sample_interval_secs"] = 1e-4.into();
    let e = error_of(&v);
    assert_eq!(e.field(), "sample_interval_secs");
    assert!(e.to_string().contains("1e8 samples"), "{e}");
    let mut v = fig7_value();
    v["object"]["shape"] =
        serde_json::json!({"type": "half_disk", "radius_m": 0.02, "fillet_radius_m": 0.02});
    assert!(
        error_of(&v)
            .to_string()
            .starts_with("object.shape.fillet_radius_m: must be < "),
        "{}",
        error_of(&v)
    );
    let mut v = fig7_value();
    v["object"]["shape"] =
        serde_json::json!({"type": "superellipse", "a_m": 0.02, "b_m": 0.02, "exponent": 1.5});
    assert_eq!(error_of(&v).field(), "object.shape.exponent");
}

#[test]
fn syntax_errors_and_wrong_types_give_a_path_and_the_position() {
    for (text, path) in [
        ("", "."),
        ("{", "."),
        ("[]", "."),
        ("{\"name\": 3}", "name"),
        ("nul", "."),
    ] {
        let e = Scenario::from_json(text).expect_err(text);
        assert_eq!(e.field(), path, "{text}: {e}");
        assert!(matches!(e, ScenarioError::Json { .. }));
    }
    let text = fig7_text().replacen("\"f_d_n\": 4", "\"f_d_n\": 4,", 1);
    let e = Scenario::from_json(&text).unwrap_err();
    assert!(e.to_string().contains("line"), "{e}");
    let text = format!("{} {{}}", fig7_text());
    let e = Scenario::from_json(&text).unwrap_err();
    assert!(e.to_string().contains("trailing"), "{e}");
    // Deep nesting hits the parser's recursion limit instead of the stack.
    let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    assert!(Scenario::from_json(&deep).is_err());
}

#[test]
fn unknown_fields_are_named_with_their_path() {
    let cases: [(&[&str], &str); 9] = [
        (&[], "nmae"),
        (&["hand"], "tip_radius"),
        (&["hand", "fingers", "1", "links", "0"], "length"),
        (&["object", "shape"], "radus_m"),
        (&["initial", "object"], "z_m"),
        (&["initial", "fingers", "0"], "qdot"),
        (&["controller"], "gamma_deg"),
        (&["integrator"], "tol"),
        (&["object"], "color"),
    ];
    for (at, key) in cases {
        let mut v = fig7_value();
        let mut target = &mut v;
        let mut path = String::new();
        for seg in at {
            if let Ok(i) = seg.parse::<usize>() {
                target = &mut target[i];
                path = format!("{path}[{i}]");
            } else {
                target = &mut target[*seg];
                path = json::join_path(&path, seg);
            }
        }
        target
            .as_object_mut()
            .unwrap()
            .insert((*key).into(), 1.into());
        let full = json::join_path(&path, key);
        let e = Scenario::from_json(&v.to_string()).expect_err(&full);
        assert_eq!(e.field(), full, "{e}");
        assert!(
            e.to_string()
                .starts_with(&format!("{full}: unknown field `{key}`")),
            "{e}"
        );
    }
    // Inside a nested tagged enum (a γs schedule inside the tagged controller).
    let mut v = fig7_value();
    v["controller"]
        .as_object_mut()
        .unwrap()
        .remove("gamma_s_deg");
    v["controller"]["gamma_s"] =
        serde_json::json!({"type": "step", "initial_deg": 0, "final_deg": 90, "at": 1});
    let e = Scenario::from_json(&v.to_string()).unwrap_err();
    assert_eq!(e.field(), "controller.gamma_s.at", "{e}");
    v["controller"]["gamma_s"] = serde_json::json!({"type": "stair"});
    let e = Scenario::from_json(&v.to_string()).unwrap_err();
    assert_eq!(e.field(), "controller.gamma_s.type", "{e}");
    assert!(e.to_string().contains("`smooth_ramp`"), "{e}");
    v["controller"]["gamma_s"] =
        serde_json::json!({"type": "step", "initial_deg": 0, "final_deg": "x", "at_secs": 1});
    let e = Scenario::from_json(&v.to_string()).unwrap_err();
    assert_eq!(e.field(), "controller.gamma_s.final_deg", "{e}");
    let mut v = fig7_value();
    v["object"]["shape"]["type"] = 7.into();
    assert_eq!(
        Scenario::from_json(&v.to_string()).unwrap_err().field(),
        "object.shape.type"
    );
}

#[test]
fn alternatives_must_be_given_exactly_once() {
    let mut v = fig7_value();
    v["initial"]["fingers"][1]["q_rad"] = serde_json::json!([0.7, 0.9, 1.2]);
    let e = error_of(&v);
    assert_eq!(e.field(), "initial.fingers[1].q_rad", "{e}");
    assert!(
        e.to_string().contains("exactly one of q_deg and q_rad"),
        "{e}"
    );
    let mut v = fig7_value();
    v["initial"]["object"]["theta_rad"] = 0.into();
    assert_eq!(error_of(&v).field(), "initial.object.theta_rad");
    let mut v = fig7_value();
    v["controller"]["gamma_s"] = serde_json::json!({"type": "constant", "value_deg": 90});
    assert_eq!(error_of(&v).field(), "controller.gamma_s");
    // q_rad alone is the same scenario as q_deg.
    let mut v = fig7_value();
    let q: Vec<f64> = paper::TABLE_II_Q_DEG[0]
        .iter()
        .map(|d| crate::math::deg_to_rad(*d))
        .collect();
    v["initial"]["fingers"][0]
        .as_object_mut()
        .unwrap()
        .remove("q_deg");
    v["initial"]["fingers"][0]["q_rad"] = serde_json::json!(q);
    let built = parse_and_build(&v.to_string()).unwrap();
    assert_eq!(built.initial, paper::table_ii_state());
}

#[test]
fn sizes_are_bounded_with_a_reason() {
    let mut v = fig7_value();
    let link = v["hand"]["fingers"][0]["links"][0].clone();
    v["hand"]["fingers"][0]["links"] = Value::Array(vec![link; crate::model::MAX_LINKS + 1]);
    let e = error_of(&v);
    assert_eq!(e.field(), "hand.fingers[0].links");
    assert!(e.to_string().contains("1 to 6 links, got 7"), "{e}");
    v["hand"]["fingers"][0]["links"] = serde_json::json!([]);
    assert_eq!(error_of(&v).field(), "hand.fingers[0].links");
    let mut v = fig7_value();
    v["initial"]["fingers"][1]["q_deg"] = Value::Array(vec![1.into(); 100_000]);
    let e = error_of(&v);
    assert!(
        e.to_string()
            .contains("finger 2 has 3 links but 100000 angles"),
        "{e}"
    );
    let mut v = fig7_value();
    v["initial"]["fingers"][1]["q_deg"] = serde_json::json!([]);
    assert_eq!(error_of(&v).field(), "initial.fingers[1].q_deg");
    let mut v = fig7_value();
    v["hand"]["fingers"] = serde_json::json!([v["hand"]["fingers"][0]]);
    assert_eq!(error_of(&v).field(), "hand.fingers");
    // A spline of MAX_POINTS + 1 points on a circle is refused before it is built.
    let n = MAX_POINTS + 1;
    let circle = |n: usize| -> Value {
        (0..n)
            .map(|k| {
                let (s, c) = crate::math::sin_cos(2.0 * crate::math::PI * k as f64 / n as f64);
                serde_json::json!([0.02 * c, 0.02 * s])
            })
            .collect()
    };
    let mut v = fig7_value();
    v["object"]["shape"] = serde_json::json!({"type": "smooth_curve", "points_m": circle(n)});
    let e = error_of(&v);
    assert_eq!(e.field(), "object.shape.points_m");
    assert!(e.to_string().contains("at most 10000 points"), "{e}");
    v["object"]["shape"] = serde_json::json!({"type": "smooth_curve", "points_m": []});
    assert_eq!(error_of(&v).field(), "object.shape.points_m");
    v["object"]["shape"] = serde_json::json!({"type": "rounded_polygon", "vertices_m": circle(n)});
    assert_eq!(error_of(&v).field(), "object.shape.vertices_m");
    v["object"]["shape"] = serde_json::json!({"type": "rounded_polygon", "vertices_m": []});
    assert_eq!(error_of(&v).field(), "object.shape.vertices_m");
    v["object"]["shape"] = serde_json::json!({"type": "rounded_polygon",
        "vertices_m": [[0.02, 0], [0, 0.02], [-0.02, 0], [0, -0.02]], "fillet_radii_m": [0.001]});
    let e = error_of(&v);
    assert_eq!(e.field(), "object.shape.fillet_radii_m");
    assert!(e.to_string().contains("one radius per vertex (4)"), "{e}");
    v["object"]["shape"]["fillet_radii_m"] = 0.05.into();
    assert_eq!(
        error_of(&v).field(),
        "object.shape.fillet_radii_m",
        "{}",
        error_of(&v)
    );
    // Clockwise vertices: the constructor's field name is mapped onto the file's.
    v["object"]["shape"] = serde_json::json!({"type": "rounded_polygon",
        "vertices_m": [[0, -0.02], [-0.02, 0], [0, 0.02], [0.02, 0]]});
    let e = error_of(&v);
    assert!(
        e.to_string().starts_with("object.shape.vertices_m: "),
        "{e}"
    );
    // A rounded square far away builds.
    v["object"]["shape"] = serde_json::json!({"type": "rounded_polygon",
        "vertices_m": [[0.02, 0], [0, 0.02], [-0.02, 0], [0, -0.02]], "fillet_radii_m": 0.002});
    assert!(parse_and_build(&v.to_string()).is_ok());
    // RK4 with too many steps.
    let mut v = fig7_value();
    v["integrator"] = serde_json::json!({"method": "rk4", "dt_secs": 1e-12});
    let e = error_of(&v);
    assert_eq!(e.field(), "integrator.dt_secs");
    assert!(e.to_string().contains("steps"), "{e}");
}

#[test]
fn a_pose_far_from_contact_names_the_finger() {
    let mut v = fig7_value();
    let x = v["initial"]["object"]["x_m"].as_f64().unwrap();
    v["initial"]["object"]["x_m"] = (x + 5e-3).into();
    let built = parse_and_build(&v.to_string()).unwrap();
    let e = built.start().unwrap_err();
    assert_eq!(e.field(), "initial");
    let msg = e.to_string();
    assert!(msg.starts_with("initial: finger "), "{msg}");
    assert!(msg.contains("from contact"), "{msg}");
    assert!(matches!(
        e,
        ScenarioError::InitialState {
            reason: crate::initial::InitialStateError::FarFromContact { finger: 1 | 2, .. },
            ..
        }
    ));
}

#[test]
fn a_built_preset_runs() {
    let mut s = presets::get("fig7_shaping_90").unwrap();
    s.duration_secs = 0.2;
    let mut sim = s.build().unwrap().start().unwrap();
    let (status, samples) = sim.run_to_end(|v| v.state.t_secs);
    assert_eq!(status, Status::Finished);
    assert_eq!(samples.len(), 201);
    assert_eq!(samples.last().copied(), Some(0.2));
    // Tactile and estimator laws as well, with RK4.
    for name in ["fig4_tactile", "fig5_estimator"] {
        let mut s = presets::get(name).unwrap();
        s.duration_secs = 0.05;
        s.integrator = IntegratorConfig::Rk4(Rk4Config { dt_secs: 1e-5 });
        let mut sim = s.build().unwrap().start().unwrap();
        assert_eq!(sim.run_to_end(|_| ()).0, Status::Finished, "{name}");
    }
}

#[test]
fn the_empty_key_is_refused_at_a_path_that_names_it() {
    // Found by tests/parsers.rs: the path was empty, naming no field.
    let e = Scenario::from_json(r#"{"": null}"#).expect_err("an unknown field");
    assert_eq!(e.field(), r#""""#, "{e}");
    let e = Scenario::from_json(r#"{"object": {"": 1}}"#).expect_err("an unknown field");
    assert_eq!(e.field(), r#"object."""#, "{e}");
}
