//! The cluster examples for real (`docs/cluster.md`): each test runs one part of
//! `scripts/test-cluster.sh` with this build's `grasplab`, and passes when the script exits
//! with 0. The script asserts, each time with `cmp` against the single-machine
//! `grasplab sweep examples/cluster/sweep.json --out FILE`:
//!
//! - `slurm`: a one-node Slurm cluster of its own (munged, slurmctld and slurmd on free
//!   loopback ports in a temporary folder, stopped on any exit) runs
//!   `examples/cluster/slurm/submit.sh` (an array job, a merge job after it); every task and
//!   the merge complete with exit code 0, and the merged CSV is the single-machine one.
//! - `kubernetes`: the manifests pass `kubernetes-validate --strict` and fit together; the
//!   Indexed Job's container command, run for every `JOB_COMPLETION_INDEX`, and the merge Job's
//!   give the single-machine CSV, and a retried pod of a finished index changes nothing.
//! - `resume`: a shard killed with SIGKILL mid-way (its last row torn) is refused by merge,
//!   then restarted, and the merge is the single-machine CSV.
//!
//! The Slurm part needs root and Debian's `slurm-wlm` and `munge`, the Kubernetes part the
//! venv `target/cluster-venv` with `kubernetes-validate` (both installed by `scripts/test.sh`).
//! Without them those tests are skipped with a note, unless `GRASPLAB_REQUIRE_SLURM=1` or
//! `GRASPLAB_REQUIRE_KUBERNETES_VALIDATE=1` (set by `scripts/test.sh`).
#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

#[expect(
    dead_code,
    reason = "these tests use only `repo()` of the shared helpers"
)]
mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::repo;

/// Longest time one part of the script may take (it bounds each of its own waits too).
const PART_TIMEOUT: Duration = Duration::from_mins(8);

/// Whether `command` runs (`command -v` through the shell, which searches PATH).
fn on_path(command: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {command}")])
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Skips (returns false, with a note) when something is missing, or fails when `require` is
/// set in the environment.
fn ready(part: &str, require: &str, missing: &[String]) -> bool {
    if missing.is_empty() {
        return true;
    }
    assert!(
        std::env::var_os(require).is_none(),
        "{require} is set but the {part} test needs {missing:?}"
    );
    println!("skipped: the {part} test needs {}", missing.join(", "));
    false
}

/// Runs `scripts/test-cluster.sh part` with this build's binary; panics with its output
/// unless it exits with 0 within [`PART_TIMEOUT`].
fn run_part(root: &Path, part: &str) {
    let log_path = std::env::temp_dir().join(format!(
        "grasplab-test-cluster-{part}-{}.log",
        std::process::id()
    ));
    let log = std::fs::File::create(&log_path).expect("log file");
    let mut child = Command::new(root.join("scripts/test-cluster.sh"))
        .arg(part)
        .current_dir(root)
        .env("GRASPLAB_BIN", env!("CARGO_BIN_EXE_grasplab"))
        .stdout(log.try_clone().expect("log"))
        .stderr(log)
        .spawn()
        .expect("start scripts/test-cluster.sh");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break Some(status);
        }
        if start.elapsed() > PART_TIMEOUT {
            // SIGTERM, so that the script's trap stops what it started.
            let _ = Command::new("kill").arg(child.id().to_string()).status();
            std::thread::sleep(Duration::from_secs(30));
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let printed = std::fs::read_to_string(&log_path).unwrap_or_default();
    let _ = std::fs::remove_file(&log_path);
    println!(
        "--- scripts/test-cluster.sh {part} ({:.1} s)\n{printed}",
        start.elapsed().as_secs_f64()
    );
    match status {
        Some(s) => assert!(
            s.success(),
            "scripts/test-cluster.sh {part}: {s} (output above)"
        ),
        None => panic!("scripts/test-cluster.sh {part} timed out after {PART_TIMEOUT:?}"),
    }
}

#[test]
fn a_slurm_array_job_and_its_merge_job_give_the_single_machine_csv() {
    let mut missing: Vec<String> = ["munged", "mungekey", "slurmctld", "slurmd", "sbatch"]
        .iter()
        .filter(|c| !on_path(c))
        .map(|c| format!("{c} (apt-get install slurm-wlm munge)"))
        .collect();
    let root_user = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| o.stdout.trim_ascii() == b"0");
    if !root_user {
        missing.push("root (slurmd runs the jobs)".to_owned());
    }
    if ready("Slurm", "GRASPLAB_REQUIRE_SLURM", &missing) {
        run_part(&repo(), "slurm");
    }
}

#[test]
fn the_kubernetes_manifests_validate_and_their_commands_give_the_single_machine_csv() {
    let root = repo();
    let missing: Vec<String> = ["kubernetes-validate", "python"]
        .iter()
        .map(|name| format!("target/cluster-venv/bin/{name}"))
        .filter(|path| !root.join(path).exists())
        .map(|path| format!("{path} (scripts/test.sh creates it)"))
        .collect();
    if ready(
        "Kubernetes",
        "GRASPLAB_REQUIRE_KUBERNETES_VALIDATE",
        &missing,
    ) {
        run_part(&root, "kubernetes");
    }
}

#[test]
fn a_shard_killed_mid_way_resumes_and_the_merge_is_unchanged() {
    run_part(&repo(), "resume");
}
