//! The run options of a scenario: duration, sampling, integrator, friction, speed bound and the health map.

use std::collections::BTreeMap;

use crate::health::{Action, EventKind, HealthPolicy};
use crate::integrate::Dopri5Options;
use crate::simulation::{IntegratorSpec, RunOptions};

use super::{
    Low, MAX_DURATION_SECS, MAX_GAIN, MAX_LENGTH_M, MAX_RK4_STEPS, MAX_SAMPLES, MIN_RTOL, check,
    non_negative, positive, show, sim_error,
};
use crate::scenario::{IntegratorConfig, Scenario, ScenarioError};

pub(super) fn build_options(sc: &Scenario) -> Result<RunOptions, ScenarioError> {
    let duration = positive("duration_secs", sc.duration_secs, MAX_DURATION_SECS)?;
    let interval = positive(
        "sample_interval_secs",
        sc.sample_interval_secs,
        MAX_DURATION_SECS,
    )?;
    let samples = duration / interval;
    if samples > MAX_SAMPLES {
        return Err(ScenarioError::invalid(
            "sample_interval_secs",
            format!(
                "duration_secs / sample_interval_secs gives {} samples, more than the {} \
                 allowed; use a larger interval, got {}",
                show(samples),
                show(MAX_SAMPLES),
                show(interval)
            ),
        ));
    }
    let integrator = match &sc.integrator {
        IntegratorConfig::Dopri5(d) | IntegratorConfig::Dopri5Rodas4(d) => {
            let rtol = check("integrator.rtol", d.rtol, Low::AtLeast(MIN_RTOL), 1.0)?;
            if rtol >= 1.0 {
                return Err(ScenarioError::invalid(
                    "integrator.rtol",
                    format!("must be < 1, got {}", show(rtol)),
                ));
            }
            let defaults = Dopri5Options::default();
            let o = Dopri5Options {
                rtol,
                atol: positive("integrator.atol", d.atol, 1.0)?,
                h_init_secs: d
                    .h_init_secs
                    .map(|h| positive("integrator.h_init_secs", h, MAX_DURATION_SECS))
                    .transpose()?,
                h_max_secs: d
                    .h_max_secs
                    .map(|h| positive("integrator.h_max_secs", h, MAX_DURATION_SECS))
                    .transpose()?
                    .unwrap_or(defaults.h_max_secs),
                max_steps: match d.max_steps {
                    None => defaults.max_steps,
                    Some(0) => {
                        return Err(ScenarioError::invalid(
                            "integrator.max_steps",
                            "must be >= 1, got 0",
                        ));
                    }
                    Some(n) => n,
                },
            };
            if let IntegratorConfig::Dopri5(_) = &sc.integrator {
                IntegratorSpec::Dopri5(o)
            } else {
                IntegratorSpec::Dopri5Rodas4(o)
            }
        }
        IntegratorConfig::Rk4(r) => {
            let dt = positive("integrator.dt_secs", r.dt_secs, MAX_DURATION_SECS)?;
            let steps = duration / dt;
            if steps > MAX_RK4_STEPS {
                return Err(ScenarioError::invalid(
                    "integrator.dt_secs",
                    format!(
                        "duration_secs / dt_secs gives {} steps, more than the {} allowed; \
                         use a larger step, got {}",
                        show(steps),
                        show(MAX_RK4_STEPS),
                        show(dt)
                    ),
                ));
            }
            IntegratorSpec::Rk4 { dt_secs: dt }
        }
    };
    let defaults = RunOptions::default();
    let options = RunOptions {
        duration_secs: duration,
        sample_interval_secs: interval,
        integrator,
        friction_coefficient: sc
            .friction_coefficient
            .map(|mu| positive("friction_coefficient", mu, MAX_GAIN))
            .transpose()?,
        max_initial_gap_m: match sc.max_initial_gap_m {
            None => defaults.max_initial_gap_m,
            Some(g) => non_negative("max_initial_gap_m", g, MAX_LENGTH_M)?,
        },
        health: build_health(&sc.health)?,
        ..defaults
    };
    options.validate().map_err(sim_error)?;
    Ok(options)
}

pub(super) fn build_health(
    overrides: &BTreeMap<EventKind, Action>,
) -> Result<HealthPolicy, ScenarioError> {
    overrides
        .iter()
        .try_fold(HealthPolicy::default(), |policy, (&kind, &action)| {
            policy.with(kind, action).map_err(|_| {
                ScenarioError::invalid(
                    format!("health.{}", kind.key()),
                    "must be \"stop\": the run has no way to go on after it, got \"record\"",
                )
            })
        })
}
