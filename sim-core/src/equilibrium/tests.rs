//! Tests of the equilibrium predictor: agreement with long simulations (the paper's presets,
//! other shapes, fingers with other link counts), the equilibrium manifold of section III-A,
//! and errors instead of panics.

use super::trust_region::trust_region_step;
use super::*;
use crate::control::{ControlLaw, TactileController, TactileSensor};
use crate::geometry::{Ellipse, Shape};
use crate::initial::make_consistent;
use crate::math::{Vec2, deg_to_rad};
use crate::model::{FingerSpec, LinkSpec, ModelSpec, ObjectSpec, Stabilization};
use crate::paper;
use crate::scenario::{BuiltScenario, presets};
use crate::simulation::{RunOptions, Simulation, Status};
use crate::testing::{assert_report_holds, between_tips, half_gap_m, trapezoid_between_tips};
use std::sync::Arc;

/// Long enough for every case here to settle far below the tolerances (they settle to 1e-6
/// within 8–16 s, exponentially).
const SETTLE_SECS: f64 = 30.0;

pub(super) fn shaping(gamma_s_deg: f64) -> ShapingController {
    ShapingController::constant([paper::KV; 2], paper::F_D_N, deg_to_rad(gamma_s_deg))
}

/// Runs `law` from `initial` for [`SETTLE_SECS`]; returns the consistent initial state and the
/// last sample.
fn settle(model: &Model, law: ControlLaw, initial: &State, max_gap_m: f64) -> (State, Observables) {
    let options = RunOptions {
        duration_secs: SETTLE_SECS,
        sample_interval_secs: 0.5,
        max_initial_gap_m: max_gap_m,
        ..RunOptions::default()
    };
    let mut sim =
        Simulation::new(Arc::new(model.clone()), Box::new(law), *initial, options).expect("start");
    let start = *sim.state();
    let (status, samples) = sim.run_to_end(Observables::from_view);
    assert_eq!(status, Status::Finished);
    (start, *samples.last().expect("samples"))
}

/// The quantities that do not depend on where the grasp sits along its neutral modes, compared
/// between a prediction and a settled run: `(name, predicted, simulated, tolerance)`.
fn compare_invariants(name: &str, p: &Observables, s: &Observables) {
    let pairs = [
        ("f_c1 (N)", p.contact_force_n[0], s.contact_force_n[0], 1e-6),
        ("f_c2 (N)", p.contact_force_n[1], s.contact_force_n[1], 1e-6),
        ("f_1 (N)", p.normal_force_n[0], s.normal_force_n[0], 1e-6),
        (
            "λ_1 (N)",
            p.tangential_force_n[0],
            s.tangential_force_n[0],
            1e-6,
        ),
        ("α (rad)", p.alpha_rad, s.alpha_rad, 1e-8),
        ("φ0 (rad)", p.phi0_rad, s.phi0_rad, 1e-8),
        ("φ (rad)", p.phi_rad, s.phi_rad, 1e-8),
        (
            "φ2 − φ1 (rad)",
            p.finger_angle_diff_rad,
            s.finger_angle_diff_rad,
            1e-8,
        ),
        (
            "φ_t1 (rad)",
            p.contact_angle_rad[0],
            s.contact_angle_rad[0],
            1e-8,
        ),
        (
            "φ_t2 (rad)",
            p.contact_angle_rad[1],
            s.contact_angle_rad[1],
            1e-8,
        ),
        (
            "l (m)",
            p.interaction_length_m,
            s.interaction_length_m,
            1e-10,
        ),
        (
            "‖p_t2 − p_t1‖ (m)",
            p.tip_distance_m,
            s.tip_distance_m,
            1e-10,
        ),
        ("V (J)", p.lyapunov_v_j, s.lyapunov_v_j, 1e-12),
    ];
    for (what, predicted, simulated, tol) in pairs {
        assert!(
            (predicted - simulated).abs() <= tol,
            "{name}: {what} predicted {predicted}, simulated {simulated} (tolerance {tol:e})"
        );
    }
}

/// The statements of section III-A at the predicted state, to tight bands, and the
/// bookkeeping of the prediction.
fn check_manifold(name: &str, model: &Model, p: &EquilibriumPrediction) {
    let bands = SettleBands {
        force_n: 1e-9,
        angle_rad: 1e-9,
        length_m: 1e-11,
    };
    let report = p.report(model, bands).expect("report");
    assert_report_holds(name, &report);
    // The KKT multipliers are the forces of the constrained dynamics at rest.
    let o = p.observables(model).expect("observables");
    for (k, f) in [
        o.normal_force_n[0],
        o.normal_force_n[1],
        o.tangential_force_n[0],
        o.tangential_force_n[1],
    ]
    .iter()
    .enumerate()
    {
        assert!(
            (p.multipliers_n[k] - f).abs() < 1e-9,
            "{name}: multiplier {k}: {} vs {f}",
            p.multipliers_n[k]
        );
    }
    assert!(p.constraint_residual_m < 1e-13, "{name}: {p:?}");
    assert!(
        p.gradient_norm_n <= 1e-11 * p.controller.f_d_n,
        "{name}: {p:?}"
    );
    assert!(p.potential_j <= p.initial_energy_j, "{name}: V rose: {p:?}");
    assert!(p.min_stiffness_n_per_m > 0.0, "{name}: {p:?}");
    assert!(o.max_position_residual_m < 1e-13);
}

/// `‖W (x − x_0)‖` with the predictor's scaling.
fn scaled_distance(model: &Model, a: &[f64], b: &[f64]) -> f64 {
    let s = State::at_rest(&a[..model.n_dof()]);
    let c = shaping(90.0);
    let problem = Problem::new(model, &c, &s, &EquilibriumOptions::default());
    libm::sqrt(
        (0..model.n_dof())
            .map(|j| {
                let d = problem.weight[j] * (a[j] - b[j]);
                d * d
            })
            .sum(),
    )
}

fn preset(name: &str) -> BuiltScenario {
    presets::get(name).expect("preset").build().expect("build")
}

#[test]
fn the_papers_shaping_presets_settle_where_predicted() {
    for name in ["fig3_shaping_140", "fig7_shaping_90", "fig6_shaping_0"] {
        let built = preset(name);
        let p = built
            .predict_equilibrium(&EquilibriumOptions::default())
            .expect("prediction");
        check_manifold(name, &built.model, &p);
        // Two 3-link fingers: the whole grasp can move rigidly without changing V.
        assert_eq!(p.neutral_directions, 3, "{name}");
        let (start, settled) = settle(
            &built.model,
            built.law,
            &built.initial,
            built.options.max_initial_gap_m,
        );
        let predicted = p.observables(&built.model).expect("observables");
        compare_invariants(name, &predicted, &settled);
        for f in settled.contact_force_n {
            assert!((f - paper::F_D_N).abs() < 1e-6, "{name}: f_c = {f}");
        }
        assert!(settled.alpha_rad.abs() < 1e-6, "{name}");
        // The pose along the neutral family depends on the transient; the prediction is the
        // member nearest to the start, so no farther from it than where the run stopped.
        let mut x_settled = [0.0; MAX_DOF];
        for i in 0..2 {
            let off = built.model.joint_offset(i);
            x_settled[off..off + 3].copy_from_slice(&settled.q_rad[i][..3]);
        }
        x_settled[6..9].copy_from_slice(&settled.object_pose);
        let d_run = scaled_distance(&built.model, &x_settled, &start.x);
        let d_predicted = scaled_distance(&built.model, &p.state.x, &start.x);
        assert!(
            (d_predicted - p.distance_from_initial_m).abs() < 1e-12,
            "{name}"
        );
        assert!(
            d_predicted <= d_run + 1e-9,
            "{name}: {d_predicted} vs {d_run}"
        );
    }
}

#[test]
fn other_shapes_settle_where_predicted() {
    let half_gap = half_gap_m();
    let trapezoid = trapezoid_between_tips();
    let cases: [(&str, Shape, f64); 2] = [
        (
            "ellipse",
            Ellipse::new(half_gap, 0.012).expect("ellipse").into(),
            90.0,
        ),
        ("trapezoid", trapezoid.into(), 120.0),
    ];
    for (name, shape, gamma) in cases {
        let (model, initial) = between_tips(shape);
        let mut consistent = initial;
        make_consistent(&model, &mut consistent, 0.01).expect("consistent");
        let p = predict_equilibrium(
            &model,
            &shaping(gamma),
            &consistent,
            &EquilibriumOptions::default(),
        )
        .expect("prediction");
        check_manifold(name, &model, &p);
        let (_, settled) = settle(&model, ControlLaw::Shaping(shaping(gamma)), &initial, 0.01);
        compare_invariants(name, &p.observables(&model).expect("observables"), &settled);
    }
}

#[test]
fn a_grasp_whose_finger_passed_its_singularity_settles_where_predicted() {
    // Finger 1's middle joint passes q2 = 0 on the way (a recorded event, not a stop).
    let built = crate::scenario::Scenario::from_json(include_str!(
        "../../tests/data/ellipse_finger1_through_q2_zero.json"
    ))
    .expect("fixture")
    .build()
    .expect("build");
    let p = built
        .predict_equilibrium(&EquilibriumOptions::default())
        .expect("prediction");
    check_manifold("ellipse through q2 = 0", &built.model, &p);
    let (_, settled) = settle(
        &built.model,
        built.law,
        &built.initial,
        built.options.max_initial_gap_m,
    );
    let predicted = p.observables(&built.model).expect("observables");
    compare_invariants("ellipse through q2 = 0", &predicted, &settled);
}

/// A 4-link finger 1 (Table I's last link split in two, the extra joint straight) and a
/// 2-link finger 2 (Table I's last two links merged into one from joint 2 to the tip): the
/// same Table II fingertip positions.
pub(super) fn four_and_two_links(shape: Shape) -> (Model, State) {
    let link = |length_m: f64, mass_kg: f64, inertia_kg_m2: f64| LinkSpec {
        length_m,
        mass_kg,
        inertia_kg_m2,
        com_from_joint_m: None,
    };
    let q1: Vec<f64> = paper::TABLE_II_Q_DEG[0]
        .iter()
        .map(|q| deg_to_rad(*q))
        .collect();
    let q2: Vec<f64> = paper::TABLE_II_Q_DEG[1]
        .iter()
        .map(|q| deg_to_rad(*q))
        .collect();
    let base2 = paper::FINGER_BASES_M[1];
    let joint1 = base2 + 0.04 * Vec2::from_angle(q2[0]);
    let tip2 = paper::table_ii_tip_m(1);
    let merged = tip2 - joint1;
    let model = Model::new(ModelSpec {
        fingers: [
            FingerSpec {
                base_m: paper::FINGER_BASES_M[0],
                links: vec![
                    link(0.04, 0.045, 6e-6),
                    link(0.03, 0.03, 4e-6),
                    link(0.012, 0.009, 1.2e-6),
                    link(0.008, 0.006, 0.8e-6),
                ],
            },
            FingerSpec {
                base_m: base2,
                links: vec![link(0.04, 0.045, 6e-6), link(merged.norm(), 0.045, 6e-6)],
            },
        ],
        tip_radius_m: paper::TIP_RADIUS_M,
        object: ObjectSpec {
            mass_kg: paper::OBJECT_MASS_KG,
            inertia_kg_m2: paper::OBJECT_INERTIA_KG_M2,
            shape,
        },
        stabilization: Stabilization::default(),
    })
    .expect("model");
    let (t1, t2) = (paper::table_ii_tip_m(0), tip2);
    let centre = (t1 + t2) * 0.5;
    let x = [
        q1[0],
        q1[1],
        q1[2],
        0.0,
        q2[0],
        merged.angle() - q2[0],
        centre.x,
        centre.y,
        (t2 - t1).angle(),
    ];
    (model, State::at_rest(&x))
}

#[test]
fn fingers_with_four_and_two_links_settle_where_predicted() {
    let shape: Shape = Ellipse::new(half_gap_m(), 0.012).expect("ellipse").into();
    let (model, initial) = four_and_two_links(shape);
    let mut consistent = initial;
    make_consistent(&model, &mut consistent, 0.01).expect("consistent");
    let law = shaping(60.0);
    let p = predict_equilibrium(&model, &law, &consistent, &EquilibriumOptions::default())
        .expect("prediction");
    assert_eq!(model.n_dof(), 9);
    assert!(p.gradient_norm_n <= 1e-11 * paper::F_D_N, "{p:?}");
    assert!(p.constraint_residual_m < 1e-13, "{p:?}");
    let (_, settled) = settle(&model, ControlLaw::Shaping(law), &initial, 0.01);
    compare_invariants(
        "4 + 2 links",
        &p.observables(&model).expect("observables"),
        &settled,
    );
}

#[test]
fn a_gamma_schedule_counts_with_its_final_value() {
    let built = preset("fig3_shaping_140");
    let mut consistent = built.initial;
    make_consistent(&built.model, &mut consistent, 0.01).expect("consistent");
    let ramp = ShapingController {
        gamma_s: GammaSchedule::SmoothRamp {
            initial_rad: deg_to_rad(140.0),
            final_rad: deg_to_rad(90.0),
            start_secs: 0.5,
            duration_secs: 2.0,
        },
        ..shaping(140.0)
    };
    let options = EquilibriumOptions::default();
    let a = predict_equilibrium(&built.model, &ramp, &consistent, &options).expect("ramp");
    let b =
        predict_equilibrium(&built.model, &shaping(90.0), &consistent, &options).expect("constant");
    assert_eq!(a.controller, shaping(90.0));
    assert_eq!(a.state.x, b.state.x);
}

#[test]
fn bad_input_gives_errors_not_panics() {
    let built = preset("fig7_shaping_90");
    let mut consistent = built.initial;
    make_consistent(&built.model, &mut consistent, 0.01).expect("consistent");
    let law = shaping(90.0);
    let options = EquilibriumOptions::default();
    // Not the shaping controller.
    let tactile = BuiltScenario {
        law: ControlLaw::Tactile(TactileController {
            kv: [paper::KV; 2],
            f_d_n: paper::F_D_N,
            sensor: TactileSensor::PERFECT,
        }),
        ..built.clone()
    };
    let err = tactile.predict_equilibrium(&options).expect_err("tactile");
    assert!(matches!(err, EquilibriumError::NotShaping { .. }), "{err}");
    assert!(err.to_string().contains("tactile"), "{err}");
    let estimator = preset("fig5_estimator");
    assert!(matches!(
        estimator.predict_equilibrium(&options),
        Err(EquilibriumError::NotShaping { .. })
    ));
    // Out of iterations.
    let few = EquilibriumOptions {
        max_iterations: 1,
        ..options
    };
    let err = predict_equilibrium(&built.model, &law, &consistent, &few).expect_err("1 step");
    assert!(
        matches!(err, EquilibriumError::NotConverged { iterations: 1, .. }),
        "{err}"
    );
    // A state off its constraints (the raw Table II pose, anchors unset).
    let err = predict_equilibrium(&built.model, &law, &built.initial, &options)
        .expect_err("inconsistent");
    assert!(
        matches!(err, EquilibriumError::Inconsistent { .. }),
        "{err}"
    );
    // Non-finite state and bad parameters.
    let mut nan = consistent;
    nan.x[2] = f64::NAN;
    assert_eq!(
        predict_equilibrium(&built.model, &law, &nan, &options),
        Err(EquilibriumError::NonFinite { index: 2 })
    );
    let bad_force = ShapingController { f_d_n: -1.0, ..law };
    assert!(matches!(
        predict_equilibrium(&built.model, &bad_force, &consistent, &options),
        Err(EquilibriumError::InvalidInput {
            field: "controller.f_d_n",
            ..
        })
    ));
    let bad_tol = EquilibriumOptions {
        gradient_tolerance_rel: f64::NAN,
        ..options
    };
    assert!(matches!(
        predict_equilibrium(&built.model, &law, &consistent, &bad_tol),
        Err(EquilibriumError::InvalidInput { .. })
    ));
    // A pose far from contact.
    let mut far = built.clone();
    far.initial.x[6] += 0.05;
    assert!(matches!(
        far.predict_equilibrium(&options),
        Err(EquilibriumError::InitialState(_))
    ));
}

#[test]
fn the_exact_rolling_rows_match_finite_differences_off_the_manifold() {
    let built = preset("fig7_shaping_90");
    let mut s = built.initial;
    make_consistent(&built.model, &mut s, 0.01).expect("consistent");
    // Off the manifold: the tips 0.3 mm from the contact distance.
    s.x[6] += 3e-4;
    s.x[7] -= 2e-4;
    let c = shaping(90.0);
    let problem = Problem::new(&built.model, &c, &s, &EquilibriumOptions::default());
    let p = problem.evaluate(&s.x, [None; 2]).expect("evaluate");
    let h = 1e-7;
    for j in 0..9 {
        let (mut xp, mut xm) = (s.x, s.x);
        xp[j] += h;
        xm[j] -= h;
        let ep = problem.evaluate(&xp, p.hints).expect("plus").residual;
        let em = problem.evaluate(&xm, p.hints).expect("minus").residual;
        for row in 0..4 {
            // jac is scaled: ∂e/∂z = ∂e/∂x / w.
            let fd = (ep[row] - em[row]) / (2.0 * h) / problem.weight[j];
            assert!(
                (fd - p.jac[row][j]).abs() < 1e-6,
                "row {row} column {j}: {fd} vs {}",
                p.jac[row][j]
            );
        }
    }
}

#[test]
fn eigen_decomposition_and_trust_region_steps() {
    let mut a = [[0.0; MAX_REDUCED]; MAX_REDUCED];
    let m = 5;
    for p in 0..m {
        for q in 0..m {
            a[p][q] = 1.0 / (1.0 + (p + q) as f64) - if p == q { 0.3 } else { 0.0 };
        }
    }
    let (sigma, v) = symmetric_eigen(&a, m);
    for k in 0..m {
        for p in 0..m {
            let av: f64 = (0..m).map(|q| a[p][q] * v[q][k]).sum();
            assert!((av - sigma[k] * v[p][k]).abs() < 1e-13, "{k} {p}");
        }
    }
    // The matrix is indefinite: the step stays in the region and lowers the model.
    let g = [1.0, -0.5, 0.25, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for radius in [1e-3, 0.1, 10.0] {
        let s = trust_region_step(&a, &g, m, radius);
        assert!(norm(&s[..m]) <= radius * (1.0 + 1e-9), "{radius}");
        let model: f64 = (0..m)
            .map(|p| g[p] * s[p] + 0.5 * s[p] * (0..m).map(|q| a[p][q] * s[q]).sum::<f64>())
            .sum();
        assert!(model < 0.0, "{radius}: {model}");
    }
}
