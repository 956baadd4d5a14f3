//! Admission: what a client submits ([`JobInput`]), the server's limits ([`JobLimits`]) and
//! the full validation that turns a submission into its canonical, stored form.

use super::error::JobError;

use sim_core::scenario::{Scenario, Sweep};

use crate::service::store::JobKind;

/// Limits on what a job may ask for.
#[derive(Clone, Debug)]
pub struct JobLimits {
    /// Jobs waiting for a worker; more are refused with 503 and `Retry-After`.
    pub max_queued: usize,
    /// Longest simulated duration of one run (s).
    pub max_duration_secs: f64,
    /// Most samples one run may record.
    pub max_samples: u64,
    /// Most runs in one sweep.
    pub max_sweep_runs: usize,
}

impl Default for JobLimits {
    fn default() -> Self {
        Self {
            max_queued: 10_000,
            max_duration_secs: 600.0,
            max_samples: 1_000_000,
            max_sweep_runs: 10_000,
        }
    }
}

/// What a client submits: a scenario, a preset by name, or a sweep.
#[derive(Clone, Debug)]
pub enum JobInput {
    /// One scenario.
    Scenario(Box<Scenario>),
    /// A sweep.
    Sweep(Box<Sweep>),
}

/// The canonical form of a validated submission.
pub(super) struct Admitted {
    pub(super) kind: JobKind,
    pub(super) spec: String,
    pub(super) total: u64,
}

/// Number of samples a scenario records: both ends of the duration included.
pub(super) fn sample_count(s: &Scenario) -> u64 {
    let n = (s.duration_secs / s.sample_interval_secs).floor();
    if n.is_finite() && n >= 0.0 {
        // Saturating: huge counts are refused by the limit check anyway.
        #[expect(
            clippy::cast_possible_truncation,
            clippy::cast_sign_loss,
            reason = "finite, non-negative and floored; `as` saturates at u64::MAX"
        )]
        let n = n as u64;
        n.saturating_add(1)
    } else {
        u64::MAX
    }
}

impl JobLimits {
    pub(super) fn check_scenario(&self, s: &Scenario, path: &str) -> Result<(), JobError> {
        let field = |f: &str| {
            if path.is_empty() {
                f.to_owned()
            } else {
                format!("{path}.{f}")
            }
        };
        if s.duration_secs > self.max_duration_secs {
            return Err(JobError::Limit {
                field: field("duration_secs"),
                reason: format!(
                    "must be <= {} s on this server, got {}",
                    self.max_duration_secs, s.duration_secs
                ),
            });
        }
        let n = sample_count(s);
        if n > self.max_samples {
            return Err(JobError::Limit {
                field: field("sample_interval_secs"),
                reason: format!(
                    "the run would record {n} samples; at most {} on this server",
                    self.max_samples
                ),
            });
        }
        Ok(())
    }

    /// Validates a submission fully (the scenario builds and its initial state projects onto
    /// contact; a sweep expands and each point builds) and returns its canonical form.
    pub(super) fn admit(&self, input: &JobInput) -> Result<Admitted, JobError> {
        match input {
            JobInput::Scenario(s) => {
                self.check_scenario(s, "scenario")?;
                s.build()
                    .and_then(sim_core::scenario::BuiltScenario::start)
                    .map_err(|e| JobError::Invalid(e.under("scenario")))?;
                Ok(Admitted {
                    kind: JobKind::Run,
                    spec: s.to_json_pretty(),
                    total: sample_count(s),
                })
            }
            JobInput::Sweep(sw) => {
                let plan = sw.plan().map_err(|e| JobError::Invalid(e.under("sweep")))?;
                if plan.len() > self.max_sweep_runs {
                    return Err(JobError::Limit {
                        field: "sweep.parameters".into(),
                        reason: format!(
                            "the sweep has {} runs; at most {} on this server",
                            plan.len(),
                            self.max_sweep_runs
                        ),
                    });
                }
                for index in 0..plan.len() {
                    let at = format!("runs[{index}]");
                    let p = plan
                        .run(index)
                        .map_err(|e| JobError::Invalid(e.under(&at)))?;
                    self.check_scenario(&p.scenario, &at)?;
                    p.scenario
                        .build()
                        .map_err(|e| JobError::Invalid(e.under(&at)))?;
                }
                Ok(Admitted {
                    kind: JobKind::Sweep,
                    spec: sw.to_json_pretty(),
                    total: plan.len() as u64,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use sim_core::scenario::presets;

    use super::*;

    /// The field a refusal names.
    fn field(e: &JobError) -> Option<&str> {
        match e {
            JobError::Limit { field, .. } => Some(field),
            JobError::Invalid(e) => Some(e.field()),
            _ => None,
        }
    }

    #[test]
    fn a_scenario_error_names_the_field_under_its_root() {
        let mut s: serde_json::Value =
            serde_json::from_str(&presets::get("fig7_shaping_90").unwrap().to_json_pretty())
                .unwrap();
        s["object"]["shape"]["radius_m"] = serde_json::Value::from(-0.01);
        let input = JobInput::Scenario(Box::new(Scenario::from_json(&s.to_string()).unwrap()));
        let Err(err) = JobLimits::default().admit(&input) else {
            panic!("admitted")
        };
        assert_eq!(field(&err), Some("scenario.object.shape.radius_m"));
        assert!(err.to_string().contains("must be > 0"), "{err}");
    }

    #[test]
    fn limits_refuse_long_runs_and_many_samples() {
        let mut s = presets::get("fig7_shaping_90").unwrap();
        let limits = JobLimits {
            max_duration_secs: 10.0,
            max_samples: 1000,
            ..JobLimits::default()
        };
        s.duration_secs = 20.0;
        let e = limits.check_scenario(&s, "scenario").unwrap_err();
        assert_eq!(field(&e), Some("scenario.duration_secs"));
        s.duration_secs = 5.0;
        let e = limits.check_scenario(&s, "").unwrap_err();
        assert_eq!(field(&e), Some("sample_interval_secs"));
        s.sample_interval_secs = 0.01;
        assert!(limits.check_scenario(&s, "").is_ok());
        assert_eq!(sample_count(&s), 501);
    }
}
