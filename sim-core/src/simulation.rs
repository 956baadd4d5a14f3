//! Stage 5 and the run loop: integrates the pipeline with RK4 or DOPRI5, samples it on a uniform grid by dense output, and watches the grasp's health ([`crate::health`]), recording events or stopping at the located time of the first that stops; never panics, always ends with a status.

use std::sync::Arc;

use crate::control::Controller;
use crate::dynamics::DynamicsError;
use crate::health::{
    Action, Event, EventLog, HEALTH_FUNCTIONS, HealthPolicy, N_HEALTH, TimedEvent, event_of,
    health_functions,
};
use crate::initial::{InitialAdjustment, InitialStateError, make_consistent};
use crate::integrate::{
    Dopri5, Dopri5Options, IntegrateError, Integrator, OdeSystem, OptionsError, Rk4, Stepper,
    locate_root,
};
use crate::model::Model;
use crate::pipeline::{Data, State, control_inputs, forward, kinematics_and_contact};

/// Which integrator advances the state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IntegratorSpec {
    /// Classic fixed-step Runge–Kutta 4.
    Rk4 {
        /// Step (s).
        dt_secs: f64,
    },
    /// Adaptive Dormand–Prince 5(4) with dense output.
    Dopri5(Dopri5Options),
}

/// How a run is carried out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunOptions {
    /// Simulated time (s). Default 5.
    pub duration_secs: f64,
    /// Spacing of the output samples (s). Default 1e-3.
    pub sample_interval_secs: f64,
    /// The integrator. Default DOPRI5 with `rtol = 1e-8`, `atol = 1e-10`.
    pub integrator: IntegratorSpec,
    /// Friction coefficient μ of the slip monitor; `None` (default) never stops for slip.
    pub friction_coefficient: Option<f64>,
    /// Largest initial gap `|d_i − r|` accepted and projected away (m). Default 2.5e-3.
    pub max_initial_gap_m: f64,
    /// Events are located to within this time (s). Default 1e-9.
    pub event_tolerance_secs: f64,
    /// The state counts as diverged when a speed exceeds this (m/s, or rad/s for joints and the
    /// object's rotation). Default 1e3.
    pub max_speed: f64,
    /// What each kind of health event does. Default: every kind stops the run except
    /// `finger_singular`, which is recorded.
    pub health: HealthPolicy,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            duration_secs: 5.0,
            sample_interval_secs: 1e-3,
            integrator: IntegratorSpec::Dopri5(Dopri5Options {
                rtol: 1e-8,
                atol: 1e-10,
                ..Dopri5Options::default()
            }),
            friction_coefficient: None,
            max_initial_gap_m: 2.5e-3,
            event_tolerance_secs: 1e-9,
            max_speed: 1e3,
            health: HealthPolicy::default(),
        }
    }
}

/// Why a simulation could not start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A run option is out of range.
    #[error("{field}: {reason}, got {value}")]
    Option {
        /// The option's name.
        field: &'static str,
        /// What it must satisfy.
        reason: &'static str,
        /// The value given.
        value: f64,
    },
    /// An integrator option is out of range.
    #[error("integrator.{0}")]
    Integrator(#[from] OptionsError),
    /// The initial state could not be made consistent.
    #[error(transparent)]
    InitialState(#[from] InitialStateError),
}

/// Where a run stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// Still going: `advance` can continue.
    Running,
    /// Reached its duration.
    Finished,
    /// Stopped early, by an event whose action is [`Action::Stop`].
    Stopped {
        /// Why.
        reason: Event,
        /// When, located to within the event tolerance (s).
        time_secs: f64,
    },
}

impl Status {
    /// The stable machine-readable key: `running`, `finished`, or the [`Event::key`].
    pub fn key(&self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Finished => "finished",
            Self::Stopped { reason, .. } => reason.key(),
        }
    }
}

/// Samples of a run of `duration` at spacing `interval`: `0, Δ, 2Δ, …` and the duration itself
/// (a grid point within 1e-9 Δ of the duration counts as the duration).
fn sample_count(duration: f64, interval: f64) -> u64 {
    let ratio = duration / interval;
    let whole = libm::floor(ratio + 1e-9);
    #[expect(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        reason = "validated: finite, > 0"
    )]
    let whole_u = whole as u64;
    if ratio - whole <= 1e-9 {
        whole_u + 1
    } else {
        whole_u + 2
    }
}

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

impl SampleView<'_> {
    /// Kinetic energy `½ ẋᵀ M_s ẋ` (J).
    pub fn kinetic_energy_j(&self) -> f64 {
        self.data.kinetic_energy_j(self.model, &self.state.xdot)
    }

    /// Eq. 30's `V`: kinetic energy plus the controller's potential, for laws that have one (J).
    pub fn lyapunov_v_j(&self) -> Option<f64> {
        let inputs = control_inputs(
            self.model,
            self.state.t_secs,
            &self.state.xdot,
            &self.state.memory,
            self.data,
        );
        self.controller
            .potential_j(&inputs)
            .map(|p| p + self.kinetic_energy_j())
    }
}

/// The ODE of stage 5: `y = [x, ẋ, ∫uᵀq̇ dt, ∫W dt]`.
struct Rhs<'a> {
    model: &'a Model,
    controller: &'a dyn Controller,
    state: &'a State,
    data: &'a mut Data,
    /// The time and state of the last evaluation, whose stage data `data` holds.
    last: &'a mut (f64, Vec<f64>),
}

impl OdeSystem for Rhs<'_> {
    type Error = DynamicsError;

    fn dim(&self) -> usize {
        2 * self.model.n_dof() + 2
    }

    fn rhs(&mut self, t_secs: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), DynamicsError> {
        let n = self.model.n_dof();
        let (x, rest) = y.split_at(n);
        let xdot = &rest[..n];
        forward(
            self.model,
            self.controller,
            t_secs,
            x,
            xdot,
            &self.state.anchors,
            &self.state.memory,
            self.data,
        )?;
        dydt[..n].copy_from_slice(xdot);
        dydt[n..2 * n].copy_from_slice(&self.data.dynamics.xddot[..n]);
        dydt[2 * n] = self.data.actuator_power_w(self.model, xdot);
        dydt[2 * n + 1] = self.data.control.dissipation_w;
        self.last.0 = t_secs;
        self.last.1.copy_from_slice(y);
        Ok(())
    }
}

fn pack(model: &Model, state: &State, y: &mut [f64]) {
    let n = model.n_dof();
    y[..n].copy_from_slice(&state.x[..n]);
    y[n..2 * n].copy_from_slice(&state.xdot[..n]);
    y[2 * n] = state.actuator_work_j;
    y[2 * n + 1] = state.dissipated_j;
}

fn unpack(model: &Model, t_secs: f64, y: &[f64], state: &mut State) {
    let n = model.n_dof();
    state.t_secs = t_secs;
    state.x[..n].copy_from_slice(&y[..n]);
    state.xdot[..n].copy_from_slice(&y[n..2 * n]);
    state.actuator_work_j = y[2 * n];
    state.dissipated_j = y[2 * n + 1];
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
    /// `(t, y)` at which `rhs_data` was last evaluated.
    rhs_last: (f64, Vec<f64>),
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

fn check_option(
    field: &'static str,
    value: f64,
    ok: bool,
    reason: &'static str,
) -> Result<(), SimError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SimError::Option {
            field,
            reason,
            value,
        })
    }
}

impl RunOptions {
    /// Checks every field.
    ///
    /// # Errors
    /// [`SimError::Option`] or [`SimError::Integrator`] naming the field.
    pub fn validate(&self) -> Result<(), SimError> {
        check_option(
            "duration_secs",
            self.duration_secs,
            self.duration_secs > 0.0,
            "must be > 0",
        )?;
        check_option(
            "sample_interval_secs",
            self.sample_interval_secs,
            self.sample_interval_secs > 0.0,
            "must be > 0",
        )?;
        if let Some(mu) = self.friction_coefficient {
            check_option("friction_coefficient", mu, mu > 0.0, "must be > 0")?;
        }
        check_option(
            "max_initial_gap_m",
            self.max_initial_gap_m,
            self.max_initial_gap_m >= 0.0,
            "must be >= 0",
        )?;
        check_option(
            "event_tolerance_secs",
            self.event_tolerance_secs,
            self.event_tolerance_secs > 0.0,
            "must be > 0",
        )?;
        check_option(
            "max_speed",
            self.max_speed,
            self.max_speed > 0.0,
            "must be > 0",
        )?;
        match self.integrator {
            IntegratorSpec::Rk4 { dt_secs } => {
                check_option("integrator.dt_secs", dt_secs, dt_secs > 0.0, "must be > 0")
            }
            IntegratorSpec::Dopri5(o) => o.validate().map_err(SimError::from),
        }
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
        };
        let mut sim = Self {
            model,
            controller,
            options,
            integrator,
            state: initial,
            data: Box::default(),
            rhs_data: Box::default(),
            rhs_last: (f64::NAN, y.clone()),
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

    fn health_at(&self, state: &State, data: &Data) -> [f64; N_HEALTH] {
        let o = &self.options;
        health_functions(
            &self.model,
            o.friction_coefficient,
            o.max_speed,
            state,
            data,
        )
    }

    /// What the run does when health function `k` fails (the speed bound always stops).
    fn action_of(&self, k: usize) -> Action {
        self.options.health.action(HEALTH_FUNCTIONS[k].0)
    }

    fn stop(&mut self, reason: Event, time_secs: f64) {
        self.status = Status::Stopped { reason, time_secs };
        self.events.push(TimedEvent {
            event: reason,
            time_secs,
            action: Action::Stop,
        });
    }

    fn record(&mut self, k: usize, time_secs: f64, data: &Data) {
        self.armed[k] = false;
        self.events.push(TimedEvent {
            event: event_of(k, data),
            time_secs,
            action: Action::Record,
        });
    }

    /// Re-arms every recorded health function that has cleared its margin.
    fn rearm(&mut self) {
        for k in 0..N_HEALTH {
            if !self.armed[k] && self.health[k] > HEALTH_FUNCTIONS[k].0.rearm_margin() {
                self.armed[k] = true;
            }
        }
    }

    /// Time of output sample `k`: `k · sample_interval_secs`, the last one at the duration.
    fn sample_time(&self, k: u64) -> f64 {
        if k + 1 >= self.n_samples {
            self.options.duration_secs
        } else {
            k as f64 * self.options.sample_interval_secs
        }
    }

    /// Emits, by dense output, every sample whose time is at most `up_to_secs`.
    fn emit_samples(&mut self, up_to_secs: f64, observer: &mut dyn FnMut(&SampleView<'_>)) {
        while self.next_sample < self.n_samples {
            let t = self.sample_time(self.next_sample);
            if t > up_to_secs {
                break;
            }
            self.integrator.interpolate(t, &mut self.y_buf);
            let mut s = self.state;
            unpack(&self.model, t, &self.y_buf, &mut s);
            // The right-hand side's scratch serves as the sample's: it no longer holds the
            // FSAL stage once the step is accepted. Warm starts come from the current state.
            self.rhs_last.0 = f64::NAN;
            let data = &mut *self.rhs_data;
            data.hints = self.data.hints;
            let evaluated = forward(
                &self.model,
                self.controller.as_ref(),
                t,
                &s.x,
                &s.xdot,
                &s.anchors,
                &s.memory,
                data,
            );
            if evaluated.is_ok() {
                observer(&SampleView {
                    model: &self.model,
                    controller: self.controller.as_ref(),
                    state: &s,
                    data,
                });
            }
            self.next_sample += 1;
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
        let t_until = t_until_secs.min(self.options.duration_secs);
        if self.status != Status::Running {
            return self.status;
        }
        if self.next_sample == 0 {
            if let Some(reason) = self.check_start() {
                observer(&SampleView {
                    model: &self.model,
                    controller: self.controller.as_ref(),
                    state: &self.state,
                    data: &self.data,
                });
                self.stop(reason, self.state.t_secs);
                return self.status;
            }
            self.emit_samples(self.state.t_secs, observer);
        }
        while self.state.t_secs < t_until {
            let mut rhs = Rhs {
                model: &self.model,
                controller: self.controller.as_ref(),
                state: &self.state,
                data: &mut self.rhs_data,
                last: &mut self.rhs_last,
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
            if self.rhs_last.0 == t_new && self.rhs_last.1 == self.integrator.y() {
                // DOPRI5's last stage (FSAL) was evaluated at the new state: reuse it.
                core::mem::swap(&mut self.data, &mut self.rhs_data);
                self.rhs_last.0 = f64::NAN;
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
                self.emit_samples(t_event, observer);
                self.integrator.interpolate(t_event, &mut self.y_buf);
                let mut s = self.state;
                unpack(&self.model, t_event, &self.y_buf, &mut s);
                self.state = s;
                self.refresh_current();
                observer(&SampleView {
                    model: &self.model,
                    controller: self.controller.as_ref(),
                    state: &self.state,
                    data: &self.data,
                });
                self.stop(reason, t_event);
                return self.status;
            }
            self.emit_samples(t_new, observer);
        }
        if self.state.t_secs >= self.options.duration_secs {
            self.status = Status::Finished;
        }
        self.status
    }

    /// Health at the start: records the recorded kinds that already fail and returns the
    /// first failing kind that stops.
    fn check_start(&mut self) -> Option<Event> {
        let mut stop = None;
        for k in 0..N_HEALTH {
            if self.health[k] > 0.0 {
                continue;
            }
            if self.action_of(k) == Action::Record {
                let data = *self.data;
                self.record(k, self.state.t_secs, &data);
            } else if stop.is_none() {
                stop = Some(event_of(k, &self.data));
            }
        }
        stop
    }

    /// The health functions that failed over the last step, each located by root finding on
    /// the dense output: records the recorded ones (up to the earliest stop) in time order and
    /// returns the earliest stop, if any, with its time.
    fn step_events(
        &mut self,
        health_prev: &[f64; N_HEALTH],
        t_prev: f64,
        t_new: f64,
    ) -> Option<(Event, f64)> {
        let mut failed = [(0_usize, 0.0_f64); N_HEALTH];
        let mut n_failed = 0;
        let mut stop: Option<(usize, f64)> = None;
        for k in 0..N_HEALTH {
            let h = self.health[k];
            let action = self.action_of(k);
            let fails = match action {
                Action::Stop => health_prev[k] > 0.0 && h <= 0.0 || h.is_nan(),
                Action::Record => self.armed[k] && (h <= 0.0 || h.is_nan()),
            };
            if !fails {
                continue;
            }
            let t_event = self.locate(k, health_prev[k], t_prev, t_new);
            match action {
                Action::Stop => {
                    if stop.is_none_or(|(_, t)| t_event < t) {
                        stop = Some((k, t_event));
                    }
                }
                Action::Record => {
                    failed[n_failed] = (k, t_event);
                    n_failed += 1;
                }
            }
        }
        let failed = &mut failed[..n_failed];
        failed.sort_by(|a, b| a.1.total_cmp(&b.1));
        for &(k, t_event) in failed.iter() {
            if stop.is_some_and(|(_, t)| t_event > t) {
                break;
            }
            let data = self.data_at(t_event).unwrap_or(*self.data);
            self.record(k, t_event, &data);
        }
        stop.map(|(k, t)| (event_of(k, &self.data), t))
    }

    /// The state at `t_secs` within the last step, by dense output, and its stage data.
    fn data_at(&self, t_secs: f64) -> Option<Data> {
        let mut y = self.y_buf.clone();
        self.integrator.interpolate(t_secs, &mut y);
        let mut s = self.state;
        unpack(&self.model, t_secs, &y, &mut s);
        let mut data = *self.data;
        forward(
            &self.model,
            self.controller.as_ref(),
            t_secs,
            &s.x,
            &s.xdot,
            &s.anchors,
            &s.memory,
            &mut data,
        )
        .ok()?;
        Some(data)
    }

    /// When health function `k` reached zero over the last step (its end, if the root cannot
    /// be bracketed).
    fn locate(&self, k: usize, h_prev: f64, t_prev: f64, t_new: f64) -> f64 {
        let mut s = self.state;
        let mut data = *self.data;
        let mut y = self.y_buf.clone();
        let g = |t: f64| -> Result<f64, ()> {
            self.integrator.interpolate(t, &mut y);
            unpack(&self.model, t, &y, &mut s);
            forward(
                &self.model,
                self.controller.as_ref(),
                t,
                &s.x,
                &s.xdot,
                &s.anchors,
                &s.memory,
                &mut data,
            )
            .map_err(|_| ())?;
            Ok(self.health_at(&s, &data)[k])
        };
        locate_root(
            t_prev,
            t_new,
            h_prev,
            self.health[k],
            g,
            self.options.event_tolerance_secs,
        )
        .ok()
        .flatten()
        .unwrap_or(t_new)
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
mod tests {
    use super::*;
    use crate::control::ShapingController;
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
}
