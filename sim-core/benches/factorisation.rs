//! Criterion benchmark of the step's two small factorisations, sim-core's hand-written `LDLᵀ` (`sim_core::linalg`) against nalgebra's Cholesky on stack matrices, on the matrices of the paper's grasp: a finger's 3 × 3 mass matrix with its three right-hand sides (stage 4's finger block), and the 4 × 4 Schur complement `Aᵀ M_s⁻¹ A` with one and its relative pivot.
//!
//! Both sides start from and end in the step's arrays, as stage 4 would use them.
#![expect(clippy::expect_used, reason = "a benchmark aborts on a broken setup")]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Cholesky, Matrix3, Matrix4, Vector4};
use sim_core::control::ShapingController;
use sim_core::initial::make_consistent;
use sim_core::linalg::{ldlt_in_place, ldlt_solve};
use sim_core::math::deg_to_rad;
use sim_core::model::{MAX_LINKS, N_CONSTRAINTS};
use sim_core::paper;
use sim_core::pipeline::{Data, forward};

type Mass = [[f64; MAX_LINKS]; MAX_LINKS];

/// Finger 1's mass matrix, its three right-hand sides (free torques, the normal and the
/// tangential constraint row) and the Schur complement with its right-hand side.
struct Inputs {
    mass: Mass,
    finger_rhs: [[f64; 3]; 3],
    k: [[f64; N_CONSTRAINTS]; N_CONSTRAINTS],
    k_rhs: [f64; N_CONSTRAINTS],
}

/// The inputs at the Table II pose (consistent), moving as in the middle of a grasp.
fn setup() -> Inputs {
    let model = paper::model().expect("paper model");
    let mut state = paper::table_ii_state();
    make_consistent(&model, &mut state, 1e-3).expect("consistent");
    state.xdot[..9].copy_from_slice(&[0.8, -1.1, 0.6, -0.4, 0.9, -0.7, 0.01, -0.02, 0.5]);
    let controller = ShapingController::constant([paper::KV; 2], paper::F_D_N, deg_to_rad(90.0));
    let mut data = Data::default();
    forward(
        &model,
        &controller,
        0.0,
        &state.x,
        &state.xdot,
        &state.anchors,
        &state.memory,
        &mut data,
    )
    .expect("forward");
    let rows = &data.contact.rows;
    let finger_rhs = [
        [0.01, -0.02, 0.005],
        [rows[0][0], rows[0][1], rows[0][2]],
        [rows[2][0], rows[2][1], rows[2][2]],
    ];
    // K = Aᵀ M_s⁻¹ A, densely (M_s block diagonal: the two fingers, then the object).
    let o = model.object_offset();
    let inverse_object = model.object_inverse_mass();
    let mut k = [[0.0; N_CONSTRAINTS]; N_CONSTRAINTS];
    for i in 0..2 {
        let off = model.joint_offset(i);
        let m = Matrix3::from_fn(|a, b| data.fingers[i].mass[a][b]);
        let inverse = m.try_inverse().expect("mass matrix");
        for a in 0..N_CONSTRAINTS {
            for b in 0..N_CONSTRAINTS {
                for p in 0..3 {
                    for q in 0..3 {
                        k[a][b] += rows[a][off + p] * inverse[(p, q)] * rows[b][off + q];
                    }
                }
            }
        }
    }
    for a in 0..N_CONSTRAINTS {
        for b in 0..N_CONSTRAINTS {
            for p in 0..3 {
                k[a][b] += rows[a][o + p] * inverse_object[p] * rows[b][o + p];
            }
        }
    }
    Inputs {
        mass: data.fingers[0].mass,
        finger_rhs,
        k,
        k_rhs: [0.3, -0.1, 0.02, 0.04],
    }
}

fn hand_finger(mass: &Mass, rhs: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let mut l = [[0.0; 3]; 3];
    for a in 0..3 {
        l[a].copy_from_slice(&mass[a][..3]);
    }
    ldlt_in_place(&mut l, 3)?;
    let mut out = *rhs;
    for b in &mut out {
        ldlt_solve(&l, 3, b);
    }
    Some(out)
}

fn nalgebra_finger(mass: &Mass, rhs: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let chol = Cholesky::new(Matrix3::from_fn(|a, b| mass[a][b]))?;
    // One column per right-hand side.
    let mut out = Matrix3::from_fn(|p, c| rhs[c][p]);
    chol.solve_mut(&mut out);
    Some(core::array::from_fn(|c| {
        core::array::from_fn(|p| out[(p, c)])
    }))
}

fn hand_schur(k: &[[f64; 4]; 4], rhs: &[f64; 4]) -> Option<([f64; 4], f64)> {
    let mut l = *k;
    let pivot = ldlt_in_place(&mut l, N_CONSTRAINTS)?;
    let mut out = *rhs;
    ldlt_solve(&l, N_CONSTRAINTS, &mut out);
    Some((out, pivot))
}

fn nalgebra_schur(k: &[[f64; 4]; 4], rhs: &[f64; 4]) -> Option<([f64; 4], f64)> {
    let m = Matrix4::from_fn(|a, b| k[a][b]);
    let max_diag = m.diagonal().max();
    let chol = Cholesky::new(m)?;
    // The LDLᵀ pivots are the squares of L's diagonal.
    let min_pivot = chol.l_dirty().diagonal().map(|d| d * d).min();
    let mut out = Vector4::from(*rhs);
    chol.solve_mut(&mut out);
    Some((out.into(), min_pivot / max_diag))
}

fn bench_factorisations(c: &mut Criterion) {
    let Inputs {
        mass,
        finger_rhs,
        k,
        k_rhs,
    } = setup();
    // Same answers (to round-off) before timing them.
    let (a, b) = (
        hand_finger(&mass, &finger_rhs).expect("spd"),
        nalgebra_finger(&mass, &finger_rhs).expect("spd"),
    );
    for (ra, rb) in a.iter().zip(&b) {
        for (x, y) in ra.iter().zip(rb) {
            assert!((x - y).abs() <= 1e-12 * x.abs().max(1e-300), "{x} vs {y}");
        }
    }
    let (a, b) = (
        hand_schur(&k, &k_rhs).expect("spd"),
        nalgebra_schur(&k, &k_rhs).expect("spd"),
    );
    for (x, y) in a.0.iter().zip(&b.0) {
        assert!((x - y).abs() <= 1e-9 * x.abs(), "{x} vs {y}");
    }
    assert!((a.1 - b.1).abs() <= 1e-9 * a.1, "{} vs {}", a.1, b.1);

    let mut group = c.benchmark_group("finger 3×3: factor, 3 solves");
    group.bench_function("hand-written LDLᵀ", |bench| {
        bench.iter(|| hand_finger(black_box(&mass), black_box(&finger_rhs)));
    });
    group.bench_function("nalgebra Cholesky", |bench| {
        bench.iter(|| nalgebra_finger(black_box(&mass), black_box(&finger_rhs)));
    });
    group.finish();
    let mut group = c.benchmark_group("Schur 4×4: factor, pivot, 1 solve");
    group.bench_function("hand-written LDLᵀ", |bench| {
        bench.iter(|| hand_schur(black_box(&k), black_box(&k_rhs)));
    });
    group.bench_function("nalgebra Cholesky", |bench| {
        bench.iter(|| nalgebra_schur(black_box(&k), black_box(&k_rhs)));
    });
    group.finish();
}

criterion_group!(benches, bench_factorisations);
criterion_main!(benches);
