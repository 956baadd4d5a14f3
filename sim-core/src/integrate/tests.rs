//! Tests of the integrators, dense output and event location.

use core::convert::Infallible;

use super::*;
use crate::math::PI;

// ---------------------------------------------------------------------------------------------
// Test systems
// ---------------------------------------------------------------------------------------------

/// y' = −y, y(0) = 1 → y = e^{−t}.
struct Decay;

impl OdeSystem for Decay {
    type Error = Infallible;
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
        dydt[0] = -y[0];
        Ok(())
    }
}

/// y = [x, v], x'' = −ω² x; from [1, 0]: x = cos ωt, v = −ω sin ωt.
struct Harmonic {
    omega: f64,
}

impl OdeSystem for Harmonic {
    type Error = Infallible;
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
        dydt[0] = y[1];
        dydt[1] = -self.omega * self.omega * y[0];
        Ok(())
    }
}

/// y' = [y2, −y1] from [0, 1]: y = [sin t, cos t].
struct SinCos;

impl OdeSystem for SinCos {
    type Error = Infallible;
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
        dydt[0] = y[1];
        dydt[1] = -y[0];
        Ok(())
    }
}

/// y' = y·cos t, y(0) = 1 → y = exp(sin t) (non-autonomous, non-polynomial).
struct ExpSin;

impl OdeSystem for ExpSin {
    type Error = Infallible;
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
        dydt[0] = y[0] * libm::cos(t);
        Ok(())
    }
}

fn exp_sin(t: f64) -> f64 {
    libm::exp(libm::sin(t))
}

/// Restricted three-body problem (Arenstorf orbit), Hairer–Nørsett–Wanner I, §II.0.
struct Arenstorf;

/// Period 17.0652165601579625588917206249 (rounded to f64).
const ARENSTORF_PERIOD_SECS: f64 = 17.065_216_560_157_964;
/// Start; the last component is −2.00158510637908252240537862224 rounded to f64.
const ARENSTORF_Y0: [f64; 4] = [0.994, 0.0, 0.0, -2.001_585_106_379_082_4];

impl OdeSystem for Arenstorf {
    type Error = Infallible;
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
        const MU: f64 = 0.012_277_471;
        const MU_P: f64 = 1.0 - MU;
        let (y1, y2, y1p, y2p) = (y[0], y[1], y[2], y[3]);
        let r1 = (y1 + MU) * (y1 + MU) + y2 * y2;
        let r1 = r1 * libm::sqrt(r1);
        let r2 = (y1 - MU_P) * (y1 - MU_P) + y2 * y2;
        let r2 = r2 * libm::sqrt(r2);
        dydt[0] = y1p;
        dydt[1] = y2p;
        dydt[2] = y1 + 2.0 * y2p - MU_P * (y1 + MU) / r1 - MU * (y1 - MU_P) / r2;
        dydt[3] = y2 - 2.0 * y1p - MU_P * y2 / r1 - MU * y2 / r2;
        Ok(())
    }
}

/// A model failure reported by [`FailAfter`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Singular {
    t_secs: f64,
}

impl core::fmt::Display for Singular {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "singular constraint matrix at t = {} s", self.t_secs)
    }
}

/// y' = −y that fails for t > `t_fail_secs`.
struct FailAfter {
    t_fail_secs: f64,
}

impl OdeSystem for FailAfter {
    type Error = Singular;
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Singular> {
        if t > self.t_fail_secs {
            return Err(Singular { t_secs: t });
        }
        dydt[0] = -y[0];
        Ok(())
    }
}

/// y' = y², y(0) = 1: blows up at t = 1.
struct BlowUp;

impl OdeSystem for BlowUp {
    type Error = Infallible;
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
        dydt[0] = y[0] * y[0];
        Ok(())
    }
}

/// Returns NaN derivatives for t ≥ `t_nan_secs`.
struct NanAfter {
    t_nan_secs: f64,
}

impl OdeSystem for NanAfter {
    type Error = Infallible;
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
        dydt[0] = if t >= self.t_nan_secs {
            f64::NAN
        } else {
            -y[0]
        };
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

fn dopri(rtol: f64, atol: f64, y0: &[f64]) -> Dopri5 {
    let opts = Dopri5Options {
        rtol,
        atol,
        ..Dopri5Options::default()
    };
    Dopri5::new(opts, 0.0, y0).unwrap()
}

/// Steps to `t_end` checking the step invariants; returns the number of steps.
fn run_checked<I: Stepper, S: OdeSystem>(integ: &mut I, sys: &mut S, t_end: f64) -> u64
where
    S::Error: core::fmt::Debug,
{
    let mut steps = 0;
    while integ.t_secs() < t_end {
        let t_before = integ.t_secs();
        integ.step(sys, t_end).unwrap();
        assert!(integ.t_secs() > t_before, "time must advance");
        assert!(integ.t_secs() <= t_end, "step passed t_end");
        assert_eq!(integ.t_prev_secs(), t_before);
        steps += 1;
    }
    assert_eq!(
        integ.t_secs().to_bits(),
        t_end.to_bits(),
        "must land on t_end exactly"
    );
    steps
}

fn rk4_error_decay(dt: f64) -> f64 {
    let mut integ = Rk4::new(dt, 0.0, &[1.0]).unwrap();
    run_checked(&mut integ, &mut Decay, 1.0);
    (integ.y()[0] - libm::exp(-1.0)).abs()
}

fn rk4_error_harmonic(dt: f64) -> f64 {
    let omega = 2.0;
    let t_end = 5.0;
    let mut integ = Rk4::new(dt, 0.0, &[1.0, 0.0]).unwrap();
    run_checked(&mut integ, &mut Harmonic { omega }, t_end);
    let x = libm::cos(omega * t_end);
    let v = -omega * libm::sin(omega * t_end);
    libm::hypot(integ.y()[0] - x, integ.y()[1] - v)
}

fn dopri_error_expsin(tol: f64, t_end: f64) -> (f64, StepStats) {
    let mut integ = dopri(tol, tol, &[1.0]);
    run_checked(&mut integ, &mut ExpSin, t_end);
    ((integ.y()[0] - exp_sin(t_end)).abs(), integ.stats())
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

// ---------------------------------------------------------------------------------------------
// RK4
// ---------------------------------------------------------------------------------------------

#[test]
fn rk4_fourth_order_on_decay() {
    // Halving dt must divide the global error by 2⁴ = 16 (asymptotically); margin [13, 19].
    let e: Vec<f64> = [0.1, 0.05, 0.025, 0.0125]
        .iter()
        .map(|&dt| rk4_error_decay(dt))
        .collect();
    for w in e.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (13.0..=19.0).contains(&ratio),
            "ratio {ratio}, errors {e:?}"
        );
    }
}

#[test]
fn rk4_fourth_order_on_harmonic_oscillator() {
    let e: Vec<f64> = [0.1, 0.05, 0.025]
        .iter()
        .map(|&dt| rk4_error_harmonic(dt))
        .collect();
    for w in e.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (13.0..=19.0).contains(&ratio),
            "ratio {ratio}, errors {e:?}"
        );
    }
}

#[test]
fn rk4_counts_four_evals_per_step_plus_one() {
    let mut integ = Rk4::new(0.01, 0.0, &[1.0]).unwrap();
    let steps = run_checked(&mut integ, &mut Decay, 1.0);
    let s = integ.stats();
    assert_eq!(s.accepted_steps, steps);
    assert_eq!(s.rejected_steps, 0);
    assert_eq!(s.rhs_evals, 4 * steps + 1);
}

#[test]
fn rk4_last_step_is_shortened_onto_t_end() {
    let mut integ = Rk4::new(0.3, 0.0, &[1.0]).unwrap();
    let steps = run_checked(&mut integ, &mut Decay, 1.0);
    assert_eq!(steps, 4); // 0.3, 0.6, 0.9, 1.0
    assert!((integ.t_prev_secs() - 0.9).abs() < 1e-15);
    // A sliver of round-off is absorbed: 10 steps of 0.1 land on 1.0 without an 11th.
    let mut integ = Rk4::new(0.1, 0.0, &[1.0]).unwrap();
    assert_eq!(run_checked(&mut integ, &mut Decay, 1.0), 10);
}

#[test]
fn rk4_hermite_dense_output_is_exact_for_a_cubic() {
    // y' = 3t² → y = t³: RK4 (Simpson) and cubic Hermite interpolation are both exact.
    struct Cubic;
    impl OdeSystem for Cubic {
        type Error = Infallible;
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, t: f64, _y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
            dydt[0] = 3.0 * t * t;
            Ok(())
        }
    }
    let mut integ = Rk4::new(0.25, 0.0, &[0.0]).unwrap();
    let mut out = [0.0];
    while integ.t_secs() < 2.0 {
        integ.step(&mut Cubic, 2.0).unwrap();
        for j in 0..=10 {
            let t = integ.t_prev_secs() + 0.025 * f64::from(j);
            integ.interpolate(t, &mut out);
            assert!((out[0] - t * t * t).abs() < 1e-14, "t = {t}: {}", out[0]);
        }
    }
}

#[test]
fn rk4_dense_output_is_third_order_accurate() {
    // The interpolation error inside steps shrinks like h⁴ (continuous extension of order 3):
    // halving dt divides the maximum error over the interior points by ~16.
    let max_err = |dt: f64| {
        let mut integ = Rk4::new(dt, 0.0, &[0.0, 1.0]).unwrap();
        let mut out = [0.0; 2];
        let mut worst = 0.0_f64;
        while integ.t_secs() < 2.0 {
            integ.step(&mut SinCos, 2.0).unwrap();
            let (a, b) = (integ.t_prev_secs(), integ.t_secs());
            for j in 1..8 {
                let t = a + (b - a) * f64::from(j) / 8.0;
                integ.interpolate(t, &mut out);
                worst = worst.max((out[0] - libm::sin(t)).abs());
            }
        }
        worst
    };
    let (e1, e2) = (max_err(0.1), max_err(0.05));
    let ratio = e1 / e2;
    assert!((12.0..=20.0).contains(&ratio), "ratio {ratio} ({e1}, {e2})");
    assert!(e1 < 1e-5, "{e1}");
}

// ---------------------------------------------------------------------------------------------
// DOPRI5 accuracy
// ---------------------------------------------------------------------------------------------

#[test]
fn dopri5_error_is_within_a_small_multiple_of_the_tolerance() {
    for tol in [1e-6, 1e-8, 1e-10] {
        let (err, _) = dopri_error_expsin(tol, 10.0);
        // |y| ≤ e, so the tolerance scale is at most atol + rtol·e < 4·tol.
        assert!(err < 20.0 * tol, "tol {tol}: error {err}");
    }
}

#[test]
fn dopri5_error_decreases_with_rtol() {
    let tols = [1e-4, 1e-6, 1e-8, 1e-10];
    let res: Vec<(f64, StepStats)> = tols
        .iter()
        .map(|&tol| dopri_error_expsin(tol, 10.0))
        .collect();
    for w in res.windows(2) {
        // Each 100× tighter tolerance must cut the error by at least 10× and cost more steps.
        assert!(w[1].0 < w[0].0 / 10.0, "errors {res:?}");
        assert!(w[1].1.accepted_steps > w[0].1.accepted_steps, "{res:?}");
    }
}

/// Largest relative energy error of the unit harmonic oscillator over 100 periods.
fn harmonic_energy_drift(tol: f64) -> f64 {
    let t_end = 100.0 * 2.0 * PI;
    let mut integ = dopri(tol, tol, &[1.0, 0.0]);
    let mut sys = Harmonic { omega: 1.0 };
    let energy = |y: &[f64]| 0.5 * (y[1] * y[1] + y[0] * y[0]);
    let e0 = energy(integ.y());
    let mut worst = 0.0_f64;
    while integ.t_secs() < t_end {
        integ.step(&mut sys, t_end).unwrap();
        worst = worst.max(((energy(integ.y()) - e0) / e0).abs());
    }
    // The phase is right too: back at (1, 0).
    assert!((integ.y()[0] - 1.0).abs() < 1e4 * tol && integ.y()[1].abs() < 1e4 * tol);
    worst
}

#[test]
fn dopri5_harmonic_oscillator_energy_drift_over_100_periods() {
    // DOPRI5 is not symplectic: the energy error grows linearly in time and is proportional to
    // the tolerance. Measured: 3.9e-8 at tol 1e-10 and 3.9e-9 at tol 1e-11.
    let d10 = harmonic_energy_drift(1e-10);
    let d11 = harmonic_energy_drift(1e-11);
    assert!(d10 < 1e-7, "tol 1e-10: relative energy drift {d10}");
    assert!(d11 < 1e-8, "tol 1e-11: relative energy drift {d11}");
    // Tolerance proportionality: 10× tighter tolerance → ~10× smaller drift.
    let ratio = d10 / d11;
    assert!((5.0..=20.0).contains(&ratio), "ratio {ratio}");
}

/// Distance from the start after one period of the Arenstorf orbit, and the work done.
fn arenstorf_closure(tol: f64) -> (f64, StepStats) {
    let mut integ = dopri(tol, tol, &ARENSTORF_Y0);
    run_checked(&mut integ, &mut Arenstorf, ARENSTORF_PERIOD_SECS);
    let dist = integ
        .y()
        .iter()
        .zip(&ARENSTORF_Y0)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>();
    (libm::sqrt(dist), integ.stats())
}

#[test]
fn dopri5_arenstorf_orbit_closes() {
    // Measured: 2.6e-6 (841 steps) at tol 1e-10, 2.9e-7 (1333 steps) at tol 1e-11.
    let (d10, s10) = arenstorf_closure(1e-10);
    let (d11, _) = arenstorf_closure(1e-11);
    assert!(
        d10 < 5e-6,
        "tol 1e-10: distance from start after one period {d10}"
    );
    assert!(
        d11 < 1e-6,
        "tol 1e-11: distance from start after one period {d11}"
    );
    // Step count of an order-5 method grows like tol^(-1/5): sanity-check the effort.
    assert!(s10.accepted_steps < 1500, "{s10:?}");
}

#[test]
fn dopri5_respects_h_max() {
    let opts = Dopri5Options {
        h_max_secs: 0.05,
        ..Dopri5Options::default()
    };
    let mut integ = Dopri5::new(opts, 0.0, &[1.0]).unwrap();
    while integ.t_secs() < 3.0 {
        integ.step(&mut Decay, 3.0).unwrap();
        assert!(integ.t_secs() - integ.t_prev_secs() <= 0.05 * (1.0 + 1e-12));
    }
}

// ---------------------------------------------------------------------------------------------
// Dense output
// ---------------------------------------------------------------------------------------------

#[test]
fn dopri5_dense_output_matches_exact_solution_inside_steps() {
    // The interpolant's own error is O(h⁵) per step (order 4) while the controller keeps the
    // local error estimate at ~tol, so inside steps the error is a few times the tolerance
    // scale sk = atol + rtol·|y| (measured max ≈ 3.9·sk at tol 1e-9, 3.2·sk at 1e-6).
    for tol in [1e-6, 1e-9] {
        let mut integ = dopri(tol, tol, &[1.0]);
        let mut out = [0.0];
        let mut worst = 0.0_f64;
        let mut n_steps = 0;
        while integ.t_secs() < 10.0 {
            integ.step(&mut ExpSin, 10.0).unwrap();
            n_steps += 1;
            let (a, b) = (integ.t_prev_secs(), integ.t_secs());
            for j in 1..20 {
                let t = a + (b - a) * f64::from(j) / 20.0;
                integ.interpolate(t, &mut out);
                let exact = exp_sin(t);
                worst = worst.max((out[0] - exact).abs() / (tol + tol * exact.abs()));
            }
        }
        assert!(n_steps > 10);
        assert!(worst < 8.0, "tol {tol}: dense error / sk = {worst}");
    }
}

#[test]
fn dopri5_dense_output_has_local_order_four() {
    // One step of prescribed size from y(0) (tolerances so loose that it is accepted): the
    // error of the interpolant at θ = 1/2 is O(h⁵), so halving h divides it by ~32; the
    // endpoint (the 5th-order solution) error is O(h⁶), ratio ~64 (measured 30.4, 31.6; 69, 70).
    let one_step = |h: f64| {
        let opts = Dopri5Options {
            rtol: 1.0,
            atol: 1.0,
            h_init_secs: Some(h),
            ..Dopri5Options::default()
        };
        let mut integ = Dopri5::new(opts, 0.0, &[1.0]).unwrap();
        integ.step(&mut ExpSin, 10.0).unwrap();
        assert_eq!(integ.t_secs(), h);
        let mut out = [0.0];
        integ.interpolate(0.5 * h, &mut out);
        (
            (out[0] - exp_sin(0.5 * h)).abs(),
            (integ.y()[0] - exp_sin(h)).abs(),
        )
    };
    let (m1, e1) = one_step(0.4);
    let (m2, e2) = one_step(0.2);
    let (m3, e3) = one_step(0.1);
    for r in [m1 / m2, m2 / m3] {
        assert!(
            (24.0..=40.0).contains(&r),
            "dense ratios {} {}",
            m1 / m2,
            m2 / m3
        );
    }
    for r in [e1 / e2, e2 / e3] {
        assert!(
            (48.0..=80.0).contains(&r),
            "endpoint ratios {} {}",
            e1 / e2,
            e2 / e3
        );
    }
}

#[test]
fn dense_output_endpoints_are_exact() {
    let mut d = dopri(1e-8, 1e-8, &[1.0, 0.0]);
    let mut r = Rk4::new(0.1, 0.0, &[1.0, 0.0]).unwrap();
    let mut sys = Harmonic { omega: 3.0 };
    let mut out = [0.0; 2];
    // Before the first step: the current state.
    d.interpolate(0.0, &mut out);
    assert_eq!(bits(&out), bits(&[1.0, 0.0]));
    let mut prev_d = d.y().to_vec();
    let mut prev_r = r.y().to_vec();
    for _ in 0..20 {
        d.step(&mut sys, 5.0).unwrap();
        r.step(&mut sys, 5.0).unwrap();
        for (integ, prev) in [
            (&d as &dyn DynView, &mut prev_d),
            (&r as &dyn DynView, &mut prev_r),
        ] {
            integ.interp(integ.t(), &mut out);
            assert_eq!(bits(&out), bits(integ.state()), "θ = 1");
            integ.interp(integ.t_prev(), &mut out);
            assert_eq!(bits(&out), bits(prev), "θ = 0");
            prev.copy_from_slice(integ.state());
        }
        // Just inside the ends: continuous to ~1e-15.
        let eps_t = 1e-13 * (d.t_secs() - d.t_prev_secs());
        d.interpolate(d.t_secs() - eps_t, &mut out);
        assert!((out[0] - d.y()[0]).abs() < 1e-12);
    }
}

/// Object-safe view used to loop over both integrators in one test.
trait DynView {
    fn t(&self) -> f64;
    fn t_prev(&self) -> f64;
    fn state(&self) -> &[f64];
    fn interp(&self, t: f64, out: &mut [f64]);
}

impl<T: Stepper> DynView for T {
    fn t(&self) -> f64 {
        self.t_secs()
    }
    fn t_prev(&self) -> f64 {
        self.t_prev_secs()
    }
    fn state(&self) -> &[f64] {
        self.y()
    }
    fn interp(&self, t: f64, out: &mut [f64]) {
        self.interpolate(t, out);
    }
}

// ---------------------------------------------------------------------------------------------
// Stepping interface
// ---------------------------------------------------------------------------------------------

#[test]
fn steps_never_pass_t_end_and_land_exactly() {
    // Uniform output grid driven by step(): each grid time is reached exactly.
    let t_outs: Vec<f64> = (1..=37).map(|i| f64::from(i) * 0.123_456_789).collect();
    let mut d: Integrator = dopri(1e-7, 1e-7, &[0.0, 1.0]).into();
    let mut r: Integrator = Rk4::new(0.01, 0.0, &[0.0, 1.0]).unwrap().into();
    for integ in [&mut d, &mut r] {
        for &t_out in &t_outs {
            run_checked(integ, &mut SinCos, t_out);
        }
        assert!((integ.y()[0] - libm::sin(t_outs[36])).abs() < 1e-6);
    }
    // Non-finite or backwards end times are refused.
    let t = d.t_secs();
    for bad in [t, t - 1.0, f64::NAN] {
        assert!(matches!(
            d.step(&mut SinCos, bad),
            Err(IntegrateError::EndTimeNotAhead { .. })
        ));
    }
    assert_eq!(d.t_secs(), t);
}

#[test]
fn landing_on_output_times_does_not_shrink_the_steps() {
    // Mechanism: a step cut to 30 % to land on a nearby t_end keeps the planned next step
    // (Hairer's rule alone would propose ≈ 0.3·2.8·0.9 ≈ 0.76 of it).
    let mut integ = dopri(1e-6, 1e-6, &[0.0, 1.0]);
    run_checked(&mut integ, &mut SinCos, 1.0);
    let planned = integ.next_step_secs().unwrap();
    let t_out = 1.0 + 0.3 * planned;
    integ.step(&mut SinCos, t_out).unwrap();
    assert_eq!(integ.t_secs(), t_out);
    assert!(integ.next_step_secs().unwrap() >= planned);

    // Effect: output times 1.05·h apart (h = the oscillator's almost constant natural step)
    // cost at most 2 steps per output interval.
    let mut free = dopri(1e-6, 1e-6, &[0.0, 1.0]);
    run_checked(&mut free, &mut SinCos, 20.0);
    let spacing = 1.05 * 20.0 / free.stats().accepted_steps as f64;
    let mut grid = dopri(1e-6, 1e-6, &[0.0, 1.0]);
    let mut n_out = 0_u64;
    while grid.t_secs() + spacing < 20.0 {
        n_out += 1;
        run_checked(&mut grid, &mut SinCos, n_out as f64 * spacing);
    }
    let steps = grid.stats().accepted_steps;
    assert!(
        steps <= 2 * n_out + 5,
        "{steps} steps for {n_out} output intervals"
    );
    assert!((grid.y()[0] - libm::sin(grid.t_secs())).abs() < 1e-5);
}

#[test]
fn advance_to_reaches_the_target() {
    let mut integ = dopri(1e-8, 1e-8, &[1.0]);
    integ.advance_to(&mut Decay, 2.5).unwrap();
    assert_eq!(integ.t_secs(), 2.5);
    integ.advance_to(&mut Decay, 2.5).unwrap(); // no-op
    assert!(matches!(
        integ.advance_to(&mut Decay, 1.0),
        Err(IntegrateError::EndTimeNotAhead { .. })
    ));
    assert!((integ.y()[0] - libm::exp(-2.5)).abs() < 1e-8);
}

#[test]
fn dopri5_fsal_costs_six_evals_per_attempt() {
    // Automatic initial step: 1 (f at start) + 1 (hinit) + 6 per attempt.
    let (_, s) = dopri_error_expsin(1e-8, 20.0);
    assert_eq!(
        s.rhs_evals,
        6 * (s.accepted_steps + s.rejected_steps) + 2,
        "{s:?}"
    );
    // A far too large initial step forces rejections: 1 + 6 per attempt.
    let opts = Dopri5Options {
        rtol: 1e-8,
        atol: 1e-8,
        h_init_secs: Some(5.0),
        ..Dopri5Options::default()
    };
    let mut integ = Dopri5::new(opts, 0.0, &[1.0]).unwrap();
    run_checked(&mut integ, &mut ExpSin, 20.0);
    let s = integ.stats();
    assert!(s.rejected_steps >= 2, "{s:?}");
    assert_eq!(
        s.rhs_evals,
        6 * (s.accepted_steps + s.rejected_steps) + 1,
        "{s:?}"
    );
}

#[test]
fn reset_restarts_like_a_fresh_integrator() {
    let y_restart = [0.3, -0.7];
    let mut used = dopri(1e-9, 1e-9, &[0.0, 1.0]);
    run_checked(&mut used, &mut SinCos, 1.7);
    used.reset(1.7, &y_restart);
    assert_eq!(used.t_prev_secs(), 1.7);
    assert_eq!(used.next_step_secs(), None);
    let mut out = [0.0; 2];
    used.interpolate(1.7, &mut out);
    assert_eq!(bits(&out), bits(&y_restart));
    let evals_before = used.stats().rhs_evals;

    let mut fresh = Dopri5::new(*used.options(), 1.7, &y_restart).unwrap();
    run_checked(&mut used, &mut SinCos, 4.0);
    run_checked(&mut fresh, &mut SinCos, 4.0);
    assert_eq!(bits(used.y()), bits(fresh.y()));
    assert_eq!(
        used.stats().rhs_evals - evals_before,
        fresh.stats().rhs_evals
    );

    // RK4: the restart re-evaluates f lazily (one extra evaluation on the next step).
    let mut r = Rk4::new(0.1, 0.0, &[0.0, 1.0]).unwrap();
    run_checked(&mut r, &mut SinCos, 1.0);
    let before = r.stats().rhs_evals;
    r.reset(1.0, &y_restart);
    assert_eq!(
        r.stats().rhs_evals,
        before,
        "reset itself evaluates nothing"
    );
    r.step(&mut SinCos, 2.0).unwrap();
    assert_eq!(r.stats().rhs_evals, before + 5);
    let mut fresh = Rk4::new(0.1, 1.0, &y_restart).unwrap();
    fresh.step(&mut SinCos, 2.0).unwrap();
    assert_eq!(bits(r.y()), bits(fresh.y()));
}

#[test]
fn integrator_enum_forwards_exactly() {
    let mut direct = dopri(1e-7, 1e-7, &ARENSTORF_Y0);
    let mut wrapped = Integrator::from(dopri(1e-7, 1e-7, &ARENSTORF_Y0));
    run_checked(&mut direct, &mut Arenstorf, 3.0);
    run_checked(&mut wrapped, &mut Arenstorf, 3.0);
    assert_eq!(bits(direct.y()), bits(wrapped.y()));
    assert_eq!(direct.stats(), wrapped.stats());
    assert_eq!(direct.t_prev_secs(), wrapped.t_prev_secs());
    let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
    let tm = 0.5 * (direct.t_prev_secs() + direct.t_secs());
    direct.interpolate(tm, &mut a);
    wrapped.interpolate(tm, &mut b);
    assert_eq!(bits(&a), bits(&b));
    wrapped.reset(0.0, &ARENSTORF_Y0);
    assert_eq!(wrapped.t_secs(), 0.0);
}

// ---------------------------------------------------------------------------------------------
// Event location
// ---------------------------------------------------------------------------------------------

#[test]
fn event_sin_crossing_zero_is_located_at_pi() {
    let mut integ = dopri(1e-12, 1e-12, &[0.0, 1.0]);
    let mut buf = [0.0; 2];
    let mut g_prev = integ.y()[0];
    let mut found = None;
    while integ.t_secs() < 5.0 && found.is_none() {
        integ.step(&mut SinCos, 5.0).unwrap();
        let g_now = integ.y()[0];
        found = locate_root(
            integ.t_prev_secs(),
            integ.t_secs(),
            g_prev,
            g_now,
            |t| {
                integ.interpolate(t, &mut buf);
                Ok::<f64, Infallible>(buf[0])
            },
            1e-12,
        )
        .unwrap();
        g_prev = g_now;
    }
    let t_event = found.expect("the crossing at π must be found");
    assert!(
        (t_event - PI).abs() < 1e-10,
        "t_event − π = {}",
        t_event - PI
    );
    // Returned on the far side: g has already changed sign.
    integ.interpolate(t_event, &mut buf);
    assert!(buf[0] <= 0.0, "g(t_event) = {}", buf[0]);
}

#[test]
fn event_with_rk4_dense_output() {
    let mut integ = Rk4::new(0.01, 0.0, &[0.0, 1.0]).unwrap();
    let mut buf = [0.0; 2];
    run_checked(&mut integ, &mut SinCos, 3.135);
    let g_lo = integ.y()[0];
    integ.step(&mut SinCos, 4.0).unwrap();
    assert!(integ.t_prev_secs() < PI && PI < integ.t_secs());
    let t = locate_root(
        integ.t_prev_secs(),
        integ.t_secs(),
        g_lo,
        integ.y()[0],
        |t| {
            integ.interpolate(t, &mut buf);
            Ok::<f64, Infallible>(buf[0])
        },
        1e-12,
    )
    .unwrap()
    .unwrap();
    assert!((t - PI).abs() < 1e-9, "{}", t - PI);
}

#[test]
fn locate_root_keeps_a_bracket_and_returns_the_far_side() {
    // Several shapes, including ones that stall plain regula falsi.
    type G = fn(f64) -> f64;
    let cases: [(G, f64); 5] = [
        (|t| t - 0.3, 0.3),
        (|t| libm::pow(t - 0.3, 9.0), 0.3),
        (|t| if t < 0.7 { 1.0 } else { -1.0 }, 0.7),
        (|t| libm::exp(20.0 * (t - 0.5)) - 1.0, 0.5),
        (|t| libm::cbrt(t - 0.123), 0.123),
    ];
    for (i, (gf, root)) in cases.iter().enumerate() {
        for tol in [1e-3, 1e-9, 1e-14, 0.0] {
            let mut evals = 0_u32;
            let (g_lo, g_hi) = (gf(0.0), gf(1.0));
            let t = locate_root(
                0.0,
                1.0,
                g_lo,
                g_hi,
                |t| {
                    evals += 1;
                    Ok::<f64, Infallible>(gf(t))
                },
                tol,
            )
            .unwrap()
            .unwrap();
            assert!(
                evals <= MAX_ROOT_ITERATIONS,
                "case {i}: {evals} evaluations"
            );
            assert!(
                t >= *root - 1e-15 && t <= root + tol.max(4e-16),
                "case {i} tol {tol}: {t}"
            );
            // Far side: g(t) has the sign of g_hi (or is 0).
            assert!(gf(t) * g_lo.signum() <= 0.0, "case {i}: g({t}) = {}", gf(t));
        }
    }
}

#[test]
fn locate_root_edge_cases() {
    let g = |t: f64| Ok::<f64, Infallible>(t - 0.5);
    // No sign change, zero or NaN at the start, reversed interval: nothing to locate.
    assert_eq!(locate_root(0.0, 0.4, -0.5, -0.1, g, 1e-9).unwrap(), None);
    assert_eq!(locate_root(0.5, 1.0, 0.0, 0.5, g, 1e-9).unwrap(), None);
    assert_eq!(locate_root(0.0, 1.0, f64::NAN, 0.5, g, 1e-9).unwrap(), None);
    assert_eq!(locate_root(1.0, 0.0, 0.5, -0.5, g, 1e-9).unwrap(), None);
    // Exactly zero at the end counts as a change and is returned.
    assert_eq!(
        locate_root(0.0, 0.5, -0.5, 0.0, g, 1e-9)
            .unwrap()
            .map(|t| t <= 0.5),
        Some(true)
    );
    // Errors of g are propagated.
    let failing = |_t: f64| Err::<f64, &str>("boom");
    assert_eq!(locate_root(0.0, 1.0, -1.0, 1.0, failing, 1e-9), Err("boom"));
}

// ---------------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------------

#[test]
fn rhs_error_is_propagated_without_panic() {
    let mut sys = FailAfter { t_fail_secs: 1.0 };
    let mut d: Integrator = dopri(1e-8, 1e-8, &[1.0]).into();
    let mut r: Integrator = Rk4::new(0.1, 0.0, &[1.0]).unwrap().into();
    for integ in [&mut d, &mut r] {
        let err = loop {
            match integ.step(&mut sys, 3.0) {
                Ok(()) => assert!(integ.t_secs() <= 1.0),
                Err(e) => break e,
            }
        };
        match err {
            IntegrateError::Rhs(Singular { t_secs }) => assert!(t_secs > 1.0),
            other => panic!("unexpected {other:?}"),
        }
        // The state is that of the last accepted step and still usable.
        assert!(integ.t_secs() <= 1.0);
        assert!((integ.y()[0] - libm::exp(-integ.t_secs())).abs() < 1e-6);
        let msg = format!("{}", IntegrateError::Rhs(Singular { t_secs: 1.5 }));
        assert!(msg.contains("singular constraint matrix"), "{msg}");
    }
}

#[test]
fn blow_up_gives_step_size_too_small() {
    let mut integ = dopri(1e-8, 1e-8, &[1.0]);
    let err = integ.advance_to(&mut BlowUp, 2.0).unwrap_err();
    match err {
        IntegrateError::StepSizeTooSmall { t_secs, h_secs } => {
            // The numerical blow-up time is 1 up to the tolerance.
            assert!((t_secs - 1.0).abs() < 1e-6, "{t_secs}");
            assert!(h_secs > 0.0 && h_secs < 1e-10, "{h_secs}");
        }
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn too_many_steps_is_reported() {
    let opts = Dopri5Options {
        max_steps: 10,
        rtol: 1e-10,
        atol: 1e-10,
        ..Dopri5Options::default()
    };
    let mut integ = Dopri5::new(opts, 0.0, &[0.0, 1.0]).unwrap();
    let err = integ.advance_to(&mut SinCos, 100.0).unwrap_err();
    assert!(
        matches!(err, IntegrateError::TooManySteps { max_steps: 10, .. }),
        "{err:?}"
    );
    assert_eq!(
        integ.stats().accepted_steps + integ.stats().rejected_steps,
        10
    );
}

#[test]
fn non_finite_derivative_is_reported() {
    let mut sys = NanAfter { t_nan_secs: 0.5 };
    let mut d: Integrator = dopri(1e-8, 1e-8, &[1.0]).into();
    let mut r: Integrator = Rk4::new(0.1, 0.0, &[1.0]).unwrap().into();
    for integ in [&mut d, &mut r] {
        let err = integ.advance_to(&mut sys, 2.0).unwrap_err();
        match err {
            IntegrateError::NonFinite { t_secs } => assert!(t_secs < 0.5, "{t_secs}"),
            other => panic!("unexpected {other:?}"),
        }
        assert!(integ.y()[0].is_finite());
    }
}

#[test]
fn dimension_mismatch_is_reported() {
    let mut integ = dopri(1e-6, 1e-6, &[1.0, 2.0]);
    assert!(matches!(
        integ.step(&mut Decay, 1.0),
        Err(IntegrateError::DimensionMismatch {
            state_len: 2,
            system_dim: 1
        })
    ));
}

#[test]
fn options_validation_names_each_field() {
    let ok = Dopri5Options::default();
    assert_eq!(ok.validate(), Ok(()));
    let cases: Vec<(Dopri5Options, &str)> = vec![
        (Dopri5Options { rtol: 0.0, ..ok }, "rtol"),
        (
            Dopri5Options {
                rtol: f64::NAN,
                ..ok
            },
            "rtol",
        ),
        (Dopri5Options { atol: -1e-9, ..ok }, "atol"),
        (
            Dopri5Options {
                atol: f64::INFINITY,
                ..ok
            },
            "atol",
        ),
        (
            Dopri5Options {
                h_init_secs: Some(0.0),
                ..ok
            },
            "h_init_secs",
        ),
        (
            Dopri5Options {
                h_init_secs: Some(f64::NAN),
                ..ok
            },
            "h_init_secs",
        ),
        (
            Dopri5Options {
                h_max_secs: -1.0,
                ..ok
            },
            "h_max_secs",
        ),
        (
            Dopri5Options {
                h_max_secs: f64::NAN,
                ..ok
            },
            "h_max_secs",
        ),
        (Dopri5Options { max_steps: 0, ..ok }, "max_steps"),
    ];
    for (opts, field) in cases {
        let err = opts.validate().unwrap_err();
        assert_eq!(err.field, field);
        assert!(err.to_string().starts_with(&format!("{field}: ")), "{err}");
        // (Compared by field: the value may be NaN.)
        assert_eq!(Dopri5::new(opts, 0.0, &[1.0]).unwrap_err().field, field);
    }
    assert_eq!(
        Dopri5Options { rtol: 0.0, ..ok }
            .validate()
            .unwrap_err()
            .to_string(),
        "rtol: must be > 0 and finite, got 0"
    );
    assert_eq!(Rk4::new(0.0, 0.0, &[1.0]).unwrap_err().field, "dt_secs");
    assert_eq!(
        Rk4::new(f64::NAN, 0.0, &[1.0]).unwrap_err().field,
        "dt_secs"
    );
    assert_eq!(
        Rk4::new(0.1, f64::NAN, &[1.0]).unwrap_err().field,
        "t0_secs"
    );
    assert_eq!(
        Dopri5::new(ok, f64::INFINITY, &[1.0]).unwrap_err().field,
        "t0_secs"
    );
    // h_max = ∞ (the default) is valid.
    assert!(
        Dopri5Options {
            h_max_secs: f64::INFINITY,
            ..ok
        }
        .validate()
        .is_ok()
    );
}

// ---------------------------------------------------------------------------------------------
// Determinism
// ---------------------------------------------------------------------------------------------

#[test]
fn runs_are_bit_identical() {
    let run = || {
        let mut integ = dopri(1e-9, 1e-9, &ARENSTORF_Y0);
        let mut trace = Vec::new();
        let mut out = [0.0; 4];
        while integ.t_secs() < ARENSTORF_PERIOD_SECS {
            integ.step(&mut Arenstorf, ARENSTORF_PERIOD_SECS).unwrap();
            trace.push(integ.t_secs().to_bits());
            trace.extend(bits(integ.y()));
            integ.interpolate(0.5 * (integ.t_prev_secs() + integ.t_secs()), &mut out);
            trace.extend(bits(&out));
        }
        let mut rk = Rk4::new(1e-3, 0.0, &ARENSTORF_Y0).unwrap();
        rk.advance_to(&mut Arenstorf, 1.0).unwrap();
        trace.extend(bits(rk.y()));
        (trace, integ.stats())
    };
    let (a, sa) = run();
    let (b, sb) = run();
    assert_eq!(sa, sb);
    assert_eq!(a, b);
}

/// [`Harmonic`] that remembers where it was last evaluated.
struct LastEvaluation {
    inner: Harmonic,
    last: (f64, Vec<f64>),
}

impl OdeSystem for LastEvaluation {
    type Error = Infallible;
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
        self.last = (t, y.to_vec());
        self.inner.rhs(t, y, dydt)
    }
}

#[test]
fn a_steps_last_evaluation_is_at_its_new_point() {
    let mut sys = LastEvaluation {
        inner: Harmonic { omega: 3.0 },
        last: (f64::NAN, Vec::new()),
    };
    let mut dopri = Dopri5::new(Dopri5Options::default(), 0.0, &[1.0, 0.0]).unwrap();
    let mut rk4 = Rk4::new(1e-2, 0.0, &[1.0, 0.0]).unwrap();
    for _ in 0..20 {
        dopri.step(&mut sys, 1.0).unwrap();
        assert_eq!(sys.last, (dopri.t_secs(), dopri.y().to_vec()));
    }
    for _ in 0..20 {
        rk4.step(&mut sys, 1.0).unwrap();
        assert_eq!(sys.last, (rk4.t_secs(), rk4.y().to_vec()));
    }
}
