//! Tests of the stiff integrators: RODAS4's order, its steps on a stiff problem, its cost per
//! step, its dense output, and the switching of `Dopri5Rodas4`.

use core::convert::Infallible;

use super::switching::ActiveMethod;
use super::{Dopri5, Dopri5Options, Dopri5Rodas4, OdeSystem, Rodas4, Stepper};

/// Van der Pol with μ = 1 (not stiff): the order test's smooth nonlinear problem.
struct VanDerPol;

impl OdeSystem for VanDerPol {
    type Error = Infallible;
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
        dydt[0] = y[1];
        dydt[1] = (1.0 - y[0] * y[0]) * y[1] - y[0];
        Ok(())
    }
}

/// Prothero–Robinson `y' = λ (y − sin t) + cos t`, solution `sin t` from `y(0) = 0`, with a
/// quadrature `q' = y` (`q = 1 − cos t`) that the right-hand side does not read.
struct ProtheroRobinson {
    lambda: f64,
}

impl OdeSystem for ProtheroRobinson {
    type Error = Infallible;
    fn dim(&self) -> usize {
        2
    }
    fn coupled_dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
        dydt[0] = self.lambda * (y[0] - libm::sin(t)) + libm::cos(t);
        dydt[1] = y[0];
        Ok(())
    }
}

/// A slow oscillator `(x, v)` with `x = cos t` and a fast damped mode `z' = −k (z − x)` that
/// follows it: `z = k/(k² + 1)·(k cos t + sin t) + C e^(−kt)`.
struct FollowedOscillator {
    k: f64,
}

impl FollowedOscillator {
    fn exact(&self, t: f64, z0: f64) -> [f64; 3] {
        let k = self.k;
        let a = k / (k * k + 1.0);
        let c = z0 - a * k;
        [
            libm::cos(t),
            -libm::sin(t),
            a * (k * libm::cos(t) + libm::sin(t)) + c * libm::exp(-k * t),
        ]
    }
}

impl OdeSystem for FollowedOscillator {
    type Error = Infallible;
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
        dydt[0] = y[1];
        dydt[1] = -y[0];
        dydt[2] = -self.k * (y[2] - y[0]);
        Ok(())
    }
}

fn opts(rtol: f64, atol: f64) -> Dopri5Options {
    Dopri5Options {
        rtol,
        atol,
        max_steps: 10_000_000,
        ..Dopri5Options::default()
    }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// RODAS4 with every step `h` (tolerances so loose that no step is rejected, `h_max = h`).
fn rodas4_fixed(h: f64, t_end: f64) -> Vec<f64> {
    let o = Dopri5Options {
        h_init_secs: Some(h),
        h_max_secs: h,
        ..opts(1e3, 1e3)
    };
    let mut r = Rodas4::new(o, 0.0, &[2.0, 0.0]).unwrap();
    r.advance_to(&mut VanDerPol, t_end).unwrap();
    assert_eq!(r.stats().rejected_steps, 0);
    r.y().to_vec()
}

#[test]
fn rodas4_is_fourth_order_on_a_smooth_problem() {
    let mut reference = Dopri5::new(opts(1e-13, 1e-15), 0.0, &[2.0, 0.0]).unwrap();
    reference.advance_to(&mut VanDerPol, 2.0).unwrap();
    let errors: Vec<f64> = [0.1, 0.05, 0.025]
        .iter()
        .map(|&h| max_diff(&rodas4_fixed(h, 2.0), reference.y()))
        .collect();
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        // Halving h divides a 4th-order error by 16 (a 3rd-order one by 8); at these steps the
        // higher-order terms still add to the ratio (measured 35 and 23). Below h ≈ 0.02 the
        // finite-difference Jacobian's error (about h²·δJ per step, δJ ≈ 10⁻⁸) takes over.
        assert!((12.0..40.0).contains(&ratio), "errors {errors:?}");
    }
}

#[test]
fn rodas4_steps_far_beyond_explicit_stability_on_a_stiff_problem() {
    // λ = −10⁵: an explicit method needs h ≤ 3.3e-5 s, 3·10⁵ steps for 10 s.
    let mut sys = ProtheroRobinson { lambda: -1e5 };
    let mut r = Rodas4::new(opts(1e-6, 1e-8), 0.0, &[0.0, 0.0]).unwrap();
    let (mut worst_end, mut worst_inside, mut h_max) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut out = [0.0; 2];
    while r.t_secs() < 10.0 {
        r.step(&mut sys, 10.0).unwrap();
        worst_end = worst_end.max((r.y()[0] - libm::sin(r.t_secs())).abs());
        let (t0, t1) = (r.t_prev_secs(), r.t_secs());
        h_max = h_max.max(t1 - t0);
        for i in 1..4 {
            let t = t0 + f64::from(i) / 4.0 * (t1 - t0);
            r.interpolate(t, &mut out);
            worst_inside = worst_inside.max((out[0] - libm::sin(t)).abs());
        }
    }
    let steps = r.stats().accepted_steps;
    assert!(steps < 300, "{steps} steps");
    assert!(worst_end < 1e-5, "largest error at the steps {worst_end:e}");
    // Inside a step the cubic Hermite interpolant errs by up to h⁴/384·max|y⁗| (here |y⁗| =
    // |sin t| ≤ 1), whatever the tolerance; plus the error at the ends, and through the slopes
    // f(yᵢ) that error times |λ|, weighted by at most 4/27·h (the slope's basis function).
    let lambda = 1e5;
    let bound = h_max * h_max * h_max * h_max / 384.0
        + worst_end * (1.0 + 2.0 * 4.0 / 27.0 * h_max * lambda);
    assert!(
        worst_inside <= bound,
        "largest error inside the steps {worst_inside:e}, bound {bound:e} (h ≤ {h_max})"
    );
    assert!((r.y()[1] - (1.0 - libm::cos(10.0))).abs() < 1e-5);
}

#[test]
fn a_rodas4_step_costs_its_jacobian_five_stages_and_the_new_slope() {
    let mut sys = ProtheroRobinson { lambda: -10.0 };
    let mut r = Rodas4::new(opts(1e-3, 1e-3), 0.0, &[0.0, 0.0]).unwrap();
    r.step(&mut sys, 1.0).unwrap();
    let first = r.stats();
    r.step(&mut sys, 1.0).unwrap();
    let second = r.stats();
    assert_eq!(second.rejected_steps, 0);
    // Jacobian over the 1 coupled component, ∂f/∂t, stages 2–6, f at the new point; the first
    // step also evaluates f at the start.
    assert_eq!(first.rhs_evals, 1 + 1 + 1 + 5 + 1);
    assert_eq!(second.rhs_evals - first.rhs_evals, 1 + 1 + 5 + 1);
}

#[test]
fn rodas4_dense_output_is_exact_at_the_ends_and_matches_f_there() {
    let mut sys = VanDerPol;
    let mut r = Rodas4::new(opts(1e-8, 1e-10), 0.0, &[2.0, 0.0]).unwrap();
    // Past the first, tiny steps: a step of some ms, so that differences resolve the slope.
    while r.t_secs() < 0.5 {
        r.step(&mut sys, 1.0).unwrap();
    }
    let (t0, t1) = (r.t_prev_secs(), r.t_secs());
    assert!(t1 - t0 > 1e-3, "step {}", t1 - t0);
    let mut out = [0.0; 2];
    r.interpolate(t1, &mut out);
    assert_eq!(out, [r.y()[0], r.y()[1]]);
    // The slope of the interpolant at the new end is f there (central difference, h·1e-3).
    let eps = (t1 - t0) * 1e-3;
    let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
    r.interpolate(t1 - eps, &mut a);
    r.interpolate(t1 + eps, &mut b);
    let mut f = [0.0; 2];
    sys.rhs(t1, r.y(), &mut f).unwrap();
    for i in 0..2 {
        let slope = (b[i] - a[i]) / (2.0 * eps);
        assert!(
            (slope - f[i]).abs() < 1e-6 * (1.0 + f[i].abs()),
            "{slope} vs {}",
            f[i]
        );
    }
}

#[test]
fn switching_hands_a_stiff_stretch_to_rodas4_at_a_fraction_of_the_work() {
    let sys_k = 3000.0;
    let z0 = 0.0;
    let y0 = [1.0, 0.0, z0];
    let t_end = 20.0;
    let mut explicit = Dopri5::new(opts(1e-8, 1e-10), 0.0, &y0).unwrap();
    explicit
        .advance_to(&mut FollowedOscillator { k: sys_k }, t_end)
        .unwrap();
    let mut sys = FollowedOscillator { k: sys_k };
    let mut switching = Dopri5Rodas4::new(opts(1e-8, 1e-10), 0.0, &y0).unwrap();
    switching.advance_to(&mut sys, t_end).unwrap();
    let exact = sys.exact(t_end, z0);
    let (e_explicit, e_switching) = (
        max_diff(explicit.y(), &exact),
        max_diff(switching.y(), &exact),
    );
    let (w_explicit, w_switching) = (explicit.stats().rhs_evals, switching.stats().rhs_evals);
    assert_eq!(switching.method(), ActiveMethod::Rodas4);
    assert!(switching.switches() >= 1);
    assert!(
        w_switching * 4 < w_explicit,
        "evaluations: switching {w_switching}, DOPRI5 {w_explicit}"
    );
    // Both within a small multiple of the tolerance of the exact solution (|y| ≤ 1).
    assert!(e_explicit < 1e-7, "DOPRI5 error {e_explicit:e}");
    assert!(e_switching < 1e-7, "switching error {e_switching:e}");
}

#[test]
fn switching_goes_back_to_dopri5_when_the_stiffness_is_gone() {
    /// `z' = −k(t)(z − x)` with `k` falling from 3000/s to 1/s around t = 5 s.
    struct Fading;
    impl OdeSystem for Fading {
        type Error = Infallible;
        fn dim(&self) -> usize {
            3
        }
        fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Infallible> {
            let k = 1.0 + 2999.0 / (1.0 + libm::exp(4.0 * (t - 5.0)));
            dydt[0] = y[1];
            dydt[1] = -y[0];
            dydt[2] = -k * (y[2] - y[0]);
            Ok(())
        }
    }
    let mut s = Dopri5Rodas4::new(opts(1e-8, 1e-10), 0.0, &[1.0, 0.0, 0.0]).unwrap();
    let mut seen_rodas = false;
    while s.t_secs() < 20.0 {
        s.step(&mut Fading, 20.0).unwrap();
        seen_rodas |= s.method() == ActiveMethod::Rodas4;
    }
    assert!(seen_rodas, "the stiff stretch went to RODAS4");
    assert_eq!(
        s.method(),
        ActiveMethod::Dopri5,
        "and the rest back to DOPRI5"
    );
    assert!(s.switches() >= 2);
}

#[test]
fn switching_runs_are_deterministic_and_reset_starts_with_dopri5() {
    let y0 = [1.0, 0.0, 0.0];
    let run = || {
        let mut s = Dopri5Rodas4::new(opts(1e-8, 1e-10), 0.0, &y0).unwrap();
        s.advance_to(&mut FollowedOscillator { k: 3000.0 }, 5.0)
            .unwrap();
        s
    };
    let (mut a, b) = (run(), run());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(a.y()), bits(b.y()));
    assert_eq!(a.stats(), b.stats());
    a.reset(5.0, &y0);
    a.step(&mut FollowedOscillator { k: 3000.0 }, 6.0).unwrap();
    assert_eq!(a.method(), ActiveMethod::Dopri5);
}
