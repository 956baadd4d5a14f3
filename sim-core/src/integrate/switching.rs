//! DOPRI5 while accuracy sets the step, RODAS4 while a stiff mode would: automatic switching
//! between an explicit and a linearly implicit method, after the idea of Petzold's LSODA.

use super::{
    Dopri5, Dopri5Options, OdeSystem, OptionsError, Rodas4, StepResult, StepStats, Stepper,
};

/// `h·|λ|` at or above which a DOPRI5 step counts as held by stability (its real stability
/// interval ends at −3.307; the step-size controller keeps a stability-bound step just below).
const STIFF_H_LAMBDA: f64 = 3.0;
/// Consecutive stability-held DOPRI5 steps before switching to RODAS4.
const STIFF_STEPS: u32 = 15;
/// Consecutive RODAS4 steps that cost more per simulated second than stable DOPRI5 steps would
/// before switching back (the first of them after a switch grow the step from DOPRI5's).
const NONSTIFF_STEPS: u32 = 15;
/// The longest RODAS4 step, seconds (or `h_max_secs` if shorter). Its dense output is cubic, and
/// live streams and the playground receive a step's samples at once: a settled grasp would
/// otherwise take steps of seconds.
pub const RODAS4_H_MAX_SECS: f64 = 0.1;
/// Evaluations of a DOPRI5 step (FSAL).
const DOPRI5_EVALS: f64 = 6.0;

/// Which method takes the steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActiveMethod {
    /// Explicit Dormand–Prince 5(4).
    Dopri5,
    /// Rosenbrock RODAS4.
    Rodas4,
}

/// DOPRI5 and RODAS4 with the same tolerances, switching where one is cheaper:
///
/// * It starts with [`Dopri5`]. After 15 (`STIFF_STEPS`) consecutive accepted steps whose
///   [`Dopri5::stiffness_estimate`] `h·|λ|` is at least 3.0 (the step held at the edge of the
///   stability interval), the next step is [`Rodas4`]'s, from DOPRI5's state and derivative.
/// * It goes back to DOPRI5 when 15 (`NONSTIFF_STEPS`) consecutive RODAS4 steps each cost more
///   evaluations per simulated second than DOPRI5 at its stable step `3.0/|λ|` would, `|λ|` the
///   spectral radius of RODAS4's Jacobian ([`Rodas4`] estimates it by power iteration).
/// * RODAS4's steps are at most [`RODAS4_H_MAX_SECS`].
/// * [`Stepper::reset`] starts again with DOPRI5.
/// * `max_steps` bounds each method's attempts; [`Stepper::stats`] adds the two methods' counts.
///
/// Every choice depends on the computed values only, so runs are deterministic, and bit-identical
/// wherever the two methods are.
#[derive(Debug, Clone)]
pub struct Dopri5Rodas4 {
    dopri5: Dopri5,
    rodas4: Rodas4,
    /// The method of the last step (whose dense output and state are current).
    last: ActiveMethod,
    /// The method of the next step.
    next: ActiveMethod,
    /// Consecutive steps that favour the other method.
    streak: u32,
    /// `|λ|` (1/s) last estimated, by DOPRI5 or from RODAS4's Jacobian.
    lambda_per_s: f64,
    /// Switches so far.
    switches: u64,
}

impl Dopri5Rodas4 {
    /// Creates the integrator at `(t0_secs, y0)`; `opts` applies to both methods.
    ///
    /// # Errors
    /// The first invalid field of `opts`, or `t0_secs` not finite.
    pub fn new(opts: Dopri5Options, t0_secs: f64, y0: &[f64]) -> Result<Self, OptionsError> {
        Ok(Self {
            dopri5: Dopri5::new(opts, t0_secs, y0)?,
            rodas4: Rodas4::new(
                Dopri5Options {
                    h_max_secs: opts.h_max_secs.min(RODAS4_H_MAX_SECS),
                    ..opts
                },
                t0_secs,
                y0,
            )?,
            last: ActiveMethod::Dopri5,
            next: ActiveMethod::Dopri5,
            streak: 0,
            lambda_per_s: 0.0,
            switches: 0,
        })
    }

    /// The method that took the last step.
    pub fn method(&self) -> ActiveMethod {
        self.last
    }

    /// Switches between the methods so far.
    pub fn switches(&self) -> u64 {
        self.switches
    }

    /// After a DOPRI5 step: counts stability-held steps, hands over when enough follow.
    fn after_dopri5(&mut self) {
        let h = self.dopri5.t_secs() - self.dopri5.t_prev_secs();
        match self.dopri5.stiffness_estimate() {
            Some(h_lambda) if h_lambda >= STIFF_H_LAMBDA => {
                self.streak += 1;
                self.lambda_per_s = h_lambda / h;
            }
            _ => self.streak = 0,
        }
        if self.streak >= STIFF_STEPS {
            let h_next = self.dopri5.next_step_secs().unwrap_or(h);
            let (t, y, f) = (self.dopri5.t_secs(), self.dopri5.y(), self.dopri5.f());
            self.rodas4.take_over(t, y, f, h_next);
            self.next = ActiveMethod::Rodas4;
            self.streak = 0;
            self.switches += 1;
        }
    }

    /// After a RODAS4 step of `h` that took `evals` evaluations: hands back when DOPRI5 has
    /// been cheaper for long enough.
    fn after_rodas4(&mut self, evals: u64) {
        let h = self.rodas4.t_secs() - self.rodas4.t_prev_secs();
        self.lambda_per_s = self.rodas4.spectral_radius_estimate();
        #[expect(clippy::cast_precision_loss, reason = "evaluations per step are few")]
        let rodas_per_s = evals as f64 / h;
        let dopri_per_s = DOPRI5_EVALS * self.lambda_per_s / STIFF_H_LAMBDA;
        if rodas_per_s > dopri_per_s {
            self.streak += 1;
        } else {
            self.streak = 0;
        }
        if self.streak >= NONSTIFF_STEPS {
            let h_next = STIFF_H_LAMBDA / self.lambda_per_s;
            let (t, y, f) = (self.rodas4.t_secs(), self.rodas4.y(), self.rodas4.f());
            self.dopri5
                .take_over(t, y, f, h_next.min(self.rodas4.next_step_secs()));
            self.next = ActiveMethod::Dopri5;
            self.streak = 0;
            self.switches += 1;
        }
    }
}

/// `$call` on the method that took the last step (its state and dense output are current).
macro_rules! on_last {
    ($self:ident.$call:ident($($arg:expr),*)) => {
        match $self.last {
            ActiveMethod::Dopri5 => $self.dopri5.$call($($arg),*),
            ActiveMethod::Rodas4 => $self.rodas4.$call($($arg),*),
        }
    };
}

impl Stepper for Dopri5Rodas4 {
    fn step<S: OdeSystem>(&mut self, sys: &mut S, t_end_secs: f64) -> StepResult<S::Error> {
        match self.next {
            ActiveMethod::Dopri5 => {
                self.dopri5.step(sys, t_end_secs)?;
                self.last = ActiveMethod::Dopri5;
                self.after_dopri5();
            }
            ActiveMethod::Rodas4 => {
                let before = self.rodas4.stats().rhs_evals;
                self.rodas4.step(sys, t_end_secs)?;
                self.last = ActiveMethod::Rodas4;
                self.after_rodas4(self.rodas4.stats().rhs_evals - before);
            }
        }
        Ok(())
    }

    fn t_secs(&self) -> f64 {
        on_last!(self.t_secs())
    }

    fn t_prev_secs(&self) -> f64 {
        on_last!(self.t_prev_secs())
    }

    fn y(&self) -> &[f64] {
        on_last!(self.y())
    }

    fn interpolate(&self, t_secs: f64, out: &mut [f64]) {
        on_last!(self.interpolate(t_secs, out));
    }

    fn reset(&mut self, t_secs: f64, y: &[f64]) {
        self.dopri5.reset(t_secs, y);
        self.rodas4.reset(t_secs, y);
        self.last = ActiveMethod::Dopri5;
        self.next = ActiveMethod::Dopri5;
        self.streak = 0;
    }

    fn stats(&self) -> StepStats {
        let (a, b) = (self.dopri5.stats(), self.rodas4.stats());
        StepStats {
            accepted_steps: a.accepted_steps + b.accepted_steps,
            rejected_steps: a.rejected_steps + b.rejected_steps,
            rhs_evals: a.rhs_evals + b.rhs_evals,
        }
    }
}
