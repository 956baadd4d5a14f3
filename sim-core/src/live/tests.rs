//! Tests of the live run: parameter changes mid-run, and an uninterrupted live run against the
//! batch run of the same scenario (samples, hash, checks), however it is advanced.

use super::*;
use crate::control::GammaSchedule;
use crate::math::{PI, deg_to_rad, wrap_angle};
use crate::scenario::{PerFinger, presets};

fn preset(name: &str, duration_secs: f64) -> LiveSimulation {
    let mut sc = presets::get(name).expect("preset");
    sc.duration_secs = duration_secs;
    sc.sample_interval_secs = 0.01;
    LiveSimulation::start(sc.build().expect("build")).expect("start")
}

fn eq27_error(o: &Observables) -> f64 {
    wrap_angle(o.finger_angle_diff_rad - (o.phi0_rad + o.gamma_s_rad))
}

#[test]
fn after_a_gamma_change_mid_run_the_grasp_settles_on_eq_27_with_the_new_gamma() {
    let mut live = preset("fig7_shaping_90", 12.0);
    live.advance(1.0);
    let change = ParameterChange {
        gamma_s_deg: Some(45.0),
        ..ParameterChange::default()
    };
    // Whole integrator steps: the change lands at the end of the step past 1 s.
    let t0 = live.state().t_secs;
    assert!((1.0..1.01).contains(&t0), "t = {t0}");
    let p = live.apply(&change).expect("apply");
    assert_eq!(p.gamma_s_deg, Some(90.0));
    assert_eq!(p.gamma_s_target_deg, Some(45.0));
    assert_eq!(
        p.gamma_s_settles_at_secs,
        Some(t0 + DEFAULT_GAMMA_RAMP_SECS)
    );
    // On the way γs follows the smooth (cosine) ramp from 90° to 45°.
    live.advance(t0 + 0.5 * DEFAULT_GAMMA_RAMP_SECS);
    let mid = live.observables();
    let s = (mid.t_secs - t0) / DEFAULT_GAMMA_RAMP_SECS;
    assert!((0.5..0.6).contains(&s), "s = {s}");
    let expected = deg_to_rad(90.0 - 45.0 * 0.5 * (1.0 - libm::cos(PI * s)));
    assert!(
        (mid.gamma_s_rad - expected).abs() < 1e-12,
        "γs = {} vs {expected}",
        mid.gamma_s_rad
    );
    let status = live.advance(12.0);
    assert_eq!(status, Status::Finished);
    let end = live.observables();
    assert!((end.gamma_s_rad - 0.25 * PI).abs() < 1e-15);
    let err = eq27_error(&end);
    assert!(err.abs() < 1e-6, "φ2 − φ1 − (φ0 + γs) = {err:e} rad");
    assert!(
        (end.phi_rad - end.phi0_rad).abs() < 1e-6,
        "φ = {} vs φ0 = {}",
        end.phi_rad,
        end.phi0_rad
    );
}

#[test]
fn a_bad_change_is_refused_with_the_field_named_and_nothing_changes() {
    let mut live = preset("fig7_shaping_90", 1.0);
    live.advance(0.1);
    let before = *live.law();
    let cases = [
        (
            ParameterChange {
                gamma_s_deg: Some(f64::NAN),
                ..ParameterChange::default()
            },
            "gamma_s_deg: must be finite, got NaN",
        ),
        (
            ParameterChange {
                gamma_s_deg: Some(10.0),
                gamma_s_rad: Some(0.1),
                ..ParameterChange::default()
            },
            "gamma_s_rad: give gamma_s_deg or gamma_s_rad, not both",
        ),
        (
            ParameterChange {
                gamma_s_deg: Some(10.0),
                f_d_n: Some(-1.0),
                ..ParameterChange::default()
            },
            "f_d_n: must be > 0, got -1",
        ),
        (
            ParameterChange {
                kv: Some(PerFinger::Each([0.006, f64::INFINITY])),
                ..ParameterChange::default()
            },
            "kv[1]: must be finite, got inf",
        ),
        (
            ParameterChange {
                gamma_s_ramp_secs: Some(1.0),
                ..ParameterChange::default()
            },
            "gamma_s_ramp_secs: only with a new γs (gamma_s_deg or gamma_s_rad)",
        ),
        (
            ParameterChange {
                sensor_error_deg: Some([1.0, 1.0]),
                ..ParameterChange::default()
            },
            "sensor_error_deg: the shaping law has no tactile sensor",
        ),
    ];
    for (change, message) in cases {
        let e = live.apply(&change).expect_err("refused");
        assert_eq!(e.to_string(), message);
        assert_eq!(*live.law(), before);
    }
    assert_eq!(
        live.apply(&ParameterChange::default())
            .expect_err("empty")
            .field,
        "."
    );
    let mut tactile = preset("fig4_tactile", 1.0);
    let e = tactile
        .apply(&ParameterChange {
            gamma_s_deg: Some(45.0),
            ..ParameterChange::default()
        })
        .expect_err("no γs");
    assert_eq!(
        e.to_string(),
        "gamma_s_deg: the tactile law has no finger shaping γs"
    );
    let p = tactile
        .apply(&ParameterChange {
            sensor_error_deg: Some([1.0, -1.0]),
            f_d_n: Some(3.0),
            ..ParameterChange::default()
        })
        .expect("tactile change");
    assert_eq!(p.f_d_n, 3.0);
    assert_eq!(p.sensor_error_deg, Some([1.0, -1.0]));
}

#[test]
fn a_change_keeps_the_state_and_the_estimators_memory() {
    let mut live = preset("fig5_estimator", 2.0);
    live.advance(0.5);
    let before = *live.state();
    live.apply(&ParameterChange {
        kv: Some(PerFinger::Both(0.01)),
        ..ParameterChange::default()
    })
    .expect("apply");
    let after = *live.state();
    assert_eq!(before.memory, after.memory);
    assert_eq!(before.x, after.x);
    assert_eq!(before.t_secs, after.t_secs);
    assert_eq!(live.advance(2.0), Status::Finished);
    assert_eq!(live.state().memory, before.memory);
    let e = live
        .apply(&ParameterChange {
            f_d_n: Some(2.0),
            ..ParameterChange::default()
        })
        .expect_err("ended");
    assert_eq!(e.to_string(), ".: the run has ended (finished)");
}

/// What the batch run keeps of `name` for `duration_secs`: every sample's row, the trajectory
/// hash and the checks (as `grasplab-outputs`' record computes them).
fn batch(name: &str, duration_secs: f64) -> (Vec<f64>, u64, RunChecks, Status) {
    let mut sc = presets::get(name).expect("preset");
    sc.duration_secs = duration_secs;
    let built = sc.build().expect("build");
    let fingers = built.model.fingers();
    let n_joints = [fingers[0].n_joints(), fingers[1].n_joints()];
    let mut sim = built.start().expect("start");
    let mut hash = TrajectoryHash::new();
    let mut rows = Vec::new();
    let table = crate::columns::ColumnTable::new(n_joints);
    let (status, samples) = sim.run_to_end(|v| {
        hash.add_sample(v);
        let o = Observables::from_view(v);
        table.sample_values(&o, &mut rows);
        o
    });
    (
        rows,
        hash.finish(),
        RunChecks::from_samples(&samples),
        status,
    )
}

fn live(name: &str, duration_secs: f64, history: usize) -> LiveSimulation {
    let mut sc = presets::get(name).expect("preset");
    sc.duration_secs = duration_secs;
    LiveSimulation::with_history(sc.build().expect("build"), history).expect("start")
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

#[test]
fn an_uninterrupted_live_run_has_the_batch_runs_samples_hash_and_checks_in_any_frames() {
    // A law with a potential (shaping), one without (tactile) and one with a memory.
    for name in ["fig7_shaping_90", "fig4_tactile", "fig5_estimator"] {
        let (rows, hash, checks, status) = batch(name, 0.6);
        let mut all = live(name, 0.6, 100_000);
        assert_eq!(all.sample_count(), 0, "no sample before the first advance");
        all.advance(0.0);
        assert_eq!(all.sample_count(), 1, "the first advance makes sample 0");
        // Frames of 1/60 s of simulated time, and frames of uneven spans.
        let mut k = 0_u32;
        while all.advance_by(1.0 / 60.0) == Status::Running {
            k += 1;
            assert!(k < 1000, "the run ends");
        }
        let mut uneven = live(name, 0.6, 64);
        let mut spans = [0.0137, 0.06, 1e-4, 0.031].iter().cycle();
        let mut seen = Vec::new();
        let mut next = 0;
        while uneven.status() == Status::Running {
            uneven.advance_by(*spans.next().expect("cycle"));
            // A reader that keeps up sees every row once.
            let (from, count) = uneven.history().copy_since(next, None, &mut seen);
            assert_eq!(from, next, "{name}: no row missed");
            next = from + count as u64;
        }
        for run in [&all, &uneven] {
            assert_eq!(run.status(), status, "{name}");
            assert_eq!(run.trajectory_hash(), hash, "{name}: the batch run's hash");
            let c = run.checks();
            assert_eq!(
                (
                    c.energy_balance_rel_err.to_bits(),
                    c.max_position_residual_m.to_bits()
                ),
                (
                    checks.energy_balance_rel_err.to_bits(),
                    checks.max_position_residual_m.to_bits()
                ),
                "{name}: the batch run's checks, {c:?} vs {checks:?}"
            );
        }
        let width = all.history().width();
        assert_eq!(all.sample_count(), (rows.len() / width) as u64, "{name}");
        let mut kept = Vec::new();
        all.history().copy_since(0, None, &mut kept);
        assert!(same_bits(&kept, &rows), "{name}: every row, bit for bit");
        assert!(
            same_bits(&seen, &rows),
            "{name}: the rows read frame by frame"
        );
        // The bounded history keeps the newest 64 rows.
        let h = uneven.history();
        assert_eq!((h.len(), h.end()), (64, all.sample_count()));
        let mut tail = Vec::new();
        h.copy_since(0, None, &mut tail);
        assert!(same_bits(&tail, &rows[rows.len() - 64 * width..]));
        let last = uneven.last_sample().expect("a sample");
        let mut last_row = Vec::new();
        uneven.table().sample_values(last, &mut last_row);
        assert!(same_bits(&last_row, &rows[rows.len() - width..]));
    }
}

#[test]
fn a_reader_that_falls_behind_the_history_is_told_how_many_rows_it_missed() {
    let mut run = live("fig7_shaping_90", 0.5, 50);
    run.advance(0.2);
    let mut out = Vec::new();
    let (from, count) = run.history().copy_since(0, None, &mut out);
    assert_eq!((from, count), (run.sample_count() - 50, 50));
    assert_eq!(from, 151, "missed: rows 0 to 150");
    // A subset of the columns, in the order asked.
    let mut two = Vec::new();
    run.history().copy_since(from, Some(&[3, 0]), &mut two);
    let width = run.history().width();
    assert_eq!((two[0], two[1]), (out[3], out[0]));
    assert_eq!((two[2], two[3]), (out[width + 3], out[width]));
}

#[test]
fn reset_starts_again_and_a_change_is_dated_for_law_at() {
    let mut run = live("fig7_shaping_90", 0.4, 1000);
    let (_, hash, _, _) = batch("fig7_shaping_90", 0.4);
    run.advance(0.1);
    let t = run.state().t_secs;
    run.apply(&ParameterChange {
        gamma_s_deg: Some(45.0),
        ..ParameterChange::default()
    })
    .expect("apply");
    let gamma = |law: &ControlLaw| match law {
        ControlLaw::Shaping(c) => c.gamma_s,
        _ => panic!("a shaping law"),
    };
    assert_eq!(
        gamma(run.law_at(t)),
        GammaSchedule::Constant {
            value_rad: deg_to_rad(90.0)
        }
    );
    assert_eq!(gamma(run.law_at(t + 1e-9)), gamma(run.law()));
    assert_eq!(run.advance(1.0), Status::Finished);
    assert_ne!(
        run.trajectory_hash(),
        hash,
        "the change is in the trajectory"
    );
    run.reset().expect("reset");
    assert_eq!(
        (run.sample_count(), run.history().len(), run.state().t_secs),
        (0, 0, 0.0)
    );
    assert!(run.last_sample().is_none() && run.checks().energy_balance_rel_err.is_nan());
    assert_eq!(
        gamma(run.law()),
        GammaSchedule::Constant {
            value_rad: deg_to_rad(90.0)
        }
    );
    assert_eq!(run.advance(1.0), Status::Finished);
    assert_eq!(
        run.trajectory_hash(),
        hash,
        "after a reset: the batch run again"
    );
    assert_eq!(run.advance(f64::NAN), Status::Finished);
}
