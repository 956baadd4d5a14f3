//! End-to-end tests of sweeps at cluster scale, with the real binary: any JSON value swept (the
//! three control laws), shards chosen by flag, by a Slurm array's or a Kubernetes Indexed Job's
//! environment, merged byte for byte into the single machine's CSV; a shard killed and
//! restarted; merges refused by name.

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

mod common;

use std::fs;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{TempDir, repo};
use serde_json::{Value, json};
use sim_core::scenario::presets;

fn grasplab(args: &[&str], cwd: &Path, env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_grasplab"));
    cmd.args(args).current_dir(cwd);
    for var in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_MAX",
        "SLURM_ARRAY_TASK_STEP",
        "SLURM_ARRAY_TASK_COUNT",
        "JOB_COMPLETION_INDEX",
    ] {
        cmd.env_remove(var);
    }
    cmd.envs(env.iter().copied());
    cmd.output().expect("run grasplab")
}

fn ok(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "stderr: {err}");
    String::from_utf8(out.stdout.clone()).expect("utf-8")
}

fn refused(out: &Output) -> String {
    assert!(!out.status.success(), "should fail");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A sweep over the three control laws (whole `controller` objects) and two durations, short
/// runs.
fn three_laws() -> Value {
    let controller = |name: &str| {
        serde_json::to_value(presets::get(name).expect("preset").controller).expect("json")
    };
    json!({
        "preset": "fig7_shaping_90",
        "parameters": [
            {"path": "controller", "values": [
                controller("fig7_shaping_90"), controller("fig4_tactile"), controller("fig5_estimator")
            ]},
            {"path": "duration_secs", "values": [0.1, 0.2]}
        ]
    })
}

fn write_sweep(dir: &Path, name: &str, sweep: &Value) {
    fs::write(dir.join(name), sweep.to_string()).expect("write sweep");
}

fn single(dir: &Path, sweep: &str) -> Vec<u8> {
    ok(&grasplab(
        &["sweep", sweep, "--out", "single.csv"],
        dir,
        &[],
    ));
    fs::read(dir.join("single.csv")).expect("single.csv")
}

fn merged(dir: &Path, shards: &str) -> Vec<u8> {
    ok(&grasplab(
        &["sweep", "merge", shards, "--out", "merged.csv"],
        dir,
        &[],
    ));
    fs::read(dir.join("merged.csv")).expect("merged.csv")
}

#[test]
fn a_sweep_of_the_three_laws_runs_and_its_shards_merge_to_the_same_bytes() {
    let dir = TempDir::new("sweep-laws");
    write_sweep(dir.path(), "laws.json", &three_laws());
    let one = single(dir.path(), "laws.json");
    let text = String::from_utf8(one.clone()).expect("utf-8");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 7, "{text}");
    // A swept object is its JSON text, quoted as RFC 4180 says; every run finished.
    for (i, line) in lines[1..].iter().enumerate() {
        let law = ["shaping", "tactile", "estimator"][i / 2];
        assert!(
            line.starts_with(&format!("{i},\"{{\"\"law\"\":\"\"{law}\"\"")),
            "{line}"
        );
        assert!(line.contains(",finished,"), "{line}");
    }
    // Shards by flag (3 and 4 of them: uneven), merged.
    for n in [3, 4] {
        for k in 0..n {
            ok(&grasplab(
                &[
                    "sweep",
                    "laws.json",
                    "--shard",
                    &format!("{k}/{n}"),
                    "--out",
                    &format!("by-{n}"),
                ],
                dir.path(),
                &[],
            ));
        }
        assert_eq!(merged(dir.path(), &format!("by-{n}")), one, "{n} shards");
    }
    // A Slurm array (--array=10-16:3: tasks 10, 13, 16) and a Kubernetes Indexed Job.
    for id in ["10", "13", "16"] {
        ok(&grasplab(
            &["sweep", "laws.json", "--out", "slurm"],
            dir.path(),
            &[
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "10"),
                ("SLURM_ARRAY_TASK_MAX", "16"),
                ("SLURM_ARRAY_TASK_STEP", "3"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ],
        ));
    }
    assert!(dir.path().join("slurm/shard-2-of-3.csv").exists());
    assert_eq!(merged(dir.path(), "slurm"), one, "slurm");
    for index in ["0", "1"] {
        ok(&grasplab(
            &["sweep", "laws.json", "--shards", "2", "--out", "k8s"],
            dir.path(),
            &[("JOB_COMPLETION_INDEX", index)],
        ));
    }
    assert_eq!(merged(dir.path(), "k8s"), one, "kubernetes");
    // A list array is not a range: refused, saying what to do.
    let e = refused(&grasplab(
        &["sweep", "laws.json", "--out", "list"],
        dir.path(),
        &[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "5"),
            ("SLURM_ARRAY_TASK_STEP", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ],
    ));
    assert!(e.contains("--shard K/N"), "{e}");
}

#[test]
fn count_prints_the_runs_and_each_shards_without_running() {
    let dir = TempDir::new("sweep-count");
    let sweep = json!({"preset": "fig7_shaping_90", "parameters": [
        {"path": "controller.gamma_s_deg", "from": 0, "to": 140, "steps": 1000},
        {"path": "controller.f_d_n", "from": 1, "to": 5, "steps": 1000}
    ]});
    write_sweep(dir.path(), "big.json", &sweep);
    let started = Instant::now();
    let out = ok(&grasplab(
        &["sweep", "big.json", "--count", "--shards", "3"],
        dir.path(),
        &[],
    ));
    assert!(
        started.elapsed() < Duration::from_secs(30),
        "no run was run"
    );
    assert_eq!(
        out.lines().collect::<Vec<_>>(),
        [
            "1000000",
            "shard-0-of-3: 333334",
            "shard-1-of-3: 333333",
            "shard-2-of-3: 333333"
        ]
    );
    let example = repo().join("scenarios/sweeps/fig7_gamma_s.json");
    let example = example.to_str().expect("utf-8 path");
    assert_eq!(
        ok(&grasplab(&["sweep", example, "--count"], dir.path(), &[])),
        "12\n"
    );
}

/// A sweep of `runs` short runs.
fn short_runs(runs: usize) -> Value {
    json!({"preset": "fig7_shaping_90", "parameters": [
        {"path": "controller.gamma_s_deg", "from": 0, "to": 140, "steps": runs},
        {"path": "duration_secs", "values": [0.05]}
    ]})
}

#[test]
fn a_shard_killed_and_restarted_gives_the_same_final_file() {
    let dir = TempDir::new("sweep-kill");
    write_sweep(dir.path(), "short.json", &short_runs(600));
    let one = single(dir.path(), "short.json");
    // Shard 0 of 2: killed once some rows are written.
    let csv = dir.path().join("shards/shard-0-of-2.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_grasplab"))
        .args(["sweep", "short.json", "--shard", "0/2", "--out", "shards"])
        .current_dir(dir.path())
        .stderr(Stdio::null())
        .spawn()
        .expect("start the shard");
    let deadline = Instant::now() + Duration::from_mins(2);
    let rows = |path: &Path| fs::read_to_string(path).map_or(0, |t| t.lines().count());
    while rows(&csv) < 2 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().expect("kill the shard");
    child.wait().expect("reap the shard");
    let written = rows(&csv) - 1;
    assert!(written >= 1, "rows were written before the kill");
    // As if the kill had torn a line in two.
    let mut torn = fs::read(&csv).expect("csv");
    torn.extend_from_slice(b"123,0.5,fini");
    fs::write(&csv, torn).expect("tear");
    // Merging now is refused: the shard is incomplete and the other one is missing.
    let e = refused(&grasplab(
        &["sweep", "merge", "shards", "--out", "m.csv"],
        dir.path(),
        &[],
    ));
    assert!(e.contains("shard-1-of-2"), "{e}");
    ok(&grasplab(
        &["sweep", "short.json", "--shard", "1/2", "--out", "shards"],
        dir.path(),
        &[],
    ));
    let e = refused(&grasplab(
        &["sweep", "merge", "shards", "--out", "m.csv"],
        dir.path(),
        &[],
    ));
    assert!(e.contains("shard-0-of-2.csv is incomplete"), "{e}");
    // Restarted: continues after the last complete row.
    let out = grasplab(
        &["sweep", "short.json", "--shard", "0/2", "--out", "shards"],
        dir.path(),
        &[],
    );
    ok(&out);
    let note = String::from_utf8_lossy(&out.stderr);
    assert!(
        note.contains(&format!("({written} from an earlier attempt)")),
        "{note}"
    );
    assert_eq!(merged(dir.path(), "shards"), one);
    // Run again when complete: nothing to do, same files.
    ok(&grasplab(
        &["sweep", "short.json", "--shard", "0/2", "--out", "shards"],
        dir.path(),
        &[],
    ));
    assert_eq!(merged(dir.path(), "shards"), one);
}

#[test]
fn merge_refuses_missing_incomplete_duplicated_and_foreign_shards_by_name() {
    let dir = TempDir::new("sweep-refuse");
    write_sweep(dir.path(), "a.json", &short_runs(6));
    write_sweep(dir.path(), "b.json", &short_runs(7));
    let shard = |sweep: &str, k: usize, out: &str| {
        ok(&grasplab(
            &["sweep", sweep, "--shard", &format!("{k}/3"), "--out", out],
            dir.path(),
            &[],
        ));
    };
    for k in 0..3 {
        shard("a.json", k, "a");
    }
    let copy = |from: &str, to: &str| {
        fs::create_dir_all(dir.path().join(to)).expect("mkdir");
        for k in 0..3 {
            for ext in ["csv", "json"] {
                let name = format!("shard-{k}-of-3.{ext}");
                fs::copy(
                    dir.path().join(from).join(&name),
                    dir.path().join(to).join(&name),
                )
                .expect("copy");
            }
        }
    };
    let merge = |folder: &str| {
        refused(&grasplab(
            &["sweep", "merge", folder, "--out", "m.csv"],
            dir.path(),
            &[],
        ))
    };
    let edit_meta = |folder: &str, k: usize, field: &str, value: Value| {
        let path = dir.path().join(folder).join(format!("shard-{k}-of-3.json"));
        let mut meta: Value =
            serde_json::from_str(&fs::read_to_string(&path).expect("meta")).expect("json");
        meta[field] = value;
        fs::write(&path, meta.to_string()).expect("write meta");
    };
    // Missing.
    copy("a", "missing");
    fs::remove_file(dir.path().join("missing/shard-1-of-3.csv")).expect("rm");
    assert!(merge("missing").contains("shard-1-of-3.csv"));
    // Incomplete.
    copy("a", "incomplete");
    edit_meta("incomplete", 2, "completed", json!(false));
    assert!(merge("incomplete").contains("shard-2-of-3.csv is incomplete"));
    // Duplicated: shard 1's files also under shard 2's names.
    copy("a", "duplicated");
    for ext in ["csv", "json"] {
        fs::copy(
            dir.path().join(format!("a/shard-1-of-3.{ext}")),
            dir.path().join(format!("duplicated/shard-2-of-3.{ext}")),
        )
        .expect("copy");
    }
    let e = merge("duplicated");
    assert!(
        e.contains("shard-2-of-3.json") && e.contains("twice"),
        "{e}"
    );
    // Foreign: shard 0 of another sweep.
    copy("a", "foreign");
    shard("b.json", 0, "b");
    for ext in ["csv", "json"] {
        fs::copy(
            dir.path().join(format!("b/shard-0-of-3.{ext}")),
            dir.path().join(format!("foreign/shard-0-of-3.{ext}")),
        )
        .expect("copy");
    }
    let e = merge("foreign");
    assert!(e.contains("another sweep") && e.contains("shard-"), "{e}");
    // Another grasplab version.
    copy("a", "versions");
    edit_meta("versions", 1, "grasplab_version", json!("0.0.1"));
    let e = merge("versions");
    assert!(e.contains("shard-1-of-3.csv") && e.contains("0.0.1"), "{e}");
    // Mixed cuts.
    copy("a", "cuts");
    fs::write(dir.path().join("cuts/shard-0-of-2.csv"), "index\n").expect("write");
    assert!(merge("cuts").contains("2, 3"));
    // A shard started for another sweep in the same folder is refused, not overwritten.
    let e = refused(&grasplab(
        &["sweep", "b.json", "--shard", "1/3", "--out", "a"],
        dir.path(),
        &[],
    ));
    assert!(e.contains("another sweep"), "{e}");
    // And the intact folder merges.
    ok(&grasplab(
        &["sweep", "merge", "a", "--out", "m.csv"],
        dir.path(),
        &[],
    ));
}

#[test]
fn a_run_whose_values_do_not_make_a_scenario_is_an_error_row_naming_the_run_and_parameter() {
    let dir = TempDir::new("sweep-bad-run");
    // A seed must be whole: 0 and 1 are, 0.5 (run 1) is not.
    let sweep = json!({"preset": "fig4_tactile", "parameters": [
        {"path": "controller.sensor.seed", "from": 0, "to": 1, "steps": 3},
        {"path": "duration_secs", "values": [0.05]}
    ]});
    write_sweep(dir.path(), "bad.json", &sweep);
    let text = String::from_utf8(single(dir.path(), "bad.json")).expect("utf-8");
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 3);
    assert!(rows[0].contains(",finished,") && rows[2].contains(",finished,"));
    assert!(
        rows[1].starts_with("1,0.5,0.05,error,,0,\"controller.sensor.seed:")
            && rows[1].contains("sweep run 1")
            && rows[1].contains("parameters[0]"),
        "{}",
        rows[1]
    );
}
