//! End-to-end tests of `grasplab shape import`: the real binary on the fixtures of `tests/data/shapes/` (the shape it writes, its refusals), the written shape run in a scenario, and the same import in WebAssembly under Node (`tests/wasm/shape-import.mjs` over `web/pkg`) giving the same shape, number for number.
//!
//! Without the wasm package the parity test is skipped with a note, unless
//! `GRASPLAB_REQUIRE_WASM=1` (set by `scripts/test.sh`, which builds the package first).

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

mod common;

use std::path::{Path, PathBuf};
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

fn fixture(name: &str) -> PathBuf {
    repo().join("tests/data/shapes").join(name)
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// `grasplab shape import FIXTURE --out shape.json [extra]`: the shape written, as JSON.
fn import(name: &str, dir: &Path, extra: &[&str]) -> Value {
    let path = fixture(name);
    let mut args = vec!["shape", "import", path.to_str().expect("utf-8 path")];
    args.extend(["--out", "shape.json"]);
    args.extend(extra);
    let out = grasplab(&args, dir);
    assert!(out.status.success(), "{name}: {}", text(&out.stderr));
    let written = std::fs::read_to_string(dir.join("shape.json")).expect("shape.json written");
    serde_json::from_str(&written).expect("shape.json is JSON")
}

/// The fixtures that import as they are, with the CLI's flags for them.
const CONVEX: [(&str, &[&str]); 3] = [
    ("egg.svg", &[]),
    ("rounded.csv", &[]),
    ("notched.csv", &["--hull"]),
];

#[test]
fn an_imported_shape_runs_in_a_scenario() {
    let dir = TempDir::new("shape-run");
    for (name, extra) in CONVEX {
        let shape = import(name, dir.path(), extra);
        assert_eq!(shape["type"], "rounded_polygon", "{name}: {shape}");
        let vertices = shape["vertices_m"].as_array().expect("vertices");
        assert!(vertices.len() >= 4, "{name}: {shape}");
        // The unknown-object grasp of the random-shapes sweep (mass from a density, placed
        // automatically, the shaping law) with the imported object, held to its end.
        let sweep: Value = serde_json::from_str(
            &std::fs::read_to_string(repo().join("scenarios/sweeps/random_shapes.json"))
                .expect("sweep"),
        )
        .expect("sweep JSON");
        let mut scenario = sweep["base"].clone();
        scenario["object"]["shape"] = shape;
        scenario["duration_secs"] = 2.into();
        let file = dir.path().join("scenario.json");
        std::fs::write(&file, scenario.to_string()).expect("write scenario");
        let out = grasplab(
            &["run", file.to_str().expect("utf-8"), "--json"],
            dir.path(),
        );
        assert!(out.status.success(), "{name}: {}", text(&out.stderr));
        let summary: Value = serde_json::from_str(&text(&out.stdout)).expect("summary JSON");
        // Placed: both tips touch to rounding; the run keeps its constraints and energy.
        for gap in summary["initial_adjustment"]["gap_before_m"]
            .as_array()
            .expect("gaps")
        {
            assert!(
                gap.as_f64().expect("gap").abs() <= 1e-12,
                "{name}: {summary}"
            );
        }
        let check = |key: &str| {
            summary["checks"][key]
                .as_f64()
                .unwrap_or_else(|| panic!("{name}: no checks.{key} in {summary}"))
        };
        assert!(
            check("max_constraint_residual_m") < 1e-7,
            "{name}: {summary}"
        );
        assert!(
            check("energy_balance_rel_err").abs() < 1e-5,
            "{name}: {summary}"
        );
        // The two rounder shapes are held for the whole run; the egg rolls on the tips until
        // a contact leaves a fingertip's hemisphere (measured: at 1.17 s), a located stop.
        let want = if name == "egg.svg" {
            "contact_off_fingertip"
        } else {
            "finished"
        };
        assert_eq!(summary["status"], want, "{name}: {summary}");
    }
}

#[test]
fn a_report_lists_the_pockets_and_refusals_name_the_file_part() {
    let dir = TempDir::new("shape-refusals");
    let notched = fixture("notched.csv");
    let notched = notched.to_str().expect("utf-8");
    let out = grasplab(&["shape", "import", notched, "--out", "s.json"], dir.path());
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(
        err.contains("notched.csv: the contour is not convex: points 2 to 6 dip 10.000 mm inside the hull (deepest: point 4 at (0.0000, 0.0100) m); use its convex hull instead (--hull)"),
        "{err}"
    );
    assert!(!dir.path().join("s.json").exists(), "nothing written");
    let out = grasplab(
        &[
            "shape", "import", notched, "--out", "s.json", "--hull", "--report", "r.json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("7 points, hull of 4 vertices (1 pockets replaced by the hull)")
    );
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("r.json")).expect("report"))
            .expect("report JSON");
    assert_eq!(report["convex"], false);
    assert_eq!(report["pockets"][0]["deepest_point"], 4);
    assert_eq!(report["hull"].as_array().map(Vec::len), Some(4));
    for (name, says) in [
        (
            "broken.csv",
            "broken.csv line 4: y_m is not a finite number: `0.0O5`",
        ),
        ("open.svg", "open.svg: no closed path"),
        ("missing.svg", "cannot read"),
    ] {
        let path = fixture(name);
        let out = grasplab(
            &[
                "shape",
                "import",
                path.to_str().expect("utf-8"),
                "--out",
                "s.json",
            ],
            dir.path(),
        );
        assert!(!out.status.success(), "{name}");
        let err = text(&out.stderr);
        assert!(err.contains(says), "{name}: {err}");
    }
}

#[test]
fn wasm_imports_give_the_cli_shapes() {
    let root = repo();
    let pkg =
        std::env::var_os("GRASPLAB_WASM_PKG").map_or_else(|| root.join("web/pkg"), PathBuf::from);
    let required = std::env::var("GRASPLAB_REQUIRE_WASM").is_ok_and(|v| v == "1");
    if !pkg.join("grasplab_wasm_bg.wasm").exists() {
        assert!(
            !required,
            "no wasm package in {} (scripts/build-wasm.sh)",
            pkg.display()
        );
        eprintln!(
            "skipped: no wasm package in {} (run scripts/build-wasm.sh)",
            pkg.display()
        );
        return;
    }
    let dir = TempDir::new("shape-wasm");
    let files: Vec<PathBuf> = CONVEX.iter().map(|(name, _)| fixture(name)).collect();
    let out = Command::new("node")
        .arg(root.join("tests/wasm/shape-import.mjs"))
        .arg("--pkg")
        .arg(&pkg)
        .args(&files)
        .output()
        .expect("node (Node.js 20 or later) runs");
    assert!(
        out.status.success(),
        "shape-import.mjs: {}",
        text(&out.stderr)
    );
    let lines: Vec<Value> = text(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert_eq!(lines.len(), CONVEX.len());
    for ((name, extra), wasm) in CONVEX.iter().zip(&lines) {
        let cli = import(name, dir.path(), extra);
        // serde_json keeps every f64 exactly (float_roundtrip), so equal values are equal bits.
        assert_eq!(wasm["report"]["shape"], cli, "{name}");
    }
}
