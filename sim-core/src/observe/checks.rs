//! [`RunChecks`]: the numerical health of a run, from its samples.

use super::Observables;

/// Numerical health of a run, from its samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunChecks {
    /// For laws with a potential (the shaping controller), the largest
    /// `|V(t) + ∫₀ᵗ W dt − V(0)| / V(0)` (eqs. 30–31); for the others the largest
    /// `|T(t) − T(0) − ∫₀ᵗ uᵀq̇ dt|` relative to the largest kinetic energy or work seen
    /// (the work–energy balance: constraint forces do no work).
    pub energy_balance_rel_err: f64,
    /// The largest position residual of the contact and rolling constraints (m).
    pub max_constraint_residual_m: f64,
}

impl RunChecks {
    /// The checks over a run's samples (NaN for an empty run).
    pub fn from_samples(samples: &[Observables]) -> Self {
        let Some(first) = samples.first() else {
            return Self {
                energy_balance_rel_err: f64::NAN,
                max_constraint_residual_m: f64::NAN,
            };
        };
        let max_constraint_residual_m = samples
            .iter()
            .fold(0.0_f64, |m, o| m.max(o.max_position_residual_m));
        let energy_balance_rel_err = if first.lyapunov_v_j.is_finite() {
            let v0 = first.lyapunov_v_j;
            samples.iter().fold(0.0_f64, |m, o| {
                m.max((o.lyapunov_v_j + o.dissipated_j - v0).abs() / v0)
            })
        } else {
            let scale = samples.iter().fold(f64::MIN_POSITIVE, |m, o| {
                m.max(o.kinetic_energy_j).max(o.actuator_work_j.abs())
            });
            samples.iter().fold(0.0_f64, |m, o| {
                m.max(
                    (o.kinetic_energy_j - first.kinetic_energy_j - o.actuator_work_j).abs() / scale,
                )
            })
        };
        Self {
            energy_balance_rel_err,
            max_constraint_residual_m,
        }
    }
}
