use super::*;
use crate::control::ShapingController;
use crate::initial::InitialStateError;
use crate::integrate::Dopri5Options;
use crate::math::PI;
use crate::math::deg_to_rad;
use crate::testing::{circle_between_tips, paper_model};

struct Audit {
    t: f64,
    v_j: f64,
    dissipated_j: f64,
    kinetic_j: f64,
    work_j: f64,
    max_residual_m: f64,
    forces: [f64; 4],
}

fn audit(v: &SampleView<'_>) -> Audit {
    let kinetic_j = v.kinetic_energy_j();
    Audit {
        t: v.state.t_secs,
        v_j: v.lyapunov_v_j().unwrap_or(f64::NAN),
        dissipated_j: v.state.dissipated_j,
        kinetic_j,
        work_j: v.state.actuator_work_j,
        max_residual_m: v
            .data
            .contact
            .position_residual_m
            .iter()
            .fold(0.0, |m, r| m.max(r.abs())),
        forces: v.data.dynamics.multipliers_n,
    }
}

fn shaping(gamma_s_deg: f64) -> Box<dyn Controller + Send> {
    Box::new(ShapingController::constant(
        [0.006; 2],
        4.0,
        deg_to_rad(gamma_s_deg),
    ))
}

fn tight(duration_secs: f64) -> RunOptions {
    RunOptions {
        duration_secs,
        sample_interval_secs: 1e-2,
        integrator: IntegratorSpec::Dopri5(Dopri5Options {
            rtol: 1e-10,
            atol: 1e-12,
            ..Dopri5Options::default()
        }),
        ..RunOptions::default()
    }
}

#[test]
fn shaping_grasp_of_a_circle_keeps_constraints_and_the_lyapunov_balance() {
    let (shape, pose) = circle_between_tips();
    let model = Arc::new(paper_model(shape));
    let mut x = [0.0; 9];
    for (k, q) in crate::testing::TABLE_II_Q_DEG.iter().enumerate() {
        x[k] = deg_to_rad(*q);
    }
    x[6..9].copy_from_slice(&pose);
    let mut sim =
        Simulation::new(model, shaping(90.0), State::at_rest(&x), tight(5.0)).expect("start");
    let (status, samples) = sim.run_to_end(audit);
    assert_eq!(status, Status::Finished, "{status:?}");
    assert_eq!(samples.len(), 501);
    let v0 = samples[0].v_j;
    let mut v_prev = v0;
    for s in &samples {
        assert!(
            s.max_residual_m < 1e-9,
            "t = {}: residual {}",
            s.t,
            s.max_residual_m
        );
        let balance = (s.v_j + s.dissipated_j - v0) / v0;
        assert!(
            balance.abs() < 1e-8,
            "t = {}: V + ∫W − V(0) = {balance:e} V(0)",
            s.t
        );
        assert!(s.v_j <= v_prev + 1e-8 * v0, "V increased at t = {}", s.t);
        let work = (s.kinetic_j - samples[0].kinetic_j - s.work_j) / v0;
        assert!(
            work.abs() < 1e-8,
            "t = {}: T − T(0) − ∫uᵀq̇ = {work:e} V(0)",
            s.t
        );
        v_prev = s.v_j;
    }
    let last = samples.last().expect("samples");
    // At equilibrium the contact force magnitudes equal f_d (section III-A).
    for i in 0..2 {
        let f_c = libm::hypot(last.forces[i], last.forces[2 + i]);
        assert!((f_c - 4.0).abs() < 1e-6, "finger {}: f_c = {f_c}", i + 1);
    }
}

fn paper_run(
    controller: Box<dyn Controller + Send>,
    initial: &State,
    options: RunOptions,
) -> (Simulation, Status, Vec<Audit>) {
    let model = Arc::new(crate::paper::model().expect("paper model"));
    let mut sim = Simulation::new(model, controller, *initial, options).expect("start");
    let (status, samples) = sim.run_to_end(audit);
    (sim, status, samples)
}

#[test]
fn paper_grasp_keeps_constraints_below_a_nanometre_and_the_lyapunov_balance() {
    let (_, status, samples) =
        paper_run(shaping(90.0), &crate::paper::table_ii_state(), tight(5.0));
    assert_eq!(status, Status::Finished);
    let v0 = samples[0].v_j;
    let mut v_prev = v0;
    for s in &samples {
        assert!(
            s.max_residual_m < 1e-9,
            "t = {}: residual {:e} m",
            s.t,
            s.max_residual_m
        );
        let balance = (s.v_j + s.dissipated_j - v0) / v0;
        assert!(
            balance.abs() < 1e-8,
            "t = {}: V + ∫W − V(0) = {balance:e} V(0)",
            s.t
        );
        assert!(s.v_j <= v_prev + 1e-8 * v0, "V increased at t = {}", s.t);
        v_prev = s.v_j;
    }
    // The grasp did something: V fell by more than 10 %.
    assert!(samples.last().expect("samples").v_j < 0.9 * v0);
}

#[test]
fn contacts_roll_without_slipping() {
    // Arc length travelled on the object equals arc length travelled on the fingertip.
    let model = Arc::new(crate::paper::model().expect("paper model"));
    let perimeter = crate::geometry::ConvexShape::perimeter_m(model.shape());
    let mut sim = Simulation::new(
        model.clone(),
        shaping(0.0),
        crate::paper::table_ii_state(),
        RunOptions {
            sample_interval_secs: 1e-4,
            ..tight(2.0)
        },
    )
    .expect("start");
    let (status, contacts) = sim.run_to_end(|v| {
        [0, 1].map(|i| {
            (
                v.data.contact.frames[i].arc_length_m,
                v.data.contact.frames[i].phi_t_rad,
            )
        })
    });
    assert_eq!(status, Status::Finished);
    for i in 0..2 {
        let (mut on_object, mut on_tip) = (0.0, 0.0);
        for w in contacts.windows(2) {
            let ds = w[1][i].0 - w[0][i].0;
            on_object += (ds - perimeter * libm::round(ds / perimeter)).abs();
            on_tip += 0.01 * crate::math::wrap_angle(w[1][i].1 - w[0][i].1).abs();
        }
        assert!(
            on_object > 1e-3,
            "finger {}: the contact hardly moved ({on_object} m)",
            i + 1
        );
        let rel = (on_object - on_tip).abs() / on_object;
        assert!(
            rel < 1e-6,
            "finger {}: object {on_object} m vs fingertip {on_tip} m",
            i + 1
        );
    }
}

/// The shaping controller with a desired force that falls through zero at 0.1 s.
struct Releasing(ShapingController);

impl Controller for Releasing {
    fn control(
        &self,
        inputs: &crate::control::ControlInputs<'_>,
        out: &mut crate::control::ControlOutput,
    ) {
        let f_d_n = 4.0 * (1.0 - 10.0 * inputs.joints.t_secs);
        ShapingController { f_d_n, ..self.0 }.control(inputs, out);
    }
    fn potential_j(&self, _inputs: &crate::control::ControlInputs<'_>) -> Option<f64> {
        None
    }
    fn desired_force_n(&self) -> f64 {
        self.0.f_d_n
    }
    fn gamma_s_rad(&self, t_secs: f64) -> Option<f64> {
        self.0.gamma_s_rad(t_secs)
    }
}

#[test]
fn a_released_grasp_stops_when_a_normal_force_reaches_zero() {
    let controller = Releasing(ShapingController::constant(
        [0.006; 2],
        4.0,
        deg_to_rad(90.0),
    ));
    let (sim, status, _) = paper_run(
        Box::new(controller),
        &crate::paper::table_ii_state(),
        tight(1.0),
    );
    let Status::Stopped {
        reason: Event::ContactLost { finger },
        time_secs,
    } = status
    else {
        panic!("expected contact_lost, got {status:?}");
    };
    assert!(time_secs > 0.0 && time_secs < 0.2, "{time_secs}");
    let f = sim.data().dynamics.multipliers_n[finger - 1];
    assert!(f.abs() < 1e-6, "f_{finger} = {f} N at the located event");
    assert_eq!(sim.state().t_secs, time_secs);
}

#[test]
fn a_contact_that_reaches_the_sharp_corner_stops_the_run_there() {
    let mut initial = crate::paper::table_ii_state();
    initial.x[7] -= 0.013;
    let options = RunOptions {
        max_initial_gap_m: 0.02,
        ..tight(1.0)
    };
    let (sim, status, _) = paper_run(shaping(-60.0), &initial, options);
    let Status::Stopped {
        reason: Event::LeftSmoothRegion { finger: 2, .. },
        time_secs,
    } = status
    else {
        panic!("expected left_smooth_region on finger 2, got {status:?}");
    };
    assert!(time_secs > 0.0);
    // At the located time the tip centre sits on the normal line through the corner.
    let s = sim.state();
    let tip = sim.data().fingers[1].tip_m();
    let local = (tip - crate::math::Vec2::new(s.x[6], s.x[7])).rotated(-s.x[8]);
    let radius = crate::paper::half_disk_radius_m();
    assert!(
        (local.y.abs() - radius).abs() < 1e-7,
        "tip at y = {} in the object frame",
        local.y
    );
}

#[test]
fn a_contact_that_reaches_the_side_of_the_fingertip_stops_the_run() {
    let mut initial = crate::paper::table_ii_state();
    initial.x[7] -= 0.013;
    let options = RunOptions {
        max_initial_gap_m: 0.02,
        ..tight(1.0)
    };
    let (sim, status, _) = paper_run(shaping(-30.0), &initial, options);
    let Status::Stopped {
        reason: Event::ContactOffFingertip { finger: 2 },
        ..
    } = status
    else {
        panic!("expected contact_off_fingertip on finger 2, got {status:?}");
    };
    let phi_t = sim.data().contact.frames[1].phi_t_rad;
    assert!((phi_t.abs() - 0.5 * PI).abs() < 1e-6, "φ_t2 = {phi_t} rad");
}

#[test]
fn a_pose_far_from_contact_is_refused_naming_the_finger() {
    let mut initial = crate::paper::table_ii_state();
    initial.x[6] += 0.004;
    let model = Arc::new(crate::paper::model().expect("paper model"));
    let err =
        Simulation::new(model, shaping(90.0), initial, RunOptions::default()).expect_err("far");
    let SimError::InitialState(InitialStateError::FarFromContact { finger, gap_m, .. }) = err
    else {
        panic!("{err}");
    };
    // Moving the object 4 mm toward finger 2 lifts it 4 mm off finger 1 (finger 1 is checked
    // first; finger 2 would report the penetration).
    assert_eq!(finger, 1);
    assert!((gap_m - 0.004).abs() < 2e-4, "{gap_m}");
    assert!(err.to_string().starts_with("finger 1:"), "{err}");
}

#[test]
fn bad_options_are_refused_naming_the_field() {
    let model = Arc::new(crate::paper::model().expect("paper model"));
    let cases: [(RunOptions, &str); 4] = [
        (
            RunOptions {
                duration_secs: -1.0,
                ..RunOptions::default()
            },
            "duration_secs",
        ),
        (
            RunOptions {
                sample_interval_secs: f64::NAN,
                ..RunOptions::default()
            },
            "sample_interval_secs",
        ),
        (
            RunOptions {
                friction_coefficient: Some(0.0),
                ..RunOptions::default()
            },
            "friction_coefficient",
        ),
        (
            RunOptions {
                integrator: IntegratorSpec::Rk4 { dt_secs: 0.0 },
                ..RunOptions::default()
            },
            "integrator.dt_secs",
        ),
    ];
    for (options, field) in cases {
        let err = Simulation::new(
            model.clone(),
            shaping(0.0),
            crate::paper::table_ii_state(),
            options,
        )
        .expect_err(field);
        assert!(err.to_string().starts_with(field), "{err}");
    }
}

#[test]
fn rk4_and_dopri5_agree_on_the_paper_grasp() {
    let run = |integrator| {
        let (sim, status, _) = paper_run(
            shaping(90.0),
            &crate::paper::table_ii_state(),
            RunOptions {
                integrator,
                ..tight(0.5)
            },
        );
        assert_eq!(status, Status::Finished);
        sim.state().x
    };
    let a = run(IntegratorSpec::Rk4 { dt_secs: 2e-5 });
    let b = run(IntegratorSpec::Dopri5(Dopri5Options {
        rtol: 1e-10,
        atol: 1e-12,
        ..Dopri5Options::default()
    }));
    for j in 0..9 {
        assert!((a[j] - b[j]).abs() < 1e-8, "x[{j}]: {} vs {}", a[j], b[j]);
    }
}

/// The trajectory hash of 1 s of the paper's grasp (γs = 90°, DOPRI5 rtol 1e-8, samples
/// every 10 ms). Native and wasm32 builds must give these bits; after an intended change of
/// the numerics, update it from the failure message.
const PAPER_TRAJECTORY_HASH: u64 = 0x6a42_0616_0116_848c;

pub(crate) fn paper_trajectory_hash() -> u64 {
    let options = RunOptions {
        duration_secs: 1.0,
        sample_interval_secs: 1e-2,
        ..RunOptions::default()
    };
    let (_, status, _) = paper_run(shaping(90.0), &crate::paper::table_ii_state(), options);
    assert_eq!(status, Status::Finished);
    let model = Arc::new(crate::paper::model().expect("paper model"));
    let mut sim = Simulation::new(
        model,
        shaping(90.0),
        crate::paper::table_ii_state(),
        options,
    )
    .expect("start");
    let mut hash = crate::hash::TrajectoryHash::new();
    let status = sim.advance(1.0, &mut |v| hash.add_sample(v));
    assert_eq!(status, Status::Finished);
    hash.finish()
}

#[test]
fn the_spans_of_advance_do_not_change_the_bits() {
    let options = RunOptions {
        duration_secs: 1.0,
        ..RunOptions::default()
    };
    let model = Arc::new(crate::paper::model().expect("paper model"));
    let start = || {
        Simulation::new(
            Arc::clone(&model),
            shaping(90.0),
            crate::paper::table_ii_state(),
            options,
        )
        .expect("start")
    };
    let mut whole = start();
    let mut whole_hash = crate::hash::TrajectoryHash::new();
    whole.advance(1.0, &mut |v| whole_hash.add_sample(v));
    for spans in [vec![1.0 / 60.0], vec![0.013, 0.21, 0.0007, 0.37]] {
        let mut framed = start();
        let mut hash = crate::hash::TrajectoryHash::new();
        let mut k = 0;
        while framed.status() == Status::Running {
            let until = framed.state().t_secs + spans[k % spans.len()];
            framed.advance(until, &mut |v| hash.add_sample(v));
            assert!(
                framed.state().t_secs >= until.min(1.0),
                "stopped short of {until}"
            );
            k += 1;
        }
        assert!(k > 4, "{k} calls");
        assert_eq!(hash.finish(), whole_hash.finish(), "spans {spans:?}");
        assert_eq!(
            framed.state().x,
            whole.state().x,
            "final state, spans {spans:?}"
        );
    }
}

#[test]
fn the_paper_trajectory_hash_is_stable() {
    let first = paper_trajectory_hash();
    assert_eq!(first, paper_trajectory_hash(), "two runs differ");
    assert_eq!(
        first, PAPER_TRAJECTORY_HASH,
        "trajectory hash {first:#018x}"
    );
}
