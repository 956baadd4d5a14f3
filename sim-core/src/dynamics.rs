//! Stage 4, dynamics: solves eqs. 7–8 under the acceleration-level constraints `Aᵀẍ + Ȧᵀẋ = −2ω Aᵀẋ − ω² e` for `ẍ` and the contact forces `λ = [f1 f2 λ1 λ2]` (Lagrange multipliers) by the Schur complement of the block-diagonal `M_s`.

use crate::contact::ContactData;
use crate::kinematics::FingerKinematics;
use crate::linalg::{ldlt_in_place, ldlt_solve, with_joint_count};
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
    /// Smallest pivot of `Aᵀ M_s⁻¹ A` (`LDLᵀ`) relative to its largest diagonal entry.
    pub constraint_pivot: f64,
    /// Scratch: `M_s⁻¹` applied to the free torques and the constraint columns.
    columns: InverseMassColumns,
}

impl Default for DynamicsData {
    fn default() -> Self {
        Self {
            xddot: [0.0; MAX_DOF],
            multipliers_n: [0.0; N_CONSTRAINTS],
            constraint_pivot: 1.0,
            columns: InverseMassColumns::default(),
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
    /// A finger's mass matrix, finite, is not positive definite.
    #[error("the mass matrix of finger {finger} is not positive definite")]
    MassMatrix {
        /// Finger index (0 = the paper's finger 1).
        finger: usize,
    },
    /// The state was not finite, so neither was a mass matrix.
    #[error("the state is not finite")]
    NonFinite,
}

/// One finger's share of the Schur complement: its block of `M_s⁻¹` applied to the free
/// torques and to the finger part of its two constraint columns (`D_i`, `A_i`).
#[derive(Clone, Copy, Debug, Default)]
struct FingerBlock {
    /// `M_i⁻¹ (u_i − C_i q̇_i)`.
    free: [f64; MAX_LINKS],
    /// `M_i⁻¹ D_iiᵀ` and `M_i⁻¹ A_iiᵀ`.
    cols: [[f64; MAX_LINKS]; 2],
    /// The finger's contribution to `Aᵀ M_s⁻¹ A` on rows/columns (normal, tangential).
    k: [[f64; 2]; 2],
    /// The finger's contribution to `Aᵀ M_s⁻¹ (U − h)` (normal, tangential).
    image: [f64; 2],
}

/// Fills `out` for a finger of `N` joints; `rows` are the finger parts of `D_i` and `A_i`.
/// `false` when `M_i` is not positive definite.
#[inline]
fn finger_block<const N: usize>(
    kin: &FingerKinematics,
    torques: &[f64; MAX_LINKS],
    rows: [&[f64]; 2],
    out: &mut FingerBlock,
) -> bool {
    let mut chol = [[0.0; N]; N];
    for a in 0..N {
        chol[a].copy_from_slice(&kin.mass[a][..N]);
    }
    if ldlt_in_place(&mut chol, N).is_none() {
        return false;
    }
    for k in 0..N {
        out.free[k] = torques[k] - kin.coriolis[k];
    }
    ldlt_solve(&chol, N, &mut out.free[..N]);
    for c in 0..2 {
        out.cols[c][..N].copy_from_slice(&rows[c][..N]);
        ldlt_solve(&chol, N, &mut out.cols[c][..N]);
    }
    for a in 0..2 {
        let row = &rows[a][..N];
        out.image[a] = (0..N).map(|j| row[j] * out.free[j]).sum();
        for b in 0..2 {
            out.k[a][b] = (0..N).map(|j| row[j] * out.cols[b][j]).sum();
        }
    }
    true
}

/// The constraint Jacobian premultiplied by `M_s⁻¹`, exploiting the block structure: row `c`
/// of `Aᵀ` touches only its own finger's joints (`c % 2`) and the object.
#[derive(Clone, Copy, Debug, Default)]
struct InverseMassColumns {
    /// Per finger.
    fingers: [FingerBlock; 2],
    /// `M_o⁻¹` times the object part of constraint column `c`.
    object: [[f64; 3]; N_CONSTRAINTS],
}

impl InverseMassColumns {
    fn fill(
        &mut self,
        model: &Model,
        fingers: &[FingerKinematics; 2],
        contact: &ContactData,
        torques: &[[f64; MAX_LINKS]; 2],
    ) -> Result<(), DynamicsError> {
        for (i, kin) in fingers.iter().enumerate() {
            let off = model.joint_offset(i);
            let rows = [&contact.rows[i][off..], &contact.rows[2 + i][off..]];
            let block = &mut self.fingers[i];
            if !with_joint_count!(kin.n, finger_block(kin, &torques[i], rows, block)) {
                let finite = kin.mass[..kin.n]
                    .iter()
                    .all(|row| row[..kin.n].iter().all(|m| m.is_finite()));
                return Err(if finite {
                    DynamicsError::MassMatrix { finger: i }
                } else {
                    DynamicsError::NonFinite
                });
            }
        }
        let o = model.object_offset();
        let inverse_mass = model.object_inverse_mass();
        for c in 0..N_CONSTRAINTS {
            for k in 0..3 {
                self.object[c][k] = contact.rows[c][o + k] * inverse_mass[k];
            }
        }
        Ok(())
    }

    /// `Aᵀ M_s⁻¹ A` into `k` and the constraint-space image of the free accelerations
    /// `Aᵀ M_s⁻¹ (U − h)` into `image`.
    fn schur(
        &self,
        model: &Model,
        contact: &ContactData,
        k: &mut [[f64; N_CONSTRAINTS]; N_CONSTRAINTS],
        image: &mut [f64; N_CONSTRAINTS],
    ) {
        let o = model.object_offset();
        for a in 0..N_CONSTRAINTS {
            let row = &contact.rows[a][o..o + 3];
            for b in 0..=a {
                let col = &self.object[b];
                let s = row[0] * col[0] + row[1] * col[1] + row[2] * col[2];
                k[a][b] = s;
                k[b][a] = s;
            }
        }
        // Constraint c of finger i is row i (normal) or 2 + i (tangential).
        for (i, block) in self.fingers.iter().enumerate() {
            let idx = [i, 2 + i];
            for a in 0..2 {
                image[idx[a]] = block.image[a];
                for b in 0..2 {
                    k[idx[a]][idx[b]] += block.k[a][b];
                }
            }
        }
    }

    /// `ẋ`-space image of constraint forces: `M_s⁻¹ (U − h) − M_s⁻¹ A λ` into `xddot`.
    fn accelerations(&self, model: &Model, lambda: &[f64; N_CONSTRAINTS], xddot: &mut [f64]) {
        for (i, block) in self.fingers.iter().enumerate() {
            let off = model.joint_offset(i);
            for j in 0..model.fingers()[i].n_joints() {
                xddot[off + j] =
                    block.free[j] - block.cols[0][j] * lambda[i] - block.cols[1][j] * lambda[2 + i];
            }
        }
        let o = model.object_offset();
        for k in 0..3 {
            xddot[o + k] = -(0..N_CONSTRAINTS)
                .map(|c| self.object[c][k] * lambda[c])
                .sum::<f64>();
        }
    }
}

/// Factors `Aᵀ M_s⁻¹ A` in place; returns the relative pivot, or the error when it is too small.
#[inline]
fn factor_schur(k: &mut [[f64; N_CONSTRAINTS]; N_CONSTRAINTS]) -> Result<f64, DynamicsError> {
    let pivot = ldlt_in_place(k, N_CONSTRAINTS).ok_or(DynamicsError::SingularConstraints {
        relative_pivot: 0.0,
    })?;
    if pivot < SINGULAR_RELATIVE_PIVOT {
        return Err(DynamicsError::SingularConstraints {
            relative_pivot: pivot,
        });
    }
    Ok(pivot)
}

/// Factors `Aᵀ M_s⁻¹ A` in place and solves it for `rhs` in place; returns the relative pivot.
fn solve_schur(
    k: &mut [[f64; N_CONSTRAINTS]; N_CONSTRAINTS],
    rhs: &mut [f64; N_CONSTRAINTS],
) -> Result<f64, DynamicsError> {
    let pivot = factor_schur(k)?;
    ldlt_solve(k, N_CONSTRAINTS, rhs);
    Ok(pivot)
}

/// Stage 4's test without its solve: `Ok` (with the relative pivot) exactly when
/// [`dynamics_stage`] succeeds at this configuration, whatever the torques, and otherwise its
/// error. Neither test reads the torques: the mass matrices `M_i` and `Aᵀ M_s⁻¹ A` are factored
/// by the same code from the same stage 1–2 data, so the two decide alike bit for bit. What a
/// sample that needs no forces ([`crate::simulation::Simulation::advance_geometry`]) evaluates
/// of stage 4.
///
/// # Errors
/// [`DynamicsError`] when the constraint or mass matrices are not positive definite.
pub fn solvable(
    model: &Model,
    fingers: &[FingerKinematics; 2],
    contact: &ContactData,
) -> Result<f64, DynamicsError> {
    let no_torque = [[0.0; MAX_LINKS]; 2];
    let mut columns = InverseMassColumns::default();
    columns.fill(model, fingers, contact, &no_torque)?;
    let mut k = [[0.0; N_CONSTRAINTS]; N_CONSTRAINTS];
    columns.schur(model, contact, &mut k, &mut [0.0; N_CONSTRAINTS]);
    factor_schur(&mut k)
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
    out.columns.fill(model, fingers, contact, torques)?;
    let mut k = [[0.0; N_CONSTRAINTS]; N_CONSTRAINTS];
    let mut rhs = [0.0; N_CONSTRAINTS];
    out.columns.schur(model, contact, &mut k, &mut rhs);
    let omega = model.stabilization().omega_rad_per_s;
    for a in 0..N_CONSTRAINTS {
        rhs[a] += contact.bias[a]
            + 2.0 * omega * contact.velocity_residual_m_per_s[a]
            + omega * omega * contact.position_residual_m[a];
    }
    out.constraint_pivot = solve_schur(&mut k, &mut rhs)?;
    out.multipliers_n = rhs;
    out.columns.accelerations(model, &rhs, &mut out.xddot);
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
    let no_torque = [[0.0; MAX_LINKS]; 2];
    let mut columns = InverseMassColumns::default();
    columns.fill(model, fingers, contact, &no_torque)?;
    let mut k = [[0.0; N_CONSTRAINTS]; N_CONSTRAINTS];
    columns.schur(model, contact, &mut k, &mut [0.0; N_CONSTRAINTS]);
    let mut w = contact.velocity_residual_m_per_s;
    solve_schur(&mut k, &mut w)?;
    // With no free acceleration, `accelerations` gives −M_s⁻¹ A w: the correction.
    for block in &mut columns.fingers {
        block.free = [0.0; MAX_LINKS];
    }
    let mut correction = [0.0; MAX_DOF];
    columns.accelerations(model, &w, &mut correction);
    for (v, c) in xdot.iter_mut().zip(correction.iter()).take(model.n_dof()) {
        *v += c;
    }
    Ok(())
}
