//! What the timing examples share: the paper's grasp set up to be run or timed, and the one
//! place where they read the clock and print (sim-core's clippy rules forbid both in the
//! library).
#![expect(
    clippy::disallowed_methods,
    clippy::disallowed_macros,
    reason = "the examples time and print at the edge of the library"
)]
#![allow(
    dead_code,
    reason = "each example uses a part of it (an `expect` would fail in the others)"
)]

use std::error::Error;
use std::sync::Arc;
use std::time::Instant;

use sim_core::control::ShapingController;
use sim_core::initial::make_consistent;
use sim_core::math::deg_to_rad;
use sim_core::model::Model;
use sim_core::paper;
use sim_core::pipeline::State;
use sim_core::simulation::{RunOptions, SimError, Simulation};

/// The shaping law of the paper's figures (`k_v`, `f_d` of Table II) with a constant γs.
pub fn shaping(gamma_s_deg: f64) -> ShapingController {
    ShapingController::constant([paper::KV; 2], paper::F_D_N, deg_to_rad(gamma_s_deg))
}

/// The paper's grasp (Tables I–II) with the shaping law at `gamma_s_deg`, ready to run.
///
/// # Errors
/// The simulation's refusal of the options or of the initial state.
pub fn paper_simulation(
    model: &Arc<Model>,
    gamma_s_deg: f64,
    options: RunOptions,
) -> Result<Simulation, SimError> {
    Simulation::new(
        model.clone(),
        Box::new(shaping(gamma_s_deg)),
        paper::table_ii_state(),
        options,
    )
}

/// The paper's model, its Table II pose made consistent, a non-zero velocity on every
/// coordinate and the shaping law with γs = 90°: a state in which every stage does real work.
///
/// # Errors
/// The model's or the projection's error.
pub fn moving_grasp() -> Result<(Model, State, ShapingController), Box<dyn Error>> {
    let model = paper::model()?;
    let mut state = paper::table_ii_state();
    make_consistent(&model, &mut state, 1e-3)?;
    state.xdot[..9].copy_from_slice(&[0.8, -1.1, 0.6, -0.4, 0.9, -0.7, 0.01, -0.02, 0.5]);
    Ok((model, state, shaping(90.0)))
}

/// `f()` and the wall time it took (s).
pub fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let start = Instant::now();
    let out = f();
    (out, start.elapsed().as_secs_f64())
}

/// Prints one line of results.
pub fn report(line: std::fmt::Arguments<'_>) {
    println!("{line}");
}
