//! [`ChecksFold`]: [`RunChecks`] folded over a run's samples one at a time, so that a live run
//! that keeps only its newest samples reports the checks of the whole run; equal, bit for bit,
//! to [`RunChecks::from_samples`] over every sample (tested against it).

use crate::observe::{Observables, RunChecks};

/// The running maxima behind [`RunChecks`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChecksFold {
    /// The first sample's `V` and kinetic energy, once there is one.
    first: Option<(f64, f64)>,
    /// The largest constraint residual.
    residual_m: f64,
    /// With a potential: the largest `|V + ∫W − V0| / V0`; without: the largest
    /// `|T − T0 − ∫uᵀq̇|`.
    energy_error: f64,
    /// Without a potential: the largest kinetic energy or `|∫uᵀq̇|` (at least the smallest
    /// positive number).
    energy_scale: f64,
}

impl ChecksFold {
    /// Takes in one more sample.
    pub fn push(&mut self, o: &Observables) {
        let (v0, t0) = *self.first.get_or_insert_with(|| {
            self.energy_scale = f64::MIN_POSITIVE;
            (o.lyapunov_v_j, o.kinetic_energy_j)
        });
        self.residual_m = self.residual_m.max(o.max_position_residual_m);
        if v0.is_finite() {
            let e = (o.lyapunov_v_j + o.dissipated_j - v0).abs() / v0;
            self.energy_error = self.energy_error.max(e);
        } else {
            self.energy_scale = self
                .energy_scale
                .max(o.kinetic_energy_j)
                .max(o.actuator_work_j.abs());
            let e = (o.kinetic_energy_j - t0 - o.actuator_work_j).abs();
            self.energy_error = self.energy_error.max(e);
        }
    }

    /// The checks over the samples so far (NaN before the first).
    pub fn checks(&self) -> RunChecks {
        match self.first {
            None => RunChecks::from_samples(&[]),
            // Dividing by the final scale once gives the same bits as dividing each term:
            // correctly rounded division by a positive number keeps the order.
            Some((v0, _)) => RunChecks {
                energy_balance_rel_err: if v0.is_finite() {
                    self.energy_error
                } else {
                    self.energy_error / self.energy_scale
                },
                max_constraint_residual_m: self.residual_m,
            },
        }
    }
}
