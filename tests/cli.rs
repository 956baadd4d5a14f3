//! End-to-end tests of the `grasplab` command line: each test runs the real binary in a fresh
//! temporary folder and checks what a user would see (exit status, stdout JSON, files written).

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{TempDir, repo};
use serde_json::Value;

fn grasplab(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_grasplab"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run grasplab")
}

fn stdout(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).expect("utf-8 stdout")
}

fn stderr(out: &Output) -> String {
    String::from_utf8(out.stderr.clone()).expect("utf-8 stderr")
}

fn num(v: &Value, pointer: &str) -> f64 {
    v.pointer(pointer)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("{pointer} is not a number in {v}"))
}

#[test]
fn run_json_has_the_stable_keys_and_the_papers_equilibrium() {
    let dir = TempDir::new("run-json");
    let out = grasplab(&["run", "fig7_shaping_90", "--json"], dir.path());
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    let text = stdout(&out);
    assert_eq!(text.lines().count(), 1, "--json prints one line: {text}");
    let s: Value = serde_json::from_str(&text).expect("stdout is JSON");

    assert_eq!(s["status"], "finished");
    assert!((num(&s, "/end_time_secs") - 5.0).abs() < 1e-12);
    assert!(s["initial_adjustment"].is_object());
    for key in [
        "/final/time_secs",
        "/final/alpha_deg",
        "/final/phi0_deg",
        "/final/phi_deg",
        "/final/finger_angle_diff_deg",
        "/final/tip_distance_m",
        "/final/interaction_length_m",
        "/final/object_pose/x_m",
        "/final/object_pose/y_m",
        "/final/object_pose/theta_deg",
        "/checks/energy_balance_rel_err",
        "/checks/max_constraint_residual_m",
    ] {
        assert!(num(&s, key).is_finite(), "{key}");
    }
    // The paper's equilibrium (section III-A) for γs = 90°: f_ci = f_d = 4 N, α = 0,
    // φ = φ0 = −1.25° (section IV), φ2 − φ1 = φ0 + γs.
    for i in 0..2 {
        let f = num(&s, &format!("/final/contact_force_n/{i}"));
        assert!((f - 4.0).abs() < 1e-6, "f_c{} = {f}", i + 1);
    }
    let phi0 = num(&s, "/final/phi0_deg");
    assert!((phi0 - -1.25).abs() < 0.01, "φ0 = {phi0}°");
    assert!(num(&s, "/final/alpha_deg").abs() < 1e-6);
    assert!((num(&s, "/final/phi_deg") - phi0).abs() < 1e-6);
    assert!((num(&s, "/final/finger_angle_diff_deg") - (phi0 + 90.0)).abs() < 1e-6);
    assert!(num(&s, "/checks/max_constraint_residual_m") < 1e-9);
    assert!(num(&s, "/checks/energy_balance_rel_err") < 1e-8);
}

#[test]
fn run_out_writes_samples_csv_with_units_and_the_summary() {
    let dir = TempDir::new("run-out");
    let scenario = repo().join("scenarios/fig6_shaping_0.json");
    let out_dir = dir.path().join("run");
    let out = grasplab(
        &[
            "run",
            scenario.to_str().expect("utf-8 path"),
            "--json",
            "--out",
            out_dir.to_str().expect("utf-8 path"),
        ],
        dir.path(),
    );
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    let printed: Value = serde_json::from_str(&stdout(&out)).expect("stdout is JSON");
    let written: Value = serde_json::from_str(
        &std::fs::read_to_string(out_dir.join("summary.json")).expect("summary.json"),
    )
    .expect("summary.json is JSON");
    assert_eq!(printed, written, "summary.json is what --json printed");

    let csv = std::fs::read_to_string(out_dir.join("samples.csv")).expect("samples.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    for col in [
        "t_s",
        "f_c_1_n",
        "f_c_2_n",
        "alpha_rad",
        "phi0_rad",
        "v_j",
        "x_o_m",
    ] {
        assert!(header.contains(&col), "column {col} in {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 5 s sampled every 1 ms, both ends included.
    assert_eq!(rows.len(), 5001);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let t_col = header.iter().position(|c| *c == "t_s").expect("t_s");
    let f_col = header
        .iter()
        .position(|c| *c == "f_c_1_n")
        .expect("f_c_1_n");
    let last = rows.last().expect("rows");
    let t_end: f64 = last[t_col].parse().expect("t is a number");
    let f_end: f64 = last[f_col].parse().expect("f_c1 is a number");
    assert!((t_end - 5.0).abs() < 1e-12);
    assert!((f_end - num(&written, "/final/contact_force_n/0")).abs() < 1e-12);
}

/// An edit of a valid scenario that makes it invalid.
type Edit = fn(&mut Value);

#[test]
fn a_bad_scenario_fails_with_the_field_and_the_reason() {
    let dir = TempDir::new("bad");
    let preset: Value = serde_json::from_str(
        &std::fs::read_to_string(repo().join("scenarios/fig7_shaping_90.json")).expect("preset"),
    )
    .expect("preset is JSON");

    let cases: [(&str, Edit, &[&str]); 3] = [
        (
            "negative radius",
            |s| s["object"]["shape"]["radius_m"] = Value::from(-0.01),
            &["object.shape.radius_m", "must be > 0", "-0.01"],
        ),
        (
            "unknown field",
            |s| s["object"]["colour"] = Value::from("red"),
            &["object", "colour"],
        ),
        (
            "far from contact",
            |s| s["initial"]["object"]["x_m"] = Value::from(0.2),
            &["contact"],
        ),
    ];
    for (label, edit, needles) in cases {
        let mut s = preset.clone();
        edit(&mut s);
        let file = dir.path().join("scenario.json");
        std::fs::write(&file, s.to_string()).expect("write scenario");
        let out = grasplab(&["run", "scenario.json", "--json"], dir.path());
        assert!(!out.status.success(), "{label}: must fail");
        assert!(out.stdout.is_empty(), "{label}: nothing on stdout");
        let err = stderr(&out);
        for needle in needles {
            assert!(err.contains(needle), "{label}: {needle:?} not in {err}");
        }
        assert!(!err.contains("panicked"), "{label}: {err}");
    }

    let out = grasplab(&["run", "no_such_preset"], dir.path());
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("fig7_shaping_90"),
        "lists the presets"
    );
}

#[test]
fn sweep_writes_one_csv_row_per_run() {
    let dir = TempDir::new("sweep");
    let sweep = r#"{
        "preset": "fig7_shaping_90",
        "parameters": [ { "path": "controller.gamma_s_deg", "values": [0, 90, 140] },
                        { "path": "controller.f_d_n", "values": [2, 4] } ],
        "mode": "grid"
    }"#;
    std::fs::write(dir.path().join("sweep.json"), sweep).expect("write sweep");
    let out = grasplab(&["sweep", "sweep.json", "--out", "table.csv"], dir.path());
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    let csv = std::fs::read_to_string(dir.path().join("table.csv")).expect("table.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|c| *c == name)
            .unwrap_or_else(|| panic!("column {name} in {header:?}"))
    };
    let (gs, fd, status, f1) = (
        col("controller.gamma_s_deg"),
        col("controller.f_d_n"),
        col("status"),
        col("f_c_1_n"),
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6);
    for r in &rows {
        assert_eq!(r[status], "finished", "{r:?}");
        let f_d: f64 = r[fd].parse().expect("f_d");
        let f_c1: f64 = r[f1].parse().expect("f_c1");
        assert!((f_c1 - f_d).abs() < 1e-3, "f_c1 = {f_c1} for f_d = {f_d}");
    }
    let mut seen: Vec<(String, String)> = rows
        .iter()
        .map(|r| (r[gs].to_owned(), r[fd].to_owned()))
        .collect();
    seen.sort();
    seen.dedup();
    assert_eq!(seen.len(), 6, "every grid point once");
}

/// A scenario whose finger 1 passes through q2 = 0 at t ≈ 0.1212 s (a recorded event).
fn singular_fixture() -> String {
    std::fs::read_to_string(repo().join("sim-core/tests/data/ellipse_finger1_through_q2_zero.json"))
        .expect("fixture")
}

#[test]
fn run_lists_recorded_events_in_the_json_and_the_text_summary() {
    let dir = TempDir::new("run-events");
    std::fs::write(dir.path().join("singular.json"), singular_fixture()).expect("write");
    let out = grasplab(&["run", "singular.json", "--json"], dir.path());
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    let s: Value = serde_json::from_str(&stdout(&out)).expect("stdout is JSON");
    assert_eq!(s["status"], "finished");
    assert_eq!(s["stop"], Value::Null);
    let events = s["events"].as_array().expect("events");
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0]["kind"], "finger_singular");
    assert_eq!(events[0]["finger"], 1);
    assert_eq!(events[0]["action"], "record");
    assert!((num(&events[0], "/time_secs") - 0.121_167_61).abs() < 1e-6);
    assert_eq!(s["events_suppressed"], serde_json::json!({}));
    let text = grasplab(&["run", "singular.json"], dir.path());
    assert!(
        stdout(&text).contains("recorded: finger_singular (finger 1) at t = 0.1211676"),
        "{}",
        stdout(&text)
    );
    // A stop is an event too: the last one, and the summary's `stop`.
    let out = grasplab(&["run", "fig14_tactile_error_5deg", "--json"], dir.path());
    let s: Value = serde_json::from_str(&stdout(&out)).expect("stdout is JSON");
    assert_eq!(s["events"].as_array().map(Vec::len), Some(1));
    assert_eq!(s["events"][0]["kind"], s["status"]);
    assert_eq!(s["events"][0]["action"], "stop");
    assert_eq!(s["events"][0]["time_secs"], s["stop"]["time_secs"]);
}

#[test]
fn sweep_rows_carry_the_stop_time_and_the_count_of_recorded_events() {
    let dir = TempDir::new("sweep-events");
    // μ = 0.05 is exceeded from the start (a slipping stop at t = 0); μ = 10 never is, and the
    // run finishes with finger 1's singularity recorded.
    let sweep = format!(
        r#"{{"base": {}, "parameters": [{{"path": "friction_coefficient", "values": [0.05, 10]}}]}}"#,
        singular_fixture()
    );
    std::fs::write(dir.path().join("sweep.json"), sweep).expect("write sweep");
    let out = grasplab(&["sweep", "sweep.json", "--out", "table.csv"], dir.path());
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    let csv = std::fs::read_to_string(dir.path().join("table.csv")).expect("table.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(
        header[..6],
        [
            "index",
            "friction_coefficient",
            "status",
            "stop_time_s",
            "warnings",
            "error"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2);
    assert_eq!((rows[0][2], rows[0][4]), ("slipping", "0"), "{:?}", rows[0]);
    assert_eq!(rows[0][3].parse::<f64>().ok(), Some(0.0), "{:?}", rows[0]);
    assert_eq!(rows[1][2..5], ["finished", "", "1"], "{:?}", rows[1]);
}

#[test]
fn reproduce_writes_every_figure_and_a_summary_that_matches_the_paper() {
    let dir = TempDir::new("reproduce");
    let out = grasplab(&["reproduce", "--out", "repro"], dir.path());
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    let repro = dir.path().join("repro");
    for fig in [
        "fig03_shaping_140",
        "fig04_tactile",
        "fig05_estimator",
        "fig06_shaping_0",
        "fig07_shaping_90",
        "fig08_joint_velocities",
        "fig09_object_velocities",
        "fig10_force_errors",
        "fig11_grasping_force",
        "fig12_force_angles",
        "fig13_angles",
        "fig14_tactile_error_force_angles",
        "fig15_tactile_error_object",
        "fig16_estimator_force",
    ] {
        let png = std::fs::read(repro.join(format!("{fig}.png"))).expect("png");
        assert_eq!(&png[1..4], b"PNG", "{fig}.png is a PNG");
        assert!(png.len() > 10_000, "{fig}.png has content");
        let svg = std::fs::read_to_string(repro.join(format!("{fig}.svg"))).expect("svg");
        assert!(svg.contains("<svg"), "{fig}.svg");
    }
    let md = std::fs::read_to_string(repro.join("summary.md")).expect("summary.md");
    let summary: Value = serde_json::from_str(
        &std::fs::read_to_string(repro.join("summary.json")).expect("summary.json"),
    )
    .expect("summary.json is JSON");
    let comparisons = summary["comparisons"].as_array().expect("comparisons");
    let find = |quantity: &str| {
        comparisons
            .iter()
            .find(|c| {
                c["quantity"]
                    .as_str()
                    .is_some_and(|q| q.starts_with(quantity))
            })
            .unwrap_or_else(|| panic!("{quantity} compared"))
    };
    for quantity in [
        "φ0 at equilibrium, shaping γs = 0°",
        "φ0 at equilibrium, shaping γs = 90°",
        "grasping force at equilibrium, controller [23]",
        "grasping force at equilibrium, controller [24] without error",
        "controller [24] with +5°/−5° contact-direction error",
        "controller [24] with +1°/−1° contact-direction error",
    ] {
        let c = find(quantity);
        assert_eq!(c["agrees"], true, "{c}");
        assert!(md.contains(quantity), "summary.md lists {quantity}");
    }
    let phi0 = find("φ0 at equilibrium, shaping γs = 0°");
    assert!(num(phi0, "/difference").abs() < 0.01);
}

#[test]
fn presets_lists_the_papers_figures() {
    let dir = TempDir::new("presets");
    let out = grasplab(&["presets"], dir.path());
    assert!(out.status.success());
    let names: Vec<String> = stdout(&out).lines().map(str::to_owned).collect();
    for name in [
        "fig3_shaping_140",
        "fig4_tactile",
        "fig5_estimator",
        "fig6_shaping_0",
        "fig7_shaping_90",
        "fig14_tactile_error_5deg",
        "tactile_error_1deg",
    ] {
        assert!(names.iter().any(|n| n == name), "{name} in {names:?}");
    }
}

#[test]
fn bench_json_reports_evaluations_and_every_preset() {
    let dir = TempDir::new("bench");
    let out = grasplab(&["bench", "--json", "--repeat", "1"], dir.path());
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    let b: Value = serde_json::from_str(&stdout(&out)).expect("stdout is JSON");
    let per_sec = num(&b, "/evaluations_per_sec");
    let ns = num(&b, "/ns_per_evaluation");
    assert!(per_sec > 0.0 && ns > 0.0, "{b}");
    assert!(
        (per_sec * ns * 1e-9 - 1.0).abs() < 1e-9,
        "the two figures agree"
    );
    let presets = b["presets"].as_array().expect("presets");
    assert_eq!(presets.len(), 7);
    for p in presets {
        assert!(num(p, "/wall_ms") > 0.0, "{p}");
        assert!(num(p, "/evaluations") > 0.0, "{p}");
        // Side by side: the integrator alone, a full run, a sweep row the old and the new way.
        for key in [
            "/evaluations_ms",
            "/unsampled_ms",
            "/record_ms",
            "/run_json_ms",
            "/row_full_ms",
            "/row_ms",
        ] {
            assert!(num(p, key) > 0.0, "{key}: {p}");
        }
        assert!(
            (num(p, "/row_speedup") - num(p, "/row_full_ms") / num(p, "/row_ms")).abs() < 1e-9,
            "{p}"
        );
        assert_eq!(p["rows_identical"], true, "the two rows are the same: {p}");
        // Counted only with --callgrind (scripts/bench-callgrind.sh runs that).
        assert!(p["callgrind"].is_null(), "{p}");
    }
    assert!(num(&b, "/row_speedup_all_presets") > 0.0, "{b}");
    let fig7 = presets
        .iter()
        .find(|p| p["preset"] == "fig7_shaping_90")
        .expect("fig7");
    assert_eq!(fig7["status"], "finished");
    assert!((num(fig7, "/simulated_secs") - 5.0).abs() < 1e-12);
}
