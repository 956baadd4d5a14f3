//! The trust-region Newton descent on the charts, and its subproblem solved exactly on the eigen-decomposition of the reduced Hessian.

use super::linalg::{max_abs, norm, symmetric_eigen};
use super::problem::{Point, Problem};
use super::{
    Counts, EquilibriumError, INITIAL_RADIUS_REL, MAX_RADIUS_REL, MAX_REDUCED, MIN_RADIUS_REL,
    Minimum, NEUTRAL_REL,
};

impl Problem<'_> {
    /// Trust-region Newton descent from `start` (on the manifold) to a stationary point.
    pub(super) fn descend(
        &self,
        start: &Point,
        counts: &mut Counts,
    ) -> Result<Minimum, EquilibriumError> {
        let mut current = *start;
        let mut frame = self.frame(&current)?;
        let mut g = frame.tangent_gradient(&current, self.m);
        let mut hessian: Option<[[f64; MAX_REDUCED]; MAX_REDUCED]> = None;
        let length = self.length_m;
        let mut radius = INITIAL_RADIUS_REL * length;
        let mut last_obstacle: Option<EquilibriumError> = None;
        let noise = 256.0 * f64::EPSILON;
        loop {
            let g_norm = norm(&g[..self.m]);
            if g_norm <= self.gradient_tol_n {
                let hessian = match hessian {
                    Some(h) => h,
                    None => self.hessian(&current, &frame, &mut counts.evaluations)?,
                };
                return Ok(Minimum {
                    point: current,
                    frame,
                    gradient: g,
                    hessian,
                });
            }
            let out_of_iterations = counts.iterations >= counts.max_iterations;
            if out_of_iterations || radius < MIN_RADIUS_REL * length {
                if let Some(e) = last_obstacle.filter(|_| !out_of_iterations) {
                    return Err(e);
                }
                return Err(EquilibriumError::NotConverged {
                    iterations: counts.iterations,
                    gradient_norm_n: g_norm,
                    constraint_residual_m: max_abs(&current.residual),
                });
            }
            counts.iterations += 1;
            let h = if let Some(h) = hessian {
                h
            } else {
                let h = self.hessian(&current, &frame, &mut counts.evaluations)?;
                hessian = Some(h);
                h
            };
            let step = trust_region_step(&h, &g, self.m, radius);
            let step_norm = norm(&step[..self.m]);
            let mut predicted = 0.0;
            for a in 0..self.m {
                predicted -= g[a] * step[a];
                for b in 0..self.m {
                    predicted -= 0.5 * step[a] * h[a][b] * step[b];
                }
            }
            match self.chart(&current, &frame, &step, &mut counts.evaluations) {
                Ok((trial, g_trial)) => {
                    let actual = current.v_j - trial.v_j;
                    let scale = noise * current.v_j.abs().max(f64::MIN_POSITIVE);
                    let (accept, ratio) = if predicted.abs() <= scale {
                        // Below round-off of V: judge the step by the gradient it leaves.
                        let better = norm(&g_trial[..self.m]) < g_norm && actual >= -scale;
                        (better, if better { 1.0 } else { 0.0 })
                    } else {
                        let ratio = actual / predicted;
                        (ratio > 0.1, ratio)
                    };
                    if ratio < 0.25 {
                        radius = 0.25 * step_norm;
                    } else if ratio > 0.75 && step_norm >= 0.99 * radius {
                        radius = (2.0 * radius).min(MAX_RADIUS_REL * length);
                    }
                    if accept {
                        current = trial;
                        frame = self.frame(&current)?;
                        g = frame.tangent_gradient(&current, self.m);
                        hessian = None;
                        last_obstacle = None;
                    }
                }
                Err(e) => {
                    last_obstacle = Some(e);
                    radius = 0.25 * step_norm.min(radius);
                }
            }
        }
    }
}

/// The minimiser of `gᵀs + ½ sᵀHs` over `‖s‖ ≤ radius`, from the eigen-decomposition of `H`.
pub(super) fn trust_region_step(
    h: &[[f64; MAX_REDUCED]; MAX_REDUCED],
    g: &[f64; MAX_REDUCED],
    m: usize,
    radius: f64,
) -> [f64; MAX_REDUCED] {
    let (mut sigma, v) = symmetric_eigen(h, m);
    // Neutral modes count as slightly stiff: the gradient has no component along them but
    // round-off, which must not move the iterate along the family of equilibria.
    let max = sigma[..m].iter().fold(0.0_f64, |a, s| a.max(s.abs()));
    for s in sigma.iter_mut().take(m) {
        if s.abs() <= NEUTRAL_REL * max {
            *s = NEUTRAL_REL * max;
        }
    }
    // Components of g on the eigenvectors.
    let mut coef = [0.0; MAX_REDUCED];
    for k in 0..m {
        coef[k] = (0..m).map(|j| v[j][k] * g[j]).sum();
    }
    let (mut k_min, mut sigma_min) = (0, f64::INFINITY);
    for k in 0..m {
        if sigma[k] < sigma_min {
            (k_min, sigma_min) = (k, sigma[k]);
        }
    }
    let length_at = |lambda: f64| -> f64 {
        libm::sqrt(
            (0..m)
                .map(|k| {
                    let d = sigma[k] + lambda;
                    if d > 0.0 {
                        (coef[k] / d) * (coef[k] / d)
                    } else {
                        f64::INFINITY
                    }
                })
                .sum(),
        )
    };
    let step_at = |lambda: f64| -> [f64; MAX_REDUCED] {
        let mut s = [0.0; MAX_REDUCED];
        for k in 0..m {
            let d = sigma[k] + lambda;
            if d > 0.0 {
                let a = -coef[k] / d;
                for j in 0..m {
                    s[j] += a * v[j][k];
                }
            }
        }
        s
    };
    if sigma_min > 0.0 && length_at(0.0) <= radius {
        return step_at(0.0);
    }
    // ‖s(λ)‖ = radius on λ > max(0, −σ_min), by bisection (‖s‖ decreases with λ).
    let g_norm = norm(&g[..m]);
    let lo0 = (-sigma_min).max(0.0);
    let mut lo = lo0;
    let mut hi = lo0 + g_norm / radius;
    if length_at(hi) > radius {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if length_at(mid) > radius {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-14 * hi {
            break;
        }
    }
    let mut s = step_at(hi);
    // Hard case: g (almost) orthogonal to the lowest mode of an indefinite H; fill the region
    // along that mode.
    let len = norm(&s[..m]);
    if sigma_min <= 0.0 && len < 0.5 * radius {
        let extra = libm::sqrt(radius * radius - len * len);
        for j in 0..m {
            s[j] += extra * v[j][k_min];
        }
    }
    s
}
