//! Adaptive Rosenbrock method RODAS4 (order 4(3), L-stable, stiffly accurate) with a
//! finite-difference Jacobian and cubic Hermite dense output: the integrator for the stretches
//! where a fast, damped mode, not accuracy, would hold an explicit method's step.

use super::lu::Lu;
use super::{
    Core, Dopri5Options, IntegrateError, OdeSystem, OptionsError, StepResult, StepStats, Stepper,
    all_finite, check_attempt, eval_rhs, landing, stepper_accessors,
};

/// Stages.
const S: usize = 6;
/// The diagonal `γ` of the method.
const GAMMA: f64 = 0.25;
/// Stage times `αᵢ` (fractions of the step).
const ALPHA: [f64; S] = [0.0, 0.386, 0.21, 0.63, 1.0, 1.0];
/// `γᵢ = Σⱼ γᵢⱼ`, the weights of `∂f/∂t` in each stage.
const GAMMA_SUM: [f64; S] = [0.25, -0.1043, 0.1035, -0.036_200_000_000_000_23, 0.0, 0.0];
/// `Yᵢ = y + Σⱼ A[i][j]·Kⱼ` (strictly lower triangular; row 6 is the weights of row 5 and 1,
/// so `Y₆ = y + Σⱼ₍≤₅₎ Mⱼ Kⱼ` and the new state is `Y₆ + K₆`: stiffly accurate).
const A: [[f64; S]; S] = {
    let mut a = [[0.0; S]; S];
    a[1][0] = 1.544;
    a[2][0] = 0.946_678_528_081_582_6;
    a[2][1] = 0.255_701_169_898_328_4;
    a[3][0] = 3.314_825_187_068_521;
    a[3][1] = 2.896_124_015_972_201;
    a[3][2] = 0.998_641_913_997_781_7;
    a[4][0] = 1.221_224_509_226_641;
    a[4][1] = 6.019_134_481_288_629;
    a[4][2] = 12.537_083_329_320_87;
    a[4][3] = -0.687_886_036_105_895;
    a[5][0] = a[4][0];
    a[5][1] = a[4][1];
    a[5][2] = a[4][2];
    a[5][3] = a[4][3];
    a[5][4] = 1.0;
    a
};
/// `(1/(hγ) − J)·Kᵢ = f(Tᵢ, Yᵢ) + Σⱼ C[i][j]/h·Kⱼ + h·γᵢ·∂f/∂t` (strictly lower triangular).
const C: [[f64; S]; S] = {
    let mut c = [[0.0; S]; S];
    c[1][0] = -5.6688;
    c[2][0] = -2.430_093_356_833_875;
    c[2][1] = -0.206_359_915_709_191_5;
    c[3][0] = -0.107_352_905_815_137_5;
    c[3][1] = -9.594_562_251_023_355;
    c[3][2] = -20.470_286_148_096_16;
    c[4][0] = 7.496_443_313_967_647;
    c[4][1] = -10.246_804_314_643_52;
    c[4][2] = -33.999_903_528_199_05;
    c[4][3] = 11.708_908_932_061_6;
    c[5][0] = 8.083_246_795_921_522;
    c[5][1] = -7.981_132_988_064_893;
    c[5][2] = -31.521_594_328_743_71;
    c[5][3] = 16.319_305_431_231_36;
    c[5][4] = -6.058_818_238_834_054;
    c
};

// Step-size controller (after Hairer's `RODAS`).
/// Safety factor.
const SAFE: f64 = 0.9;
/// Bounds of `h_new / h`.
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 6.0;
/// Unit round-off used for the finite-difference increments.
const UROUND: f64 = 1e-16;
/// Consecutive non-finite (or singular) trial steps before giving up.
const MAX_NONFINITE_TRIALS: u32 = 8;

/// RODAS4 of Hairer & Wanner (*Solving ODEs II*, 2nd ed., §IV.7, the coefficients of their
/// `RODAS`), a 6-stage Rosenbrock method of order 4 with an embedded order-3 solution, L-stable
/// and stiffly accurate. Each stage solves one linear system with `1/(hγ) − J`, so the step is
/// bounded by accuracy alone, however fast a damped mode is.
///
/// * The Jacobian `J = ∂f/∂y` and `∂f/∂t` are forward differences (increment
///   `√(10⁻¹⁶·max(10⁻⁵, |yⱼ|))`, as in `RODAS`), over the first [`OdeSystem::coupled_dim`]
///   components only: `OdeSystem::coupled_dim() + 1` evaluations, once per accepted step.
/// * A step attempt costs 5 evaluations; an accepted one 1 more, `f(t + h, y_new)`, which is
///   the next step's first stage and, with `f(t, y)`, gives the cubic Hermite dense output
///   (order 3, as `RODAS`'s own). Inside a step it errs by up to `h⁴/384·max|y⁗|` plus the
///   ends' error `e` amplified through the slopes, about `(1 + 0.3·h·|λ|)·e` for a mode `λ`.
/// * With a finite-difference Jacobian (relative error about 10⁻⁸) the method is not exactly
///   RODAS4: each step adds about `h²·δJ·‖f‖`, which dominates at very small steps of a
///   moving solution and vanishes as the solution settles (`f → 0`).
/// * Error `err = sqrt(1/n · Σ (K₆ᵢ / skᵢ)²)`, `skᵢ = atol + rtol·max(|yᵢ|, |y_newᵢ|)`;
///   `h_new = h · clamp(0.9·err^(−1/4), 0.2, 6)`, no growth right after a rejection.
#[derive(Debug, Clone)]
pub struct Rodas4 {
    opts: Dopri5Options,
    core: Core,
    /// `f(t, y)`, valid iff `core.f_valid`.
    f: Vec<f64>,
    /// `y` and `f` at the start of the last accepted step (the dense output's other end).
    y_prev: Vec<f64>,
    f_prev: Vec<f64>,
    /// The stage increments `Kᵢ`.
    k: [Vec<f64>; S],
    y_stage: Vec<f64>,
    f_stage: Vec<f64>,
    y_new: Vec<f64>,
    /// `J` row-major and `∂f/∂t` at `(t, y)`, valid iff `jac_valid`.
    jac: Vec<f64>,
    f_t: Vec<f64>,
    jac_valid: bool,
    /// The factors of `1/(h_lu·γ) − J`; `h_lu = 0` when they are stale.
    lu: Lu,
    h_lu: f64,
    /// Step size to try next, seconds; 0 means "select on the next step".
    h_next_secs: f64,
    reject: bool,
    attempts: u64,
}

impl Rodas4 {
    /// Creates the integrator at `(t0_secs, y0)`; validates `opts` and allocates all buffers.
    /// `opts` has the same meaning as for [`super::Dopri5`]; without `h_init_secs` the first
    /// step is 10⁻⁶ s.
    ///
    /// # Errors
    /// The first invalid field of `opts`, or `t0_secs` not finite.
    pub fn new(opts: Dopri5Options, t0_secs: f64, y0: &[f64]) -> Result<Self, OptionsError> {
        opts.validate()?;
        let core = Core::new(t0_secs, y0)?;
        let n = y0.len();
        let zeros = || vec![0.0; n];
        Ok(Self {
            opts,
            core,
            f: zeros(),
            y_prev: y0.to_vec(),
            f_prev: zeros(),
            k: core::array::from_fn(|_| zeros()),
            y_stage: zeros(),
            f_stage: zeros(),
            y_new: zeros(),
            jac: vec![0.0; n * n],
            f_t: zeros(),
            jac_valid: false,
            lu: Lu::new(n),
            h_lu: 0.0,
            h_next_secs: 0.0,
            reject: false,
            attempts: 0,
        })
    }

    /// Continues from `(t_secs, y)` where `f = f(t_secs, y)` is known, trying a step of `h_secs`
    /// first (a hand-over from another integrator); the counters are kept.
    pub(super) fn take_over(&mut self, t_secs: f64, y: &[f64], f: &[f64], h_secs: f64) {
        self.core.reset(t_secs, y);
        self.f.copy_from_slice(f);
        self.core.f_valid = true;
        self.jac_valid = false;
        self.h_lu = 0.0;
        self.h_next_secs = h_secs.min(self.opts.h_max_secs);
        self.reject = false;
    }

    /// `f(t, y)` (valid after a step).
    pub(super) fn f(&self) -> &[f64] {
        &self.f
    }

    /// The step size the next step will try first, seconds.
    pub(super) fn next_step_secs(&self) -> f64 {
        self.h_next_secs
    }

    /// The spectral radius of the last Jacobian (1/s) by power iteration from the vector of ones:
    /// the geometric mean of the growth over iterations 5–8 (the first four turn the vector
    /// towards the fastest mode; a mean, as a complex pair's growth alternates). `|λ|` of the
    /// fastest mode, from which an explicit method's stable step follows; 0 before a first
    /// Jacobian.
    pub(super) fn spectral_radius_estimate(&mut self) -> f64 {
        const ITERATIONS: u32 = 8;
        const COUNTED: u32 = 4;
        let n = self.core.y.len();
        let (v, w) = (&mut self.y_stage, &mut self.f_stage);
        v.fill(1.0);
        let mut norm = libm::sqrt(n as f64);
        let mut ln_growth = 0.0;
        for iteration in 0..ITERATIONS {
            for (wi, row) in w.iter_mut().zip(self.jac.chunks_exact(n)) {
                let mut s = 0.0;
                for (a, x) in row.iter().zip(v.iter()) {
                    s += a * x;
                }
                *wi = s / norm;
            }
            let next = libm::sqrt(w.iter().map(|x| x * x).sum::<f64>());
            if !(next > 0.0 && next.is_finite()) {
                return 0.0;
            }
            if iteration >= ITERATIONS - COUNTED {
                ln_growth += libm::log(next);
            }
            core::mem::swap(v, w);
            norm = next;
        }
        libm::exp(ln_growth / f64::from(COUNTED))
    }

    /// `J` and `∂f/∂t` at `(t, y)` by forward differences (`f` is valid).
    fn jacobian<S: OdeSystem>(&mut self, sys: &mut S) -> StepResult<S::Error> {
        let n = self.core.y.len();
        let t = self.core.t_secs;
        self.jac.fill(0.0);
        self.y_stage.copy_from_slice(&self.core.y);
        for j in 0..sys.coupled_dim().min(n) {
            let y_j = self.core.y[j];
            let delta = libm::sqrt(UROUND * y_j.abs().max(1e-5));
            self.y_stage[j] = y_j + delta;
            eval_rhs(
                sys,
                &mut self.core.stats,
                t,
                &self.y_stage,
                &mut self.f_stage,
            )?;
            self.y_stage[j] = y_j;
            for i in 0..n {
                self.jac[i * n + j] = (self.f_stage[i] - self.f[i]) / delta;
            }
        }
        let delta_t = libm::sqrt(UROUND * t.abs().max(1e-5));
        eval_rhs(
            sys,
            &mut self.core.stats,
            t + delta_t,
            &self.core.y,
            &mut self.f_stage,
        )?;
        for i in 0..n {
            self.f_t[i] = (self.f_stage[i] - self.f[i]) / delta_t;
        }
        self.jac_valid = true;
        self.h_lu = 0.0;
        Ok(())
    }

    /// Factorises `1/(hγ) − J`; `false` if it is singular.
    fn factor(&mut self, h: f64) -> bool {
        let n = self.core.y.len();
        let d = 1.0 / (h * GAMMA);
        for (g, j) in self.lu.a.iter_mut().zip(&self.jac) {
            *g = -j;
        }
        for i in 0..n {
            self.lu.a[i * n + i] += d;
        }
        self.h_lu = h;
        self.lu.factor()
    }

    /// The trial step of size `h` to `t_new`: fills `k` and `y_new`, returns the error norm
    /// (`NaN` if the trial is not finite).
    fn trial<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        h: f64,
        t_new: f64,
    ) -> Result<f64, IntegrateError<S::Error>> {
        let n = self.core.y.len();
        let t = self.core.t_secs;
        for i in 0..S {
            let (done, rest) = self.k.split_at_mut(i);
            let ki = &mut rest[0][..n];
            if i == 0 {
                ki.copy_from_slice(&self.f[..n]);
            } else {
                // Yᵢ = y + Σⱼ aᵢⱼ Kⱼ, the terms added in the order of j for each component.
                let ys = &mut self.y_stage[..n];
                ys.copy_from_slice(&self.core.y[..n]);
                for (a, kj) in A[i].iter().zip(done.iter()) {
                    for (y, k) in ys.iter_mut().zip(&kj[..n]) {
                        *y += a * k;
                    }
                }
                let t_i = if ALPHA[i] == 1.0 {
                    t_new
                } else {
                    t + ALPHA[i] * h
                };
                eval_rhs(sys, &mut self.core.stats, t_i, &self.y_stage, ki)?;
            }
            let g = h * GAMMA_SUM[i];
            for (k, ft) in ki.iter_mut().zip(&self.f_t[..n]) {
                *k += g * ft;
            }
            for (c, kj) in C[i].iter().zip(done.iter()) {
                let c_over_h = c / h;
                for (k, kj) in ki.iter_mut().zip(&kj[..n]) {
                    *k += c_over_h * kj;
                }
            }
            self.lu.solve(ki);
        }
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let mut err = 0.0;
        let k6 = &self.k[S - 1];
        for m in 0..n {
            // Y₆ + K₆ (stiffly accurate: row 6 of A holds the weights of the solution).
            let y6 = self.y_stage[m];
            let y_new = y6 + k6[m];
            self.y_new[m] = y_new;
            let sk = atol + rtol * self.core.y[m].abs().max(y_new.abs());
            let r = k6[m] / sk;
            err += r * r;
        }
        if !all_finite(&self.y_new) {
            return Ok(f64::NAN);
        }
        Ok(libm::sqrt(err / n.max(1) as f64))
    }
}

impl Stepper for Rodas4 {
    fn step<S: OdeSystem>(&mut self, sys: &mut S, t_end_secs: f64) -> StepResult<S::Error> {
        self.core.begin_step(sys, t_end_secs, &mut self.f)?;
        if !self.jac_valid {
            self.jacobian(sys)?;
        }
        let t = self.core.t_secs;
        if self.h_next_secs <= 0.0 {
            self.h_next_secs = self
                .opts
                .h_init_secs
                .unwrap_or(1e-6)
                .min(self.opts.h_max_secs);
        }
        let mut h = self.h_next_secs;
        let mut nonfinite_trials = 0_u32;
        loop {
            check_attempt(t, h, self.attempts, self.opts.max_steps, nonfinite_trials)?;
            let h_planned = h;
            let (t_new, last) = landing(t, &mut h, t_end_secs);
            self.attempts += 1;
            let err = if h == self.h_lu || self.factor(h) {
                self.trial(sys, h, t_new)?
            } else {
                f64::NAN
            };
            let accepted = err <= 1.0 && {
                // The next step's first stage, and the dense output's slope at the new end.
                eval_rhs(
                    sys,
                    &mut self.core.stats,
                    t_new,
                    &self.y_new,
                    &mut self.f_stage,
                )?;
                all_finite(&self.f_stage)
            };
            if accepted {
                let fac = (SAFE / libm::sqrt(libm::sqrt(err.max(1e-10)))).clamp(FAC_MIN, FAC_MAX);
                let mut h_new = (h * fac).min(self.opts.h_max_secs);
                if self.reject {
                    h_new = h_new.min(h);
                } else if last && h < h_planned {
                    h_new = h_new.max(h_planned);
                }
                core::mem::swap(&mut self.y_prev, &mut self.core.y);
                core::mem::swap(&mut self.core.y, &mut self.y_new);
                core::mem::swap(&mut self.f_prev, &mut self.f);
                core::mem::swap(&mut self.f, &mut self.f_stage);
                self.core.accept(t_new);
                self.jac_valid = false;
                self.reject = false;
                self.h_next_secs = h_new;
                return Ok(());
            }
            self.core.stats.rejected_steps += 1;
            self.reject = true;
            if err.is_finite() {
                nonfinite_trials = 0;
                h *= (SAFE / libm::sqrt(libm::sqrt(err))).max(FAC_MIN);
            } else {
                nonfinite_trials += 1;
                if nonfinite_trials >= MAX_NONFINITE_TRIALS {
                    return Err(IntegrateError::NonFinite { t_secs: t });
                }
                h *= FAC_MIN;
            }
        }
    }

    stepper_accessors!();

    fn interpolate(&self, t_secs: f64, out: &mut [f64]) {
        if self.core.interpolate_at_ends(t_secs, &self.y_prev, out) {
            return;
        }
        let (t0, t1) = (self.core.t_prev_secs, self.core.t_secs);
        let h = t1 - t0;
        let theta = (t_secs - t0) / h;
        let (y0, y1) = (&self.y_prev, &self.core.y);
        let (f0, f1) = (&self.f_prev, &self.f);
        for i in 0..out.len() {
            let dy = y1[i] - y0[i];
            out[i] = y0[i]
                + theta
                    * (dy
                        + (theta - 1.0)
                            * ((1.0 - 2.0 * theta) * dy
                                + (theta - 1.0) * h * f0[i]
                                + theta * h * f1[i]));
        }
    }

    fn reset(&mut self, t_secs: f64, y: &[f64]) {
        self.core.reset(t_secs, y);
        self.jac_valid = false;
        self.h_lu = 0.0;
        self.h_next_secs = 0.0;
        self.reject = false;
        self.attempts = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::{Dopri5Options, Rodas4, Stepper};
    use crate::integrate::OdeSystem;
    use core::convert::Infallible;

    /// `y' = A y + b t`, `A` non-symmetric with eigenvalues −1, −20 and −300.
    struct Linear;

    const A: [[f64; 3]; 3] = [[-1.0, 2.0, 0.0], [0.0, -20.0, 5.0], [0.0, 0.0, -300.0]];

    impl OdeSystem for Linear {
        type Error = Infallible;
        fn dim(&self) -> usize {
            3
        }
        fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
            for (i, row) in A.iter().enumerate() {
                dydt[i] = row.iter().zip(y).map(|(a, x)| a * x).sum::<f64>() + t;
            }
            Ok(())
        }
    }

    #[test]
    fn the_finite_difference_jacobian_and_time_derivative_match_the_matrix() {
        let mut r = Rodas4::new(Dopri5Options::default(), 0.5, &[1.0, -2.0, 0.3]).unwrap();
        r.step(&mut Linear, 1.0).unwrap();
        // The Jacobian of the step just taken (at its start), relative error of the forward
        // differences about √ε.
        for (i, row) in A.iter().enumerate() {
            for (j, a) in row.iter().enumerate() {
                let got = r.jac[i * 3 + j];
                assert!(
                    (got - a).abs() <= 1e-6 * (1.0 + a.abs()),
                    "J[{i}][{j}] = {got}"
                );
            }
            assert!((r.f_t[i] - 1.0).abs() < 1e-6, "df/dt[{i}] = {}", r.f_t[i]);
        }
        let rho = r.spectral_radius_estimate();
        // Power iteration from the ones vector: within a few per cent of 300 after 8 iterations.
        assert!((rho - 300.0).abs() < 0.05 * 300.0, "spectral radius {rho}");
    }
}
