//! Stage 4, dynamics: solves eqs. 7–8 under the acceleration-level constraints `Aᵀẍ + Ȧᵀẋ = −2ω Aᵀẋ − ω² e` for `ẍ` and the contact forces `λ = [f1 f2 λ1 λ2]` (Lagrange multipliers) by the Schur complement of the block-diagonal `M_s`.

use crate::contact::ContactData;
use crate::kinematics::FingerKinematics;
use crate::linalg::{cholesky_in_place, cholesky_solve};
use crate::model::{MAX_DOF, MAX_LINKS, Model, N_CONSTRAINTS};

/// The constraint matrix `Aᵀ M_s⁻¹ A` is numerically singular below this relative pivot.
pub const SINGULAR_RELATIVE_PIVOT: f64 = 1e-12;

/// Stage 4 output.
#[derive(Clone, Copy, Debug)]
pub struct DynamicsData {
    /// `ẍ` (rad/s² for joints, m/s² and rad/s² for the object).
    pub xddot: [f64; MAX_DOF],
    /// `λ = [f1, f2, λ1, λ2]` (N): normal forces (positive when pushing into the object)
    /// and tangential forces, as the paper orders them.
    pub multipliers_n: [f64; N_CONSTRAINTS],
    /// Smallest Cholesky pivot of `Aᵀ M_s⁻¹ A` relative to its largest diagonal entry.
    pub constraint_pivot: f64,
}

impl Default for DynamicsData {
    fn default() -> Self {
        Self {
            xddot: [0.0; MAX_DOF],
            multipliers_n: [0.0; N_CONSTRAINTS],
            constraint_pivot: 1.0,
        }
    }
}

/// Why stage 4 could not produce accelerations.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// The contact constraints are (numerically) dependent: `Aᵀ M_s⁻¹ A` lost rank.
    #[error("the contact constraints became singular (relative pivot {relative_pivot:e})")]
    SingularConstraints {
        /// Smallest relative pivot found (0 when a pivot was not positive).
        relative_pivot: f64,
    },
    /// A finger's mass matrix is not positive definite (non-finite state).
    #[error("the mass matrix of finger {finger} is not positive definite")]
    MassMatrix {
        /// Finger index (0 = the paper's finger 1).
        finger: usize,
    },
}

/// Applies `M_s⁻¹` to `v` in place (block by block).
fn apply_inverse_mass(
    model: &Model,
    chol: &[[[f64; MAX_LINKS]; MAX_LINKS]; 2],
    v: &mut [f64; MAX_DOF],
) {
    for (i, l) in chol.iter().enumerate() {
        let off = model.joint_offset(i);
        let n = model.fingers()[i].n_joints();
        cholesky_solve(l, n, &mut v[off..off + n]);
    }
    let o = model.object_offset();
    let object = model.object();
    v[o] /= object.mass_kg;
    v[o + 1] /= object.mass_kg;
    v[o + 2] /= object.inertia_kg_m2;
}

/// Stage 4: accelerations and contact forces from the joint torques `u` (N·m).
///
/// # Errors
/// [`DynamicsError`] when the constraint or mass matrices are not positive definite.
pub fn dynamics_stage(
    model: &Model,
    fingers: &[FingerKinematics; 2],
    contact: &ContactData,
    torques: &[[f64; MAX_LINKS]; 2],
    out: &mut DynamicsData,
) -> Result<(), DynamicsError> {
    let n_dof = model.n_dof();
    let mut chol = [[[0.0; MAX_LINKS]; MAX_LINKS]; 2];
    // M_s⁻¹ (U − C ẋ): the unconstrained accelerations.
    let mut free = [0.0; MAX_DOF];
    for (i, kin) in fingers.iter().enumerate() {
        chol[i] = kin.mass;
        if cholesky_in_place(&mut chol[i], kin.n).is_none() {
            return Err(DynamicsError::MassMatrix { finger: i });
        }
        let off = model.joint_offset(i);
        for k in 0..kin.n {
            free[off + k] = torques[i][k] - kin.coriolis[k];
        }
    }
    apply_inverse_mass(model, &chol, &mut free);

    // M_s⁻¹ A, one column per constraint.
    let mut inv_mass_a = contact.rows;
    for col in &mut inv_mass_a {
        apply_inverse_mass(model, &chol, col);
    }
    let omega = model.stabilization().omega_rad_per_s;
    let mut k = [[0.0; N_CONSTRAINTS]; N_CONSTRAINTS];
    let mut rhs = [0.0; N_CONSTRAINTS];
    for a in 0..N_CONSTRAINTS {
        let row = &contact.rows[a];
        for b in 0..=a {
            let mut s = 0.0;
            for j in 0..n_dof {
                s += row[j] * inv_mass_a[b][j];
            }
            k[a][b] = s;
            k[b][a] = s;
        }
        let mut s = 0.0;
        for j in 0..n_dof {
            s += row[j] * free[j];
        }
        rhs[a] = s
            + contact.bias[a]
            + 2.0 * omega * contact.velocity_residual_m_per_s[a]
            + omega * omega * contact.position_residual_m[a];
    }
    let pivot =
        cholesky_in_place(&mut k, N_CONSTRAINTS).ok_or(DynamicsError::SingularConstraints {
            relative_pivot: 0.0,
        })?;
    if pivot < SINGULAR_RELATIVE_PIVOT {
        return Err(DynamicsError::SingularConstraints {
            relative_pivot: pivot,
        });
    }
    cholesky_solve(&k, N_CONSTRAINTS, &mut rhs);
    out.multipliers_n = rhs;
    out.constraint_pivot = pivot;
    for j in 0..n_dof {
        let mut acc = free[j];
        for (c, col) in inv_mass_a.iter().enumerate() {
            acc -= col[j] * rhs[c];
        }
        out.xddot[j] = acc;
    }
    Ok(())
}

/// Removes from `xdot` the component that violates `Aᵀẋ = 0`, with the smallest change in
/// kinetic-energy norm: `ẋ ← ẋ − M_s⁻¹A (Aᵀ M_s⁻¹ A)⁻¹ Aᵀẋ`.
///
/// # Errors
/// [`DynamicsError`] when the constraint or mass matrices are not positive definite.
pub fn project_velocity(
    model: &Model,
    fingers: &[FingerKinematics; 2],
    contact: &ContactData,
    xdot: &mut [f64],
) -> Result<(), DynamicsError> {
    let n_dof = model.n_dof();
    let mut chol = [[[0.0; MAX_LINKS]; MAX_LINKS]; 2];
    for (i, kin) in fingers.iter().enumerate() {
        chol[i] = kin.mass;
        if cholesky_in_place(&mut chol[i], kin.n).is_none() {
            return Err(DynamicsError::MassMatrix { finger: i });
        }
    }
    let mut inv_mass_a = contact.rows;
    for col in &mut inv_mass_a {
        apply_inverse_mass(model, &chol, col);
    }
    let mut k = [[0.0; N_CONSTRAINTS]; N_CONSTRAINTS];
    let mut w = [0.0; N_CONSTRAINTS];
    for a in 0..N_CONSTRAINTS {
        for b in 0..N_CONSTRAINTS {
            k[a][b] = (0..n_dof)
                .map(|j| contact.rows[a][j] * inv_mass_a[b][j])
                .sum();
        }
        w[a] = (0..n_dof).map(|j| contact.rows[a][j] * xdot[j]).sum();
    }
    let pivot =
        cholesky_in_place(&mut k, N_CONSTRAINTS).ok_or(DynamicsError::SingularConstraints {
            relative_pivot: 0.0,
        })?;
    if pivot < SINGULAR_RELATIVE_PIVOT {
        return Err(DynamicsError::SingularConstraints {
            relative_pivot: pivot,
        });
    }
    cholesky_solve(&k, N_CONSTRAINTS, &mut w);
    for (j, v) in xdot.iter_mut().enumerate().take(n_dof) {
        for (c, col) in inv_mass_a.iter().enumerate() {
            *v -= col[j] * w[c];
        }
    }
    Ok(())
}
