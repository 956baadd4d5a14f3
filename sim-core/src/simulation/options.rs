//! The run's settings: [`IntegratorSpec`], [`RunOptions`] and their validation; the uniform sample grid.

use super::SimError;
use crate::health::HealthPolicy;
use crate::integrate::Dopri5Options;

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
    /// DOPRI5 switching to the Rosenbrock method RODAS4 where a stiff mode holds the step
    /// ([`crate::integrate::Dopri5Rodas4`]); the options apply to both.
    Dopri5Rodas4(Dopri5Options),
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

/// Samples of a run of `duration` at spacing `interval`: `0, Δ, 2Δ, …` and the duration itself
/// (a grid point within 1e-9 Δ of the duration counts as the duration).
pub(super) fn sample_count(duration: f64, interval: f64) -> u64 {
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

pub(super) fn check_option(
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
            IntegratorSpec::Dopri5(o) | IntegratorSpec::Dopri5Rodas4(o) => {
                o.validate().map_err(SimError::from)
            }
        }
    }
}
