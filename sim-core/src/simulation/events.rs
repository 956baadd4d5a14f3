//! Health events during a run: the health functions watched every step, each failure located by root finding on the dense output, then recorded (and re-armed past its margin) or stopping the run.

use super::rhs::forward_at;
use super::{Simulation, Status};
use crate::health::{
    Action, Event, HEALTH_FUNCTIONS, N_HEALTH, TimedEvent, event_of, health_functions,
};
use crate::integrate::locate_root;
use crate::pipeline::{Data, State};

impl Simulation {
    pub(super) fn health_at(&self, state: &State, data: &Data) -> [f64; N_HEALTH] {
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
    pub(super) fn action_of(&self, k: usize) -> Action {
        self.options.health.action(HEALTH_FUNCTIONS[k].0)
    }

    pub(super) fn stop(&mut self, reason: Event, time_secs: f64) {
        self.status = Status::Stopped { reason, time_secs };
        self.events.push(TimedEvent {
            event: reason,
            time_secs,
            action: Action::Stop,
        });
    }

    pub(super) fn record(&mut self, k: usize, time_secs: f64, data: &Data) {
        self.armed[k] = false;
        self.events.push(TimedEvent {
            event: event_of(k, data),
            time_secs,
            action: Action::Record,
        });
    }

    /// Re-arms every recorded health function that has cleared its margin.
    pub(super) fn rearm(&mut self) {
        for k in 0..N_HEALTH {
            if !self.armed[k] && self.health[k] > HEALTH_FUNCTIONS[k].0.rearm_margin() {
                self.armed[k] = true;
            }
        }
    }

    /// Health at the start: records the recorded kinds that already fail and returns the
    /// first failing kind that stops.
    pub(super) fn check_start(&mut self) -> Option<Event> {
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
    pub(super) fn step_events(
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

    /// The stage data at `t_secs` within the last step, by dense output.
    pub(super) fn data_at(&self, t_secs: f64) -> Option<Data> {
        let (mut y, mut s, mut data) = (self.y_buf.clone(), self.state, *self.data);
        forward_at(
            &self.model,
            self.controller.as_ref(),
            &self.integrator,
            t_secs,
            &mut y,
            &mut s,
            &mut data,
        )
        .ok()?;
        Some(data)
    }

    /// When health function `k` reached zero over the last step (its end, if the root cannot
    /// be bracketed).
    pub(super) fn locate(&self, k: usize, h_prev: f64, t_prev: f64, t_new: f64) -> f64 {
        let (mut y, mut s, mut data) = (self.y_buf.clone(), self.state, *self.data);
        let g = |t: f64| -> Result<f64, ()> {
            forward_at(
                &self.model,
                self.controller.as_ref(),
                &self.integrator,
                t,
                &mut y,
                &mut s,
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
}
