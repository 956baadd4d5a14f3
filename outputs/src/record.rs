//! Runs one simulation to its end and keeps what the outputs need: every sample's observables, the status, the initial adjustment, the equilibrium report and the numerical checks.

use std::convert::Infallible;
use std::ops::ControlFlow;

use sim_core::hash::TrajectoryHash;
use sim_core::health::EventLog;
use sim_core::initial::InitialAdjustment;
use sim_core::observe::{EquilibriumReport, Observables, RunChecks, Scene, SettleBands};
use sim_core::simulation::{SampleView, Simulation, Status};

/// A finished (or stopped) run.
#[derive(Clone, Debug)]
pub struct RunRecord {
    /// The scenario's name.
    pub name: String,
    /// How the run ended.
    pub status: Status,
    /// The health events: the recorded ones and the stop.
    pub events: EventLog,
    /// What the initial projection changed.
    pub adjustment: InitialAdjustment,
    /// Joints per finger (for the CSV columns).
    pub n_joints: [usize; 2],
    /// Every sample.
    pub samples: Vec<Observables>,
    /// The equilibrium report, for laws the theory covers.
    pub report: Option<EquilibriumReport>,
    /// Energy balance and constraint residuals.
    pub checks: RunChecks,
    /// What a viewer draws at the first and the last sample.
    pub scenes: Option<(Scene, Scene)>,
    /// The trajectory hash of every sample (sim-core's [`TrajectoryHash`]), when the record saw
    /// them all.
    pub trajectory_hash: Option<u64>,
}

/// Points on the object's contour in a [`Scene`].
const CONTOUR_POINTS: usize = 240;

/// Number of progress reports over a run.
const PROGRESS_STEPS: u32 = 100;

/// Runs `sim` to its end; `progress` gets the simulated time after each hundredth of the
/// duration (s).
pub fn record(name: &str, sim: Simulation, progress: &mut dyn FnMut(f64)) -> RunRecord {
    let flow = record_until::<Infallible>(name, sim, &mut |p| {
        progress(p.t_secs);
        ControlFlow::Continue(())
    });
    match flow {
        ControlFlow::Continue(run) => run,
        ControlFlow::Break(never) => match never {},
    }
}

/// What [`record_until`]'s callback sees after each hundredth of the duration.
pub struct RecordProgress<'a> {
    /// Simulated time reached (s).
    pub t_secs: f64,
    /// Samples recorded so far.
    pub done: usize,
    /// The samples new since the previous call.
    pub new_samples: &'a [Observables],
}

/// Runs `sim` to its end unless `progress`, called after each hundredth of the duration, breaks
/// (a canceled job): then its reason is returned instead of a record.
pub fn record_until<B>(
    name: &str,
    sim: Simulation,
    progress: &mut dyn FnMut(RecordProgress<'_>) -> ControlFlow<B>,
) -> ControlFlow<B, RunRecord> {
    record_observed(name, sim, &mut |_, _| (), progress)
}

/// [`record_until`] that also shows `on_sample` each sample as it is made: the simulation's
/// view of it (to draw a [`Scene`] from) and its observables (those the record keeps).
pub fn record_observed<B>(
    name: &str,
    mut sim: Simulation,
    on_sample: &mut dyn FnMut(&SampleView<'_>, &Observables),
    progress: &mut dyn FnMut(RecordProgress<'_>) -> ControlFlow<B>,
) -> ControlFlow<B, RunRecord> {
    let duration = sim.options().duration_secs;
    let mut samples = Vec::new();
    let mut first_scene = None;
    let mut status = sim.status();
    let mut reported = 0;
    let mut hash = TrajectoryHash::new();
    for k in 1..=PROGRESS_STEPS {
        let until = duration * f64::from(k) / f64::from(PROGRESS_STEPS);
        status = sim.advance(until, &mut |v| {
            if first_scene.is_none() {
                first_scene = Some(Scene::from_view(v, CONTOUR_POINTS));
            }
            let observables = Observables::from_view(v);
            on_sample(v, &observables);
            samples.push(observables);
            hash.add_sample(v);
        });
        progress(RecordProgress {
            t_secs: sim.state().t_secs,
            done: samples.len(),
            new_samples: &samples[reported..],
        })?;
        reported = samples.len();
        if status != Status::Running {
            break;
        }
    }
    // The last sample is the current state (the stop, or the duration).
    let view = sim.view();
    let last_scene = Scene::from_view(&view, CONTOUR_POINTS);
    let tip_radius_m = sim.model().tip_radius_m();
    let report = sim.controller().equilibrium_theory().map(|theory| {
        EquilibriumReport::new(theory, tip_radius_m, &samples, SettleBands::default())
    });
    let fingers = sim.model().fingers();
    ControlFlow::Continue(RunRecord {
        name: name.to_owned(),
        status,
        events: sim.events().clone(),
        adjustment: *sim.initial_adjustment(),
        n_joints: [fingers[0].n_joints(), fingers[1].n_joints()],
        checks: RunChecks::from_samples(&samples),
        samples,
        report,
        scenes: first_scene.map(|first| (first, last_scene)),
        trajectory_hash: Some(hash.finish()),
    })
}

impl RunRecord {
    /// The last sample (the end of the run), if any.
    pub fn last(&self) -> Option<&Observables> {
        self.samples.last()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use std::sync::Arc;

    use sim_core::control::{ControlLaw, ShapingController};
    use sim_core::math::deg_to_rad;
    use sim_core::paper;
    use sim_core::simulation::{RunOptions, Simulation};

    use super::*;

    /// The paper's grasp with the shaping controller for `duration_secs`.
    pub(crate) fn paper_record(gamma_s_deg: f64, duration_secs: f64) -> RunRecord {
        let model = Arc::new(paper::model().expect("paper model"));
        let law = ControlLaw::Shaping(ShapingController::constant(
            [paper::KV; 2],
            paper::F_D_N,
            deg_to_rad(gamma_s_deg),
        ));
        let options = RunOptions {
            duration_secs,
            sample_interval_secs: 1e-2,
            ..RunOptions::default()
        };
        let sim =
            Simulation::new(model, Box::new(law), paper::table_ii_state(), options).expect("start");
        record("paper", sim, &mut |_| ())
    }

    #[test]
    fn a_record_keeps_every_sample_the_scenes_and_reports_progress_to_the_end() {
        let model = Arc::new(paper::model().expect("paper model"));
        let law = ControlLaw::Shaping(ShapingController::constant(
            [paper::KV; 2],
            paper::F_D_N,
            deg_to_rad(90.0),
        ));
        let options = RunOptions {
            duration_secs: 0.5,
            sample_interval_secs: 1e-2,
            ..RunOptions::default()
        };
        let start = || {
            Simulation::new(
                Arc::clone(&model),
                Box::new(law),
                paper::table_ii_state(),
                options,
            )
            .expect("start")
        };
        let mut one_go = start();
        let mut hash = TrajectoryHash::new();
        one_go.advance(0.5, &mut |v| hash.add_sample(v));
        let sim = start();
        let mut progress = Vec::new();
        let run = record("paper", sim, &mut |t| progress.push(t));
        assert_eq!(run.status, Status::Finished);
        assert_eq!(run.samples.len(), 51);
        assert_eq!(progress.len(), 100);
        assert!(progress.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(progress.last().copied(), Some(0.5));
        let (start, end) = run.scenes.as_ref().expect("scenes");
        assert_eq!((start.t_secs, end.t_secs), (0.0, 0.5));
        assert_eq!(start.finger_joints_m[0].len(), 4);
        assert!(run.report.is_some());
        assert_eq!(
            run.trajectory_hash,
            Some(hash.finish()),
            "a hundred chunks give the bits of the run in one go"
        );
    }
}
