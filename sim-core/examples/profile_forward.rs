//! Calls the forward pipeline in a loop (for profilers) and prints evaluations per second.

mod common;

use sim_core::pipeline::{Data, forward};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (model, mut state, controller) = common::moving_grasp()?;
    let mut data = Data::default();
    let n = 2_000_000;
    let mut acc = 0.0;
    let (result, secs) = common::timed(|| {
        (0..n).try_for_each(|k| {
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
            Ok::<_, sim_core::dynamics::DynamicsError>(())
        })
    });
    result?;
    common::report(format_args!(
        "{:.0} evaluations/s ({acc:e})",
        f64::from(n) / secs
    ));
    Ok(())
}
