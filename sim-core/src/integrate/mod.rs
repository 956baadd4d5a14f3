//! Deterministic, allocation-free-per-step ODE integrators (RK4, DOPRI5, RODAS4 and DOPRI5 switching to RODAS4) with dense output and event location; every step lands on or before the requested end time.
//!
//! # Overview
//!
//! * [`OdeSystem`] is the right-hand side `y' = f(t, y)`; it may fail, and the failure is
//!   propagated unchanged inside [`IntegrateError::Rhs`].
//! * [`Rk4`] (classic fixed-step Runge–Kutta 4) and [`Dopri5`] (adaptive Dormand–Prince
//!   5(4) after Hairer's `DOPRI5`) both implement [`Stepper`], the step-by-step interface a
//!   simulation loop drives: [`Stepper::step`] advances by one accepted step, never past the
//!   given end time, and [`Stepper::interpolate`] evaluates the dense output on the last step.
//! * [`Rodas4`] (the Rosenbrock method of Hairer & Wanner, order 4(3), L-stable, with a
//!   finite-difference Jacobian) takes steps that no stability limit holds, and
//!   [`Dopri5Rodas4`] switches between DOPRI5 and RODAS4 where one is cheaper (a fast damped
//!   mode holds DOPRI5's step on a settled grasp).
//! * [`Integrator`] is an enum over RK4, DOPRI5 and the switching pair, so a simulation can hold
//!   any without generics.
//! * [`locate_root`] brackets the time of a sign change of a scalar event function evaluated on
//!   the dense output.
//!
//! # Determinism
//!
//! All buffers are allocated in the constructors; a step allocates nothing. Arithmetic is plain
//! IEEE-754 `+ - * /` in a fixed order (no fused multiply-add, no threads, no randomness), and the
//! only transcendental functions (`sqrt`, `pow`) come from `libm`, so a run is bit-identical on
//! x86-64 and wasm32.
//!
//! # State invariant
//!
//! After every successful [`Stepper::step`], `t_prev_secs() < t_secs() <= t_end_secs`, `y()` is
//! the (finite) solution at `t_secs()`, and the dense output covers `[t_prev_secs(), t_secs()]`.
//! When a call returns an error, the time and state are those of the last accepted step (only
//! the counters may have changed).

mod dopri5;
mod event;
mod lu;
mod rk4;
mod rodas4;
mod switching;

#[cfg(test)]
mod stiff_tests;
#[cfg(test)]
mod tests;

pub use dopri5::{Dopri5, Dopri5Options};
pub use event::{MAX_ROOT_ITERATIONS, locate_root};
pub use rk4::Rk4;
pub use rodas4::Rodas4;
pub use switching::{ActiveMethod, Dopri5Rodas4, RODAS4_H_MAX_SECS};

/// The right-hand side of a first-order ODE system `y' = f(t, y)`, `y ∈ ℝⁿ`.
///
/// `rhs` takes `&mut self` so a physics model can reuse its own scratch buffers.
pub trait OdeSystem {
    /// Error reported by the right-hand side (e.g. a singular constraint matrix); integrators
    /// return it unchanged inside [`IntegrateError::Rhs`].
    type Error;

    /// Dimension `n` of the state vector; must stay constant while an integrator uses it.
    fn dim(&self) -> usize;

    /// Writes `f(t_secs, y)` into `dydt` (`y.len() == dydt.len() == self.dim()`).
    ///
    /// # Errors
    ///
    /// Any model failure; the integrator aborts the current step and propagates it.
    fn rhs(&mut self, t_secs: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Self::Error>;

    /// The right-hand side depends on the first `coupled_dim()` components of `y` only; the
    /// rest are quadratures (running integrals that nothing reads back). Default: all of them.
    /// [`Rodas4`] differentiates over these components only.
    fn coupled_dim(&self) -> usize {
        self.dim()
    }
}

/// Why a step could not be taken. `E` is the [`OdeSystem::Error`] of the system being integrated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegrateError<E> {
    /// The right-hand side failed; its error is carried unchanged.
    #[error("right-hand side failed: {0}")]
    Rhs(E),
    /// The adaptive step size fell below the resolution of `t` (`0.1·h ≤ ε·|t|`, or `h` is 0):
    /// typically a singularity or extreme stiffness.
    #[error("step size too small at t = {t_secs} s: h = {h_secs} s")]
    StepSizeTooSmall {
        /// Time of the last accepted step, seconds.
        t_secs: f64,
        /// The step size that would have been tried next, seconds.
        h_secs: f64,
    },
    /// More than `max_steps` step attempts (accepted + rejected) since construction or the
    /// last [`Stepper::reset`].
    #[error("step budget of {max_steps} attempts exhausted at t = {t_secs} s")]
    TooManySteps {
        /// Time of the last accepted step, seconds.
        t_secs: f64,
        /// The limit that was exceeded.
        max_steps: u64,
    },
    /// The solution or its derivative became NaN or infinite ([`Dopri5`] first retries with
    /// smaller steps, since an overflow may come from a too large trial step).
    #[error("solution became non-finite after t = {t_secs} s")]
    NonFinite {
        /// Time of the last finite state, seconds.
        t_secs: f64,
    },
    /// `t_end_secs` is not strictly ahead of the current time (or is NaN); integrators only
    /// step forward.
    #[error("end time {t_end_secs} s is not after the current time {t_secs} s")]
    EndTimeNotAhead {
        /// Current time, seconds.
        t_secs: f64,
        /// The requested end time, seconds.
        t_end_secs: f64,
    },
    /// The system's dimension differs from the integrator's state length.
    #[error("system dimension {system_dim} differs from the integrator state length {state_len}")]
    DimensionMismatch {
        /// Length of the integrator's state vector.
        state_len: usize,
        /// `OdeSystem::dim()` of the system passed to `step`.
        system_dim: usize,
    },
}

/// What a step returns: `E` is the [`OdeSystem::Error`] of the system being integrated.
pub type StepResult<E> = Result<(), IntegrateError<E>>;

/// An invalid integrator option: names the field, the requirement and the offending value.
///
/// Displays as e.g. `rtol: must be > 0 and finite, got 0`.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{field}: {requirement}, got {value}")]
pub struct OptionsError {
    /// Name of the offending field, e.g. `"rtol"`.
    pub field: &'static str,
    /// What the field must satisfy, e.g. `"must be > 0 and finite"`.
    pub requirement: &'static str,
    /// The rejected value (integers converted to `f64`).
    pub value: f64,
}

/// Work counters, cumulative since construction ([`Stepper::reset`] does not clear them).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepStats {
    /// Accepted steps.
    pub accepted_steps: u64,
    /// Rejected step attempts (always 0 for [`Rk4`]).
    pub rejected_steps: u64,
    /// Calls of [`OdeSystem::rhs`] (successful or not).
    pub rhs_evals: u64,
}

/// Step-by-step interface shared by [`Rk4`], [`Dopri5`] and [`Integrator`].
///
/// Typical loop: sample a uniform output grid from the dense output and watch an event
/// function `g(y)` (a sketch, not compiled):
///
/// ```text
/// let mut k = 1; // next output index; t_out = t0 + k·dt_out avoids accumulating round-off
/// while integ.t_secs() < t_final_secs {
///     let g_lo = g(integ.y());
///     integ.step(&mut sys, t_final_secs)?;
///     let event = locate_root(integ.t_prev_secs(), integ.t_secs(), g_lo, g(integ.y()),
///         |t| { integ.interpolate(t, &mut buf); Ok(g(&buf)) }, 1e-9)?;
///     let t_stop = event.unwrap_or(integ.t_secs());
///     while t0 + k as f64 * dt_out <= t_stop {
///         integ.interpolate(t0 + k as f64 * dt_out, &mut buf); /* record buf */ k += 1;
///     }
///     if let Some(t_event) = event {
///         integ.interpolate(t_event, &mut buf);
///         /* handle the event: change the state in buf */
///         integ.reset(t_event, &buf);
///     }
/// }
/// ```
pub trait Stepper {
    /// Advances `(t, y)` by one accepted step that never passes `t_end_secs`; the step that
    /// reaches `t_end_secs` sets `t_secs()` to exactly `t_end_secs`.
    ///
    /// # Errors
    ///
    /// [`IntegrateError::Rhs`] when the right-hand side fails, and the other
    /// [`IntegrateError`] variants as documented there. On error the state is unchanged.
    ///
    /// The last right-hand-side evaluation of a successful step is `f(t_secs(), y())`, at the
    /// new point ("first same as last": DOPRI5's stage 7, RK4's evaluation for its dense
    /// output), so a caller that keeps what that evaluation derived has it for the new state.
    fn step<S: OdeSystem>(&mut self, sys: &mut S, t_end_secs: f64) -> StepResult<S::Error>;

    /// Calls [`Stepper::step`] until `t_secs() == t_end_secs` (no-op if already there).
    ///
    /// # Errors
    ///
    /// The first error of [`Stepper::step`]; [`IntegrateError::EndTimeNotAhead`] if
    /// `t_end_secs < t_secs()` or is NaN.
    fn advance_to<S: OdeSystem>(&mut self, sys: &mut S, t_end_secs: f64) -> StepResult<S::Error> {
        if self.t_secs() == t_end_secs {
            return Ok(());
        }
        while self.t_secs() < t_end_secs {
            self.step(sys, t_end_secs)?;
        }
        if self.t_secs() == t_end_secs {
            Ok(())
        } else {
            Err(IntegrateError::EndTimeNotAhead {
                t_secs: self.t_secs(),
                t_end_secs,
            })
        }
    }

    /// Current time, seconds.
    fn t_secs(&self) -> f64;

    /// Start time of the last accepted step, seconds (equals `t_secs()` before the first step
    /// and right after [`Stepper::reset`]).
    fn t_prev_secs(&self) -> f64;

    /// Current state `y(t_secs())`.
    fn y(&self) -> &[f64];

    /// Dense output: writes the interpolated state at `t_secs` into `out`.
    ///
    /// Meant for `t_secs ∈ [t_prev_secs(), t_secs()]`; outside that interval the polynomial is
    /// extrapolated (inaccurate). At the two endpoints the stored states are returned bit-exactly.
    /// Before the first step (or right after a reset) it returns `y()`.
    ///
    /// # Panics
    ///
    /// If `out.len()` differs from the state length.
    fn interpolate(&self, t_secs: f64, out: &mut [f64]);

    /// Restarts at `(t_secs, y)` after an external change of state (projection, impact, parameter
    /// change). The right-hand side is re-evaluated lazily at the start of the next step, and
    /// the dense output collapses to the point `(t_secs, y)`. [`Dopri5`] also forgets its step
    /// size and controller history, so the next step starts exactly like a fresh integrator.
    /// Counters ([`Stepper::stats`]) are kept; the `max_steps` budget restarts.
    ///
    /// # Panics
    ///
    /// If `y.len()` differs from the state length or `t_secs` is not finite.
    fn reset(&mut self, t_secs: f64, y: &[f64]);

    /// Work counters.
    fn stats(&self) -> StepStats;
}

/// Either integrator behind one concrete type; every [`Stepper`] method forwards.
///
/// Both variants are boxed so the enum is small and its variants equal in size; the box is
/// allocated once, when the enum is built (e.g. with `Integrator::from(rk4)`).
#[derive(Debug, Clone)]
pub enum Integrator {
    /// Fixed-step Runge–Kutta 4.
    Rk4(Box<Rk4>),
    /// Adaptive Dormand–Prince 5(4).
    Dopri5(Box<Dopri5>),
    /// DOPRI5 switching to RODAS4 where a stiff mode holds the step.
    Dopri5Rodas4(Box<Dopri5Rodas4>),
}

impl From<Dopri5Rodas4> for Integrator {
    fn from(value: Dopri5Rodas4) -> Self {
        Self::Dopri5Rodas4(Box::new(value))
    }
}

impl From<Rk4> for Integrator {
    fn from(value: Rk4) -> Self {
        Self::Rk4(Box::new(value))
    }
}

impl From<Dopri5> for Integrator {
    fn from(value: Dopri5) -> Self {
        Self::Dopri5(Box::new(value))
    }
}

impl Stepper for Integrator {
    fn step<S: OdeSystem>(&mut self, sys: &mut S, t_end_secs: f64) -> StepResult<S::Error> {
        match self {
            Self::Rk4(i) => i.step(sys, t_end_secs),
            Self::Dopri5(i) => i.step(sys, t_end_secs),
            Self::Dopri5Rodas4(i) => i.step(sys, t_end_secs),
        }
    }

    fn t_secs(&self) -> f64 {
        match self {
            Self::Rk4(i) => i.t_secs(),
            Self::Dopri5(i) => i.t_secs(),
            Self::Dopri5Rodas4(i) => i.t_secs(),
        }
    }

    fn t_prev_secs(&self) -> f64 {
        match self {
            Self::Rk4(i) => i.t_prev_secs(),
            Self::Dopri5(i) => i.t_prev_secs(),
            Self::Dopri5Rodas4(i) => i.t_prev_secs(),
        }
    }

    fn y(&self) -> &[f64] {
        match self {
            Self::Rk4(i) => i.y(),
            Self::Dopri5(i) => i.y(),
            Self::Dopri5Rodas4(i) => i.y(),
        }
    }

    fn interpolate(&self, t_secs: f64, out: &mut [f64]) {
        match self {
            Self::Rk4(i) => i.interpolate(t_secs, out),
            Self::Dopri5(i) => i.interpolate(t_secs, out),
            Self::Dopri5Rodas4(i) => i.interpolate(t_secs, out),
        }
    }

    fn reset(&mut self, t_secs: f64, y: &[f64]) {
        match self {
            Self::Rk4(i) => i.reset(t_secs, y),
            Self::Dopri5(i) => i.reset(t_secs, y),
            Self::Dopri5Rodas4(i) => i.reset(t_secs, y),
        }
    }

    fn stats(&self) -> StepStats {
        match self {
            Self::Rk4(i) => i.stats(),
            Self::Dopri5(i) => i.stats(),
            Self::Dopri5Rodas4(i) => i.stats(),
        }
    }
}

/// The accessors of [`Stepper`] for an integrator whose [`Core`] is its field `core`.
macro_rules! stepper_accessors {
    () => {
        fn t_secs(&self) -> f64 {
            self.core.t_secs
        }

        fn t_prev_secs(&self) -> f64 {
            self.core.t_prev_secs
        }

        fn y(&self) -> &[f64] {
            &self.core.y
        }

        fn stats(&self) -> StepStats {
            self.core.stats
        }
    };
}
use stepper_accessors;

/// What every integrator keeps besides its stages: the current point `(t, y)`, the start of the
/// last step, whether `f(t, y)` (held by the integrator) is known, and the work counters.
#[derive(Debug, Clone)]
struct Core {
    t_secs: f64,
    t_prev_secs: f64,
    y: Vec<f64>,
    /// The integrator's `f(t, y)` is valid.
    f_valid: bool,
    /// `true` once a step has been taken since construction or reset.
    has_step: bool,
    stats: StepStats,
}

impl Core {
    /// The start `(t0_secs, y0)`.
    ///
    /// # Errors
    /// `t0_secs` not finite.
    fn new(t0_secs: f64, y0: &[f64]) -> Result<Self, OptionsError> {
        if !t0_secs.is_finite() {
            return Err(OptionsError {
                field: "t0_secs",
                requirement: "must be finite",
                value: t0_secs,
            });
        }
        Ok(Self {
            t_secs: t0_secs,
            t_prev_secs: t0_secs,
            y: y0.to_vec(),
            f_valid: false,
            has_step: false,
            stats: StepStats::default(),
        })
    }

    /// The start of every step: checks the preconditions (matching dimension, an end time
    /// ahead), then makes `f = f(t, y)` valid if it is not (after construction or a reset).
    ///
    /// # Errors
    /// [`IntegrateError::DimensionMismatch`], [`IntegrateError::EndTimeNotAhead`], the
    /// right-hand side's error, or [`IntegrateError::NonFinite`] for a non-finite `f`.
    fn begin_step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t_end_secs: f64,
        f: &mut [f64],
    ) -> StepResult<S::Error> {
        let (state_len, system_dim, t_secs) = (self.y.len(), sys.dim(), self.t_secs);
        if state_len != system_dim {
            return Err(IntegrateError::DimensionMismatch {
                state_len,
                system_dim,
            });
        }
        if t_end_secs.is_nan() || t_end_secs <= t_secs {
            return Err(IntegrateError::EndTimeNotAhead { t_secs, t_end_secs });
        }
        if !self.f_valid {
            eval_rhs(sys, &mut self.stats, t_secs, &self.y, f)?;
            if !all_finite(f) {
                return Err(IntegrateError::NonFinite { t_secs });
            }
            self.f_valid = true;
        }
        Ok(())
    }

    /// Moves on to the accepted step ending at `t_new` (the integrator has swapped the new
    /// state into `y`).
    fn accept(&mut self, t_new: f64) {
        self.t_prev_secs = self.t_secs;
        self.t_secs = t_new;
        self.has_step = true;
        self.stats.accepted_steps += 1;
    }

    /// The dense output at the ends of the last step, where the stored states are returned
    /// bit-exactly: writes `y` (at `t`, or the only point before a first step) or `y_prev`
    /// (the state at `t_prev`) into `out` and returns `true`; `false` inside the step, for the
    /// integrator's polynomial.
    ///
    /// # Panics
    /// If `out.len()` differs from the state length.
    fn interpolate_at_ends(&self, t_secs: f64, y_prev: &[f64], out: &mut [f64]) -> bool {
        assert_eq!(out.len(), self.y.len(), "interpolate: output length");
        if !self.has_step || t_secs == self.t_secs {
            out.copy_from_slice(&self.y);
            true
        } else if t_secs == self.t_prev_secs {
            out.copy_from_slice(y_prev);
            true
        } else {
            false
        }
    }

    /// Restarts at `(t_secs, y)`: `f` unknown, no step (see [`Stepper::reset`]).
    ///
    /// # Panics
    /// If `y.len()` differs from the state length or `t_secs` is not finite.
    fn reset(&mut self, t_secs: f64, y: &[f64]) {
        assert_eq!(y.len(), self.y.len(), "reset: state length");
        assert!(
            t_secs.is_finite(),
            "reset: t_secs must be finite, got {t_secs}"
        );
        self.t_secs = t_secs;
        self.t_prev_secs = t_secs;
        self.y.copy_from_slice(y);
        self.f_valid = false;
        self.has_step = false;
    }
}

/// The last step is stretched onto `t_end` if `t + 1.01·h` reaches it (as in dopri5.f).
const LAST_STEP_STRETCH: f64 = 1.01;

/// The guards an adaptive step attempt passes first: the attempt budget, then a step `h` that `t`
/// can still resolve (after trials that overflowed or hit NaN, reported as such).
///
/// # Errors
/// [`IntegrateError::TooManySteps`], [`IntegrateError::NonFinite`] or
/// [`IntegrateError::StepSizeTooSmall`].
fn check_attempt<E>(
    t_secs: f64,
    h_secs: f64,
    attempts: u64,
    max_steps: u64,
    nonfinite_trials: u32,
) -> StepResult<E> {
    if attempts >= max_steps {
        return Err(IntegrateError::TooManySteps { t_secs, max_steps });
    }
    if h_secs.is_nan() || h_secs <= 0.0 || 0.1 * h_secs <= t_secs.abs() * f64::EPSILON {
        return Err(if nonfinite_trials > 0 {
            IntegrateError::NonFinite { t_secs }
        } else {
            IntegrateError::StepSizeTooSmall { t_secs, h_secs }
        });
    }
    Ok(())
}

/// The end of an adaptive step of `h` from `t`: `t + h`, or exactly `t_end` (with `h` set to
/// reach it) when `t + 1.01·h` reaches it; and whether it is that last step.
fn landing(t_secs: f64, h_secs: &mut f64, t_end_secs: f64) -> (f64, bool) {
    if t_secs + LAST_STEP_STRETCH * *h_secs >= t_end_secs {
        *h_secs = t_end_secs - t_secs;
        (t_end_secs, true)
    } else {
        (t_secs + *h_secs, false)
    }
}

/// `ys = y + c·k`, componentwise (a Runge–Kutta stage input with one earlier stage).
fn axpy(ys: &mut [f64], y: &[f64], c: f64, k: &[f64]) {
    for ((ys, y), k) in ys.iter_mut().zip(y).zip(k) {
        *ys = y + c * k;
    }
}

/// Evaluates the right-hand side, counting the call.
fn eval_rhs<S: OdeSystem>(
    sys: &mut S,
    stats: &mut StepStats,
    t_secs: f64,
    y: &[f64],
    dydt: &mut [f64],
) -> StepResult<S::Error> {
    stats.rhs_evals += 1;
    sys.rhs(t_secs, y, dydt).map_err(IntegrateError::Rhs)
}

/// `true` when every component is finite.
fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}
