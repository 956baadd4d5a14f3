//! Calls the forward pipeline in a loop (for profilers) and prints evaluations per second.
#![expect(
    clippy::disallowed_methods,
    clippy::disallowed_macros,
    reason = "an example times and prints at the edge of the library"
)]

use sim_core::control::ShapingController;
use sim_core::initial::make_consistent;
use sim_core::math::deg_to_rad;
use sim_core::paper;
use sim_core::pipeline::{Data, forward};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = paper::model()?;
    let mut state = paper::table_ii_state();
    make_consistent(&model, &mut state, 1e-3)?;
    state.xdot[..9].copy_from_slice(&[0.8, -1.1, 0.6, -0.4, 0.9, -0.7, 0.01, -0.02, 0.5]);
    let controller = ShapingController::constant([paper::KV; 2], paper::F_D_N, deg_to_rad(90.0));
    let mut data = Data::default();
    let n = 2_000_000;
    let start = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        state.x[0] += 1e-12 * f64::from(k % 7);
        forward(
            &model,
            &controller,
            0.0,
            &state.x,
            &state.xdot,
            &state.anchors,
            &state.memory,
            &mut data,
        )?;
        acc += data.dynamics.xddot[0];
    }
    let secs = start.elapsed().as_secs_f64();
    println!("{:.0} evaluations/s ({acc:e})", f64::from(n) / secs);
    Ok(())
}
