//! Output samples on the uniform grid, by dense output: evaluated in full ([`Simulation::advance`])
//! or only as far as the run checks need ([`Simulation::advance_geometry`]).

use super::rhs::{forward_at, geometry_at};
use super::{SampleView, Simulation};
use crate::pipeline::{Data, State, forward};

/// The warm starts of stage 2's closest-point searches ([`Data::hints`]).
type Hints = [Option<f64>; 2];

/// A sample of [`Simulation::advance_geometry`].
#[derive(Clone, Copy)]
pub struct GeometrySample<'a> {
    /// The sample. On the grid its `data` holds stages 1–2 only (kinematics and contact at the
    /// sample's state; stages 3–4 are not this sample's), so read from it only what they and the
    /// state determine: [`SampleView::kinetic_energy_j`], [`SampleView::lyapunov_v_j`], the
    /// constraint residuals, the geometry ([`crate::observe::CheckValues::from_view`]). The
    /// start and stop samples hold stages 1–4.
    pub view: SampleView<'a>,
    /// The warm starts stage 2 began from, for a grid sample; `None` for the start or stop
    /// sample, the simulation's current state.
    hints_before: Option<Hints>,
}

impl GeometrySample<'_> {
    /// What gives this sample in full after the run ([`Simulation::full_sample`]).
    pub fn key(&self) -> SampleKey {
        SampleKey(self.hints_before.map(|hints| (*self.view.state, hints)))
    }
}

/// A sample of a run, to be evaluated in full later: a grid sample's state and the warm starts
/// of its contact search, or the run's current state (the start or stop sample).
#[derive(Clone, Copy, Debug)]
pub struct SampleKey(Option<(State, Hints)>);

/// The observer of a run's samples, with how far the pipeline is evaluated for each.
pub(super) enum Sampler<'o> {
    /// Stages 1–4 at every sample.
    Full(&'o mut dyn FnMut(&SampleView<'_>)),
    /// Stages 1–2 and stage 4's solvability test at the grid samples.
    Geometry(&'o mut dyn FnMut(&GeometrySample<'_>)),
}

impl Sampler<'_> {
    /// Observes the start or the stop sample: the current state and its data, in full.
    pub(super) fn current(&mut self, view: &SampleView<'_>) {
        match self {
            Self::Full(observer) => observer(view),
            Self::Geometry(observer) => observer(&GeometrySample {
                view: *view,
                hints_before: None,
            }),
        }
    }
}

impl Simulation {
    /// Time of output sample `k`: `k · sample_interval_secs`, the last one at the duration.
    pub(super) fn sample_time(&self, k: u64) -> f64 {
        if k + 1 >= self.n_samples {
            self.options.duration_secs
        } else {
            k as f64 * self.options.sample_interval_secs
        }
    }

    /// Emits, by dense output, every sample whose time is at most `up_to_secs`.
    ///
    /// A sample whose stage 4 fails is skipped; the geometry samples test stage 4's
    /// solvability ([`crate::dynamics::solvable`]) to skip the same ones.
    pub(super) fn emit_samples(&mut self, up_to_secs: f64, sampler: &mut Sampler<'_>) {
        while self.next_sample < self.n_samples {
            let t = self.sample_time(self.next_sample);
            if t > up_to_secs {
                break;
            }
            let mut s = self.state;
            // The right-hand side's scratch serves as the sample's: it no longer holds the
            // FSAL stage once the step is accepted. Warm starts come from the current state.
            self.rhs_last_secs = f64::NAN;
            let data = &mut *self.rhs_data;
            let hints_before = self.data.hints;
            data.hints = hints_before;
            let (model, controller) = (&*self.model, self.controller.as_ref());
            let (integrator, y) = (&self.integrator, &mut self.y_buf);
            match sampler {
                Sampler::Full(observer) => {
                    if forward_at(model, controller, integrator, t, y, &mut s, data).is_ok() {
                        observer(&SampleView {
                            model,
                            controller,
                            state: &s,
                            data,
                        });
                    }
                }
                Sampler::Geometry(observer) => {
                    if geometry_at(model, integrator, t, y, &mut s, data).is_ok() {
                        observer(&GeometrySample {
                            view: SampleView {
                                model,
                                controller,
                                state: &s,
                                data,
                            },
                            hints_before: Some(hints_before),
                        });
                    }
                }
            }
            self.next_sample += 1;
        }
    }

    /// The sample `key` in full, stages 1–4 into `scratch`: the very bits [`Simulation::advance`]
    /// observes at that sample. `key` comes from a [`GeometrySample`] of this run, with the same
    /// controller in charge: a grid sample is evaluated again at its state from the warm starts
    /// it had; the start or stop sample is the current state and data (a stopped run is not
    /// advanced further). `None` if stage 4 fails, which it does not at an observed sample.
    pub fn full_sample<'s>(
        &'s self,
        key: &'s SampleKey,
        scratch: &'s mut Data,
    ) -> Option<SampleView<'s>> {
        let Some((state, hints)) = &key.0 else {
            return Some(self.view());
        };
        scratch.hints = *hints;
        forward(
            &self.model,
            self.controller.as_ref(),
            state.t_secs,
            &state.x,
            &state.xdot,
            &state.anchors,
            &state.memory,
            scratch,
        )
        .ok()?;
        Some(SampleView {
            model: &self.model,
            controller: self.controller.as_ref(),
            state,
            data: scratch,
        })
    }
}
