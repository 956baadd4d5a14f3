//! Output samples on the uniform grid, by dense output.

use super::rhs::forward_at;
use super::{SampleView, Simulation};

impl Simulation {
    /// Time of output sample `k`: `k · sample_interval_secs`, the last one at the duration.
    pub(super) fn sample_time(&self, k: u64) -> f64 {
        if k + 1 >= self.n_samples {
            self.options.duration_secs
        } else {
            k as f64 * self.options.sample_interval_secs
        }
    }

    /// Emits, by dense output, every sample whose time is at most `up_to_secs`.
    pub(super) fn emit_samples(
        &mut self,
        up_to_secs: f64,
        observer: &mut dyn FnMut(&SampleView<'_>),
    ) {
        while self.next_sample < self.n_samples {
            let t = self.sample_time(self.next_sample);
            if t > up_to_secs {
                break;
            }
            let mut s = self.state;
            // The right-hand side's scratch serves as the sample's: it no longer holds the
            // FSAL stage once the step is accepted. Warm starts come from the current state.
            self.rhs_last.0 = f64::NAN;
            let data = &mut *self.rhs_data;
            data.hints = self.data.hints;
            let evaluated = forward_at(
                &self.model,
                self.controller.as_ref(),
                &self.integrator,
                t,
                &mut self.y_buf,
                &mut s,
                data,
            );
            if evaluated.is_ok() {
                observer(&SampleView {
                    model: &self.model,
                    controller: self.controller.as_ref(),
                    state: &s,
                    data,
                });
            }
            self.next_sample += 1;
        }
    }
}
