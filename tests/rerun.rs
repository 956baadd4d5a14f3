//! End-to-end tests of the `rerun` feature: `grasplab run --rrd` and `--rerun-connect` as a user
//! calls them, and `GET /api/v1/jobs/{id}/recording.rrd` of a real `grasplab serve`. Each
//! recording is read back (`grasplab::outputs::rerun::read_contents`, the SDK's own decoder) and its
//! entity paths and `sim_time` times compared with the run's samples CSV; when the pinned Python
//! wheel's `rerun` is there (`GRASPLAB_RERUN_CLI`, or `target/rerun-venv/bin/rerun` as
//! `scripts/test.sh` installs it) it verifies the file and serves as the live viewer; with
//! `GRASPLAB_REQUIRE_RERUN_CLI=1` its absence fails the test.

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

mod common;
#[path = "common/server.rs"]
#[expect(dead_code, reason = "these tests use only part of the server helper")]
mod server;

use std::collections::BTreeSet;
use std::io::Read as _;
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{TempDir, repo};
use grasplab::outputs::rerun::{Contents, EVENTS, TIMELINE, TextRow, read_contents};
use serde_json::Value;
use server::{BIN, Server};

/// The Fig. 7 preset cut to 0.5 s (its 1 ms samples: 501; scenes every 10 ms: 51).
fn short_scenario(dir: &Path) -> PathBuf {
    let mut s: Value = serde_json::from_str(
        &std::fs::read_to_string(repo().join("scenarios/fig7_shaping_90.json")).expect("preset"),
    )
    .expect("JSON");
    s["duration_secs"] = Value::from(0.5);
    let path = dir.join("short.json");
    std::fs::write(&path, s.to_string()).expect("write the scenario");
    path
}

fn grasplab(args: &[&str], cwd: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run grasplab")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn read_file(path: &Path) -> Contents {
    let file = std::fs::File::open(path).expect("the recording exists");
    read_contents(std::io::BufReader::new(file)).expect("the recording decodes")
}

/// The samples CSV: its header and, per column, the times (ns) of its non-empty cells.
fn csv_times(path: &Path) -> Vec<(String, BTreeSet<i64>)> {
    let csv = std::fs::read_to_string(path).expect("samples.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let mut columns: Vec<(String, BTreeSet<i64>)> = header
        .iter()
        .map(|h| ((*h).to_owned(), BTreeSet::new()))
        .collect();
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let t: f64 = cells[0].parse().expect("t_s");
        #[expect(
            clippy::cast_possible_truncation,
            reason = "test times are seconds: far inside i64 ns"
        )]
        let ns = (t * 1e9).round() as i64;
        for (column, cell) in columns.iter_mut().zip(&cells) {
            if !cell.is_empty() {
                column.1.insert(ns);
            }
        }
    }
    columns
}

/// Every CSV column (but `t_s`) is one scalar entity under the same key (both in SI units)
/// whose times are the column's cells; returns the number of samples.
fn assert_scalars_match_the_csv(contents: &Contents, csv: &Path) -> usize {
    let columns = csv_times(csv);
    let samples = columns[0].1.len();
    assert!(samples > 1, "{samples} samples");
    for (column, times) in &columns[1..] {
        let series = column;
        let matching: Vec<_> = contents
            .entities
            .iter()
            .filter(|(path, _)| {
                path.starts_with("/plots/") && path.ends_with(&format!("/{series}"))
            })
            .collect();
        assert_eq!(matching.len(), 1, "{column}: entities {matching:?}");
        let (path, entity) = matching[0];
        if times.is_empty() {
            continue;
        }
        assert_eq!(
            &entity.times, times,
            "{path} against the CSV column {column}"
        );
        assert!(
            entity.other_timelines.is_empty(),
            "{path}: {:?}",
            entity.other_timelines
        );
        assert!(
            entity.components.iter().any(|c| c == "Scalars:scalars"),
            "{path}"
        );
    }
    samples
}

/// The scene entities and their times: the first sample at or after each 10 ms, and the end.
fn assert_scenes(contents: &Contents, expected: &BTreeSet<i64>) {
    for e in [
        "object/contour",
        "object/centre",
        "finger1/links",
        "finger1/joints",
        "finger1/tip",
        "finger2/links",
        "finger2/joints",
        "finger2/tip",
        "contacts",
        "forces",
        "lines/t1t2",
        "lines/c1c2",
    ] {
        let path = format!("/scene/world/{e}");
        let entity = contents
            .entities
            .get(&path)
            .unwrap_or_else(|| panic!("{path} is missing"));
        assert_eq!(&entity.times, expected, "{path}");
        assert!(entity.has_static, "{path}: its style is static");
        assert!(entity.other_timelines.is_empty(), "{path}");
    }
    let forces = &contents.entities["/scene/world/forces"].components;
    assert!(forces.contains("Arrows2D:vectors") && forces.contains("Arrows2D:origins"));
    let tip = &contents.entities["/scene/world/finger1/tip"].components;
    assert!(tip.contains("Points2D:radii"), "the tip radius: {tip:?}");
    for doc in ["/info/scenario", "/info/equilibrium"] {
        let e = &contents.entities[doc];
        assert!(e.has_static && e.times.is_empty(), "{doc}");
        assert!(
            e.components.contains("TextDocument:text"),
            "{doc}: {:?}",
            e.components
        );
    }
    assert!(contents.has_blueprint, "a blueprint comes with it");
    assert_eq!(contents.application_id.as_deref(), Some("grasplab"));
}

/// Grid times of `n` scenes 10 ms apart (ns).
fn scene_grid(n: i64) -> BTreeSet<i64> {
    (0..n).map(|k| k * 10_000_000).collect()
}

/// The pinned wheel's `rerun`, if installed; fails when `GRASPLAB_REQUIRE_RERUN_CLI` is set
/// and it is not.
fn rerun_cli() -> Option<PathBuf> {
    let path = std::env::var_os("GRASPLAB_RERUN_CLI")
        .map_or_else(|| repo().join("target/rerun-venv/bin/rerun"), PathBuf::from);
    if path.exists() {
        return Some(path);
    }
    assert!(
        std::env::var_os("GRASPLAB_REQUIRE_RERUN_CLI").is_none(),
        "GRASPLAB_REQUIRE_RERUN_CLI is set but {} is missing \
         (python3 -m venv target/rerun-venv && target/rerun-venv/bin/pip install rerun-sdk==0.33.0)",
        path.display()
    );
    println!(
        "note: {} is missing; the checks with Rerun's own CLI are skipped",
        path.display()
    );
    None
}

fn rerun_command(cli: &Path) -> Command {
    let mut c = Command::new(cli);
    // Rerun's CLI sends no usage analytics when `CI` is set.
    c.env("CI", "1");
    c
}

#[test]
fn run_rrd_writes_every_sample_and_scene_and_rerun_verifies_it() {
    let dir = TempDir::new("rerun-rrd");
    let scenario = short_scenario(dir.path());
    let scenario = scenario.to_str().expect("utf-8");
    let out = grasplab(
        &[
            "run", scenario, "--rrd", "out.rrd", "--out", "csv", "--json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "stderr: {}", text(&out.stderr));
    let summary: Value = serde_json::from_slice(&out.stdout).expect("the summary JSON");
    assert_eq!(summary["status"], "finished");
    assert_eq!(summary["samples"], 501);
    assert!(
        text(&out.stderr)
            .contains("rerun: 501 samples, 51 scenes and 0 health events on the sim_time timeline"),
        "{}",
        text(&out.stderr)
    );

    let contents = read_file(&dir.path().join("out.rrd"));
    let samples = assert_scalars_match_the_csv(&contents, &dir.path().join("csv/samples.csv"));
    assert_eq!(samples, 501);
    assert_scenes(&contents, &scene_grid(51));
    let f_d = &contents.entities["/plots/grasping_force/f_d_n"];
    assert_eq!(f_d.times.len(), 501, "the reference f_d at every sample");
    assert_eq!(TIMELINE, "sim_time");

    if let Some(cli) = rerun_cli() {
        let verify = rerun_command(&cli)
            .args(["rrd", "verify", "out.rrd"])
            .current_dir(dir.path())
            .output()
            .expect("rerun rrd verify");
        assert!(
            verify.status.success(),
            "rerun rrd verify: {}{}",
            text(&verify.stdout),
            text(&verify.stderr)
        );
    }
}

/// `grasplab run <scenario> --rrd <rrd> --json` in `dir`: the summary JSON and the recording's
/// text events on `events`.
fn run_with_events(dir: &Path, scenario: &str, rrd: &str) -> (Value, Vec<TextRow>) {
    let out = grasplab(&["run", scenario, "--rrd", rrd, "--json"], dir);
    assert!(out.status.success(), "stderr: {}", text(&out.stderr));
    let summary: Value = serde_json::from_slice(&out.stdout).expect("the summary JSON");
    let contents = read_file(&dir.join(rrd));
    let events = contents
        .entities
        .get(&format!("/{EVENTS}"))
        .unwrap_or_else(|| panic!("no /{EVENTS}: {:?}", contents.entities.keys()));
    assert!(events.other_timelines.is_empty(), "{events:?}");
    assert!(!events.has_static, "{events:?}");
    assert_eq!(
        contents.blueprint_views.get("/events").map(String::as_str),
        Some("TextLog"),
        "{:?}",
        contents.blueprint_views
    );
    (summary, events.texts.clone())
}

/// Seconds of a timeline time (ns).
#[expect(
    clippy::cast_precision_loss,
    reason = "test times are seconds: exact enough in f64"
)]
fn secs(ns: Option<i64>) -> f64 {
    ns.expect("on sim_time") as f64 * 1e-9
}

#[test]
fn health_events_are_text_events_at_their_own_times() {
    let dir = TempDir::new("rerun-events");
    // Finger 1 passes through q2 = 0: one recorded finger_singular, and the run goes on to 2 s.
    let fixture = repo().join("sim-core/tests/data/ellipse_finger1_through_q2_zero.json");
    let (summary, texts) =
        run_with_events(dir.path(), fixture.to_str().expect("utf-8"), "singular.rrd");
    assert_eq!(summary["status"], "finished", "{summary}");
    assert_eq!(texts.len(), 1, "{texts:?}");
    let e = &texts[0];
    assert!((secs(e.time) - 0.121_167_610).abs() < 1e-6, "{e:?}");
    assert!(
        (secs(e.time) - summary["events"][0]["time_secs"].as_f64().expect("a time")).abs() < 1e-9,
        "{e:?} against {summary}"
    );
    assert_eq!(e.level.as_deref(), Some("WARN"), "{e:?}");
    assert!(
        e.text
            .starts_with("finger_singular (finger 1) at t = 0.1211676")
            && e.text.ends_with(" s: recorded"),
        "{e:?}"
    );

    // The preset stops when the contact leaves fingertip: the stop is the last event.
    let (summary, texts) = run_with_events(dir.path(), "fig14_tactile_error_5deg", "stop.rrd");
    assert_eq!(summary["status"], "contact_off_fingertip", "{summary}");
    let stop = texts.last().expect("the stop event");
    assert_eq!(stop.level.as_deref(), Some("ERROR"), "{texts:?}");
    assert!(
        stop.text.starts_with("contact_off_fingertip")
            && stop.text.ends_with(" s: stopped the run"),
        "{stop:?}"
    );
    assert!((secs(stop.time) - 1.602).abs() < 1e-3, "{stop:?}");
    let stop_secs = summary["stop"]["time_secs"].as_f64().expect("a stop time");
    assert!(
        (secs(stop.time) - stop_secs).abs() < 1e-9,
        "{stop:?} against {summary}"
    );
    assert_eq!(
        texts.len(),
        summary["events"].as_array().expect("events").len(),
        "{texts:?}"
    );
}

#[test]
fn bad_flags_and_paths_are_clear_errors_and_nothing_panics() {
    let dir = TempDir::new("rerun-bad");
    let scenario = short_scenario(dir.path());
    let scenario = scenario.to_str().expect("utf-8");
    let closed_port = TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port();
    let nobody = format!("rerun+http://127.0.0.1:{closed_port}/proxy");
    let cases: [(&[&str], &[&str]); 5] = [
        (
            &["--rrd", "no/such/folder/x.rrd"],
            &["--rrd no/such/folder/x.rrd", "No such file or directory"],
        ),
        (&["--rrd", "."], &["--rrd .", "Is a directory"]),
        (
            &["--rerun-connect", "http://127.0.0.1:9876"],
            &[
                "--rerun-connect http://127.0.0.1:9876",
                "not a Rerun gRPC proxy URL",
                "rerun+http://127.0.0.1:9876/proxy",
            ],
        ),
        (
            &["--rerun-connect", &nobody],
            &[&nobody, "no Rerun viewer listens", "rerun --serve-grpc"],
        ),
        (
            &["--rrd", "a.rrd", "--rerun-connect", &nobody],
            &["cannot be used with"],
        ),
    ];
    for (flags, expected) in cases {
        let mut args = vec!["run", scenario];
        args.extend_from_slice(flags);
        let start = Instant::now();
        let out = grasplab(&args, dir.path());
        let err = text(&out.stderr);
        assert!(!out.status.success(), "{flags:?} succeeded");
        assert!(!err.contains("panicked"), "{flags:?}: {err}");
        for e in expected {
            assert!(err.contains(e), "{flags:?}: {e:?} not in {err}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "{flags:?} took {:?}",
            start.elapsed()
        );
        assert!(
            out.stdout.is_empty(),
            "{flags:?}: nothing runs before the error"
        );
    }
    assert!(!dir.path().join("a.rrd").exists());
}

/// A `rerun --serve-grpc` that saves what it receives, in a process group of its own (the
/// wheel's `rerun` is a Python launcher that starts the real binary as its child); the group is
/// killed on drop.
struct Viewer(Child);

impl Viewer {
    fn start(mut command: Command) -> Self {
        use std::os::unix::process::CommandExt as _;
        Self(
            command
                .process_group(0)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("start rerun --serve-grpc"),
        )
    }
}

impl Drop for Viewer {
    fn drop(&mut self) {
        let group = format!("-{}", self.0.id());
        let _ = Command::new("kill").args(["-KILL", "--", &group]).status();
        let _ = self.0.wait();
    }
}

#[test]
fn run_streams_live_to_a_viewer_over_grpc() {
    let Some(cli) = rerun_cli() else { return };
    let dir = TempDir::new("rerun-live");
    let scenario = short_scenario(dir.path());
    let port = TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port();
    let received = dir.path().join("received.rrd");
    let mut command = rerun_command(&cli);
    command
        .args([
            "--serve-grpc",
            "--bind",
            "127.0.0.1",
            "--port",
            &port.to_string(),
        ])
        .arg("--save")
        .arg(&received);
    let viewer = Viewer::start(command);
    let deadline = Instant::now() + Duration::from_secs(30);
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(Instant::now() < deadline, "rerun did not listen on {port}");
        std::thread::sleep(Duration::from_millis(50));
    }
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let out = grasplab(
        &[
            "run",
            scenario.to_str().expect("utf-8"),
            "--rerun-connect",
            &url,
            "--out",
            "csv",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "stderr: {}", text(&out.stderr));
    // grasplab returns once its messages were delivered; the viewer writes them as they come.
    let deadline = Instant::now() + Duration::from_secs(30);
    let contents = loop {
        let contents = std::fs::read(&received)
            .ok()
            .and_then(|bytes| read_contents(bytes.as_slice()).ok());
        if let Some(c) = contents.filter(|c| c.entities.contains_key("/info/equilibrium")) {
            break c;
        }
        assert!(
            Instant::now() < deadline,
            "the viewer did not save the stream"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    drop(viewer);
    assert_eq!(
        assert_scalars_match_the_csv(&contents, &dir.path().join("csv/samples.csv")),
        501
    );
    assert_scenes(&contents, &scene_grid(51));
}

fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_mins(2)))
        .build()
        .into()
}

/// `(status, content type, body)` of a GET.
fn get(url: &str) -> (u16, String, Vec<u8>) {
    let mut r = agent().get(url).call().expect("request");
    let status = r.status().as_u16();
    let kind = r
        .headers()
        .get("content-type")
        .and_then(|v| v.to_str().ok())
        .unwrap_or_default()
        .to_owned();
    let mut body = Vec::new();
    r.body_mut()
        .as_reader()
        .read_to_end(&mut body)
        .expect("body");
    (status, kind, body)
}

fn submit(server: &Server, body: &str) -> String {
    let mut r = agent()
        .post(server.api("/jobs"))
        .header("content-type", "application/json")
        .send(body)
        .expect("submit");
    let text = r.body_mut().read_to_string().expect("body");
    assert_eq!(r.status().as_u16(), 202, "{text}");
    let job: Value = serde_json::from_str(&text).expect("JSON");
    job["id"].as_str().expect("an id").to_owned()
}

fn wait_until_succeeded(server: &Server, id: &str) {
    let deadline = Instant::now() + Duration::from_mins(1);
    loop {
        let (status, _, body) = get(&server.api(&format!("/jobs/{id}")));
        assert_eq!(status, 200);
        let job: Value = serde_json::from_slice(&body).expect("JSON");
        if job["state"] == "succeeded" {
            return;
        }
        assert!(
            job["state"] == "queued" || job["state"] == "running",
            "job {id}: {job}"
        );
        assert!(Instant::now() < deadline, "job {id} still {}", job["state"]);
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn error_code(body: &[u8]) -> String {
    let v: Value = serde_json::from_slice(body).expect("an error body");
    v["error"]["code"].as_str().expect("a code").to_owned()
}

#[test]
fn the_service_serves_a_runs_recording() {
    let dir = TempDir::new("rerun-serve");
    let server = Server::start(&dir.path().join("data"), &["--workers", "1"]);
    let mut scenario: Value = serde_json::from_str(
        &std::fs::read_to_string(repo().join("scenarios/fig7_shaping_90.json")).expect("preset"),
    )
    .expect("JSON");
    scenario["duration_secs"] = Value::from(0.5);
    let id = submit(
        &server,
        &serde_json::json!({ "scenario": scenario }).to_string(),
    );
    wait_until_succeeded(&server, &id);

    let recording = server.api(&format!("/jobs/{id}/recording.rrd"));
    let (status, kind, bytes) = get(&recording);
    assert_eq!(status, 200, "{}", text(&bytes));
    assert_eq!(kind, "application/octet-stream");
    let contents = read_contents(bytes.as_slice()).expect("decodable");
    assert_eq!(contents.recording_id.as_deref(), Some(id.as_str()));
    assert_scenes(&contents, &scene_grid(51));
    // The job's own samples, as the service stores them.
    let (status, _, csv) = get(&server.api(&format!("/jobs/{id}/samples.csv")));
    assert_eq!(status, 200);
    let csv_path = dir.path().join("samples.csv");
    std::fs::write(&csv_path, csv).expect("write the CSV");
    assert_eq!(assert_scalars_match_the_csv(&contents, &csv_path), 501);
    // Kept: the second answer is the same bytes.
    let (_, _, again) = get(&recording);
    assert_eq!(again, bytes, "the cached recording");

    let (status, _, body) =
        get(&server.api("/jobs/0123456789abcdef0123456789abcdef/recording.rrd"));
    assert_eq!((status, error_code(&body).as_str()), (404, "not_found"));

    // A run that has not finished, and a sweep.
    scenario["duration_secs"] = Value::from(300);
    // DOPRI5's 1-ms steps keep it running (dopri5_rodas4 steps 0.1 s once the grasp settles).
    scenario["integrator"] = serde_json::json!({"method": "dopri5", "rtol": 1e-8, "atol": 1e-10});
    let long = submit(
        &server,
        &serde_json::json!({ "scenario": scenario }).to_string(),
    );
    let (status, _, body) = get(&server.api(&format!("/jobs/{long}/recording.rrd")));
    assert_eq!((status, error_code(&body).as_str()), (409, "conflict"));
    let canceled = agent()
        .post(server.api(&format!("/jobs/{long}/cancel")))
        .send_empty()
        .expect("cancel");
    assert_eq!(canceled.status().as_u16(), 200);
    let sweep = submit(
        &server,
        r#"{"sweep": {"preset": "fig7_shaping_90", "mode": "grid",
            "parameters": [{"path": "duration_secs", "values": [0.05, 0.1]}]}}"#,
    );
    wait_until_succeeded(&server, &sweep);
    let (status, _, body) = get(&server.api(&format!("/jobs/{sweep}/recording.rrd")));
    assert_eq!(status, 409);
    assert!(
        text(&body).contains("recordings exist for runs, not sweeps"),
        "{}",
        text(&body)
    );

    let (_, _, doc) = get(&server.api("/openapi.json"));
    let doc: Value = serde_json::from_slice(&doc).expect("OpenAPI JSON");
    let path = &doc["paths"]["/api/v1/jobs/{id}/recording.rrd"]["get"];
    assert!(
        path["responses"]["200"]["content"]["application/octet-stream"].is_object(),
        "documented: {path}"
    );
    assert!(server.terminate().success());
}
