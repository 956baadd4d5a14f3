//! Property tests of the simulation over a constructive generator: valid scenarios made from
//! the presets by perturbing their gains, γs, object shape, sensor errors and integrator
//! within the ranges below, at most 1 s simulated each. Every run finishes or stops with a
//! health event at its located time; no sample has a NaN (but the columns a law leaves
//! undefined, documented as NaN for laws without γs or a potential); and the energy balance
//! of `RunChecks` (the run checks of every output) stays within [`SHAPING_BALANCE`] or
//! [`WORK_BALANCE`] until the end or the stop.
//!
//! The case count and seed are fixed ([`CASES`], [`SEED`]), so a run is reproducible; a
//! failure prints the perturbation, shrunk.

#![expect(
    clippy::expect_used,
    reason = "tests: a failed expectation is a failed test, with its message"
)]

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};
use serde_json::{Value, json};
use sim_core::columns::ColumnTable;
use sim_core::observe::{Observables, RunChecks};
use sim_core::scenario::{BuiltScenario, ControllerConfig, Scenario, presets};
use sim_core::simulation::Status;

/// Runs per property test (each at most 1 s simulated; the 96 take about 11 s in release on
/// the 2-core development machine under load).
const CASES: u32 = 96;

/// The generator's seed.
const SEED: u64 = 0x1407_2026;

/// Largest `|V(t) + ∫W − V(0)| / V(0)` of the shaping law over a run, per integrator: DOPRI5
/// at the presets' tolerances (rtol 1e-8) and RK4 at the steps drawn below (10–50 µs; the
/// core's own RK4 test uses 20 µs). Measured over this test's 96 cases (79 finished, 17
/// stopped by `slipping`): at most 4.0e-12 (DOPRI5) and 6.0e-10 (RK4); the bounds leave a
/// factor of 25–35.
const SHAPING_BALANCE: [(&str, f64); 2] = [("dopri5", 1e-10), ("rk4", 2e-8)];

/// Largest `|T(t) − T(0) − ∫uᵀq̇| / max(T, |∫uᵀq̇|)` of the tactile and estimator laws (the
/// work–energy balance). Measured: at most 2.4e-9 (DOPRI5) and 4.3e-5 (RK4: its error grows
/// with the step, and a short run's energy scale is small); bounds with a factor of 12–20.
const WORK_BALANCE: [(&str, f64); 2] = [("dopri5", 5e-8), ("rk4", 5e-4)];

/// How a preset is perturbed (every range inside what `Scenario::build` accepts).
#[derive(Clone, Debug)]
struct Perturbation {
    preset: usize,
    kv_factor: f64,
    f_d_n: f64,
    gamma_s_deg: f64,
    estimator_gain: f64,
    angle_error_deg: [f64; 2],
    noise_std_deg: f64,
    radius_factor: f64,
    fillet_radius_m: f64,
    duration_secs: f64,
    rk4_dt_secs: Option<f64>,
    /// The slip monitor's μ: low values stop runs with `slipping`.
    friction_coefficient: Option<f64>,
}

fn perturbation() -> impl Strategy<Value = Perturbation> {
    (
        0..presets::names().len(),
        0.5..2.0_f64,
        2.0..8.0_f64,
        0.0..180.0_f64,
        0.0005..0.002_f64,
        [-5.0..5.0_f64, -5.0..5.0_f64],
        0.0..1.0_f64,
        0.98..1.02_f64,
        0.0..0.002_f64,
        0.05..1.0_f64,
        proptest::option::of(1e-5..5e-5_f64),
        proptest::option::of(0.05..1.0_f64),
    )
        .prop_map(
            |(
                preset,
                kv_factor,
                f_d_n,
                gamma_s_deg,
                estimator_gain,
                angle_error_deg,
                noise_std_deg,
                radius_factor,
                fillet_radius_m,
                duration_secs,
                rk4_dt_secs,
                friction_coefficient,
            )| Perturbation {
                preset,
                kv_factor,
                f_d_n,
                gamma_s_deg,
                estimator_gain,
                angle_error_deg,
                noise_std_deg,
                radius_factor,
                fillet_radius_m,
                duration_secs,
                rk4_dt_secs,
                friction_coefficient,
            },
        )
}

/// The perturbed scenario, as a scenario file would give it.
fn scenario(p: &Perturbation) -> Scenario {
    let name = presets::names()[p.preset];
    let preset = presets::get(name).expect("preset");
    let mut v: Value = serde_json::from_str(&preset.to_json_pretty()).expect("JSON");
    let c = &mut v["controller"];
    c["kv"] = json!(c["kv"].as_f64().expect("kv") * p.kv_factor);
    c["f_d_n"] = json!(p.f_d_n);
    match c["law"].as_str().expect("law") {
        "shaping" => c["gamma_s_deg"] = json!(p.gamma_s_deg),
        "estimator" => c["gain"] = json!(p.estimator_gain),
        "tactile" => {
            c["sensor"]["angle_error_deg"] = json!(p.angle_error_deg);
            c["sensor"]["noise_std_deg"] = json!(p.noise_std_deg);
        }
        other => panic!("a preset with law {other}"),
    }
    let shape = &mut v["object"]["shape"];
    if let Some(r) = shape["radius_m"].as_f64() {
        shape["radius_m"] = json!(r * p.radius_factor);
    }
    if shape["type"] == "half_disk" {
        shape["fillet_radius_m"] = json!(p.fillet_radius_m);
    }
    v["duration_secs"] = json!(p.duration_secs);
    if let Some(mu) = p.friction_coefficient {
        v["friction_coefficient"] = json!(mu);
    }
    if let Some(dt) = p.rk4_dt_secs {
        v["integrator"] = json!({"method": "rk4", "dt_secs": dt});
    }
    Scenario::from_json(&v.to_string()).expect("a valid scenario file")
}

/// The columns a law leaves undefined (NaN by their documentation).
fn undefined_for_the_law(table: &ColumnTable, shaping: bool) -> Vec<bool> {
    table
        .samples()
        .iter()
        .map(|c| !shaping && c.quantity.description.contains("NaN for laws without"))
        .collect()
}

fn check(p: &Perturbation) -> Result<(), TestCaseError> {
    let sc = scenario(p);
    let shaping = matches!(sc.controller, ControllerConfig::Shaping(_));
    let mut sim = sc
        .build()
        .and_then(BuiltScenario::start)
        .map_err(|e| TestCaseError::fail(format!("{p:?} refused: {e}")))?;
    let (status, samples) = sim.run_to_end(Observables::from_view);
    let end = samples.last().map_or(0.0, |o| o.t_secs);
    match status {
        Status::Finished => prop_assert!(
            (end - sc.duration_secs).abs() < 1e-9,
            "finished, last sample at {end}"
        ),
        Status::Stopped { reason, time_secs } => prop_assert!(
            time_secs <= sc.duration_secs && end <= time_secs + 1e-12,
            "stopped by {reason:?} at {time_secs}, last sample {end}"
        ),
        Status::Running => prop_assert!(false, "still running after run_to_end"),
    }
    prop_assert!(!samples.is_empty());
    let table = ColumnTable::new([3, 3]);
    let undefined = undefined_for_the_law(&table, shaping);
    let mut row = Vec::new();
    for o in &samples {
        row.clear();
        table.sample_values(o, &mut row);
        for ((value, column), skip) in row.iter().zip(table.samples()).zip(&undefined) {
            prop_assert!(
                *skip || value.is_finite(),
                "{} = {value} at t = {}",
                column.key,
                o.t_secs
            );
        }
    }
    let checks = RunChecks::from_samples(&samples);
    let method = if p.rk4_dt_secs.is_some() {
        "rk4"
    } else {
        "dopri5"
    };
    let bounds = if shaping {
        SHAPING_BALANCE
    } else {
        WORK_BALANCE
    };
    let bound = bounds
        .iter()
        .find(|(m, _)| *m == method)
        .map(|(_, b)| *b)
        .expect("a bound per integrator");
    prop_assert!(
        checks.energy_balance_rel_err <= bound,
        "{method}: energy balance {:e} > {bound:e} ({status:?})",
        checks.energy_balance_rel_err
    );
    Ok(())
}

#[test]
fn perturbed_presets_finish_or_stop_with_an_event_without_nan_and_keep_their_energy_balance() {
    let config = Config {
        cases: CASES,
        rng_seed: RngSeed::Fixed(SEED),
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = TestRunner::new(config);
    let result = runner.run(&perturbation(), |p| check(&p));
    if let Err(e) = result {
        panic!("{e}");
    }
}
