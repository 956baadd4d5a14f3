//! The column vocabulary end to end: every data output of the real `grasplab` binary — the
//! samples CSV of `run --out`, the sweep CSV, a run job's `samples.csv` and `samples.json`, a
//! sweep job's rows, and `GET /api/v1/schema/columns.json` — names its columns with the keys of
//! sim-core's column table, key by key and in order, with the table's units; and docs/columns.md
//! lists the table as the code defines it (`GRASPLAB_BLESS=1 cargo test -p grasplab --test
//! columns docs_columns_md` rewrites its generated section after a change to the table).

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

mod common;
#[expect(dead_code, reason = "the shared server helpers; this test uses some")]
#[path = "common/server.rs"]
mod server;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::TempDir;
use serde_json::Value;
use server::{BIN, Server};
use std::fmt::Write as _;

use sim_core::columns::{ColumnTable, Indexing, PANELS, QUANTITIES, Scope, Unit};

/// The preset cut short (0.2 s) for the run and the two-point sweep.
const SCENARIO_EDIT: &str = "fig7_shaping_90";

fn keys(table: &ColumnTable) -> Vec<String> {
    table.samples().iter().map(|c| c.key.clone()).collect()
}

/// The sweep's columns: index, the parameter, status, stop time, warnings, error, then every
/// per-sample column and every run-wide quantity.
fn sweep_keys(table: &ColumnTable, param: &str) -> Vec<String> {
    let mut k: Vec<String> = ["index", param, "status", "stop_time_s", "warnings", "error"]
        .map(str::to_owned)
        .to_vec();
    k.extend(keys(table));
    k.extend(table.run_wide().iter().map(|c| c.key.clone()));
    k
}

fn short_scenario(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("short.json");
    let mut scenario: Value =
        serde_json::from_str(&preset_text(SCENARIO_EDIT)).expect("preset JSON");
    scenario["duration_secs"] = 0.2.into();
    std::fs::write(&path, scenario.to_string()).expect("write scenario");
    path
}

fn preset_text(name: &str) -> String {
    let s = sim_core::scenario::presets::get(name).expect("preset");
    s.to_json_pretty()
}

fn cli_ok(args: &[&str], cwd: &Path) -> String {
    let out = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run grasplab");
    assert!(
        out.status.success(),
        "grasplab {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

fn header(csv: &str) -> Vec<String> {
    csv.lines()
        .next()
        .expect("a header")
        .split(',')
        .map(str::to_owned)
        .collect()
}

fn get(url: &str) -> (u16, String) {
    let agent: ureq::Agent = ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_mins(1)))
        .build()
        .into();
    let mut r = agent.get(url).call().expect("request");
    let status = r.status().as_u16();
    (status, r.body_mut().read_to_string().expect("body"))
}

fn post(url: &str, body: &str) -> Value {
    let agent: ureq::Agent = ureq::Agent::config_builder()
        .http_status_as_error(false)
        .build()
        .into();
    let mut r = agent
        .post(url)
        .header("content-type", "application/json")
        .send(body)
        .expect("request");
    let text = r.body_mut().read_to_string().expect("body");
    assert_eq!(r.status().as_u16(), 202, "{text}");
    serde_json::from_str(&text).expect("JSON")
}

fn wait_succeeded(server: &Server, id: &str) {
    let deadline = Instant::now() + Duration::from_mins(2);
    loop {
        let (_, text) = get(&server.api(&format!("/jobs/{id}")));
        let job: Value = serde_json::from_str(&text).expect("JSON");
        if job["state"] == "succeeded" {
            return;
        }
        assert!(
            job["state"] == "queued" || job["state"] == "running",
            "{text}"
        );
        assert!(Instant::now() < deadline, "job {id} still {}", job["state"]);
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn every_output_names_its_columns_with_the_tables_keys_and_units() {
    let dir = TempDir::new("columns");
    let table = ColumnTable::new([3, 3]);
    let scenario = short_scenario(dir.path());
    let scenario_arg = scenario.to_str().expect("utf-8 path");

    // The samples CSV of `grasplab run --out`.
    cli_ok(&["run", scenario_arg, "--out", "run"], dir.path());
    let csv = std::fs::read_to_string(dir.path().join("run/samples.csv")).expect("samples.csv");
    assert_eq!(header(&csv), keys(&table), "run --out samples.csv");

    // The sweep CSV.
    let scenario_json = std::fs::read_to_string(&scenario).expect("scenario");
    let sweep = format!(
        r#"{{"base": {scenario_json}, "parameters": [{{"path": "controller.gamma_s_deg", "values": [0, 90]}}]}}"#
    );
    std::fs::write(dir.path().join("sweep.json"), &sweep).expect("write sweep");
    cli_ok(&["sweep", "sweep.json", "--out", "sweep.csv"], dir.path());
    let sweep_csv = std::fs::read_to_string(dir.path().join("sweep.csv")).expect("sweep.csv");
    let expected_sweep = sweep_keys(&table, "controller.gamma_s_deg");
    assert_eq!(header(&sweep_csv), expected_sweep, "sweep CSV");
    // Angles are data in radians: γs = 90° gives γs = π/2 in its row.
    let row: Vec<&str> = sweep_csv
        .lines()
        .nth(2)
        .expect("row 1")
        .split(',')
        .collect();
    let at = |key: &str| expected_sweep.iter().position(|k| k == key).expect(key);
    let gamma: f64 = row[at("gamma_s_rad")].parse().expect("γs");
    assert!(
        (gamma - std::f64::consts::FRAC_PI_2).abs() < 1e-12,
        "γs = {gamma} rad"
    );

    // The service: the table itself, and a run job's and a sweep job's results.
    let server = Server::start(&dir.path().join("data"), &[]);
    let (status, text) = get(&server.api("/schema/columns.json"));
    assert_eq!(status, 200, "{text}");
    let doc: Value = serde_json::from_str(&text).expect("JSON");
    let served: Vec<&Value> = doc["columns"].as_array().expect("columns").iter().collect();
    assert_eq!(served.len(), table.samples().len());
    for (c, s) in table.samples().iter().zip(&served) {
        assert_eq!(s["key"], c.key.as_str());
        let unit = serde_json::to_value(c.quantity.unit).expect("unit");
        assert_eq!(s["unit"], unit, "{}", c.key);
        let suffix = c.quantity.unit.suffix();
        if c.quantity.unit == Unit::Dimensionless {
            assert!(
                !c.key.ends_with("_rad") && !c.key.ends_with("_n"),
                "{}",
                c.key
            );
        } else {
            assert!(
                c.key.ends_with(&format!("_{suffix}")),
                "{} in {suffix}",
                c.key
            );
        }
        if c.quantity.unit == Unit::Radian {
            assert_eq!(s["display_unit"], "deg", "{}", c.key);
        }
    }
    let run_wide: Vec<&str> = doc["run_wide"]
        .as_array()
        .expect("run_wide")
        .iter()
        .filter_map(|c| c["key"].as_str())
        .collect();
    assert_eq!(
        run_wide,
        table
            .run_wide()
            .iter()
            .map(|c| c.key.as_str())
            .collect::<Vec<_>>()
    );
    let (status, text) = get(&server.api("/schema/columns.json?preset=fig4_tactile"));
    assert_eq!(status, 200, "{text}");
    let (status, text) = get(&server.api("/schema/columns.json?preset=nope"));
    assert_eq!(status, 404, "{text}");
    assert!(text.contains("nope"), "{text}");
    let (status, text) = get(&server.api("/schema/columns.json?joints=4"));
    assert_eq!(status, 422, "{text}");
    assert!(text.contains("joints"), "{text}");

    let job = post(
        &server.api("/jobs"),
        &format!(r#"{{"scenario": {scenario_json}}}"#),
    );
    let id = job["id"].as_str().expect("id").to_owned();
    wait_succeeded(&server, &id);
    let (status, csv) = get(&server.api(&format!("/jobs/{id}/samples.csv")));
    assert_eq!(status, 200, "{csv}");
    assert_eq!(header(&csv), keys(&table), "job samples.csv");
    let (_, text) = get(&server.api(&format!("/jobs/{id}/samples.json")));
    let samples: Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(
        samples["columns"],
        serde_json::to_value(keys(&table)).expect("keys")
    );

    let job = post(&server.api("/jobs"), &format!(r#"{{"sweep": {sweep}}}"#));
    let id = job["id"].as_str().expect("id").to_owned();
    wait_succeeded(&server, &id);
    let (_, csv) = get(&server.api(&format!("/jobs/{id}/samples.csv")));
    assert_eq!(header(&csv), expected_sweep, "sweep job CSV");
    let (_, text) = get(&server.api(&format!("/jobs/{id}/summary")));
    let summary: Value = serde_json::from_str(&text).expect("JSON");
    let first = summary["runs"][0].as_object().expect("a row");
    let mut row_keys: Vec<&str> = first.keys().map(String::as_str).collect();
    let mut expected: Vec<&str> = expected_sweep.iter().map(String::as_str).collect();
    row_keys.sort_unstable();
    expected.sort_unstable();
    assert_eq!(row_keys, expected, "sweep job rows as JSON");
    server.terminate();
}

const BEGIN: &str = "<!-- generated by tests/columns.rs: begin -->";
const END: &str = "<!-- generated by tests/columns.rs: end -->";

fn rendered() -> String {
    let table = ColumnTable::new([3, 3]);
    let mut out = String::new();
    for scope in [Scope::Sample, Scope::Run] {
        let title = match scope {
            Scope::Sample => "Per-sample columns (the paper's hand, 3 + 3 joints)",
            Scope::Run => "Run-wide quantities",
        };
        let _ = writeln!(out, "\n### {title}\n");
        out.push_str("| key | symbol | unit | indexed | panel | what |\n");
        out.push_str("| --- | --- | --- | --- | --- | --- |\n");
        for q in QUANTITIES.iter().filter(|q| q.scope == scope) {
            let keys: Vec<String> = table
                .samples()
                .iter()
                .chain(table.run_wide())
                .filter(|c| c.quantity.name == q.name)
                .map(|c| format!("`{}`", c.key))
                .collect();
            let keys = if keys.len() > 2 {
                format!("{} … {}", keys[0], keys[keys.len() - 1])
            } else {
                keys.join(", ")
            };
            let indexed = match q.indexing {
                Indexing::Scalar => "—",
                Indexing::PerFinger => "finger",
                Indexing::PerJoint => "finger, joint",
            };
            let unit = match q.unit.symbol() {
                "" => "1",
                s => s,
            };
            let _ = writeln!(
                out,
                "| {keys} | {} | {unit} | {indexed} | {} | {} |",
                q.symbol,
                q.panel.map_or("—".to_owned(), |p| format!("`{p}`")),
                q.description.replace('|', "\\|")
            );
        }
    }
    out.push_str("\n### Panels\n\n| panel | title | series | references | playground |\n");
    out.push_str("| --- | --- | --- | --- | --- |\n");
    for p in PANELS {
        let names = |qs: Vec<&str>| {
            qs.iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} | {} |",
            p.id,
            p.title,
            names(p.series().map(|q| q.name).collect()),
            names(p.references.to_vec()),
            if p.playground { "yes" } else { "" }
        );
    }
    out
}

#[test]
fn docs_columns_md_lists_the_table_as_the_code_defines_it() {
    let path = common::repo().join("docs/columns.md");
    let text = std::fs::read_to_string(&path).expect("docs/columns.md");
    let (head, rest) = text.split_once(BEGIN).expect("the begin marker");
    let (_, tail) = rest.split_once(END).expect("the end marker");
    let expected = format!("{head}{BEGIN}\n{}\n{END}{tail}", rendered().trim());
    if std::env::var_os("GRASPLAB_BLESS").is_some() {
        std::fs::write(&path, &expected).expect("write docs/columns.md");
    } else {
        assert!(
            text == expected,
            "docs/columns.md is out of date: run GRASPLAB_BLESS=1 cargo test -p grasplab --test columns docs_columns_md"
        );
    }
}
