//! Unit tests of the recordings.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::Duration;

use sim_core::columns::{ColumnTable, PANELS};
use sim_core::control::{ControlLaw, ShapingController};
use sim_core::math::deg_to_rad;
use sim_core::paper;
use sim_core::scenario::{Scenario, presets};
use sim_core::simulation::{RunOptions, Simulation};

use super::events::log_events;
use super::stream::{CONNECT_TIMEOUT, builder, check_listening};
use super::*;
use crate::outputs::summary::{EventEntry, Summary};

/// The paper's grasp with the shaping controller for `duration_secs` (as in
/// `grasplab-outputs`' own record tests).
fn paper_record(gamma_s_deg: f64, duration_secs: f64) -> crate::outputs::record::RunRecord {
    let model = Arc::new(paper::model().expect("paper model"));
    let law = ControlLaw::Shaping(ShapingController::constant(
        [paper::KV; 2],
        paper::F_D_N,
        deg_to_rad(gamma_s_deg),
    ));
    let options = RunOptions {
        duration_secs,
        sample_interval_secs: 1e-2,
        ..RunOptions::default()
    };
    let sim =
        Simulation::new(model, Box::new(law), paper::table_ii_state(), options).expect("start");
    crate::outputs::record::record("paper", sim, &mut |_| ())
}

/// The Fig. 7 preset cut to `duration_secs`, sampled every `sample_secs`.
fn short(duration_secs: f64, sample_secs: f64) -> Scenario {
    let mut s = presets::get("fig7_shaping_90").expect("preset");
    s.duration_secs = duration_secs;
    s.sample_interval_secs = sample_secs;
    s
}

#[test]
fn every_column_but_time_has_a_series_and_every_panel_one_tab() {
    for n_joints in [[3, 3], [2, 4], [1, 1]] {
        let table = ColumnTable::new(n_joints);
        for c in &table.samples()[1..] {
            let path = series_path(c).unwrap_or_else(|| panic!("{} has no series", c.key));
            assert!(path.ends_with(&format!("/{}", c.key)), "{path}");
        }
        assert!(
            series_path(&table.samples()[0]).is_none(),
            "t_s is the timeline"
        );
    }
    let table = ColumnTable::new([3, 3]);
    let path = |key: &str| series_path(table.sample_column(key).expect(key).1);
    assert_eq!(
        path("qdot_1_2_rad_per_s").as_deref(),
        Some("plots/joint_velocities/qdot_1_2_rad_per_s")
    );
    assert_eq!(path("phi0_rad").as_deref(), Some("plots/angles/phi0_rad"));
    let mut tabbed: Vec<&str> = TABS
        .iter()
        .flat_map(|(_, ids)| ids.iter().copied())
        .collect();
    tabbed.sort_unstable();
    let mut panels: Vec<&str> = PANELS.iter().map(|p| p.id).collect();
    panels.sort_unstable();
    assert_eq!(tabbed, panels, "every panel in exactly one tab");
}

#[test]
fn a_recording_reads_back_with_every_sample_scene_and_document() {
    // 0.25 s sampled every 5 ms: 51 samples, a scene every other sample (26).
    let (bytes, written) =
        recording_bytes(&short(0.25, 0.005), "unit-test", Decimation::FULL).expect("recording");
    assert_eq!(
        written,
        Written {
            samples: 51,
            scenes: 26,
            events: 0
        }
    );
    let contents = read_contents(bytes.as_slice()).expect("readable");
    assert_eq!(contents.application_id.as_deref(), Some(APPLICATION_ID));
    assert_eq!(contents.recording_id.as_deref(), Some("unit-test"));
    assert!(contents.has_blueprint);
    let times = |path: &str| {
        let e = contents
            .entities
            .get(path)
            .unwrap_or_else(|| panic!("{path} missing: {:?}", contents.entities.keys()));
        assert!(
            e.other_timelines.is_empty(),
            "{path}: {:?}",
            e.other_timelines
        );
        e.times.clone()
    };
    let grid = |n: i64, step_ns: i64| (0..n).map(|k| k * step_ns).collect::<BTreeSet<_>>();
    assert_eq!(times("/plots/grasping_force/f_c_1_n"), grid(51, 5_000_000));
    assert_eq!(times("/plots/angles/phi0_rad"), grid(51, 5_000_000));
    assert_eq!(
        times("/plots/joint_velocities/qdot_2_3_rad_per_s"),
        grid(51, 5_000_000)
    );
    assert_eq!(times("/plots/grasping_force/f_d_n"), grid(51, 5_000_000));
    for e in [
        "object/contour",
        "object/centre",
        "finger1/links",
        "finger1/joints",
        "finger1/tip",
        "finger2/tip",
        "contacts",
        "forces",
        "lines/t1t2",
        "lines/c1c2",
    ] {
        assert_eq!(times(&format!("/{WORLD}/{e}")), grid(26, 10_000_000), "{e}");
    }
    let scalars = contents
        .entities
        .keys()
        .filter(|p| p.starts_with("/plots/"))
        .count();
    // Every column but t_s (6 joint angles, 6 rates, …, f_d).
    assert_eq!(scalars, ColumnTable::new([3, 3]).samples().len() - 1);
    for doc in [SCENARIO_DOC, REPORT_DOC] {
        let e = &contents.entities[&format!("/{doc}")];
        assert!(e.has_static && e.times.is_empty(), "{doc}");
        assert!(
            e.components.iter().any(|c| c.contains("text")),
            "{doc}: {:?}",
            e.components
        );
    }
}

#[test]
fn an_end_between_grid_times_gets_its_own_last_scene() {
    // 0.123 s with 2 ms samples: scenes at 0, 10, …, 120 ms (13) and at the end.
    let run_end = 0.123;
    let (bytes, written) =
        recording_bytes(&short(run_end, 0.002), "stop", Decimation::FULL).expect("recording");
    let contents = read_contents(bytes.as_slice()).expect("readable");
    let scene_times = &contents.entities[&format!("/{WORLD}/contacts")].times;
    assert_eq!(scene_times.len(), written.scenes);
    assert_eq!(scene_times.last().copied(), Some(nanos(run_end)));
    let samples = &contents.entities["/plots/angles/alpha_rad"].times;
    assert_eq!(samples.len(), written.samples);
    assert_eq!(samples.last().copied(), Some(nanos(run_end)));
    // Grid scenes (0 … 120 ms) and the end.
    assert_eq!(written.scenes, 13 + 1);
}

#[test]
fn a_thinned_recording_keeps_every_kth_sample_the_last_and_sparser_scenes() {
    // 0.5 s every 2 ms: 251 samples; at most 60 → every 5th (0, 10, …, 500 ms: 51), and
    // at most 20 scenes → one every 25 ms (21).
    let scenario = short(0.5, 0.002);
    let decimation = Decimation::at_most(&scenario, 60, 20);
    assert_eq!(decimation.sample_stride, 5);
    assert!((decimation.scene_interval_secs - 0.025).abs() < 1e-15);
    let (bytes, written) = recording_bytes(&scenario, "thin", decimation).expect("recording");
    assert_eq!(
        written,
        Written {
            samples: 51,
            scenes: 21,
            events: 0
        }
    );
    let contents = read_contents(bytes.as_slice()).expect("readable");
    let samples = &contents.entities["/plots/angles/alpha_rad"].times;
    assert_eq!(*samples, (0..51).map(|k| k * 10_000_000).collect());
    let scenes = &contents.entities[&format!("/{WORLD}/forces")].times;
    // The first 2 ms sample at or after each 25 ms: 0, 26, 50, 76, … ms.
    let at_or_after = |k: i64| (25 * k + 1) / 2 * 2 * 1_000_000;
    assert_eq!(*scenes, (0..21).map(at_or_after).collect());
    // 0.5 s every 3 ms: 167 grid samples and the end (168); every 3rd (0, 3, …, 165: 56)
    // misses the end, which is logged too.
    let scenario = short(0.5, 0.003);
    let decimation = Decimation::at_most(&scenario, 60, 20);
    assert_eq!(decimation.sample_stride, 3);
    let (bytes, written) = recording_bytes(&scenario, "end", decimation).expect("recording");
    assert_eq!(written.samples, 57);
    let contents = read_contents(bytes.as_slice()).expect("readable");
    let samples = &contents.entities["/plots/angles/alpha_rad"].times;
    assert_eq!(samples.last().copied(), Some(500_000_000));
    assert_eq!(samples.len(), 57);
    // Runs within the bounds are logged in full.
    assert_eq!(
        Decimation::at_most(&short(5.0, 0.001), 20_000, 2_000),
        Decimation::FULL
    );
}

#[test]
fn undefined_quantities_are_left_out_not_logged_as_nan() {
    // The tactile law [24] has no γs: φ, γs and ΔN are NaN at every sample.
    let mut s = presets::get("fig4_tactile").expect("preset");
    s.duration_secs = 0.05;
    s.sample_interval_secs = 0.01;
    let (bytes, written) = recording_bytes(&s, "tactile", Decimation::FULL).expect("recording");
    let contents = read_contents(bytes.as_slice()).expect("readable");
    assert_eq!(written.samples, 6);
    assert!(!contents.entities.contains_key("/plots/angles/phi_rad"));
    assert!(!contents.entities.contains_key("/plots/shaping/gamma_s_rad"));
    assert_eq!(contents.entities["/plots/angles/phi0_rad"].times.len(), 6);
}

#[test]
fn the_report_document_has_a_row_per_equilibrium_statement() {
    let run = paper_record(90.0, 0.3);
    let summary = Summary::of(&run);
    let md = report_markdown(&summary);
    assert!(md.starts_with("# paper: finished at t = 0.3000 s"), "{md}");
    for c in &summary.equilibrium {
        assert!(
            md.contains(&format!("| {} |", c.check.statement)),
            "{}",
            c.check.statement
        );
    }
    assert!(!summary.equilibrium.is_empty());
    let scenario = presets::get("fig7_shaping_90").expect("preset");
    let doc = scenario_markdown(&scenario);
    let json = doc
        .split("```json\n")
        .nth(1)
        .and_then(|rest| rest.split("\n```").next())
        .expect("a json block");
    assert_eq!(
        Scenario::from_json(json).expect("the JSON reads back"),
        scenario
    );
}

#[test]
fn health_events_are_text_events_at_their_own_times() {
    let recorded = EventEntry {
        kind: "finger_singular",
        finger: Some(1),
        corner: None,
        time_secs: 0.121_167_610_4,
        action: "record",
    };
    let stop = EventEntry {
        kind: "left_smooth_region",
        finger: Some(2),
        corner: Some(3),
        time_secs: 0.25,
        action: "stop",
    };
    assert_eq!(
        event_text(&recorded),
        "finger_singular (finger 1) at t = 0.121167610 s: recorded"
    );
    assert_eq!(
        event_text(&stop),
        "left_smooth_region (finger 2, corner 3) at t = 0.250000000 s: stopped the run"
    );
    assert_eq!(
        (event_level(&recorded), event_level(&stop)),
        ("WARN", "ERROR")
    );
    let mut summary = Summary::of(&paper_record(90.0, 0.3));
    summary.events = vec![recorded.clone(), stop.clone()];
    summary.events_suppressed.insert("finger_singular", 7);
    let (rec, storage) = builder(Some("events")).memory().expect("memory");
    assert_eq!(log_events(&rec, &summary).expect("logged"), 3);
    let contents =
        read_contents(storage.drain_as_bytes().expect("bytes").as_slice()).expect("readable");
    let events = &contents.entities[&format!("/{EVENTS}")];
    assert!(events.other_timelines.is_empty(), "{events:?}");
    let row = |time: f64, text: String, level: &str| TextRow {
        time: Some(nanos(time)),
        text,
        level: Some(level.to_owned()),
    };
    assert_eq!(
        events.texts,
        [
            row(0.121_167_610_4, event_text(&recorded), "WARN"),
            row(0.25, event_text(&stop), "ERROR"),
            row(
                summary.end_time_secs,
                suppressed_text("finger_singular", 7),
                "WARN"
            ),
        ]
    );
    // Nothing to log: no chunk.
    summary.events.clear();
    summary.events_suppressed.clear();
    let (rec, _) = builder(None).memory().expect("memory");
    assert_eq!(log_events(&rec, &summary).expect("nothing"), 0);
}

#[test]
fn the_blueprint_has_a_text_log_view_of_the_events() {
    let (bytes, _) =
        recording_bytes(&short(0.02, 0.01), "views", Decimation::FULL).expect("recording");
    let contents = read_contents(bytes.as_slice()).expect("readable");
    let views = &contents.blueprint_views;
    assert_eq!(views.get("/events").map(String::as_str), Some("TextLog"));
    assert_eq!(
        views.get("/info/equilibrium").map(String::as_str),
        Some("TextDocument")
    );
    assert_eq!(
        views.get("/info/scenario").map(String::as_str),
        Some("TextDocument")
    );
    assert_eq!(views.get("/scene").map(String::as_str), Some("2D"));
    let series = views.values().filter(|c| *c == "TimeSeries").count();
    assert_eq!(series, PANELS.len(), "{views:?}");
    // A run without events logs none.
    assert!(!contents.entities.contains_key(&format!("/{EVENTS}")));
}

#[test]
fn bad_targets_give_errors_naming_them() {
    let dir = std::env::temp_dir().join(format!("grasplab-rerun-unit-{}", std::process::id()));
    let missing = dir.join("no/such/folder/x.rrd");
    let err = open(&Target::File(missing.clone()), None).expect_err("no folder");
    let text = err.to_string();
    assert!(text.contains(&missing.display().to_string()), "{text}");
    assert!(text.contains("No such file or directory"), "{text}");
    let err =
        open(&Target::Connect("http://localhost:9876".into()), None).expect_err("not rerun+http");
    let text = err.to_string();
    assert!(
        text.contains("http://localhost:9876") && text.contains(EXAMPLE_URL),
        "{text}"
    );
    let err = open(
        &Target::Connect("rerun+http://127.0.0.1:9876/catalog".into()),
        None,
    )
    .expect_err("not /proxy");
    assert!(matches!(err, RerunError::Url { .. }), "{err}");
    // A port nobody listens on: taken, then closed again.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port();
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let start = std::time::Instant::now();
    let err = open(&Target::Connect(url.clone()), None).expect_err("nothing listens");
    assert!(start.elapsed() < CONNECT_TIMEOUT + Duration::from_secs(1));
    let text = err.to_string();
    assert!(matches!(err, RerunError::NoViewer { .. }), "{text}");
    assert!(
        text.contains(&url) && text.contains("rerun --serve-grpc"),
        "{text}"
    );
}

#[test]
fn a_listening_port_passes_the_check() {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = listener.local_addr().expect("addr").port();
    check_listening(&format!("rerun+http://127.0.0.1:{port}/proxy")).expect("listening");
    check_listening(&format!("rerun+http://localhost:{port}/proxy")).expect("by name");
}
