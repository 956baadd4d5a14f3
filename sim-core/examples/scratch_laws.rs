#![allow(clippy::disallowed_macros, missing_docs)]
use sim_core::control::{Controller, EstimatorController, TactileController, TactileSensor};
use sim_core::math::{deg_to_rad, rad_to_deg};
use sim_core::paper;
use sim_core::simulation::{RunOptions, Simulation};
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = Arc::new(paper::model()?);
    let laws: Vec<(&str, Box<dyn Controller + Send>)> = vec![
        (
            "[23]",
            Box::new(EstimatorController {
                kv: [paper::KV; 2],
                f_d_n: 4.0,
                gain: [paper::ESTIMATOR_GAIN; 2],
            }),
        ),
        (
            "[24] perfect",
            Box::new(TactileController {
                kv: [paper::KV; 2],
                f_d_n: 4.0,
                sensor: TactileSensor::PERFECT,
            }),
        ),
        (
            "[24] +5/-5",
            Box::new(TactileController {
                kv: [paper::KV; 2],
                f_d_n: 4.0,
                sensor: TactileSensor {
                    angle_error_rad: [deg_to_rad(5.0), deg_to_rad(-5.0)],
                    ..TactileSensor::PERFECT
                },
            }),
        ),
        (
            "[24] +1/-1",
            Box::new(TactileController {
                kv: [paper::KV; 2],
                f_d_n: 4.0,
                sensor: TactileSensor {
                    angle_error_rad: [deg_to_rad(1.0), deg_to_rad(-1.0)],
                    ..TactileSensor::PERFECT
                },
            }),
        ),
        (
            "[24] +1/+1",
            Box::new(TactileController {
                kv: [paper::KV; 2],
                f_d_n: 4.0,
                sensor: TactileSensor {
                    angle_error_rad: [deg_to_rad(1.0), deg_to_rad(1.0)],
                    ..TactileSensor::PERFECT
                },
            }),
        ),
    ];
    for (name, law) in laws {
        let mut sim = Simulation::new(
            model.clone(),
            law,
            paper::table_ii_state(),
            RunOptions {
                duration_secs: 10.0,
                ..RunOptions::default()
            },
        )?;
        let mut last_print = -1.0;
        let (status, _) = sim.run_to_end(|v| {
            if v.state.t_secs - last_print >= 1.0 {
                last_print = v.state.t_secs;
                let f = v.data.dynamics.multipliers_n;
                print!(
                    " t={:.0}: fc=({:.3},{:.3}) xo=({:.4},{:.4},{:.1}°);",
                    v.state.t_secs,
                    libm::hypot(f[0], f[2]),
                    libm::hypot(f[1], f[3]),
                    v.state.x[6],
                    v.state.x[7],
                    rad_to_deg(v.state.x[8])
                );
            }
        });
        println!("\n{name}: {status:?}");
    }
    Ok(())
}
