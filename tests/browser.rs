//! Runs the browser tests: for each `tests/browser/*.test.mjs`, a real `grasplab serve` on a
//! free loopback port serving `web/`, and `node FILE` driving Debian's chromium through
//! playwright-core; a test passes when node exits with 0.
//!
//! Needs chromium (`/usr/bin/chromium`, or `CHROMIUM`), node, `node_modules/playwright-core`
//! (`npm ci`) and the built page (`scripts/build-web.sh`). Without them the tests are skipped
//! with a note, unless `GRASPLAB_REQUIRE_BROWSER=1` (set by `scripts/test.sh`). Screenshots go
//! to `target/browser-screenshots/`. `GRASPLAB_BROWSER_TESTS=word,…` runs only the files whose
//! names contain one of the words.
#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

mod common;
#[path = "common/server.rs"]
#[expect(
    dead_code,
    reason = "the browser tests use only part of the server helper"
)]
mod server;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use common::{TempDir, repo};
use server::{BIN, Server};

/// Longest time one test file may take.
const FILE_TIMEOUT: Duration = Duration::from_mins(5);

fn chromium() -> PathBuf {
    std::env::var_os("CHROMIUM").map_or_else(|| PathBuf::from("/usr/bin/chromium"), PathBuf::from)
}

/// What is missing for the browser tests, if anything.
fn missing(root: &Path) -> Vec<String> {
    let mut missing = Vec::new();
    if !chromium().exists() {
        missing.push(format!(
            "{} (apt-get install chromium)",
            chromium().display()
        ));
    }
    if Command::new("node").arg("--version").output().is_err() {
        missing.push("node".to_owned());
    }
    for (path, how) in [
        ("node_modules/playwright-core", "npm ci"),
        ("web/pkg/grasplab_wasm.js", "scripts/build-web.sh"),
        ("web/vendor/uplot/uPlot.esm.js", "scripts/build-web.sh"),
        (
            "web/vendor/swagger-ui/swagger-ui-bundle.js",
            "scripts/build-web.sh",
        ),
    ] {
        if !root.join(path).exists() {
            missing.push(format!("{path} ({how})"));
        }
    }
    missing
}

/// The test files, or those whose names contain one of the comma-separated words of
/// `GRASPLAB_BROWSER_TESTS` (e.g. `rerun`).
fn test_files(root: &Path) -> Vec<PathBuf> {
    let only = std::env::var("GRASPLAB_BROWSER_TESTS").unwrap_or_default();
    let wanted = |name: &str| only.is_empty() || only.split(',').any(|w| name.contains(w.trim()));
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("tests/browser"))
        .expect("tests/browser")
        .map(|e| e.expect("entry").path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.ends_with(".test.mjs") && wanted(n))
        })
        .collect();
    files.sort();
    files
}

/// Runs `node file` against `server`, killing it after [`FILE_TIMEOUT`]; returns whether it
/// passed and what it printed.
fn run_node(root: &Path, file: &Path, server: &Server, shots: &Path) -> (bool, String) {
    let out_path = shots.join(format!(
        "{}.log",
        file.file_name().and_then(|n| n.to_str()).expect("name")
    ));
    let log = std::fs::File::create(&out_path).expect("log file");
    let mut child = Command::new("node")
        .arg(file)
        .current_dir(root)
        .env("GRASPLAB_URL", &server.url)
        .env("GRASPLAB_BIN", BIN)
        .env("GRASPLAB_SCREENSHOTS", shots)
        .env("CHROMIUM", chromium())
        .stdout(log.try_clone().expect("log"))
        .stderr(log)
        .spawn()
        .expect("start node");
    let deadline = Instant::now() + FILE_TIMEOUT;
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break Some(status);
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let printed = std::fs::read_to_string(&out_path).unwrap_or_default();
    match status {
        Some(s) => (s.success(), printed),
        None => (
            false,
            format!("{printed}\ntimed out after {FILE_TIMEOUT:?}"),
        ),
    }
}

#[test]
fn the_playground_works_in_a_real_browser() {
    let root = repo();
    let missing = missing(&root);
    if !missing.is_empty() {
        assert!(
            std::env::var_os("GRASPLAB_REQUIRE_BROWSER").is_none(),
            "GRASPLAB_REQUIRE_BROWSER is set but these are missing: {missing:?}"
        );
        println!("skipped: the browser tests need {}", missing.join(", "));
        return;
    }
    let shots = root.join("target/browser-screenshots");
    std::fs::create_dir_all(&shots).expect("screenshot folder");
    let files = test_files(&root);
    assert!(
        !files.is_empty(),
        "no tests/browser/*.test.mjs (GRASPLAB_BROWSER_TESTS selects by name)"
    );
    let mut failed = Vec::new();
    for file in &files {
        let data = TempDir::new("browser");
        let web = root.join("web");
        let server = Server::start(
            &data.path().join("data"),
            &["--web-dir", web.to_str().expect("utf-8 path")],
        );
        let start = Instant::now();
        let (passed, printed) = run_node(&root, file, &server, &shots);
        let name = file.display();
        println!(
            "--- {name} ({:.1} s)\n{printed}",
            start.elapsed().as_secs_f64()
        );
        if !passed {
            failed.push(name.to_string());
        }
        assert!(
            server.terminate().success(),
            "{name}: the server did not stop cleanly"
        );
    }
    assert!(
        failed.is_empty(),
        "failed: {failed:?} (screenshots and logs in {})",
        shots.display()
    );
}
