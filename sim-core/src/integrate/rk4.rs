//! Classic fixed-step Runge–Kutta 4 with cubic Hermite dense output.

use super::{
    IntegrateError, OdeSystem, OptionsError, StepStats, Stepper, all_finite, check_step_args,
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
    t_secs: f64,
    t_prev_secs: f64,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    /// `f(t, y)`; valid iff `f_valid`.
    f: Vec<f64>,
    /// `f(t_prev, y_prev)`.
    f_prev: Vec<f64>,
    f_valid: bool,
    /// `true` once a step has been taken since construction or reset.
    has_step: bool,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    y_stage: Vec<f64>,
    stats: StepStats,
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
        if !t0_secs.is_finite() {
            return Err(OptionsError {
                field: "t0_secs",
                requirement: "must be finite",
                value: t0_secs,
            });
        }
        let n = y0.len();
        Ok(Self {
            dt_secs,
            t_secs: t0_secs,
            t_prev_secs: t0_secs,
            y: y0.to_vec(),
            y_prev: y0.to_vec(),
            f: vec![0.0; n],
            f_prev: vec![0.0; n],
            f_valid: false,
            has_step: false,
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            y_stage: vec![0.0; n],
            stats: StepStats::default(),
        })
    }

    /// The nominal step size, seconds.
    pub fn dt_secs(&self) -> f64 {
        self.dt_secs
    }

    /// Evaluates the right-hand side, counting the call.
    fn eval<S: OdeSystem>(
        sys: &mut S,
        stats: &mut StepStats,
        t_secs: f64,
        y: &[f64],
        dydt: &mut [f64],
    ) -> Result<(), IntegrateError<S::Error>> {
        stats.rhs_evals += 1;
        sys.rhs(t_secs, y, dydt).map_err(IntegrateError::Rhs)
    }
}

impl Stepper for Rk4 {
    fn step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t_end_secs: f64,
    ) -> Result<(), IntegrateError<S::Error>> {
        check_step_args(self.y.len(), sys.dim(), self.t_secs, t_end_secs)?;
        let t = self.t_secs;
        if !self.f_valid {
            Self::eval(sys, &mut self.stats, t, &self.y, &mut self.f)?;
            if !all_finite(&self.f) {
                return Err(IntegrateError::NonFinite { t_secs: t });
            }
            self.f_valid = true;
        }
        let (h, t_new) = if t + self.dt_secs * (1.0 + LANDING_SLACK) >= t_end_secs {
            (t_end_secs - t, t_end_secs)
        } else {
            (self.dt_secs, t + self.dt_secs)
        };
        let half_h = 0.5 * h;
        let t_mid = t + half_h;

        // k1 = self.f
        for ((ys, y), k1) in self.y_stage.iter_mut().zip(&self.y).zip(&self.f) {
            *ys = y + half_h * k1;
        }
        Self::eval(sys, &mut self.stats, t_mid, &self.y_stage, &mut self.k2)?;
        for ((ys, y), k2) in self.y_stage.iter_mut().zip(&self.y).zip(&self.k2) {
            *ys = y + half_h * k2;
        }
        Self::eval(sys, &mut self.stats, t_mid, &self.y_stage, &mut self.k3)?;
        for ((ys, y), k3) in self.y_stage.iter_mut().zip(&self.y).zip(&self.k3) {
            *ys = y + h * k3;
        }
        Self::eval(sys, &mut self.stats, t_new, &self.y_stage, &mut self.k4)?;
        let sixth_h = h / 6.0;
        for i in 0..self.y.len() {
            self.y_stage[i] = self.y[i]
                + sixth_h * (self.f[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
        if !all_finite(&self.y_stage) {
            return Err(IntegrateError::NonFinite { t_secs: t });
        }
        // f at the new point (kept for dense output and reused as k1 of the next step); k2 is
        // free now and receives it.
        Self::eval(sys, &mut self.stats, t_new, &self.y_stage, &mut self.k2)?;
        if !all_finite(&self.k2) {
            return Err(IntegrateError::NonFinite { t_secs: t });
        }

        // Commit: prev <- current, current <- new (swaps only, no allocation).
        core::mem::swap(&mut self.y_prev, &mut self.y);
        core::mem::swap(&mut self.y, &mut self.y_stage);
        core::mem::swap(&mut self.f_prev, &mut self.f);
        core::mem::swap(&mut self.f, &mut self.k2);
        self.t_prev_secs = t;
        self.t_secs = t_new;
        self.has_step = true;
        self.stats.accepted_steps += 1;
        Ok(())
    }

    fn t_secs(&self) -> f64 {
        self.t_secs
    }

    fn t_prev_secs(&self) -> f64 {
        self.t_prev_secs
    }

    fn y(&self) -> &[f64] {
        &self.y
    }

    fn interpolate(&self, t_secs: f64, out: &mut [f64]) {
        assert_eq!(out.len(), self.y.len(), "interpolate: output length");
        if !self.has_step || t_secs == self.t_secs {
            out.copy_from_slice(&self.y);
            return;
        }
        if t_secs == self.t_prev_secs {
            out.copy_from_slice(&self.y_prev);
            return;
        }
        let h = self.t_secs - self.t_prev_secs;
        let s = (t_secs - self.t_prev_secs) / h;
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
            .zip(self.y.iter().zip(&self.f));
        for (o, ((y0, f0), (y1, f1))) in out.iter_mut().zip(ends) {
            *o = h00 * y0 + h10 * f0 + h01 * y1 + h11 * f1;
        }
    }

    fn reset(&mut self, t_secs: f64, y: &[f64]) {
        assert_eq!(y.len(), self.y.len(), "reset: state length");
        assert!(
            t_secs.is_finite(),
            "reset: t_secs must be finite, got {t_secs}"
        );
        self.t_secs = t_secs;
        self.t_prev_secs = t_secs;
        self.y.copy_from_slice(y);
        self.y_prev.copy_from_slice(y);
        self.f_valid = false;
        self.has_step = false;
    }

    fn stats(&self) -> StepStats {
        self.stats
    }
}
