//! The bindings called natively (the same Rust API that JS calls), and the cross-target parity: the presets run to their end in WebAssembly under Node (`tests/wasm/parity.mjs` over the package of `scripts/build-wasm.sh`) must give the native trajectory hash bit for bit; the wall times give WASM's speed relative to native.
//!
//! Without the package (`web/pkg/`) the parity test is skipped with a note, unless
//! `GRASPLAB_REQUIRE_WASM=1` (set by `scripts/test.sh`, which builds the package first).
#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use grasplab_wasm::{Geometry, Sim, column_names_for, preset_json, presets};
use sim_core::hash::TrajectoryHash;
use sim_core::scenario::presets as core_presets;

const PARITY_PRESETS: [&str; 2] = ["fig7_shaping_90", "fig5_estimator"];

fn sim(name: &str) -> Sim {
    Sim::from_preset(name).expect("preset")
}

/// The hash of a whole run computed straight on sim-core, as its golden-hash test does.
fn core_hash(name: &str) -> String {
    let mut run = core_presets::get(name)
        .expect("preset")
        .build()
        .expect("build")
        .start()
        .expect("start");
    let mut hash = TrajectoryHash::new();
    let end = run.options().duration_secs;
    run.advance(end, &mut |v| hash.add_sample(v));
    format!("{:016x}", hash.finish())
}

/// Advances in frames of 1/60 s until the run ends, as a page would; returns the frames.
fn run_in_frames(s: &mut Sim) -> usize {
    let mut frames = 0;
    while s.status() == "running" {
        s.advance(FRAME_SECS);
        frames += 1;
    }
    frames
}

const FRAME_SECS: f64 = 1.0 / 60.0;

#[test]
fn the_bindings_hash_a_run_as_sim_core_does_and_reset_repeats_it() {
    for name in PARITY_PRESETS {
        let mut whole = sim(name);
        whole.run_to_end();
        assert_eq!(whole.trajectory_hash(), core_hash(name), "{name}");
        // In frames: the very same bits (the integrator takes whole steps whatever the spans).
        let mut framed = sim(name);
        let frames = run_in_frames(&mut framed);
        assert!(frames > 100, "{name}: {frames} frames");
        assert_eq!(framed.sample_count(), whole.sample_count());
        let framed_hash = framed.trajectory_hash();
        assert_eq!(framed_hash, whole.trajectory_hash(), "{name}: frames");
        // reset() starts over: the same run again.
        framed.reset().expect("reset");
        assert_eq!(framed.sample_count(), 0);
        assert_eq!(framed.time(), 0.0);
        assert_eq!(framed.status(), "running");
        run_in_frames(&mut framed);
        assert_eq!(framed.trajectory_hash(), framed_hash, "{name}");
        framed.reset().expect("reset");
        framed.run_to_end();
        assert_eq!(framed.trajectory_hash(), whole.trajectory_hash(), "{name}");
    }
}

#[test]
fn readers_have_the_documented_layouts() {
    let mut s = sim("fig7_shaping_90");
    assert_eq!(s.name(), "fig7_shaping_90");
    assert_eq!(s.joint_counts(), vec![3, 3]);
    let names = s.column_names();
    assert_eq!(names, column_names_for(3, 3));
    assert_eq!(names.len(), s.column_count());
    assert_eq!(names[0], "t_s");
    assert_eq!(s.status(), "running");
    assert_eq!(s.stop_time(), None);
    assert_eq!(s.events(), "[]");
    assert_eq!(s.event_count(), 0);
    assert_eq!(s.events_suppressed(), "{}");

    let new = s.advance(0.1);
    // Whole integrator steps: at most one step (well under 10 ms here) past the span.
    assert!(s.time() >= 0.1 && s.time() < 0.11, "t = {}", s.time());
    let on_grid = |t: f64| {
        (0..1_000_000_u32)
            .take_while(|&k| f64::from(k) * 0.001 <= t + 1e-12)
            .count()
    };
    assert_eq!(new, on_grid(s.time()), "samples at 0, 1 ms, … up to now");
    let state = s.state();
    assert_eq!(state.len(), 1 + 2 * 9);
    assert_eq!(state[0], s.time());
    let obs = s.observables();
    assert_eq!(obs.len(), names.len());
    assert_eq!(obs[0], state[0]);
    assert_eq!(obs[1..7], state[1..7], "q1…, q2…");
    assert_eq!(obs[7..13], state[10..16], "q̇1…, q̇2…");
    assert_eq!(obs[13..16], state[7..10], "the object pose");

    let rows = s.samples_since(0);
    assert_eq!(rows.len(), new * names.len());
    let last_row = &rows[rows.len() - names.len()..];
    assert!(
        last_row[0] <= s.time() && s.time() - last_row[0] < 0.001,
        "the last row is the newest grid time"
    );
    assert_eq!(s.samples_since(new - 1).len(), names.len());
    assert!(s.samples_since(new).is_empty());
    assert!(s.samples_since(usize::MAX).is_empty());

    let scene = s.scene(32);
    assert_eq!(scene[..5], [s.time(), 0.01, 3.0, 3.0, 32.0]);
    // joints, contour, p_o, contacts, forces, normals, tangents, normal and tangential parts
    let points = 4 + 4 + 32 + 1 + 2 + 2 + 2 + 2 + 2 + 2;
    assert_eq!(scene.len(), 5 + 2 * points);
    let base2 = &scene[5 + 8..5 + 10];
    assert_eq!(base2, [0.02, 0.0], "finger 2's base (Table I)");

    // The history keeps at most its limit, the hash sees everything.
    s.set_history_limit(10);
    assert!(s.samples_since(0).len() <= 10 * names.len());
    assert!(s.first_kept_sample() > 0);
    s.advance_to(0.15);
    assert_eq!(s.sample_count(), on_grid(s.time()));
    assert!(s.samples_since(0).len() <= 10 * names.len());
    let last = s.samples_since(s.sample_count() - 1);
    assert_eq!(last.len(), names.len(), "the newest sample is kept");
    assert!((last[0] - 0.001 * (s.sample_count() - 1) as f64).abs() < 1e-12);
    assert_eq!(s.advance_to(0.1), 0, "back in time: nothing");

    // Advancing by nothing, or by nonsense, does nothing.
    assert_eq!(s.advance(0.0), 0);
    assert_eq!(s.advance(f64::NAN), 0);
    assert_eq!(s.advance(-1.0), 0);
}

/// A caller may pass any count: the largest ones are read as "all" or cut to a bound, never
/// overflowed (the debug profile checks for overflow) nor allocated.
#[test]
fn the_largest_counts_do_not_overflow() {
    let mut s = sim("fig7_shaping_90");
    s.set_history_limit(usize::MAX);
    let new = s.advance(0.01);
    assert!(new > 0);
    assert_eq!(s.samples_since(0).len(), new * s.column_count(), "all kept");
    assert!(s.samples_since(usize::MAX).is_empty());
    let scene = s.scene(usize::MAX);
    let m = sim_core::observe::MAX_CONTOUR_POINTS;
    assert_eq!(scene[4], m as f64, "the contour's count, cut to the bound");
    assert_eq!(scene.len(), 5 + 2 * (4 + 4 + m + 1 + 2 * 6));
    assert!(s.scene_at(usize::MAX, 8).is_err(), "no such sample");
    assert!(s.scene_at(0, usize::MAX).is_ok());
}

#[test]
fn errors_carry_the_field_path() {
    let err = |r: Result<Sim, grasplab_wasm::Error>| r.expect_err("refused").0;
    assert!(err(Sim::new("{")).starts_with(". ") || err(Sim::new("{")).starts_with(".:"));
    let mut text = preset_json("fig7_shaping_90").expect("preset");
    assert!(Sim::new(&text).is_ok());
    text = text.replacen("\"kv\": 0.006", "\"kv\": -1", 1);
    let e = err(Sim::new(&text));
    assert!(e.starts_with("controller.kv: "), "{e}");
    let e = err(Sim::from_preset("fig99"));
    assert!(
        e.starts_with("preset: ") && e.contains("fig7_shaping_90"),
        "{e}"
    );
    assert!(preset_json("fig99").is_err());
    assert_eq!(
        presets(),
        core_presets::names()
            .iter()
            .map(|n| (*n).to_owned())
            .collect::<Vec<_>>()
    );
    let e = sim("fig5_estimator")
        .predict_equilibrium()
        .expect_err("not shaping")
        .0;
    assert!(e.starts_with("equilibrium: "), "{e}");
}

#[test]
fn the_predicted_equilibrium_is_where_the_run_ends() {
    let mut s = sim("fig7_shaping_90");
    let predicted = s.predict_equilibrium().expect("prediction");
    s.run_to_end();
    assert_eq!(s.status(), "finished");
    let end = s.observables();
    let names = s.column_names();
    for col in [
        "f_c_1_n",
        "f_c_2_n",
        "phi0_rad",
        "alpha_rad",
        "tip_distance_m",
    ] {
        let k = names.iter().position(|n| n == col).expect(col);
        assert!(
            (predicted[k] - end[k]).abs() < 1e-3,
            "{col}: predicted {} vs {}",
            predicted[k],
            end[k]
        );
    }
}

fn column(s: &Sim, name: &str) -> usize {
    s.column_names()
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn a_live_gamma_s_change_reshapes_the_grasp_as_eq_27_says() {
    let mut s = sim("fig7_shaping_90");
    s.advance_to(1.0);
    let parameters: serde_json::Value = serde_json::from_str(
        &s.set(r#"{"gamma_s_deg": 60, "gamma_s_ramp_secs": 0.5}"#)
            .expect("set"),
    )
    .expect("JSON");
    assert_eq!(parameters["law"], "shaping");
    let target = parameters["gamma_s_target_deg"].as_f64().expect("target");
    assert!((target - 60.0).abs() < 1e-12, "{parameters}");
    let settles = parameters["gamma_s_settles_at_secs"]
        .as_f64()
        .expect("ramping");
    assert!((settles - (s.time() + 0.5)).abs() < 1e-12, "{parameters}");
    // The ghost now shows the rest pose of the new γs.
    let ghost = s.predict_equilibrium().expect("prediction");
    s.run_to_end();
    assert_eq!(s.status(), "finished");
    let end = s.observables();
    let (diff, phi0) = (column(&s, "phi2_minus_phi1_rad"), column(&s, "phi0_rad"));
    let eq27 = end[phi0] + 60_f64.to_radians();
    assert!(
        (end[diff] - eq27).abs() < 1e-4,
        "φ2 − φ1 = {} vs φ0 + γs = {eq27}",
        end[diff]
    );
    assert!(
        (ghost[diff] - end[diff]).abs() < 1e-3,
        "ghost {} vs end {}",
        ghost[diff],
        end[diff]
    );
    let params: serde_json::Value =
        serde_json::from_str(&s.parameters().expect("JSON")).expect("JSON");
    let now = params["gamma_s_deg"].as_f64().expect("γs");
    assert!((now - 60.0).abs() < 1e-12, "{params}");

    // Refused changes name the field and change nothing.
    let mut s = sim("fig7_shaping_90");
    s.advance(0.1);
    let before = s.parameters().expect("JSON");
    for (change, field) in [
        (r#"{"f_d_n": -1}"#, "f_d_n: "),
        (r#"{"sensor_error_deg": [1, 1]}"#, "sensor_error_deg: "),
        (r#"{"gamma": 1}"#, "gamma"),
    ] {
        let e = s.set(change).expect_err(change).0;
        assert!(e.starts_with(field), "{change}: {e}");
    }
    assert_eq!(s.parameters().expect("JSON"), before);
    s.run_to_end();
    assert!(
        s.set(r#"{"f_d_n": 3}"#)
            .expect_err("ended")
            .0
            .starts_with(".: ")
    );
}

#[test]
fn scenes_of_kept_samples_and_of_the_ghost_have_the_scene_layout() {
    let mut s = sim("fig7_shaping_90");
    let at_start = s.scene(16);
    assert_eq!(
        s.scene_at(0, 16)
            .expect_err("nothing kept yet")
            .0
            .split(':')
            .next(),
        Some("sample")
    );
    s.advance_to(0.2);
    assert_eq!(
        s.scene_at(0, 16).expect("kept"),
        at_start,
        "sample 0 is the start"
    );
    s.set(r#"{"f_d_n": 2}"#).expect("set");
    s.advance_to(0.4);
    let k = s.sample_count() - 1;
    let row = s.samples_since(k);
    let scene = s.scene_at(k, 16).expect("kept");
    assert_eq!(scene.len(), at_start.len());
    assert_eq!(scene[0], row[0], "the sample's time");
    // The contact forces drawn are the sample's (under the law in charge then: f_d = 2 N).
    let forces = 5 + 2 * (4 + 4 + 16 + 1 + 2);
    let drawn = scene[forces].hypot(scene[forces + 1]);
    let f_c1 = row[column(&s, "f_c_1_n")];
    assert!(
        (drawn - f_c1).abs() < 1e-9 * f_c1,
        "drawn {drawn} vs sample {f_c1}"
    );
    assert!(s.scene_at(k + 1, 16).is_err());
    let ghost = s.equilibrium_scene(16).expect("ghost");
    assert_eq!(ghost.len(), at_start.len());
    assert!(
        (ghost[forces].hypot(ghost[forces + 1]) - 2.0).abs() < 1e-6,
        "f_c = f_d at rest"
    );
}

/// The state `x` and the forces `[f1 f2 λ1 λ2]` of an observables row, by column name.
fn state_and_forces(s: &Sim, row: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let [n1, n2] = [s.joint_counts()[0], s.joint_counts()[1]];
    let q = (1..=2).flat_map(|i| (1..=[n1, n2][i - 1]).map(move |k| format!("q_{i}_{k}_rad")));
    let pose = ["x_o_m", "y_o_m", "theta_o_rad"].map(str::to_owned);
    let x = q.chain(pose).map(|name| row[column(s, &name)]).collect();
    let forces = ["f_1_n", "f_2_n", "lambda_1_n", "lambda_2_n"]
        .map(|name| row[column(s, name)])
        .to_vec();
    (x, forces)
}

fn max_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "the same layout");
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn the_scene_of_a_sampled_state_is_the_scene_at_that_sample() {
    for name in PARITY_PRESETS {
        let mut s = sim(name);
        s.advance_to(0.6);
        if name == "fig7_shaping_90" {
            // A second law in charge: the scene of a state does not depend on the law.
            s.set(r#"{"gamma_s_deg": 45}"#).expect("set");
        }
        s.advance_to(1.2);
        let geometry = Geometry::from_preset(name).expect("preset");
        assert_eq!(geometry.joint_counts(), s.joint_counts());
        let n = s.sample_count();
        let mut worst = 0.0_f64;
        for k in (0..n).step_by(97).chain([n - 1]) {
            let row = s.samples_since(k);
            let row = &row[..s.column_count()];
            let (x, forces) = state_and_forces(&s, row);
            let at = s.scene_at(k, 24).expect("kept");
            let of = s
                .scene_of(row[0], &x, Some(forces.clone()), 24)
                .expect("scene of");
            worst = worst.max(max_difference(&at, &of));
            // From the scenario alone (a live session's frames), the same numbers.
            let g = geometry
                .scene_of(row[0], &x, Some(forces), 24)
                .expect("geometry");
            assert_eq!(g, of, "{name}: sample {k}, Geometry vs Sim");
        }
        assert!(
            worst < 1e-12,
            "{name}: sceneOf differs from sceneAt by {worst}"
        );
    }
}

#[test]
fn the_scene_of_a_state_checks_its_input() {
    let s = sim("fig7_shaping_90");
    let state = s.state();
    let x = &state[1..10];
    let now = s.scene(16);
    // With ẋ, or without the forces (zero at the start: the run has not produced any).
    assert_eq!(
        s.scene_of(0.0, &state[1..], None, 16).expect("x, ẋ").len(),
        now.len()
    );
    let zero = s.scene_of(0.0, x, None, 16).expect("x");
    let geometry = 5..5 + 2 * (4 + 4 + 16 + 1 + 2);
    assert!(max_difference(&zero[geometry.clone()], &now[geometry]) < 1e-12);
    let forces = 5 + 2 * (4 + 4 + 16 + 1 + 2);
    assert!(zero[forces..forces + 4].iter().all(|&f| f == 0.0));
    let err = |r: Result<Vec<f64>, grasplab_wasm::Error>| r.expect_err("refused").0;
    assert!(err(s.scene_of(0.0, &x[..8], None, 16)).starts_with("state: 8 values, expected 9"));
    let mut bad = x.to_vec();
    bad[4] = f64::NAN;
    assert_eq!(
        err(s.scene_of(0.0, &bad, None, 16)),
        "state: value 4 is NaN, not a finite number"
    );
    assert!(err(s.scene_of(0.0, x, Some(vec![1.0]), 16)).starts_with("forces: 1 values"));
    let text = preset_json("fig7_shaping_90")
        .expect("preset")
        .replace("\"tip_radius_m\": 0.01", "\"tip_radius_m\": -0.01");
    assert_eq!(
        Geometry::new(&text).expect_err("refused").0,
        Sim::new(&text).expect_err("refused").0,
        "sim-core's message"
    );
    assert!(
        Sim::new(&text)
            .expect_err("refused")
            .0
            .starts_with("hand.tip_radius_m:")
    );
}

#[test]
fn the_checks_of_section_iii_a_are_those_of_the_law_in_charge() {
    let checks = |s: &Sim, row: &[f64]| -> Vec<serde_json::Value> {
        serde_json::from_str(&s.equilibrium_checks(row).expect("checks")).expect("JSON")
    };
    let find = |checks: &[serde_json::Value], start: &str| {
        checks
            .iter()
            .find(|c| {
                c["statement"]
                    .as_str()
                    .is_some_and(|t| t.starts_with(start))
            })
            .unwrap_or_else(|| panic!("no statement {start}: {checks:?}"))
            .clone()
    };
    // The shaping law at rest: every statement holds, eq. 27 among them.
    let mut s = sim("fig7_shaping_90");
    s.run_to_end();
    let end = checks(&s, &s.observables());
    assert!(end.iter().all(|c| c["holds"] == true), "{end:?}");
    let eq27 = find(&end, "φ2 − φ1 = φ0 + γs");
    assert!(eq27["difference"].as_f64().expect("difference").abs() < 1e-6);
    // At the start it does not hold yet.
    let start = checks(&s, &s.samples_since(0)[..s.column_count()]);
    assert_eq!(find(&start, "α = 0")["holds"], false, "{start:?}");
    // The estimator law [23] predicts its own force (7.78 N in Fig. 16), not f_d.
    let mut e = sim("fig5_estimator");
    e.run_to_end();
    let force = find(&checks(&e, &e.observables()), "f_c1 = f_d/(2r)");
    assert!(
        (force["predicted"].as_f64().expect("predicted") - 7.7857).abs() < 1e-3,
        "{force}"
    );
    assert_eq!(force["holds"], true);
    // After a change of f_d, rows after it are checked against the new f_d, rows before
    // against the old one.
    let mut s = sim("fig7_shaping_90");
    s.advance_to(0.5);
    let before = s.observables();
    s.set(r#"{"f_d_n": 3}"#).expect("set");
    s.advance_to(0.6);
    let f_d = |row: &[f64]| {
        find(&checks(&s, row), "f_c1 = f_d")["predicted"]
            .as_f64()
            .expect("f_d")
    };
    assert_eq!(f_d(&before), 4.0);
    assert_eq!(f_d(&s.observables()), 3.0);
    assert!(
        s.equilibrium_checks(&before[1..])
            .expect_err("short row")
            .0
            .starts_with("row: ")
    );
}

/// Finger 1's middle joint passes through q2 = 0 (sim-core's test scenario).
const FINGER1_THROUGH_Q2_ZERO: &str =
    include_str!("../../sim-core/tests/data/ellipse_finger1_through_q2_zero.json");

#[test]
fn a_finger_passing_a_singularity_is_one_recorded_event_and_the_run_finishes() {
    let mut s = Sim::new(FINGER1_THROUGH_Q2_ZERO).expect("scenario");
    s.run_to_end();
    assert_eq!(s.status(), "finished");
    assert_eq!(s.stop_time(), None);
    let events: serde_json::Value = serde_json::from_str(&s.events()).expect("JSON");
    let list = events.as_array().expect("an array");
    assert_eq!(list.len(), 1, "{events}");
    assert_eq!(s.event_count(), 1);
    let e = &list[0];
    assert_eq!(e["kind"], "finger_singular", "{e}");
    assert_eq!(e["finger"], 1, "{e}");
    assert_eq!(e["corner"], serde_json::Value::Null, "{e}");
    assert_eq!(e["action"], "record", "{e}");
    let t = e["time_secs"].as_f64().expect("time_secs");
    assert!((t - 0.121_167_610).abs() < 1e-6, "t = {t}");
    assert_eq!(s.events_suppressed(), "{}");
    // reset() starts a fresh log, and the same run records the same event again.
    let first = s.events();
    s.reset().expect("reset");
    assert_eq!(s.events(), "[]");
    assert_eq!(s.event_count(), 0);
    run_in_frames(&mut s);
    assert_eq!(s.status(), "finished");
    assert_eq!(s.events(), first, "in frames, after reset");
}

/// One line of `parity.mjs`.
#[derive(Debug)]
struct WasmRun {
    preset: String,
    status: String,
    samples: u64,
    hash: String,
    hash_frames: String,
    wall_ms: f64,
}

fn parse_line(line: &str) -> WasmRun {
    let v: serde_json::Value = serde_json::from_str(line).expect("a JSON line");
    let s = |k: &str| v[k].as_str().expect(k).to_owned();
    WasmRun {
        preset: s("preset"),
        status: s("status"),
        samples: v["samples"].as_u64().expect("samples"),
        hash: s("hash"),
        hash_frames: s("hash_frames"),
        wall_ms: v["wall_ms"].as_f64().expect("wall_ms"),
    }
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace")
        .to_owned()
}

#[test]
fn wasm_runs_give_the_native_hashes() {
    let root = workspace();
    let pkg =
        std::env::var_os("GRASPLAB_WASM_PKG").map_or_else(|| root.join("web/pkg"), PathBuf::from);
    let required = std::env::var("GRASPLAB_REQUIRE_WASM").is_ok_and(|v| v == "1");
    if !pkg.join("grasplab_wasm_bg.wasm").exists() {
        assert!(
            !required,
            "no wasm package in {} (scripts/build-wasm.sh builds it)",
            pkg.display()
        );
        eprintln!(
            "skipped: no wasm package in {} (run scripts/build-wasm.sh)",
            pkg.display()
        );
        return;
    }
    let repeats = 10;
    let out = Command::new("node")
        .arg(root.join("tests/wasm/parity.mjs"))
        .arg("--pkg")
        .arg(&pkg)
        .args(["--repeats", &repeats.to_string()])
        .args(PARITY_PRESETS)
        .output()
        .expect("node (Node.js 20 or later) runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "parity.mjs failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let runs: Vec<WasmRun> = stdout.lines().map(parse_line).collect();
    assert_eq!(runs.len(), PARITY_PRESETS.len(), "{stdout}");
    for (name, wasm) in PARITY_PRESETS.iter().zip(&runs) {
        assert_eq!(wasm.preset, *name);
        let mut best_ms = f64::INFINITY;
        let mut native = sim(name);
        for _ in 0..repeats {
            let start = Instant::now();
            native = sim(name);
            native.run_to_end();
            best_ms = best_ms.min(start.elapsed().as_secs_f64() * 1e3);
        }
        assert_eq!(wasm.status, native.status(), "{name}: status");
        assert_eq!(
            wasm.samples,
            native.sample_count() as u64,
            "{name}: samples"
        );
        assert_eq!(
            wasm.hash,
            native.trajectory_hash(),
            "{name}: the wasm trajectory differs from the native one"
        );
        let mut framed = sim(name);
        run_in_frames(&mut framed);
        assert_eq!(
            wasm.hash_frames,
            framed.trajectory_hash(),
            "{name}: the wasm trajectory in frames of 1/60 s differs from the native one"
        );
        assert_eq!(
            wasm.hash_frames, wasm.hash,
            "{name}: frames changed the bits"
        );
        println!(
            "{name}: hash {} (in frames {}) on both; {} samples; wasm {:.1} ms, native {:.1} ms: wasm runs at {:.2}× native speed",
            wasm.hash,
            wasm.hash_frames,
            wasm.samples,
            wasm.wall_ms,
            best_ms,
            best_ms / wasm.wall_ms
        );
    }
}
