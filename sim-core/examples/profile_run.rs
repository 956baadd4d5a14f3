//! Runs the paper's 5 s grasp repeatedly (for profilers) and prints the mean wall time.
#![expect(
    clippy::disallowed_methods,
    clippy::disallowed_macros,
    reason = "an example times and prints at the edge of the library"
)]

use std::sync::Arc;

use sim_core::control::ShapingController;
use sim_core::math::deg_to_rad;
use sim_core::paper;
use sim_core::simulation::{RunOptions, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = Arc::new(paper::model()?);
    let options = RunOptions {
        sample_interval_secs: 1e-2,
        ..RunOptions::default()
    };
    let runs = 40;
    let start = std::time::Instant::now();
    for _ in 0..runs {
        let controller =
            ShapingController::constant([paper::KV; 2], paper::F_D_N, deg_to_rad(90.0));
        let mut sim = Simulation::new(
            model.clone(),
            Box::new(controller),
            paper::table_ii_state(),
            options,
        )?;
        sim.run_to_end(|_| ());
    }
    println!(
        "{:.2} ms per 5 s run",
        start.elapsed().as_secs_f64() * 1e3 / f64::from(runs)
    );
    Ok(())
}
