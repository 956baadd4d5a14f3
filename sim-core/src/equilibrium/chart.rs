//! Local charts of the contact manifold: the frame at a point (Householder QR of the constraint Jacobian), the chart's Newton projection with its exact gradient, and the difference Hessian of that gradient.

use super::linalg::{max_abs, solve4};
use super::problem::{Frame, Point, Problem};
use super::{
    EquilibriumError, HESSIAN_STEP_REL, MAX_CHART_ITERATIONS, MAX_REDUCED, SINGULAR_PIVOT_REL,
};
use crate::model::{MAX_DOF, N_CONSTRAINTS};

impl Problem<'_> {
    /// The bases at `p` by Householder QR of `(∂e/∂z)ᵀ` (n × 4).
    pub(super) fn frame(&self, p: &Point) -> Result<Frame, EquilibriumError> {
        let n = self.n;
        let mut a = [[0.0; N_CONSTRAINTS]; MAX_DOF];
        for j in 0..n {
            for c in 0..N_CONSTRAINTS {
                a[j][c] = p.jac[c][j];
            }
        }
        let scale = (0..N_CONSTRAINTS)
            .map(|c| libm::sqrt((0..n).map(|j| a[j][c] * a[j][c]).sum::<f64>()))
            .fold(0.0_f64, f64::max);
        let mut vs = [[0.0; MAX_DOF]; N_CONSTRAINTS];
        let mut betas = [0.0; N_CONSTRAINTS];
        let mut r = [[0.0; N_CONSTRAINTS]; N_CONSTRAINTS];
        let mut min_pivot = f64::INFINITY;
        for c in 0..N_CONSTRAINTS {
            let col_norm = libm::sqrt((c..n).map(|j| a[j][c] * a[j][c]).sum::<f64>());
            let alpha = if a[c][c] > 0.0 { -col_norm } else { col_norm };
            let v = &mut vs[c];
            for j in c..n {
                v[j] = a[j][c];
            }
            v[c] -= alpha;
            let beta = (c..n).map(|j| v[j] * v[j]).sum::<f64>();
            betas[c] = beta;
            if beta > 0.0 {
                for k in c..N_CONSTRAINTS {
                    let s = 2.0 * (c..n).map(|j| v[j] * a[j][k]).sum::<f64>() / beta;
                    for j in c..n {
                        a[j][k] -= s * v[j];
                    }
                }
            }
            min_pivot = min_pivot.min(alpha.abs());
            for k in c..N_CONSTRAINTS {
                r[c][k] = a[c][k];
            }
        }
        let relative_pivot = if scale > 0.0 { min_pivot / scale } else { 0.0 };
        if !(relative_pivot > SINGULAR_PIVOT_REL) {
            return Err(EquilibriumError::SingularConstraints { relative_pivot });
        }
        // Q = H_0 H_1 H_2 H_3, applied to the identity.
        let mut q = [[0.0; MAX_DOF]; MAX_DOF];
        for (j, row) in q.iter_mut().enumerate().take(n) {
            row[j] = 1.0;
        }
        for c in (0..N_CONSTRAINTS).rev() {
            let (v, beta) = (&vs[c], betas[c]);
            if beta == 0.0 {
                continue;
            }
            for k in 0..n {
                let s = 2.0 * (c..n).map(|j| v[j] * q[j][k]).sum::<f64>() / beta;
                for j in c..n {
                    q[j][k] -= s * v[j];
                }
            }
        }
        Ok(Frame { q, r, n })
    }

    /// The chart at `base`: the point `x_b + W⁻¹(Z y + Y w)` with `e = 0`, and the gradient of
    /// `V` along the chart there.
    pub(super) fn chart(
        &self,
        base: &Point,
        frame: &Frame,
        y: &[f64; MAX_REDUCED],
        evaluations: &mut usize,
    ) -> Result<(Point, [f64; MAX_REDUCED]), EquilibriumError> {
        let (n, m) = (self.n, self.m);
        let mut w = [0.0; N_CONSTRAINTS];
        let mut tangent = [0.0; MAX_DOF];
        for j in 0..n {
            tangent[j] = (0..m).map(|a| frame.q[j][N_CONSTRAINTS + a] * y[a]).sum();
        }
        let mut residual = f64::NAN;
        for _ in 0..MAX_CHART_ITERATIONS {
            let mut x = base.x;
            for j in 0..n {
                let normal: f64 = (0..N_CONSTRAINTS).map(|c| frame.q[j][c] * w[c]).sum();
                x[j] += (tangent[j] + normal) / self.weight[j];
            }
            let p = self.evaluate(&x, base.hints)?;
            *evaluations += 1;
            // ∂e/∂w = (∂e/∂z) Y.
            let mut jw = [[0.0; N_CONSTRAINTS]; N_CONSTRAINTS];
            for c in 0..N_CONSTRAINTS {
                for k in 0..N_CONSTRAINTS {
                    jw[c][k] = (0..n).map(|j| p.jac[c][j] * frame.q[j][k]).sum();
                }
            }
            residual = max_abs(&p.residual);
            if residual <= self.constraint_tol_m {
                // g = Zᵀ∇V + (∂w/∂y)ᵀ Yᵀ∇V with ∂w/∂y = −(∂e/∂w)⁻¹ (∂e/∂z) Z.
                let mut yg = [0.0; N_CONSTRAINTS];
                for (c, v) in yg.iter_mut().enumerate() {
                    *v = (0..n).map(|j| frame.q[j][c] * p.grad[j]).sum();
                }
                let mut jwt = [[0.0; N_CONSTRAINTS]; N_CONSTRAINTS];
                for c in 0..N_CONSTRAINTS {
                    for k in 0..N_CONSTRAINTS {
                        jwt[c][k] = jw[k][c];
                    }
                }
                let mu = solve4(jwt, yg)?;
                let mut g = [0.0; MAX_REDUCED];
                for (a, ga) in g.iter_mut().enumerate().take(m) {
                    let col = N_CONSTRAINTS + a;
                    let direct: f64 = (0..n).map(|j| frame.q[j][col] * p.grad[j]).sum();
                    let coupled: f64 = (0..N_CONSTRAINTS)
                        .map(|c| mu[c] * (0..n).map(|j| p.jac[c][j] * frame.q[j][col]).sum::<f64>())
                        .sum();
                    *ga = direct - coupled;
                }
                return Ok((p, g));
            }
            let dw = solve4(jw, p.residual.map(|e| -e))?;
            for c in 0..N_CONSTRAINTS {
                w[c] += dw[c];
            }
        }
        Err(EquilibriumError::ProjectionFailed {
            residual_m: residual,
        })
    }

    /// The reduced Hessian at `base` (N/m): central differences of the chart gradient.
    pub(super) fn hessian(
        &self,
        base: &Point,
        frame: &Frame,
        evaluations: &mut usize,
    ) -> Result<[[f64; MAX_REDUCED]; MAX_REDUCED], EquilibriumError> {
        let m = self.m;
        let h = HESSIAN_STEP_REL * self.length_m;
        let g0 = frame.tangent_gradient(base, m);
        let mut out = [[0.0; MAX_REDUCED]; MAX_REDUCED];
        for a in 0..m {
            let mut y = [0.0; MAX_REDUCED];
            y[a] = h;
            let plus = self.chart(base, frame, &y, evaluations);
            y[a] = -h;
            let minus = self.chart(base, frame, &y, evaluations);
            let column: [f64; MAX_REDUCED] = match (plus, minus) {
                (Ok((_, gp)), Ok((_, gm))) => core::array::from_fn(|b| (gp[b] - gm[b]) / (2.0 * h)),
                (Ok((_, gp)), Err(_)) => core::array::from_fn(|b| (gp[b] - g0[b]) / h),
                (Err(_), Ok((_, gm))) => core::array::from_fn(|b| (g0[b] - gm[b]) / h),
                (Err(e), Err(_)) => return Err(e),
            };
            for b in 0..m {
                out[b][a] = column[b];
            }
        }
        for a in 0..m {
            for b in (a + 1)..m {
                let s = 0.5 * (out[a][b] + out[b][a]);
                out[a][b] = s;
                out[b][a] = s;
            }
        }
        Ok(out)
    }
}
