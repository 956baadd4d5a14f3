//! Criterion benchmarks of sim-core: one constrained-dynamics evaluation (stages 1–4) and a 5 s run of the paper's grasp at rtol 1e-8.
#![expect(clippy::expect_used, reason = "a benchmark aborts on a broken setup")]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use sim_core::control::ShapingController;
use sim_core::initial::make_consistent;
use sim_core::math::deg_to_rad;
use sim_core::paper;
use sim_core::pipeline::{Data, forward};
use sim_core::simulation::{RunOptions, Simulation};

fn shaping(gamma_s_deg: f64) -> ShapingController {
    ShapingController::constant([paper::KV; 2], paper::F_D_N, deg_to_rad(gamma_s_deg))
}

fn bench_forward(c: &mut Criterion) {
    let model = paper::model().expect("paper model");
    let mut state = paper::table_ii_state();
    make_consistent(&model, &mut state, 1e-3).expect("consistent");
    // A moving state: joint rates and object twist, as in the middle of a grasp.
    let xdot = [0.8, -1.1, 0.6, -0.4, 0.9, -0.7, 0.01, -0.02, 0.5];
    state.xdot[..9].copy_from_slice(&xdot);
    let controller = shaping(90.0);
    let mut data = Data::default();
    c.bench_function(
        "forward (kinematics, contact, A, Ȧᵀẋ, control, KKT)",
        |b| {
            b.iter(|| {
                forward(
                    &model,
                    &controller,
                    0.0,
                    black_box(&state.x),
                    black_box(&state.xdot),
                    &state.anchors,
                    &state.memory,
                    &mut data,
                )
                .expect("forward");
                black_box(data.dynamics.xddot[0])
            });
        },
    );
}

fn bench_run(c: &mut Criterion) {
    let model = Arc::new(paper::model().expect("paper model"));
    let options = RunOptions {
        duration_secs: 5.0,
        sample_interval_secs: 1e-2,
        ..RunOptions::default()
    };
    let mut group = c.benchmark_group("paper grasp 5 s, DOPRI5 rtol 1e-8");
    group.sample_size(20);
    group.bench_function("gamma_s = 90 deg", |b| {
        b.iter(|| {
            let mut sim = Simulation::new(
                model.clone(),
                Box::new(shaping(90.0)),
                paper::table_ii_state(),
                options,
            )
            .expect("start");
            let (status, _) = sim.run_to_end(|_| ());
            black_box(status)
        });
    });
    group.finish();
}

criterion_group!(benches, bench_forward, bench_run);
criterion_main!(benches);
