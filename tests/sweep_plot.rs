//! Pictures of a study, end to end: a real sweep run by the binary, drawn by `grasplab sweep
//! plot` as a line and a heatmap (SVG and PNG files, the stop reason in the legend, errors that
//! name the column and list the others); a hand-written CSV with quoted JSON parameters drawn on
//! a categorical axis; and a sweep job's `plot.svg`, the same bytes as the command line's, with
//! its refusals (404, 409, 422 naming the field).

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

mod common;
#[path = "common/server.rs"]
#[expect(
    dead_code,
    reason = "this test starts servers and reads their API only"
)]
mod server;

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use common::{TempDir, repo};
use serde_json::Value;
use server::{BIN, Server};

fn grasplab(args: &[&str], cwd: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run grasplab")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// μ = 0.05 slips at t = 0, μ = 10 holds: of the four runs, two stop (`slipping`).
fn sweep_json() -> String {
    let base = std::fs::read_to_string(
        repo().join("sim-core/tests/data/ellipse_finger1_through_q2_zero.json"),
    )
    .expect("fixture");
    format!(
        r#"{{"base": {base}, "parameters": [
            {{"path": "friction_coefficient", "values": [0.05, 10]}},
            {{"path": "controller.f_d_n", "values": [3, 4]}}]}}"#
    )
}

/// A folder holding `rows.csv`, the rows of [`sweep_json`] written by `grasplab sweep`.
fn swept() -> TempDir {
    let dir = TempDir::new("sweep-plot");
    std::fs::write(dir.path().join("sweep.json"), sweep_json()).expect("write sweep");
    let out = grasplab(&["sweep", "sweep.json", "--out", "rows.csv"], dir.path());
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    dir
}

/// Width and height from a PNG's IHDR chunk (after the signature and the chunk header).
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "a PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |k: usize| u32::from_be_bytes(bytes[k..k + 4].try_into().expect("4 bytes"));
    (be(16), be(20))
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn sweep_plot_draws_a_line_and_a_heatmap_with_the_stopped_runs_named() {
    let dir = swept();
    let out = grasplab(
        &[
            "sweep",
            "plot",
            "rows.csv",
            "--x",
            "controller.f_d_n",
            "--value",
            "phi0_rad",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    // Next to the CSV, named after what it shows.
    let line = read(&dir.path().join("phi0_rad_over_controller.f_d_n.svg"));
    for text in [
        "final phi0_rad over controller.f_d_n",
        "φ0 (deg)",
        "finished (2 runs)",
        "slipping (2 runs)",
        "up to 2 runs per x",
    ] {
        assert!(line.contains(text), "{text:?} missing from the line plot");
    }
    assert_eq!(
        line.matches("<circle ").count(),
        2 + 1,
        "2 finished runs and the legend"
    );
    assert_eq!(
        line.matches("<polygon ").count(),
        2 + 1,
        "2 stopped runs and the legend"
    );
    let png = std::fs::read(dir.path().join("phi0_rad_over_controller.f_d_n.png")).expect("png");
    assert_eq!(png_size(&png), (1200, 800));

    let out = grasplab(
        &[
            "sweep",
            "plot",
            "rows.csv",
            "--x",
            "friction_coefficient",
            "--y",
            "controller.f_d_n",
            "--value",
            "f_c_1_n",
            "--out",
            "plots/heat",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    let heat = read(&dir.path().join("plots/heat.svg"));
    for text in [
        "f_c1 (N)",
        "stopped runs:",
        "slipping (2 runs)",
        "friction_coefficient",
    ] {
        assert!(heat.contains(text), "{text:?} missing from the heatmap");
    }
    assert!(!heat.contains("up to"), "one run a cell");
    let png = std::fs::read(dir.path().join("plots/heat.png")).expect("png");
    assert_eq!(png_size(&png), (1200, 800));

    let out = grasplab(
        &[
            "sweep",
            "plot",
            "rows.csv",
            "--x",
            "controller.f_d_n",
            "--value",
            "f_c_1_n",
            "--out-dir",
            "figs",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    assert!(
        dir.path()
            .join("figs/f_c_1_n_over_controller.f_d_n.svg")
            .is_file()
    );
    // An extension given to --out is not doubled.
    let out = grasplab(
        &[
            "sweep",
            "plot",
            "rows.csv",
            "--x",
            "controller.f_d_n",
            "--value",
            "t_s",
            "--out",
            "named.svg",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    assert!(dir.path().join("named.svg").is_file() && dir.path().join("named.png").is_file());
}

#[test]
fn a_missing_column_is_named_with_the_ones_there_are() {
    let dir = swept();
    let out = grasplab(
        &[
            "sweep",
            "plot",
            "rows.csv",
            "--x",
            "controller.gamma_s_deg",
            "--value",
            "phi0_rad",
        ],
        dir.path(),
    );
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains(
            "--x: \"controller.gamma_s_deg\" is not a parameter of this sweep; its \
                      parameters: friction_coefficient, controller.f_d_n"
        ),
        "{err}"
    );
    let out = grasplab(
        &[
            "sweep",
            "plot",
            "rows.csv",
            "--x",
            "controller.f_d_n",
            "--value",
            "phi_zero",
        ],
        dir.path(),
    );
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("--value: \"phi_zero\" is not a value column") && err.contains("phi0_rad, "),
        "{err}"
    );
    assert!(
        !dir.path()
            .join("phi_zero_over_controller.f_d_n.svg")
            .exists(),
        "nothing written"
    );
}

#[test]
fn json_parameters_in_quoted_cells_make_a_categorical_axis() {
    let dir = TempDir::new("sweep-plot-csv");
    let csv = "index,controller,status,stop_time_s,warnings,error,phi0_rad\n\
               0,\"\"\"tactile\"\"\",finished,,0,,0.01\n\
               1,\"{\"\"law\"\":\"\"estimator\"\",\"\"gain\"\":2}\",finished,,0,,0.02\n\
               2,\"\"\"tactile\"\"\",slipping,0.5,0,\"a message, with a comma\",0.03\n";
    std::fs::write(dir.path().join("rows.csv"), csv).expect("write csv");
    let out = grasplab(
        &[
            "sweep",
            "plot",
            "rows.csv",
            "--x",
            "controller",
            "--value",
            "phi0_rad",
            "--out",
            "cat",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    let svg = read(&dir.path().join("cat.svg"));
    let (tactile, estimator) = (svg.find("\ntactile\n"), svg.find("estimator…\n"));
    assert!(tactile.is_some() && estimator.is_some(), "category labels");
    assert!(tactile < estimator, "first-appearance order");
    assert!(svg.contains("slipping (1 run)") && svg.contains("finished (2 runs)"));
}

fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_mins(1)))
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
    let body = r
        .body_mut()
        .with_config()
        .limit(64 << 20)
        .read_to_vec()
        .expect("body");
    (status, kind, body)
}

fn json(bytes: &[u8]) -> Value {
    serde_json::from_slice(bytes).unwrap_or_else(|e| panic!("not JSON ({e})"))
}

fn submit(server: &Server, body: &str) -> String {
    let mut r = agent()
        .post(server.api("/jobs"))
        .header("content-type", "application/json")
        .send(body)
        .expect("submit");
    let text = r.body_mut().read_to_string().expect("body");
    assert_eq!(r.status().as_u16(), 202, "{text}");
    serde_json::from_str::<Value>(&text).expect("job")["id"]
        .as_str()
        .expect("id")
        .to_owned()
}

fn wait_until_succeeded(server: &Server, id: &str) {
    let deadline = Instant::now() + Duration::from_mins(2);
    loop {
        let (status, _, body) = get(&server.api(&format!("/jobs/{id}")));
        assert_eq!(status, 200);
        let state = json(&body)["state"].clone();
        if state == "succeeded" {
            return;
        }
        assert!(
            Instant::now() < deadline && state != "failed",
            "job {id}: {state}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `(status, error.field, error.message)` of a refused plot request.
fn refusal(server: &Server, path: &str) -> (u16, Value, String) {
    let (status, _, body) = get(&server.api(path));
    let e = json(&body)["error"].clone();
    (
        status,
        e["field"].clone(),
        e["message"].as_str().unwrap_or_default().to_owned(),
    )
}

#[test]
fn a_sweep_job_plots_what_the_command_line_plots() {
    let dir = swept();
    let server = Server::start(&dir.path().join("data"), &["--workers", "1"]);
    // A long run holds the one worker, so the sweep behind it is still queued.
    let mut long: Value =
        serde_json::from_str(&read(&repo().join("scenarios/fig7_shaping_90.json"))).expect("json");
    long["duration_secs"] = Value::from(300);
    // DOPRI5's 1-ms steps keep it running (dopri5_rodas4 steps 0.1 s once the grasp settles).
    long["integrator"] = serde_json::json!({"method": "dopri5", "rtol": 1e-8, "atol": 1e-10});
    let blocker = submit(
        &server,
        &serde_json::json!({ "scenario": long }).to_string(),
    );
    let sweep = submit(&server, &format!(r#"{{"sweep": {}}}"#, sweep_json()));
    let query = "x=controller.f_d_n&value=phi0_rad";
    let (status, _, message) = refusal(&server, &format!("/jobs/{sweep}/plot.svg?{query}"));
    assert_eq!(status, 409, "an unfinished sweep: {message}");
    let cancel = agent()
        .post(server.api(&format!("/jobs/{blocker}/cancel")))
        .send_empty()
        .expect("cancel");
    assert!(cancel.status().is_success(), "{}", cancel.status());
    wait_until_succeeded(&server, &sweep);

    let (status, kind, svg) = get(&server.api(&format!("/jobs/{sweep}/plot.svg?{query}")));
    assert_eq!((status, kind.as_str()), (200, "image/svg+xml"));
    let out = grasplab(
        &[
            "sweep",
            "plot",
            "rows.csv",
            "--x",
            "controller.f_d_n",
            "--value",
            "phi0_rad",
            "--out",
            "cli",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "stderr: {}", stderr(&out));
    assert!(
        svg == std::fs::read(dir.path().join("cli.svg")).expect("cli.svg"),
        "the job's plot is the command line's, byte for byte"
    );
    let heat =
        format!("/jobs/{sweep}/plot.png?x=friction_coefficient&y=controller.f_d_n&value=f_c_1_n");
    let (status, kind, png) = get(&server.api(&heat));
    assert_eq!((status, kind.as_str()), (200, "image/png"));
    assert_eq!(png_size(&png), (1200, 800));

    let (status, field, message) = refusal(
        &server,
        &format!("/jobs/{sweep}/plot.svg?x=controller.f_d_n&value=nope"),
    );
    assert_eq!((status, field), (422, Value::from("value")));
    assert!(
        message.starts_with("value: \"nope\" is not a value column")
            && message.contains("phi0_rad"),
        "{message}"
    );
    let (status, field, message) = refusal(
        &server,
        &format!("/jobs/{sweep}/plot.svg?x=q&value=phi0_rad"),
    );
    assert_eq!((status, field), (422, Value::from("x")));
    assert!(
        message.ends_with("its parameters: friction_coefficient, controller.f_d_n"),
        "{message}"
    );
    let (status, field, _) = refusal(&server, &format!("/jobs/{sweep}/plot.svg?value=phi0_rad"));
    assert_eq!((status, field), (422, Value::from("x")), "x is required");
    let (status, field, _) = refusal(
        &server,
        &format!("/jobs/{sweep}/plot.svg?{query}&colour=red"),
    );
    assert_eq!((status, field), (422, Value::from("colour")));
    let run = submit(&server, r#"{"preset": "fig7_shaping_90"}"#);
    wait_until_succeeded(&server, &run);
    let (status, _, message) = refusal(&server, &format!("/jobs/{run}/plot.svg?{query}"));
    assert_eq!(status, 409, "{message}");
    assert!(message.contains("for sweeps, not runs"), "{message}");
    let (status, _, _) = refusal(&server, &format!("/jobs/nosuchjob/plot.svg?{query}"));
    assert_eq!(status, 404);
}
