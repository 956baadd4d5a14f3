//! `grasplab bench`: the figures of the sim-core benchmarks in one process — constrained-dynamics evaluations per second, and per preset, side by side, the integrator's work, a full run and a sweep row made the old and the new way, and with `--callgrind` the instructions of `grasplab run PRESET --json` (load-independent) — for people without criterion.

use std::hint::black_box;
use std::process::{Command, Stdio};
use std::time::Instant;

use anyhow::Result;
use serde::Serialize;
use sim_core::initial::make_consistent;
use sim_core::observe::RunEnd;
use sim_core::pipeline::{Data, forward};
use sim_core::scenario::{Scenario, presets};
use sim_core::simulation::Simulation;

use crate::outputs::record::record;
use crate::outputs::summary::Summary;

/// One preset's timing.
#[derive(Clone, Debug, Serialize)]
pub struct PresetTiming {
    /// Preset name.
    pub preset: String,
    /// Simulated time (s).
    pub simulated_secs: f64,
    /// Wall time of the run with its samples evaluated (stages 1–4) but not observed, best of
    /// the repetitions (ms).
    pub wall_ms: f64,
    /// Integrator steps accepted / rejected and right-hand-side evaluations.
    pub accepted_steps: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
    /// Status key at the end.
    pub status: &'static str,
    /// The integrator's evaluations alone, estimated: `evaluations × ns_per_evaluation` (ms;
    /// the paper's state's cost per evaluation).
    pub evaluations_ms: f64,
    /// The run with no sampling but its first and last sample (`sample_interval_secs` = the
    /// duration), best of the repetitions (ms): the integrator and the health watch.
    pub unsampled_ms: f64,
    /// A full `run`, best of the repetitions (ms): the record with every sample's observables,
    /// the report, the scenes, the events and the trajectory hash.
    pub record_ms: f64,
    /// `grasplab run PRESET --json` in process, best of the repetitions (ms): the scenario built
    /// and started, the full run ([`PresetTiming::record_ms`]'s), its summary and the summary's
    /// JSON text — what a Rust caller pays for a run, and what `grasplab.run` in Python is
    /// compared with (`scripts/bench-python.py`).
    pub run_json_ms: f64,
    /// A sweep row the old way, best of the repetitions (ms): stages 1–4 and every observable at
    /// every sample into the run checks ([`RunEnd::observing_every_sample`]).
    pub row_full_ms: f64,
    /// A sweep row the new way, best of the repetitions (ms): per sample stages 1–2 and the
    /// run checks' scalars, the last sample in full ([`RunEnd::run`], `grasplab sweep`'s).
    pub row_ms: f64,
    /// `row_full_ms / row_ms`.
    pub row_speedup: f64,
    /// Whether the two rows are the same, bit for bit (status, warnings, last sample, checks).
    pub rows_identical: bool,
    /// With `--callgrind`: the instructions `grasplab run PRESET --json` executes, counted by
    /// callgrind (the same on a loaded machine); `None` (JSON `null`) without.
    pub callgrind: Option<InstructionCount>,
}

/// Callgrind's count of one preset's `grasplab run PRESET --json`, the whole process.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct InstructionCount {
    /// Instructions executed (callgrind's `Ir`).
    pub instructions: u64,
    /// `instructions / evaluations`: the run's instructions per right-hand-side evaluation,
    /// everything included (the samples, the summary, start-up).
    pub per_evaluation: f64,
}

/// What `bench` measures.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Constrained-dynamics evaluations per second on one core (the paper's setup, a moving state).
    pub evaluations_per_sec: f64,
    /// Nanoseconds per evaluation.
    pub ns_per_evaluation: f64,
    /// The old sweep rows' time over the new ones', all presets together.
    pub row_speedup_all_presets: f64,
    /// Each preset's run.
    pub presets: Vec<PresetTiming>,
}

/// Runs the measurements (about 1 s of evaluations, then every preset `repeat` times in each
/// of five ways; with `callgrind`, each preset's `grasplab run PRESET --json` once more under
/// `valgrind --tool=callgrind`).
///
/// # Errors
/// A preset that does not build; with `callgrind`, valgrind missing or failing.
pub fn bench(repeat: usize, callgrind: bool) -> Result<BenchReport> {
    let scenario = presets::get("fig7_shaping_90")
        .ok_or_else(|| anyhow::anyhow!("preset fig7_shaping_90 missing"))?;
    let built = scenario.build()?;
    let mut state = built.initial;
    make_consistent(&built.model, &mut state, built.options.max_initial_gap_m)?;
    let n = built.model.n_dof();
    for (j, v) in state.xdot.iter_mut().enumerate().take(n) {
        *v = 0.5 * ((j as f64) * 1.7).sin();
    }
    let mut data = Data::default();
    let mut calls = 0_u64;
    let start = Instant::now();
    while start.elapsed().as_secs_f64() < 1.0 {
        for _ in 0..10_000 {
            forward(
                &built.model,
                &built.law,
                0.0,
                black_box(&state.x),
                &state.xdot,
                &state.anchors,
                &state.memory,
                &mut data,
            )?;
            black_box(data.dynamics.xddot[0]);
        }
        calls += 10_000;
    }
    let secs = start.elapsed().as_secs_f64();
    let ns_per_evaluation = secs * 1e9 / calls as f64;
    let mut timings = Vec::new();
    for name in presets::names() {
        let scenario =
            presets::get(name).ok_or_else(|| anyhow::anyhow!("preset {name} missing"))?;
        let mut timing = time_preset(name, &scenario, repeat.max(1), ns_per_evaluation)?;
        if callgrind {
            let instructions = count_instructions(name)?;
            timing.callgrind = Some(InstructionCount {
                instructions,
                per_evaluation: instructions as f64 / timing.evaluations.max(1) as f64,
            });
        }
        timings.push(timing);
    }
    let (full, fast) = timings
        .iter()
        .fold((0.0, 0.0), |(a, b), t| (a + t.row_full_ms, b + t.row_ms));
    Ok(BenchReport {
        evaluations_per_sec: calls as f64 / secs,
        ns_per_evaluation,
        row_speedup_all_presets: full / fast,
        presets: timings,
    })
}

/// The instructions of `grasplab run PRESET --json` (this very binary) under callgrind, read
/// from valgrind's `Collected : N` line.
fn count_instructions(preset: &str) -> Result<u64> {
    let exe = std::env::current_exe()?;
    let out = Command::new("valgrind")
        .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
        .arg(&exe)
        .args(["run", preset, "--json"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
        .map_err(|e| {
            anyhow::anyhow!(
                "--callgrind: cannot run valgrind ({e}); install it (Debian: apt-get install valgrind)"
            )
        })?;
    let log = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        anyhow::bail!(
            "--callgrind: valgrind on `run {preset} --json` failed ({}): {log}",
            out.status
        );
    }
    log.lines()
        .find_map(|line| {
            let (_, n) = line.split_once("Collected :")?;
            n.trim().parse::<u64>().ok()
        })
        .ok_or_else(|| {
            anyhow::anyhow!("--callgrind: no `Collected :` line in valgrind's log: {log}")
        })
}

/// Starts `scenario` (not timed).
fn start(scenario: &Scenario) -> Result<Simulation> {
    Ok(scenario.build()?.start()?)
}

/// The wall time of `f` on a simulation started from `scenario` (s), and its result.
fn timed<T>(scenario: &Scenario, f: impl FnOnce(&mut Simulation) -> T) -> Result<(f64, T)> {
    let mut sim = start(scenario)?;
    let t0 = Instant::now();
    let out = f(&mut sim);
    Ok((t0.elapsed().as_secs_f64(), out))
}

/// A row's values, exactly: the debug form prints every `f64` in full.
fn row_text(end: &RunEnd, sim: &Simulation) -> String {
    format!(
        "{:?} {:?} {:?} {}",
        end.status,
        end.last,
        end.checks,
        sim.events().warnings()
    )
}

/// One preset's measurements, each the best of `repeat`, the kinds taking turns.
fn time_preset(
    name: &str,
    scenario: &Scenario,
    repeat: usize,
    ns_per_evaluation: f64,
) -> Result<PresetTiming> {
    let mut unsampled = scenario.clone();
    unsampled.sample_interval_secs = unsampled.duration_secs;
    let mut best = [f64::INFINITY; 6];
    let mut last = None;
    let mut rows_identical = true;
    for _ in 0..repeat {
        let (wall, (status, stats, t)) = timed(scenario, |sim| {
            let status = sim.advance(f64::INFINITY, &mut |_| ());
            (status, sim.integrator_stats(), sim.state().t_secs)
        })?;
        last = Some((status, stats, t));
        let (bare, ()) = timed(&unsampled, |sim| {
            sim.advance(f64::INFINITY, &mut |_| ());
        })?;
        let sim = start(scenario)?;
        let t0 = Instant::now();
        black_box(record(name, sim, &mut |_| ()));
        let full_run = t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let run = record(name, scenario.build()?.start()?, &mut |_| ());
        black_box(serde_json::to_string(&Summary::of(&run))?);
        let run_json = t0.elapsed().as_secs_f64();
        let (old_row, old) = timed(scenario, |sim| {
            let end = RunEnd::observing_every_sample(sim);
            row_text(&end, sim)
        })?;
        let (new_row, new) = timed(scenario, |sim| {
            let end = RunEnd::run(sim);
            row_text(&end, sim)
        })?;
        rows_identical &= old == new;
        for (b, t) in best
            .iter_mut()
            .zip([wall, bare, full_run, run_json, old_row, new_row])
        {
            *b = b.min(t);
        }
    }
    let (status, stats, t) = last.ok_or_else(|| anyhow::anyhow!("no repetition"))?;
    let [wall, bare, full_run, run_json, old_row, new_row] = best.map(|s| s * 1e3);
    Ok(PresetTiming {
        preset: name.to_owned(),
        simulated_secs: t,
        wall_ms: wall,
        accepted_steps: stats.accepted_steps,
        rejected_steps: stats.rejected_steps,
        evaluations: stats.rhs_evals,
        status: status.key(),
        evaluations_ms: stats.rhs_evals as f64 * ns_per_evaluation * 1e-6,
        unsampled_ms: bare,
        record_ms: full_run,
        run_json_ms: run_json,
        row_full_ms: old_row,
        row_ms: new_row,
        row_speedup: old_row / new_row,
        rows_identical,
        callgrind: None,
    })
}
