//! Local charts of the contact manifold: the frame at a point (Householder QR of the constraint Jacobian), the chart's Newton projection with its exact gradient, and the difference Hessian of that gradient.

use super::linalg::{max_abs, qr_frame, solve4};
use super::problem::{Frame, Point, Problem};
use super::{EquilibriumError, HESSIAN_STEP_REL, MAX_CHART_ITERATIONS, MAX_REDUCED};
use crate::model::{MAX_DOF, N_CONSTRAINTS};

impl Problem<'_> {
    /// The bases at `p` by Householder QR of `(∂e/∂z)ᵀ` (n × 4).
    pub(super) fn frame(&self, p: &Point) -> Result<Frame, EquilibriumError> {
        let (q, r) = qr_frame(&p.jac, self.n)?;
        Ok(Frame { q, r, n: self.n })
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
