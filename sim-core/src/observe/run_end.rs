//! [`RunEnd`]: what a run to its end leaves for a sweep row (its status, its last sample in full,
//! the run checks over every sample), with per sample only what the run checks read.

use super::{CheckValues, ChecksTracker, Observables, RunChecks};
use crate::pipeline::Data;
use crate::simulation::{Simulation, Status};

/// The end of a run: its status, its last sample and the checks over all its samples.
#[derive(Clone, Copy, Debug)]
pub struct RunEnd {
    /// Where the run ended.
    pub status: Status,
    /// The observables of the last sample (`None` for a run without samples).
    pub last: Option<Observables>,
    /// The run-wide quantities over every sample ([`RunChecks::from_samples`]).
    pub checks: RunChecks,
}

impl RunEnd {
    /// Runs `sim` to its end the cheap way, for sweep rows. Per sample: the state by dense output,
    /// stages 1–2 and stage 4's solvability test ([`Simulation::advance_geometry`]) and the six
    /// scalars of [`CheckValues`] (`V`, `∫W dt`, kinetic energy, `∫uᵀq̇ dt`, the largest position
    /// and velocity residuals) into a [`ChecksTracker`]; no control torques, forces or other
    /// observables, nothing kept but the last sample's state. That sample is evaluated in full
    /// once, at the end ([`Simulation::full_sample`]). The values are bit for bit those of
    /// [`RunEnd::observing_every_sample`].
    pub fn run(sim: &mut Simulation) -> Self {
        let mut tracker = ChecksTracker::default();
        let mut last = None;
        let status = sim.advance_geometry(f64::INFINITY, &mut |sample| {
            tracker.add_values(&CheckValues::from_view(&sample.view));
            last = Some(sample.key());
        });
        let mut scratch = Data::default();
        let last = last
            .as_ref()
            .and_then(|key| sim.full_sample(key, &mut scratch))
            .map(|view| Observables::from_view(&view));
        Self {
            status,
            last,
            checks: tracker.checks(),
        }
    }

    /// The same values the long way, as sweep rows were made before [`RunEnd::run`]: stages 1–4
    /// and the full [`Observables`] at every sample, each into a [`ChecksTracker`], the last one
    /// kept. The reference of the tests and of `grasplab bench`.
    pub fn observing_every_sample(sim: &mut Simulation) -> Self {
        let mut tracker = ChecksTracker::default();
        let mut last = None;
        let status = sim.advance(f64::INFINITY, &mut |view| {
            let o = Observables::from_view(view);
            tracker.add(&o);
            last = Some(o);
        });
        Self {
            status,
            last,
            checks: tracker.checks(),
        }
    }
}

#[cfg(test)]
#[path = "run_end_tests.rs"]
mod tests;
