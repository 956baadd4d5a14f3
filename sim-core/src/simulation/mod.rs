//! Stage 5 and the run loop: integrates the pipeline with RK4 or DOPRI5, samples it on a uniform grid by dense output, and watches the grasp's health ([`crate::health`]), recording events or stopping at the located time of the first that stops; never panics, always ends with a status.

use std::sync::Arc;

use crate::control::Controller;
use crate::health::{Event, EventLog, N_HEALTH};
use crate::initial::{InitialAdjustment, make_consistent};
use crate::integrate::{Dopri5, Dopri5Rodas4, IntegrateError, Integrator, Rk4, Stepper};
use crate::model::Model;
use crate::pipeline::{Data, State, control_inputs, forward, kinematics_and_contact};

mod events;
mod options;
mod rhs;
mod sampling;
mod status;

use options::sample_count;
pub use options::{IntegratorSpec, RunOptions};
use rhs::{Rhs, pack, unpack};
use sampling::Sampler;
pub use sampling::{GeometrySample, SampleKey};
pub use status::{SimError, Status};

/// A sample of the run: the state and the data derived from it at one time.
#[derive(Clone, Copy)]
pub struct SampleView<'a> {
    /// The model.
    pub model: &'a Model,
    /// The controller in charge.
    pub controller: &'a dyn Controller,
    /// The state at the sample time.
    pub state: &'a State,
    /// Everything stages 1–4 derived from it.
    pub data: &'a Data,
}

/// Stages 1–2 of the data and the state are all [`SampleView::kinetic_energy_j`],
/// [`SampleView::potential_j`] and [`SampleView::lyapunov_v_j`] read.
impl SampleView<'_> {
    /// Kinetic energy `½ ẋᵀ M_s ẋ` (J).
    pub fn kinetic_energy_j(&self) -> f64 {
        self.data.kinetic_energy_j(self.model, &self.state.xdot)
    }

    /// The controller's potential, for laws that have one (J).
    pub fn potential_j(&self) -> Option<f64> {
        let inputs = control_inputs(
            self.model,
            self.state.t_secs,
            &self.state.xdot,
            &self.state.memory,
            self.data,
        );
        self.controller.potential_j(&inputs)
    }

    /// Eq. 30's `V`: kinetic energy plus the controller's potential, for laws that have one (J).
    pub fn lyapunov_v_j(&self) -> Option<f64> {
        self.potential_j().map(|p| p + self.kinetic_energy_j())
    }
}

/// A running simulation: model, controller, integrator and the latest state.
pub struct Simulation {
    model: Arc<Model>,
    controller: Box<dyn Controller + Send>,
    options: RunOptions,
    integrator: Integrator,
    /// The state at the integrator's current time.
    state: State,
    /// Stage data at `state` (boxed, so that handing over the FSAL stage's data is a pointer
    /// swap).
    data: Box<Data>,
    /// Scratch for the right-hand side (and for samples between steps).
    rhs_data: Box<Data>,
    /// The time at which `rhs_data` was last evaluated by the integrator (NaN once a sample
    /// used it).
    rhs_last_secs: f64,
    /// Health at `state` (positive = healthy).
    health: [f64; N_HEALTH],
    /// Whether each health function may fire a recorded event (it has cleared its margin
    /// since the last one).
    armed: [bool; N_HEALTH],
    /// The events so far.
    events: EventLog,
    /// Interpolation buffer.
    y_buf: Vec<f64>,
    /// Index of the next output sample.
    next_sample: u64,
    /// Number of output samples of a full run (the last one at the duration).
    n_samples: u64,
    status: Status,
    adjustment: InitialAdjustment,
}

impl core::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Simulation")
            .field("t_secs", &self.state.t_secs)
            .field("status", &self.status)
            .finish_non_exhaustive()
    }
}

impl Simulation {
    /// Makes `initial` consistent (see [`make_consistent`]) and prepares the integrator.
    ///
    /// # Errors
    /// [`SimError`] for invalid options or an initial state that cannot be made consistent.
    pub fn new(
        model: Arc<Model>,
        controller: Box<dyn Controller + Send>,
        mut initial: State,
        options: RunOptions,
    ) -> Result<Self, SimError> {
        options.validate()?;
        let adjustment = make_consistent(&model, &mut initial, options.max_initial_gap_m)?;
        let mut start = Data::default();
        kinematics_and_contact(
            &model,
            &initial.x,
            &initial.xdot,
            &initial.anchors,
            &mut start,
        );
        initial.memory.phi_start_rad = [start.fingers[0].phi_rad, start.fingers[1].phi_rad];
        let dim = 2 * model.n_dof() + 2;
        let mut y = vec![0.0; dim];
        pack(&model, &initial, &mut y);
        let integrator = match options.integrator {
            IntegratorSpec::Rk4 { dt_secs } => {
                Integrator::from(Rk4::new(dt_secs, initial.t_secs, &y)?)
            }
            IntegratorSpec::Dopri5(o) => Integrator::from(Dopri5::new(o, initial.t_secs, &y)?),
            IntegratorSpec::Dopri5Rodas4(o) => {
                Integrator::from(Dopri5Rodas4::new(o, initial.t_secs, &y)?)
            }
        };
        let mut sim = Self {
            model,
            controller,
            options,
            integrator,
            state: initial,
            data: Box::default(),
            rhs_data: Box::default(),
            rhs_last_secs: f64::NAN,
            health: [1.0; N_HEALTH],
            armed: [false; N_HEALTH],
            events: EventLog::with_capacity(),
            y_buf: y,
            next_sample: 0,
            n_samples: sample_count(options.duration_secs, options.sample_interval_secs),
            status: Status::Running,
            adjustment,
        };
        sim.refresh_current();
        sim.armed = sim.health.map(|h| h > 0.0);
        Ok(sim)
    }

    /// What the initial projection changed.
    pub fn initial_adjustment(&self) -> &InitialAdjustment {
        &self.adjustment
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// The current state as a sample.
    pub fn view(&self) -> SampleView<'_> {
        SampleView {
            model: &self.model,
            controller: self.controller.as_ref(),
            state: &self.state,
            data: &self.data,
        }
    }

    /// The controller in charge.
    pub fn controller(&self) -> &dyn Controller {
        self.controller.as_ref()
    }

    /// The options.
    pub fn options(&self) -> &RunOptions {
        &self.options
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Stage data at the current state.
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// Where the run stands.
    pub fn status(&self) -> Status {
        self.status
    }

    /// The health events so far, in time order: the recorded ones and the stop.
    pub fn events(&self) -> &EventLog {
        &self.events
    }

    /// Integrator work counters: accepted steps, rejected steps, right-hand-side evaluations.
    pub fn integrator_stats(&self) -> crate::integrate::StepStats {
        self.integrator.stats()
    }

    /// Replaces the controller (e.g. a new γs) from the current state on.
    pub fn set_controller(&mut self, controller: Box<dyn Controller + Send>) {
        self.controller = controller;
        pack(&self.model, &self.state, &mut self.y_buf);
        self.integrator.reset(self.state.t_secs, &self.y_buf);
        self.refresh_current();
    }

    /// Evaluates stages 1–4 and the health at `self.state`; stops the run on a failure.
    fn refresh_current(&mut self) {
        let s = self.state;
        match forward(
            &self.model,
            self.controller.as_ref(),
            s.t_secs,
            &s.x,
            &s.xdot,
            &s.anchors,
            &s.memory,
            &mut self.data,
        ) {
            Ok(()) => self.health = self.health_at(&self.state, &self.data),
            Err(e) => self.stop(Event::of_dynamics_error(&e), s.t_secs),
        }
    }

    /// Advances until `t_until_secs` (clamped to the duration) or an event, calling `observer`
    /// for every sample on the grid `k · sample_interval_secs` and once more at a stop.
    ///
    /// The integrator takes whole steps: the state ends at the end of the step that reaches
    /// `t_until_secs` (at most one step later; exactly at the duration at the end), and only
    /// the duration and events cut a step short. So a run's bits do not depend on the spans it
    /// is advanced by: frames of 1/60 s, a hundred progress chunks and one call to the end give
    /// the same samples and the same trajectory hash.
    pub fn advance(
        &mut self,
        t_until_secs: f64,
        observer: &mut dyn FnMut(&SampleView<'_>),
    ) -> Status {
        self.advance_sampled(t_until_secs, &mut Sampler::Full(observer))
    }

    /// [`Simulation::advance`] with the grid samples evaluated only as far as the run checks
    /// need: the state by dense output, stages 1–2 (kinematics, contact) and stage 4's
    /// solvability test, not the control torques, forces and accelerations (see
    /// [`GeometrySample`]). The run itself is the same bit for bit (the samples' contact
    /// searches leave the same warm starts), the same samples are observed, and
    /// [`Simulation::full_sample`] gives any of them in full afterwards.
    pub fn advance_geometry(
        &mut self,
        t_until_secs: f64,
        observer: &mut dyn FnMut(&GeometrySample<'_>),
    ) -> Status {
        self.advance_sampled(t_until_secs, &mut Sampler::Geometry(observer))
    }

    /// The run loop of [`Simulation::advance`], with the samples evaluated as `sampler` says.
    fn advance_sampled(&mut self, t_until_secs: f64, sampler: &mut Sampler<'_>) -> Status {
        let t_until = t_until_secs.min(self.options.duration_secs);
        if self.status != Status::Running {
            return self.status;
        }
        if self.next_sample == 0 {
            if let Some(reason) = self.check_start() {
                sampler.current(&self.view());
                self.stop(reason, self.state.t_secs);
                return self.status;
            }
            self.emit_samples(self.state.t_secs, sampler);
        }
        while self.state.t_secs < t_until {
            let mut rhs = Rhs {
                model: &self.model,
                controller: self.controller.as_ref(),
                state: &self.state,
                data: &mut self.rhs_data,
                last_secs: &mut self.rhs_last_secs,
            };
            if let Err(e) = self.integrator.step(&mut rhs, self.options.duration_secs) {
                let reason = match e {
                    IntegrateError::Rhs(e) => Event::of_dynamics_error(&e),
                    _ => Event::Diverged,
                };
                self.stop(reason, self.state.t_secs);
                return self.status;
            }
            let health_prev = self.health;
            let t_prev = self.integrator.t_prev_secs();
            let t_new = self.integrator.t_secs();
            let mut new_state = self.state;
            unpack(&self.model, t_new, self.integrator.y(), &mut new_state);
            self.state = new_state;
            if self.rhs_last_secs == t_new {
                // The step's last evaluation (FSAL, `Stepper::step`) was at the new state: reuse it.
                core::mem::swap(&mut self.data, &mut self.rhs_data);
                self.rhs_last_secs = f64::NAN;
                self.health = self.health_at(&self.state, &self.data);
            } else {
                self.refresh_current();
            }
            if let Status::Stopped { .. } = self.status {
                return self.status;
            }
            let stop = self.step_events(&health_prev, t_prev, t_new);
            self.rearm();
            if let Some((reason, t_event)) = stop {
                self.emit_samples(t_event, sampler);
                self.integrator.interpolate(t_event, &mut self.y_buf);
                let mut s = self.state;
                unpack(&self.model, t_event, &self.y_buf, &mut s);
                self.state = s;
                self.refresh_current();
                sampler.current(&self.view());
                self.stop(reason, t_event);
                return self.status;
            }
            self.emit_samples(t_new, sampler);
        }
        if self.state.t_secs >= self.options.duration_secs {
            self.status = Status::Finished;
        }
        self.status
    }

    /// Runs to the end, collecting every sample with `record`.
    pub fn run_to_end<T>(
        &mut self,
        mut record: impl FnMut(&SampleView<'_>) -> T,
    ) -> (Status, Vec<T>) {
        let mut out = Vec::new();
        let status = self.advance(self.options.duration_secs, &mut |v| out.push(record(v)));
        (status, out)
    }
}

#[cfg(test)]
mod tests;
