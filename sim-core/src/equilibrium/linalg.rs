//! Dense linear algebra of the search, by nalgebra (no std, its maths from libm): the QR frame of the constraint Jacobian, 4 × 4 solves (LU) and the symmetric eigen-decomposition of the reduced Hessian; and two norms.

use super::{EquilibriumError, MAX_REDUCED, SINGULAR_PIVOT_REL};
use crate::model::{MAX_DOF, N_CONSTRAINTS};
use nalgebra::{DMatrix, Dyn, Matrix4, OMatrix, QR, SymmetricEigen, U4, Vector4};

/// Iterations of the eigen-decomposition's implicit QR algorithm before it gives up (it needs
/// a few per eigenvalue).
const MAX_EIGEN_ITERATIONS: usize = 1000;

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

/// Refuses a pivot at most [`SINGULAR_PIVOT_REL`] of `scale` (or NaN).
fn check_pivot(pivot: f64, scale: f64) -> Result<(), EquilibriumError> {
    let relative_pivot = if scale > 0.0 { pivot / scale } else { 0.0 };
    if relative_pivot > SINGULAR_PIVOT_REL {
        Ok(())
    } else {
        Err(EquilibriumError::SingularConstraints { relative_pivot })
    }
}

/// Solves the 4 × 4 system `a x = b` (LU with partial pivoting). A pivot at most
/// [`SINGULAR_PIVOT_REL`] of the largest entry of `a` makes it singular.
pub(super) fn solve4(
    a: [[f64; N_CONSTRAINTS]; N_CONSTRAINTS],
    b: [f64; N_CONSTRAINTS],
) -> Result<[f64; N_CONSTRAINTS], EquilibriumError> {
    let a = Matrix4::from_fn(|i, j| a[i][j]);
    let scale = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let lu = a.lu();
    for pivot in lu.u().diagonal().iter() {
        check_pivot(pivot.abs(), scale)?;
    }
    let x = lu
        .solve(&Vector4::from(b))
        .ok_or(EquilibriumError::SingularConstraints {
            relative_pivot: 0.0,
        })?;
    Ok(x.into())
}

/// Householder QR `aᵀ = Q R` of the `4 × n` matrix `a` (the first `n` columns): the full
/// orthogonal `Q` (`q[j][c]`, its first 4 columns a basis of the row space of `a`, the others
/// of its null space) and the upper triangular `R` (positive diagonal). A diagonal entry of `R`
/// at most [`SINGULAR_PIVOT_REL`] of the largest row norm of `a` makes it singular.
pub(super) fn qr_frame(
    a: &[[f64; MAX_DOF]; N_CONSTRAINTS],
    n: usize,
) -> Result<([[f64; MAX_DOF]; MAX_DOF], Matrix4<f64>), EquilibriumError> {
    let at: OMatrix<f64, Dyn, U4> = OMatrix::from_fn_generic(Dyn(n), U4, |j, c| a[c][j]);
    let scale = at.column_iter().map(|c| c.norm()).fold(0.0_f64, f64::max);
    let qr = QR::new(at);
    // R is min(n, 4) × 4; with fewer than 4 rows its missing diagonal counts as singular.
    let r_dyn = qr.r();
    let r = Matrix4::from_fn(|i, j| r_dyn.get((i, j)).copied().unwrap_or(0.0));
    let min_pivot = r
        .diagonal()
        .iter()
        .fold(f64::INFINITY, |m, v| m.min(v.abs()));
    check_pivot(min_pivot, scale)?;
    let mut qt = DMatrix::<f64>::identity(n, n);
    qr.q_tr_mul(&mut qt);
    let mut q = [[0.0; MAX_DOF]; MAX_DOF];
    for (j, row) in q.iter_mut().enumerate().take(n) {
        for (c, v) in row.iter_mut().enumerate().take(n) {
            *v = qt[(c, j)];
        }
    }
    Ok((q, r))
}

/// Eigenvalues and eigenvectors (columns `v[·][k]`) of the symmetric `m × m` matrix `a`
/// (its lower triangle); all NaN when the decomposition does not converge (a NaN entry).
pub(super) fn symmetric_eigen(
    a: &[[f64; MAX_REDUCED]; MAX_REDUCED],
    m: usize,
) -> ([f64; MAX_REDUCED], [[f64; MAX_REDUCED]; MAX_REDUCED]) {
    let mut values = [0.0; MAX_REDUCED];
    let mut vectors = [[0.0; MAX_REDUCED]; MAX_REDUCED];
    let matrix = DMatrix::from_fn(m, m, |i, j| a[i][j]);
    if let Some(e) = SymmetricEigen::try_new(matrix, f64::EPSILON, MAX_EIGEN_ITERATIONS) {
        for k in 0..m {
            values[k] = e.eigenvalues[k];
            for (p, row) in vectors.iter_mut().enumerate().take(m) {
                row[k] = e.eigenvectors[(p, k)];
            }
        }
    } else {
        values[..m].fill(f64::NAN);
        for row in vectors.iter_mut().take(m) {
            row[..m].fill(f64::NAN);
        }
    }
    (values, vectors)
}
