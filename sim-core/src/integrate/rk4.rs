//! Classic fixed-step Runge–Kutta 4 with cubic Hermite dense output.

use super::{
    Core, IntegrateError, OdeSystem, OptionsError, StepResult, StepStats, Stepper, all_finite,
    axpy, eval_rhs, stepper_accessors,
};

/// Relative slack on the last step: if `t + dt·(1 + LANDING_SLACK)` reaches `t_end`, the step is
/// stretched (by at most this fraction of `dt`) to land exactly on `t_end` instead of leaving a
/// round-off-sized sliver.
const LANDING_SLACK: f64 = 1e-6;

/// Classic 4-stage Runge–Kutta with fixed step `dt_secs` (global error `O(dt⁴)`).
///
/// The step that would pass `t_end_secs` is shortened to land exactly on it (and a step that
/// would end within `1e-6·dt` before it is stretched onto it). `f` is kept at both ends of the
/// last step: the derivative at the new point is evaluated once and reused as the first stage of
/// the next step, so a step costs 4 right-hand-side evaluations (plus 1 after construction or a
/// reset).
///
/// Dense output is cubic Hermite interpolation of `(y, f)` at the two ends of the step: it is
/// exact for cubics, its interpolation error is `O(h⁴)` (≤ `h⁴/384 · max|y⁗|`), i.e. a
/// continuous extension of order 3, matching the `O(dt⁴)` global error of RK4.
#[derive(Debug, Clone)]
pub struct Rk4 {
    dt_secs: f64,
    /// `(t, y)`, `t_prev`, the counters.
    core: Core,
    y_prev: Vec<f64>,
    /// `f(t, y)`; valid iff `core.f_valid`.
    f: Vec<f64>,
    /// `f(t_prev, y_prev)`.
    f_prev: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    y_stage: Vec<f64>,
}

impl Rk4 {
    /// Creates the integrator at `(t0_secs, y0)` with step `dt_secs`; allocates all buffers.
    ///
    /// # Errors
    ///
    /// `dt_secs` not finite and > 0, or `t0_secs` not finite (field `t0_secs`).
    pub fn new(dt_secs: f64, t0_secs: f64, y0: &[f64]) -> Result<Self, OptionsError> {
        if !(dt_secs.is_finite() && dt_secs > 0.0) {
            return Err(OptionsError {
                field: "dt_secs",
                requirement: "must be > 0 and finite",
                value: dt_secs,
            });
        }
        let core = Core::new(t0_secs, y0)?;
        let n = y0.len();
        Ok(Self {
            dt_secs,
            core,
            y_prev: y0.to_vec(),
            f: vec![0.0; n],
            f_prev: vec![0.0; n],
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            y_stage: vec![0.0; n],
        })
    }

    /// The nominal step size, seconds.
    pub fn dt_secs(&self) -> f64 {
        self.dt_secs
    }
}

impl Stepper for Rk4 {
    fn step<S: OdeSystem>(&mut self, sys: &mut S, t_end_secs: f64) -> StepResult<S::Error> {
        self.core.begin_step(sys, t_end_secs, &mut self.f)?;
        let t = self.core.t_secs;
        let (h, t_new) = if t + self.dt_secs * (1.0 + LANDING_SLACK) >= t_end_secs {
            (t_end_secs - t, t_end_secs)
        } else {
            (self.dt_secs, t + self.dt_secs)
        };
        let half_h = 0.5 * h;
        let t_mid = t + half_h;

        let (y, stats) = (&self.core.y, &mut self.core.stats);
        // k1 = self.f
        axpy(&mut self.y_stage, y, half_h, &self.f);
        eval_rhs(sys, stats, t_mid, &self.y_stage, &mut self.k2)?;
        axpy(&mut self.y_stage, y, half_h, &self.k2);
        eval_rhs(sys, stats, t_mid, &self.y_stage, &mut self.k3)?;
        axpy(&mut self.y_stage, y, h, &self.k3);
        eval_rhs(sys, stats, t_new, &self.y_stage, &mut self.k4)?;
        let sixth_h = h / 6.0;
        for i in 0..y.len() {
            self.y_stage[i] =
                y[i] + sixth_h * (self.f[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
        if !all_finite(&self.y_stage) {
            return Err(IntegrateError::NonFinite { t_secs: t });
        }
        // f at the new point (kept for dense output and reused as k1 of the next step); k2 is
        // free now and receives it.
        eval_rhs(sys, stats, t_new, &self.y_stage, &mut self.k2)?;
        if !all_finite(&self.k2) {
            return Err(IntegrateError::NonFinite { t_secs: t });
        }

        // Commit: prev <- current, current <- new (swaps only, no allocation).
        core::mem::swap(&mut self.y_prev, &mut self.core.y);
        core::mem::swap(&mut self.core.y, &mut self.y_stage);
        core::mem::swap(&mut self.f_prev, &mut self.f);
        core::mem::swap(&mut self.f, &mut self.k2);
        self.core.accept(t_new);
        Ok(())
    }

    stepper_accessors!();

    fn interpolate(&self, t_secs: f64, out: &mut [f64]) {
        if self.core.interpolate_at_ends(t_secs, &self.y_prev, out) {
            return;
        }
        let (t0, t1) = (self.core.t_prev_secs, self.core.t_secs);
        let h = t1 - t0;
        let s = (t_secs - t0) / h;
        let s2 = s * s;
        let s3 = s2 * s;
        // Cubic Hermite basis.
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = (s3 - 2.0 * s2 + s) * h;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = (s3 - s2) * h;
        let ends = self
            .y_prev
            .iter()
            .zip(&self.f_prev)
            .zip(self.core.y.iter().zip(&self.f));
        for (o, ((y0, f0), (y1, f1))) in out.iter_mut().zip(ends) {
            *o = h00 * y0 + h10 * f0 + h01 * y1 + h11 * f1;
        }
    }

    fn reset(&mut self, t_secs: f64, y: &[f64]) {
        self.core.reset(t_secs, y);
        self.y_prev.copy_from_slice(y);
    }
}
