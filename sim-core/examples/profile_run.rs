//! Runs the paper's 5 s grasp repeatedly (for profilers) and prints the mean wall time.

mod common;

use std::sync::Arc;

use sim_core::paper;
use sim_core::simulation::RunOptions;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = Arc::new(paper::model()?);
    let options = RunOptions {
        sample_interval_secs: 1e-2,
        ..RunOptions::default()
    };
    let runs = 40;
    let (result, secs) = common::timed(|| {
        (0..runs).try_for_each(|_| {
            let mut sim = common::paper_simulation(&model, 90.0, options)?;
            sim.run_to_end(|_| ());
            Ok::<_, sim_core::simulation::SimError>(())
        })
    });
    result?;
    common::report(format_args!(
        "{:.2} ms per 5 s run",
        secs * 1e3 / f64::from(runs)
    ));
    Ok(())
}
