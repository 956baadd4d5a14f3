//! [`RunChecks`]: the numerical health of a run, from its samples — all at once
//! ([`RunChecks::from_samples`]) or one sample at a time ([`ChecksTracker`]), with the same
//! result.

use super::Observables;

/// Numerical health of a run, from its samples: the run-wide quantities of the column table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunChecks {
    /// For laws with a potential (the shaping controller), the largest
    /// `|V(t) + ∫₀ᵗ W dt − V(0)| / V(0)` (eqs. 30–31); for the others the largest
    /// `|T(t) − T(0) − ∫₀ᵗ uᵀq̇ dt|` relative to the largest kinetic energy or work seen
    /// (the work–energy balance: constraint forces do no work).
    pub energy_balance_rel_err: f64,
    /// The largest position residual of the contact and rolling constraints (m).
    pub max_position_residual_m: f64,
    /// The largest velocity residual of the constraints (m/s).
    pub max_velocity_residual_m_per_s: f64,
}

impl RunChecks {
    /// The checks over a run's samples (NaN for an empty run).
    pub fn from_samples(samples: &[Observables]) -> Self {
        let mut tracker = ChecksTracker::default();
        for o in samples {
            tracker.add(o);
        }
        tracker.checks()
    }
}

/// [`RunChecks`] kept up to date sample by sample (live sessions, sweeps), without keeping the
/// samples: the same values as [`RunChecks::from_samples`] over the samples added.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChecksTracker {
    /// `V(0)` (laws with a potential) or `T(0)`, from the first sample.
    first: Option<(f64, f64)>,
    /// Largest absolute energy-balance error.
    max_error: f64,
    /// Largest kinetic energy or |work| (laws without a potential).
    scale: f64,
    max_position_residual_m: f64,
    max_velocity_residual_m_per_s: f64,
}

impl ChecksTracker {
    /// Takes one more sample into account.
    pub fn add(&mut self, o: &Observables) {
        let (v0, t0) = *self
            .first
            .get_or_insert((o.lyapunov_v_j, o.kinetic_energy_j));
        let error = if v0.is_finite() {
            o.lyapunov_v_j + o.dissipated_j - v0
        } else {
            self.scale = self
                .scale
                .max(o.kinetic_energy_j)
                .max(o.actuator_work_j.abs());
            o.kinetic_energy_j - t0 - o.actuator_work_j
        };
        self.max_error = self.max_error.max(error.abs());
        self.max_position_residual_m = self.max_position_residual_m.max(o.max_position_residual_m);
        self.max_velocity_residual_m_per_s = self
            .max_velocity_residual_m_per_s
            .max(o.max_velocity_residual_m_per_s);
    }

    /// The checks over the samples added so far (NaN before the first).
    pub fn checks(&self) -> RunChecks {
        let Some((v0, _)) = self.first else {
            return RunChecks {
                energy_balance_rel_err: f64::NAN,
                max_position_residual_m: f64::NAN,
                max_velocity_residual_m_per_s: f64::NAN,
            };
        };
        let scale = if v0.is_finite() {
            v0
        } else {
            self.scale.max(f64::MIN_POSITIVE)
        };
        RunChecks {
            energy_balance_rel_err: self.max_error / scale,
            max_position_residual_m: self.max_position_residual_m,
            max_velocity_residual_m_per_s: self.max_velocity_residual_m_per_s,
        }
    }
}
