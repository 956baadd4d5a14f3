//! Small dense linear algebra of the search: norms, a 4 × 4 solve and the symmetric eigen-decomposition of the reduced Hessian.

use super::{EquilibriumError, MAX_REDUCED, SINGULAR_PIVOT_REL};
use crate::model::N_CONSTRAINTS;

pub(super) fn norm(v: &[f64]) -> f64 {
    libm::sqrt(v.iter().map(|a| a * a).sum())
}

pub(super) fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(
        0.0_f64,
        |m, a| {
            if a.is_nan() { f64::NAN } else { m.max(a.abs()) }
        },
    )
}

/// Solves the 4 × 4 system `a x = b` by Gaussian elimination with partial pivoting.
pub(super) fn solve4(
    mut a: [[f64; N_CONSTRAINTS]; N_CONSTRAINTS],
    mut b: [f64; N_CONSTRAINTS],
) -> Result<[f64; N_CONSTRAINTS], EquilibriumError> {
    let scale = a
        .iter()
        .flat_map(|row| row.iter())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    for c in 0..N_CONSTRAINTS {
        let mut p = c;
        for k in (c + 1)..N_CONSTRAINTS {
            if a[k][c].abs() > a[p][c].abs() {
                p = k;
            }
        }
        let relative_pivot = if scale > 0.0 {
            a[p][c].abs() / scale
        } else {
            0.0
        };
        if !(relative_pivot > SINGULAR_PIVOT_REL) {
            return Err(EquilibriumError::SingularConstraints { relative_pivot });
        }
        a.swap(c, p);
        b.swap(c, p);
        for k in (c + 1)..N_CONSTRAINTS {
            let f = a[k][c] / a[c][c];
            for l in c..N_CONSTRAINTS {
                a[k][l] -= f * a[c][l];
            }
            b[k] -= f * b[c];
        }
    }
    for c in (0..N_CONSTRAINTS).rev() {
        let mut s = b[c];
        for k in (c + 1)..N_CONSTRAINTS {
            s -= a[c][k] * b[k];
        }
        b[c] = s / a[c][c];
    }
    Ok(b)
}

/// Eigenvalues and eigenvectors (columns `v[·][k]`) of the symmetric `m × m` matrix `a`
/// (cyclic Jacobi).
pub(super) fn symmetric_eigen(
    a: &[[f64; MAX_REDUCED]; MAX_REDUCED],
    m: usize,
) -> ([f64; MAX_REDUCED], [[f64; MAX_REDUCED]; MAX_REDUCED]) {
    let mut a = *a;
    let mut v = [[0.0; MAX_REDUCED]; MAX_REDUCED];
    for (k, row) in v.iter_mut().enumerate().take(m) {
        row[k] = 1.0;
    }
    let total: f64 = (0..m)
        .flat_map(|p| (0..m).map(move |q| (p, q)))
        .map(|(p, q)| a[p][q] * a[p][q])
        .sum();
    for _sweep in 0..64 {
        let off: f64 = (0..m)
            .flat_map(|p| ((p + 1)..m).map(move |q| (p, q)))
            .map(|(p, q)| a[p][q] * a[p][q])
            .sum();
        if !(off > 1e-32 * total) {
            break;
        }
        for p in 0..m {
            for q in (p + 1)..m {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = if theta.is_finite() {
                    let sign = if theta >= 0.0 { 1.0 } else { -1.0 };
                    sign / (theta.abs() + libm::sqrt(theta * theta + 1.0))
                } else {
                    0.0
                };
                let c = 1.0 / libm::sqrt(t * t + 1.0);
                let s = t * c;
                for k in 0..m {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..m {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                a[p][q] = 0.0;
                a[q][p] = 0.0;
                for row in v.iter_mut().take(m) {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    let mut values = [0.0; MAX_REDUCED];
    for k in 0..m {
        values[k] = a[k][k];
    }
    (values, v)
}
