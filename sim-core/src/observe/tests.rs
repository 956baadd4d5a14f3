use super::*;
use crate::control::EquilibriumTheory;
use crate::control::{
    ControlLaw, EstimatorController, ShapingController, TactileController, TactileSensor,
};
use crate::health::Event;
use crate::math::{deg_to_rad, rad_to_deg};
use crate::paper;
use crate::simulation::{RunOptions, Simulation, Status};
use std::sync::Arc;

fn run(law: ControlLaw, duration_secs: f64) -> (Status, Vec<Observables>) {
    let model = Arc::new(paper::model().expect("paper model"));
    let options = RunOptions {
        duration_secs,
        sample_interval_secs: 1e-2,
        ..RunOptions::default()
    };
    let mut sim =
        Simulation::new(model, Box::new(law), paper::table_ii_state(), options).expect("start");
    sim.run_to_end(Observables::from_view)
}

fn shaping(gamma_s_deg: f64) -> ControlLaw {
    ControlLaw::Shaping(ShapingController::constant(
        [paper::KV; 2],
        paper::F_D_N,
        deg_to_rad(gamma_s_deg),
    ))
}

#[test]
fn shaping_settles_on_the_equilibrium_manifold_for_the_papers_three_shapings() {
    for gamma in [140.0, 90.0, 0.0] {
        let (status, samples) = run(shaping(gamma), 8.0);
        assert_eq!(status, Status::Finished, "γs = {gamma}°");
        let report = EquilibriumReport::new(
            EquilibriumTheory::Shaping {
                f_d_n: paper::F_D_N,
            },
            paper::TIP_RADIUS_M,
            &samples,
            SettleBands {
                force_n: 1e-6,
                angle_rad: 1e-6,
                length_m: 1e-9,
            },
        );
        crate::testing::assert_report_holds(&format!("γs = {gamma}°"), &report);
    }
}

#[test]
fn the_papers_phi0_for_gamma_s_0_and_90_degrees() {
    // Section IV: φ0 = −14.19° for γs = 0° and −1.25° for γs = 90° (printed to 0.01°).
    for (gamma, printed_deg) in [(0.0, -14.19), (90.0, -1.25)] {
        let (_, samples) = run(shaping(gamma), 8.0);
        let phi0_deg = rad_to_deg(samples.last().expect("samples").phi0_rad);
        assert!(
            (phi0_deg - printed_deg).abs() < 0.01,
            "γs = {gamma}°: φ0 = {phi0_deg}°"
        );
    }
}

#[test]
fn the_estimator_law_settles_at_the_papers_7_78_newtons() {
    let law = ControlLaw::Estimator(EstimatorController {
        kv: [paper::KV; 2],
        f_d_n: paper::F_D_N,
        gain: [paper::ESTIMATOR_GAIN; 2],
    });
    let (status, samples) = run(law, 10.0);
    assert_eq!(status, Status::Finished);
    let last = samples.last().expect("samples");
    for f in last.contact_force_n {
        assert!((f - 7.78).abs() < 0.01, "f_c = {f} N");
    }
    // And it is the value its theory predicts: f_d/(2r)(l + 2r cos φ0).
    let report = EquilibriumReport::new(
        EquilibriumTheory::Estimator {
            f_d_n: paper::F_D_N,
        },
        paper::TIP_RADIUS_M,
        &samples,
        SettleBands::default(),
    );
    assert!(report.all_hold(), "{report:#?}");
    let checks = RunChecks::from_samples(&samples);
    assert!(checks.energy_balance_rel_err < 1e-6, "{checks:?}");
    assert!(checks.max_position_residual_m < 1e-8, "{checks:?}");
}

#[test]
fn the_tactile_law_is_stable_with_a_perfect_sensor_and_unstable_with_5_and_1_degree_errors() {
    let tactile = |e1: f64, e2: f64| {
        ControlLaw::Tactile(TactileController {
            kv: [paper::KV; 2],
            f_d_n: paper::F_D_N,
            sensor: TactileSensor {
                angle_error_rad: [deg_to_rad(e1), deg_to_rad(e2)],
                ..TactileSensor::PERFECT
            },
        })
    };
    let (status, samples) = run(tactile(0.0, 0.0), 8.0);
    assert_eq!(status, Status::Finished);
    let report = EquilibriumReport::new(
        EquilibriumTheory::ForceAlongInteractionLine {
            f_d_n: paper::F_D_N,
        },
        paper::TIP_RADIUS_M,
        &samples,
        SettleBands::default(),
    );
    assert!(report.all_hold(), "{report:#?}");
    // With the paper's +5°/−5° error the object is carried away until a contact reaches the
    // side of a fingertip; with 1° it drifts too, more slowly.
    for (error, latest_secs) in [(5.0, 3.0), (1.0, 12.0)] {
        let (status, samples) = run(tactile(error, -error), 15.0);
        let Status::Stopped {
            reason: Event::ContactOffFingertip { .. },
            time_secs,
        } = status
        else {
            panic!("±{error}°: expected the contact to leave the fingertip, got {status:?}");
        };
        assert!(
            time_secs < latest_secs,
            "±{error}°: stopped only at {time_secs} s"
        );
        // Not a settled grasp at any time: the object keeps moving.
        let speed = samples
            .iter()
            .rev()
            .take(10)
            .map(|o| libm::hypot(o.object_velocity[0], o.object_velocity[1]));
        assert!(
            speed.fold(0.0, f64::max) > 1e-4,
            "±{error}°: the object came to rest"
        );
    }
}

/// An object of `shape` between the Table II fingertips, centred between them.
fn run_shape(
    shape: crate::geometry::Shape,
    gamma_s_deg: f64,
    duration_secs: f64,
) -> (Status, Vec<Observables>) {
    let (model, initial) = crate::testing::between_tips(shape);
    let model = Arc::new(model);
    let options = RunOptions {
        duration_secs,
        sample_interval_secs: 1e-2,
        max_initial_gap_m: 0.01,
        ..RunOptions::default()
    };
    let mut sim =
        Simulation::new(model, Box::new(shaping(gamma_s_deg)), initial, options).expect("start");
    sim.run_to_end(Observables::from_view)
}

#[test]
fn shaping_settles_on_the_equilibrium_manifold_for_other_shapes_and_poses() {
    use crate::geometry::{Ellipse, Superellipse};
    let half_gap = crate::testing::half_gap_m();
    let trapezoid = crate::testing::trapezoid_between_tips();
    // (name, shape, γs in degrees, seconds to settle to the tight bands below)
    let shapes: [(&str, crate::geometry::Shape, f64, f64); 3] = [
        (
            "ellipse",
            Ellipse::new(half_gap, 0.012).expect("ellipse").into(),
            90.0,
            8.0,
        ),
        ("trapezoid", trapezoid.into(), 120.0, 8.0),
        (
            "superellipse",
            Superellipse::new(half_gap, 0.011, 4.0)
                .expect("superellipse")
                .into(),
            60.0,
            16.0,
        ),
    ];
    for (name, shape, gamma, duration) in shapes {
        let (status, samples) = run_shape(shape, gamma, duration);
        assert_eq!(status, Status::Finished, "{name}");
        let report = EquilibriumReport::new(
            EquilibriumTheory::Shaping {
                f_d_n: paper::F_D_N,
            },
            paper::TIP_RADIUS_M,
            &samples,
            SettleBands {
                force_n: 1e-6,
                angle_rad: 1e-6,
                length_m: 1e-9,
            },
        );
        crate::testing::assert_report_holds(name, &report);
        let v0 = samples[0].lyapunov_v_j;
        for o in &samples {
            let balance = (o.lyapunov_v_j + o.dissipated_j - v0) / v0;
            assert!(
                balance.abs() < 1e-7,
                "{name}: V + ∫W − V(0) = {balance:e} V(0) at t = {}",
                o.t_secs
            );
        }
    }
}
