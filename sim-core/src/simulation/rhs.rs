//! The pipeline as an ODE right-hand side over `y = [x, ẋ, ∫uᵀq̇, ∫W]`, and the packing of a `State` into `y`.

use crate::control::Controller;
use crate::dynamics::DynamicsError;
use crate::dynamics::solvable;
use crate::integrate::{Integrator, OdeSystem, Stepper};
use crate::model::Model;
use crate::pipeline::{Data, State, forward, kinematics_and_contact};

/// The ODE of stage 5: `y = [x, ẋ, ∫uᵀq̇ dt, ∫W dt]`.
pub(super) struct Rhs<'a> {
    pub(super) model: &'a Model,
    pub(super) controller: &'a dyn Controller,
    pub(super) state: &'a State,
    pub(super) data: &'a mut Data,
    /// The time of the last evaluation, whose stage data `data` holds (after a step, at the
    /// integrator's new state: [`Stepper::step`]).
    pub(super) last_secs: &'a mut f64,
}

impl OdeSystem for Rhs<'_> {
    type Error = DynamicsError;

    fn dim(&self) -> usize {
        2 * self.model.n_dof() + 2
    }

    /// `(x, ẋ)`: the two energy integrals are read by nothing.
    fn coupled_dim(&self) -> usize {
        2 * self.model.n_dof()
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
        *self.last_secs = t_secs;
        Ok(())
    }
}

pub(super) fn pack(model: &Model, state: &State, y: &mut [f64]) {
    let n = model.n_dof();
    y[..n].copy_from_slice(&state.x[..n]);
    y[n..2 * n].copy_from_slice(&state.xdot[..n]);
    y[2 * n] = state.actuator_work_j;
    y[2 * n + 1] = state.dissipated_j;
}

pub(super) fn unpack(model: &Model, t_secs: f64, y: &[f64], state: &mut State) {
    let n = model.n_dof();
    state.t_secs = t_secs;
    state.x[..n].copy_from_slice(&y[..n]);
    state.xdot[..n].copy_from_slice(&y[n..2 * n]);
    state.actuator_work_j = y[2 * n];
    state.dissipated_j = y[2 * n + 1];
}

/// Stages 1–4 at time `t_secs` of the integrator's last step: the state by dense output (into
/// the buffer `y` and `state`, whose anchors and memory are kept), its stage data into `data`.
pub(super) fn forward_at(
    model: &Model,
    controller: &dyn Controller,
    integrator: &Integrator,
    t_secs: f64,
    y: &mut [f64],
    state: &mut State,
    data: &mut Data,
) -> Result<(), DynamicsError> {
    integrator.interpolate(t_secs, y);
    unpack(model, t_secs, y, state);
    forward(
        model,
        controller,
        t_secs,
        &state.x,
        &state.xdot,
        &state.anchors,
        &state.memory,
        data,
    )
}

/// [`forward_at`] for a sample that needs no forces: the state by dense output, stages 1–2 into
/// `data`, and of stage 4 only its solvability test ([`solvable`]), so that it fails where
/// `forward_at` does. `data`'s control and dynamics are left as they were.
pub(super) fn geometry_at(
    model: &Model,
    integrator: &Integrator,
    t_secs: f64,
    y: &mut [f64],
    state: &mut State,
    data: &mut Data,
) -> Result<(), DynamicsError> {
    integrator.interpolate(t_secs, y);
    unpack(model, t_secs, y, state);
    kinematics_and_contact(model, &state.x, &state.xdot, &state.anchors, data);
    solvable(model, &data.fingers, &data.contact).map(|_| ())
}
