//! `grasplab bench`: the figures of the sim-core benchmarks in one process — constrained-dynamics evaluations per second and the wall time of each preset — for people without criterion.

use std::hint::black_box;
use std::time::Instant;

use anyhow::Result;
use serde::Serialize;
use sim_core::initial::make_consistent;
use sim_core::pipeline::{Data, forward};
use sim_core::scenario::presets;

/// One preset's timing.
#[derive(Clone, Debug, Serialize)]
pub struct PresetTiming {
    /// Preset name.
    pub preset: String,
    /// Simulated time (s).
    pub simulated_secs: f64,
    /// Wall time of the run, best of the repetitions (ms).
    pub wall_ms: f64,
    /// Integrator steps accepted / rejected and right-hand-side evaluations.
    pub accepted_steps: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
    /// Status key at the end.
    pub status: &'static str,
}

/// What `bench` measures.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Constrained-dynamics evaluations per second on one core (the paper's setup, a moving state).
    pub evaluations_per_sec: f64,
    /// Nanoseconds per evaluation.
    pub ns_per_evaluation: f64,
    /// Each preset's run.
    pub presets: Vec<PresetTiming>,
}

/// Runs the measurements (about 1 s of evaluations, then every preset `repeat` times).
///
/// # Errors
/// A preset that does not build.
pub fn bench(repeat: usize) -> Result<BenchReport> {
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
    let mut timings = Vec::new();
    for name in presets::names() {
        let mut best = f64::INFINITY;
        let mut last = None;
        for _ in 0..repeat.max(1) {
            let mut sim = presets::get(name)
                .ok_or_else(|| anyhow::anyhow!("preset {name} missing"))?
                .build()?
                .start()?;
            let t0 = Instant::now();
            let status = sim.advance(f64::INFINITY, &mut |_| ());
            best = best.min(t0.elapsed().as_secs_f64());
            last = Some((status, sim.integrator_stats(), sim.state().t_secs));
        }
        if let Some((status, stats, t)) = last {
            timings.push(PresetTiming {
                preset: (*name).to_owned(),
                simulated_secs: t,
                wall_ms: best * 1e3,
                accepted_steps: stats.accepted_steps,
                rejected_steps: stats.rejected_steps,
                evaluations: stats.rhs_evals,
                status: status.key(),
            });
        }
    }
    Ok(BenchReport {
        evaluations_per_sec: calls as f64 / secs,
        ns_per_evaluation: secs * 1e9 / calls as f64,
        presets: timings,
    })
}
