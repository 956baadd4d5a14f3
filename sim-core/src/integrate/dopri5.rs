//! Adaptive Dormand–Prince 5(4) after Hairer's `DOPRI5`, with its 4th-order dense output.

use super::{
    Core, IntegrateError, OdeSystem, OptionsError, StepResult, StepStats, Stepper, all_finite,
    axpy, check_attempt, eval_rhs, landing, stepper_accessors,
};

// Butcher tableau of Dormand & Prince (1980), as in Hairer's dopri5.f.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error estimator: difference of the 5th- and embedded 4th-order weights (E7 multiplies the
// FSAL stage f(t + h, y_new)).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339_200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output of Shampine (1986), as in dopri5.f (D7 multiplies the FSAL stage).
const D1: f64 = -12_715_105_075.0 / 11_282_082_432.0;
const D3: f64 = 87_487_479_700.0 / 32_700_410_799.0;
const D4: f64 = -10_690_763_975.0 / 1_880_347_072.0;
const D5: f64 = 701_980_252_875.0 / 199_316_789_632.0;
const D6: f64 = -1_453_857_185.0 / 822_651_844.0;
const D7: f64 = 69_997_945.0 / 29_380_423.0;

// Step-size controller (Hairer–Wanner, dopri5.f defaults).
/// Safety factor.
const SAFE: f64 = 0.9;
/// Lower bound of `h_new / h`.
const FAC_MIN: f64 = 0.2;
/// Upper bound of `h_new / h`.
const FAC_MAX: f64 = 10.0;
/// PI (Lund-stabilisation) parameter β.
const BETA: f64 = 0.04;
/// Exponent of the error in the controller: `1/5 − 0.75·β`.
const EXPO1: f64 = 0.2 - BETA * 0.75;
/// Initial (and floor) value of the previous accepted error norm.
const FACOLD_MIN: f64 = 1e-4;
/// `ln FACOLD_MIN` (the controller keeps the logarithm of the previous error norm).
const LN_FACOLD_MIN: f64 = -9.210_340_371_976_182;
/// Consecutive non-finite trial steps (each shrinking `h` by 5) before giving up.
const MAX_NONFINITE_TRIALS: u32 = 8;

/// Options of [`Dopri5`]. Build with struct-update syntax from [`Dopri5Options::default`] and
/// check with [`Dopri5Options::validate`] (also done by [`Dopri5::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Options {
    /// Relative tolerance (per component). Default `1e-6`. Must be > 0 and finite.
    pub rtol: f64,
    /// Absolute tolerance (per component, in the units of each state component). Default `1e-9`.
    /// Must be > 0 and finite.
    pub atol: f64,
    /// Initial step size, seconds; `None` (default) selects it automatically with Hairer's
    /// `hinit` (costs one extra right-hand-side evaluation). If set, must be > 0 and finite.
    pub h_init_secs: Option<f64>,
    /// Largest allowed step, seconds. Default `f64::INFINITY` (no limit). Must be > 0 (not NaN).
    pub h_max_secs: f64,
    /// Maximum number of step attempts (accepted + rejected) since construction or the last
    /// [`Stepper::reset`]. Default `100_000`. Must be > 0.
    pub max_steps: u64,
}

impl Default for Dopri5Options {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            h_init_secs: None,
            h_max_secs: f64::INFINITY,
            max_steps: 100_000,
        }
    }
}

impl Dopri5Options {
    /// Checks every field; the first invalid one is reported.
    ///
    /// # Errors
    ///
    /// An [`OptionsError`] naming the field, e.g. `rtol: must be > 0 and finite, got 0`.
    pub fn validate(&self) -> Result<(), OptionsError> {
        const POS_FINITE: &str = "must be > 0 and finite";
        if !(self.rtol.is_finite() && self.rtol > 0.0) {
            return Err(OptionsError {
                field: "rtol",
                requirement: POS_FINITE,
                value: self.rtol,
            });
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return Err(OptionsError {
                field: "atol",
                requirement: POS_FINITE,
                value: self.atol,
            });
        }
        if let Some(h) = self.h_init_secs
            && !(h.is_finite() && h > 0.0)
        {
            return Err(OptionsError {
                field: "h_init_secs",
                requirement: POS_FINITE,
                value: h,
            });
        }
        // +inf means "no limit".
        if self.h_max_secs.is_nan() || self.h_max_secs <= 0.0 {
            return Err(OptionsError {
                field: "h_max_secs",
                requirement: "must be > 0 (may be infinite)",
                value: self.h_max_secs,
            });
        }
        if self.max_steps == 0 {
            return Err(OptionsError {
                field: "max_steps",
                requirement: "must be > 0",
                value: 0.0,
            });
        }
        Ok(())
    }
}

/// Adaptive explicit Runge–Kutta method of Dormand & Prince, order 5(4), following Hairer's
/// `DOPRI5` (Hairer, Nørsett & Wanner, *Solving ODEs I*, 2nd ed., §II.4–II.6):
///
/// * FSAL: the 7th stage `f(t + h, y_new)` is the first stage of the next step, so a step
///   attempt (accepted or rejected) costs 6 right-hand-side evaluations; start-up costs 1 (plus 1
///   for the automatic initial step size);
/// * error estimate `err = sqrt(1/n · Σ (eᵢ / skᵢ)²)` with `skᵢ = atol + rtol·max(|yᵢ|, |y_newᵢ|)`,
///   accepted iff `err ≤ 1`;
/// * PI step-size control: `h_new = h / clamp(err^(0.2−0.75β) / err_old^β / 0.9, 1/10, 1/0.2)`
///   with β = 0.04; after a rejection the step may not grow; `h ≤ h_max_secs`;
/// * 4th-order continuous extension (Shampine's dense-output coefficients `d1 … d7`).
///
/// The time grid only moves forward; the step that would reach within `0.01·h` past `t_end`
/// is set to land exactly on `t_end`. If that landing step was shorter than planned (and not
/// preceded by a rejection), the next step starts from the planned size rather than from the
/// controller's proposal for the short step, so stepping to nearby output times one after the
/// other does not shrink the steps (a small extension of `dopri5.f`, which only has one end).
#[derive(Debug, Clone)]
pub struct Dopri5 {
    opts: Dopri5Options,
    /// `(t, y)`, `t_prev`, the counters.
    core: Core,
    /// Stage derivatives; `k[0]` is `f(t, y)` (valid iff `core.f_valid`), `k[6]` the FSAL stage
    /// of the current trial.
    k: [Vec<f64>; 7],
    /// Stage input, then the trial solution `y_new`.
    y_stage: Vec<f64>,
    y_new: Vec<f64>,
    /// Dense-output coefficients `rcont1..rcont5` of the last accepted step `[t_prev, t]`
    /// (valid iff `core.has_step`).
    cont: [Vec<f64>; 5],
    /// Step size to try next, seconds; 0 means "select on the next step".
    h_next_secs: f64,
    /// Natural logarithm of the error norm of the last accepted step (for the PI controller;
    /// kept as a logarithm so that the controller needs one `log` and one `exp` per step
    /// instead of two `pow`).
    ln_facold: f64,
    /// The previous attempt was rejected.
    reject: bool,
    /// Step attempts since construction or reset (for `max_steps`).
    attempts: u64,
}

impl Dopri5 {
    /// Creates the integrator at `(t0_secs, y0)`; validates `opts` and allocates all buffers.
    ///
    /// # Errors
    ///
    /// The first invalid field of `opts` (see [`Dopri5Options::validate`]), or `t0_secs` not
    /// finite.
    pub fn new(opts: Dopri5Options, t0_secs: f64, y0: &[f64]) -> Result<Self, OptionsError> {
        opts.validate()?;
        let core = Core::new(t0_secs, y0)?;
        let n = y0.len();
        let zeros = || vec![0.0; n];
        Ok(Self {
            opts,
            core,
            k: core::array::from_fn(|_| zeros()),
            y_stage: zeros(),
            y_new: zeros(),
            cont: core::array::from_fn(|_| zeros()),
            h_next_secs: 0.0,
            ln_facold: LN_FACOLD_MIN,
            reject: false,
            attempts: 0,
        })
    }

    /// The options in use.
    pub fn options(&self) -> &Dopri5Options {
        &self.opts
    }

    /// The step size the next step will try first, seconds (`None` until it has been selected,
    /// i.e. before the first step and after a reset).
    pub fn next_step_secs(&self) -> Option<f64> {
        (self.h_next_secs > 0.0).then_some(self.h_next_secs)
    }

    /// Hairer's estimate of `h·|λ|` for the last accepted step, `λ` the eigenvalue of largest
    /// modulus of `∂f/∂y` along the solution: `h·‖k₇ − k₆‖ / ‖y_new − Y₆‖` (both stages at
    /// `t + h`). Near 3.3, the end of DOPRI5's stability interval on the negative real axis, the
    /// step is held by stability rather than accuracy. `None` before a first step.
    pub fn stiffness_estimate(&self) -> Option<f64> {
        if !self.core.has_step {
            return None;
        }
        let h = self.core.t_secs - self.core.t_prev_secs;
        let (mut num, mut den) = (0.0, 0.0);
        // After the step `k[0]` holds k₇ (FSAL), `y_stage` the input of stage 6.
        for (((k7, k6), y), ys) in self.k[0]
            .iter()
            .zip(&self.k[5])
            .zip(&self.core.y)
            .zip(&self.y_stage)
        {
            num += (k7 - k6) * (k7 - k6);
            den += (y - ys) * (y - ys);
        }
        (den > 0.0).then(|| h * libm::sqrt(num / den))
    }

    /// `f(t, y)` (valid after a step).
    pub(super) fn f(&self) -> &[f64] {
        &self.k[0]
    }

    /// Continues from `(t_secs, y)` where `f = f(t_secs, y)` is known, trying a step of `h_secs`
    /// first (a hand-over from another integrator); the counters are kept.
    pub(super) fn take_over(&mut self, t_secs: f64, y: &[f64], f: &[f64], h_secs: f64) {
        self.core.reset(t_secs, y);
        self.k[0].copy_from_slice(f);
        self.core.f_valid = true;
        self.h_next_secs = h_secs.min(self.opts.h_max_secs);
        self.ln_facold = LN_FACOLD_MIN;
        self.reject = false;
    }

    /// Hairer's `hinit`: initial step size from `‖f0‖`, `‖y0‖` and a finite-difference estimate
    /// of the second derivative (one right-hand-side evaluation). Needs `k[0] = f(t, y)`.
    fn hinit<S: OdeSystem>(&mut self, sys: &mut S) -> Result<f64, IntegrateError<S::Error>> {
        const ORDER: f64 = 5.0;
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let h_max = self.opts.h_max_secs;
        let mut dnf = 0.0;
        let mut dny = 0.0;
        for (y, f0) in self.core.y.iter().zip(&self.k[0]) {
            let sk = atol + rtol * y.abs();
            let a = f0 / sk;
            let b = y / sk;
            dnf += a * a;
            dny += b * b;
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            libm::sqrt(dny / dnf) * 0.01
        };
        h = h.min(h_max);
        // Explicit Euler step, then f there.
        axpy(&mut self.y_stage, &self.core.y, h, &self.k[0]);
        let (k0, rest) = self.k.split_at_mut(1);
        eval_rhs(
            sys,
            &mut self.core.stats,
            self.core.t_secs + h,
            &self.y_stage,
            &mut rest[0],
        )?;
        let mut der2 = 0.0;
        for ((y, f0), f1) in self.core.y.iter().zip(&k0[0]).zip(&rest[0]) {
            let sk = atol + rtol * y.abs();
            let d = (f1 - f0) / sk;
            der2 += d * d;
        }
        let der2 = libm::sqrt(der2) / h;
        let der12 = der2.abs().max(libm::sqrt(dnf));
        let h1 = if der12 <= 1e-15 {
            (h.abs() * 1e-3).max(1e-6)
        } else {
            libm::pow(0.01 / der12, 1.0 / ORDER)
        };
        let h = (100.0 * h.abs()).min(h1).min(h_max);
        // A NaN here (non-finite f1) would poison the controller; fall back to a tiny step.
        Ok(if h.is_finite() && h > 0.0 {
            h
        } else {
            1e-6_f64.min(h_max)
        })
    }

    /// Computes the trial step of size `h` from `(t, y)`: fills `k[1..7]` and `y_new`, returns
    /// the error norm (`NaN`/`inf` if the trial is not finite).
    fn trial<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        h: f64,
        t_new: f64,
    ) -> Result<f64, IntegrateError<S::Error>> {
        let t = self.core.t_secs;
        let n = self.core.y.len();
        // Every buffer re-sliced to `n`, so that the loops below carry no bounds checks.
        let y = &self.core.y[..n];
        let ys = &mut self.y_stage[..n];
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let (k1, k2, k3, k4, k5, k6, k7) = (
            &mut k1[..n],
            &mut k2[..n],
            &mut k3[..n],
            &mut k4[..n],
            &mut k5[..n],
            &mut k6[..n],
            &mut k7[..n],
        );
        let stats = &mut self.core.stats;

        for i in 0..n {
            ys[i] = y[i] + h * (A21 * k1[i]);
        }
        eval_rhs(sys, stats, t + C2 * h, ys, k2)?;
        for i in 0..n {
            ys[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        eval_rhs(sys, stats, t + C3 * h, ys, k3)?;
        for i in 0..n {
            ys[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        eval_rhs(sys, stats, t + C4 * h, ys, k4)?;
        for i in 0..n {
            ys[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        eval_rhs(sys, stats, t + C5 * h, ys, k5)?;
        for i in 0..n {
            ys[i] =
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        // Stages 6 and 7 sit at t + h; use the exact landing time.
        eval_rhs(sys, stats, t_new, ys, k6)?;
        let yn = &mut self.y_new[..n];
        for i in 0..n {
            yn[i] =
                y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        eval_rhs(sys, stats, t_new, yn, k7)?;

        if !all_finite(yn) || !all_finite(k7) {
            return Ok(f64::NAN);
        }
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let mut err = 0.0;
        for i in 0..n {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sk = atol + rtol * y[i].abs().max(yn[i].abs());
            let r = e / sk;
            err += r * r;
        }
        Ok(libm::sqrt(err / n.max(1) as f64))
    }

    /// Stores the dense-output coefficients of the accepted trial step `[t, t + h]`.
    fn store_dense(&mut self, h: f64) {
        let n = self.core.y.len();
        let [k1, _, k3, k4, k5, k6, k7] = &self.k;
        let (k1, k3, k4, k5, k6, k7) = (&k1[..n], &k3[..n], &k4[..n], &k5[..n], &k6[..n], &k7[..n]);
        let [c1, c2, c3, c4, c5] = &mut self.cont;
        let (c1, c2, c3, c4, c5) = (
            &mut c1[..n],
            &mut c2[..n],
            &mut c3[..n],
            &mut c4[..n],
            &mut c5[..n],
        );
        let (y, y_new) = (&self.core.y[..n], &self.y_new[..n]);
        for i in 0..n {
            let y0 = y[i];
            let y1 = y_new[i];
            let ydiff = y1 - y0;
            let bspl = h * k1[i] - ydiff;
            c1[i] = y0;
            c2[i] = ydiff;
            c3[i] = bspl;
            c4[i] = ydiff - h * k7[i] - bspl;
            c5[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
    }
}

impl Stepper for Dopri5 {
    fn step<S: OdeSystem>(&mut self, sys: &mut S, t_end_secs: f64) -> StepResult<S::Error> {
        self.core.begin_step(sys, t_end_secs, &mut self.k[0])?;
        let t = self.core.t_secs;
        if self.h_next_secs <= 0.0 {
            let h = match self.opts.h_init_secs {
                Some(h) => h,
                None => self.hinit(sys)?,
            };
            self.h_next_secs = h.min(self.opts.h_max_secs);
        }
        let mut h = self.h_next_secs;
        let mut nonfinite_trials = 0_u32;
        loop {
            check_attempt(t, h, self.attempts, self.opts.max_steps, nonfinite_trials)?;
            let h_planned = h;
            let (t_new, last) = landing(t, &mut h, t_end_secs);
            self.attempts += 1;
            let err = self.trial(sys, h, t_new)?;

            if !err.is_finite() {
                // Overflow/NaN in the trial: shrink as much as the controller allows and retry.
                nonfinite_trials += 1;
                self.core.stats.rejected_steps += 1;
                if nonfinite_trials >= MAX_NONFINITE_TRIALS {
                    return Err(IntegrateError::NonFinite { t_secs: t });
                }
                h *= FAC_MIN;
                self.reject = true;
                continue;
            }
            // err^EXPO1 / err_old^β as exp(EXPO1·ln err − β·ln err_old) (err = 0 gives 0, as
            // pow would).
            let ln_err = libm::log(err);
            if err <= 1.0 {
                // Accepted.
                let fac = (libm::exp(EXPO1 * ln_err - BETA * self.ln_facold) / SAFE)
                    .clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
                let mut h_new = (h / fac).min(self.opts.h_max_secs);
                if self.reject {
                    h_new = h_new.min(h);
                } else if last && h < h_planned {
                    // A step cut short to land on `t_end` says little about the attainable
                    // step: keep the planned one (matters when `t_end` is a nearby output time).
                    h_new = h_new.max(h_planned);
                }
                self.ln_facold = if err > FACOLD_MIN {
                    ln_err
                } else {
                    LN_FACOLD_MIN
                };
                self.store_dense(h);
                core::mem::swap(&mut self.core.y, &mut self.y_new);
                // FSAL: f(t_new, y_new) becomes the first stage of the next step.
                self.k.swap(0, 6);
                self.core.accept(t_new);
                self.reject = false;
                self.h_next_secs = h_new;
                return Ok(());
            }
            // Rejected.
            h /= (1.0 / FAC_MIN).min(libm::exp(EXPO1 * ln_err) / SAFE);
            nonfinite_trials = 0;
            self.reject = true;
            self.core.stats.rejected_steps += 1;
        }
    }

    stepper_accessors!();

    fn interpolate(&self, t_secs: f64, out: &mut [f64]) {
        // `c1` is the state at the start of the step.
        let [c1, c2, c3, c4, c5] = &self.cont;
        if self.core.interpolate_at_ends(t_secs, c1, out) {
            return;
        }
        let (t0, t1) = (self.core.t_prev_secs, self.core.t_secs);
        let theta = (t_secs - t0) / (t1 - t0);
        let theta1 = 1.0 - theta;
        for i in 0..out.len() {
            out[i] = c1[i] + theta * (c2[i] + theta1 * (c3[i] + theta * (c4[i] + theta1 * c5[i])));
        }
    }

    fn reset(&mut self, t_secs: f64, y: &[f64]) {
        self.core.reset(t_secs, y);
        self.h_next_secs = 0.0;
        self.ln_facold = LN_FACOLD_MIN;
        self.reject = false;
        self.attempts = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_logarithm_of_the_error_floor_is_exact() {
        assert_eq!(LN_FACOLD_MIN, libm::log(FACOLD_MIN));
    }
}
