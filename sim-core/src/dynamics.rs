//! Stage 4, dynamics: solves eqs. 7–8 under the acceleration-level constraints `Aᵀẍ + Ȧᵀẋ = −2ω Aᵀẋ − ω² e` for `ẍ` and the contact forces `λ = [f1 f2 λ1 λ2]` (Lagrange multipliers) by the Schur complement of the block-diagonal `M_s`.

use crate::contact::ContactData;
use crate::kinematics::FingerKinematics;
use crate::linalg::{cholesky_in_place, cholesky_solve, with_joint_count};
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

/// The constraint Jacobian premultiplied by `M_s⁻¹`, exploiting the block structure: row `c`
/// of `Aᵀ` touches only its own finger's joints (`c % 2`) and the object.
struct InverseMassColumns {
    /// `M_i⁻¹ (u_i − C_i q̇_i)` per finger.
    free: [[f64; MAX_LINKS]; 2],
    /// `M_i⁻¹` times the finger part of constraint column `c` (finger `c % 2`).
    finger: [[f64; MAX_LINKS]; N_CONSTRAINTS],
    /// `M_o⁻¹` times the object part of constraint column `c`.
    object: [[f64; 3]; N_CONSTRAINTS],
}

impl InverseMassColumns {
    fn new(
        model: &Model,
        fingers: &[FingerKinematics; 2],
        contact: &ContactData,
        torques: &[[f64; MAX_LINKS]; 2],
    ) -> Result<Self, DynamicsError> {
        let mut out = Self {
            free: [[0.0; MAX_LINKS]; 2],
            finger: [[0.0; MAX_LINKS]; N_CONSTRAINTS],
            object: [[0.0; 3]; N_CONSTRAINTS],
        };
        for (i, kin) in fingers.iter().enumerate() {
            let rows = [
                &contact.rows[i][model.joint_offset(i)..],
                &contact.rows[2 + i][model.joint_offset(i)..],
            ];
            let mut cols = [out.finger[i], out.finger[2 + i]];
            let solved = with_joint_count!(
                kin.n,
                finger_block(kin, &torques[i], rows, &mut out.free[i], &mut cols)
            );
            if !solved {
                return Err(DynamicsError::MassMatrix { finger: i });
            }
            out.finger[i] = cols[0];
            out.finger[2 + i] = cols[1];
        }
        let o = model.object_offset();
        let object = model.object();
        let inverse_mass = [
            1.0 / object.mass_kg,
            1.0 / object.mass_kg,
            1.0 / object.inertia_kg_m2,
        ];
        for c in 0..N_CONSTRAINTS {
            for k in 0..3 {
                out.object[c][k] = contact.rows[c][o + k] * inverse_mass[k];
            }
        }
        Ok(out)
    }

    /// `Aᵀ M_s⁻¹ A` and the constraint-space image of the free accelerations `Aᵀ M_s⁻¹ (U − h)`.
    fn schur(
        &self,
        model: &Model,
        contact: &ContactData,
    ) -> ([[f64; N_CONSTRAINTS]; N_CONSTRAINTS], [f64; N_CONSTRAINTS]) {
        let o = model.object_offset();
        let mut k = [[0.0; N_CONSTRAINTS]; N_CONSTRAINTS];
        let mut image = [0.0; N_CONSTRAINTS];
        for a in 0..N_CONSTRAINTS {
            let finger = a % 2;
            let off = model.joint_offset(finger);
            let n = model.fingers()[finger].n_joints();
            let row = &contact.rows[a];
            image[a] = (0..n).map(|j| row[off + j] * self.free[finger][j]).sum();
            for b in 0..=a {
                let mut s = (0..3).map(|j| row[o + j] * self.object[b][j]).sum::<f64>();
                if b % 2 == finger {
                    s += (0..n)
                        .map(|j| row[off + j] * self.finger[b][j])
                        .sum::<f64>();
                }
                k[a][b] = s;
                k[b][a] = s;
            }
        }
        (k, image)
    }

    /// `ẋ`-space image of constraint forces: `M_s⁻¹ (U − h) − M_s⁻¹ A λ` into `xddot`.
    fn accelerations(&self, model: &Model, lambda: &[f64; N_CONSTRAINTS], xddot: &mut [f64]) {
        for i in 0..2 {
            let off = model.joint_offset(i);
            for j in 0..model.fingers()[i].n_joints() {
                xddot[off + j] = self.free[i][j]
                    - self.finger[i][j] * lambda[i]
                    - self.finger[2 + i][j] * lambda[2 + i];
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

/// One finger's block of `M_s⁻¹`: `M_i⁻¹ (u_i − C_i q̇_i)` into `free` and `M_i⁻¹` times the
/// finger part of its two constraint columns (`rows`, starting at the finger's first joint)
/// into `cols`. `false` when `M_i` is not positive definite.
#[inline]
fn finger_block<const N: usize>(
    kin: &FingerKinematics,
    torques: &[f64; MAX_LINKS],
    rows: [&[f64]; 2],
    free: &mut [f64; MAX_LINKS],
    cols: &mut [[f64; MAX_LINKS]; 2],
) -> bool {
    let mut chol = kin.mass;
    if cholesky_in_place(&mut chol, N).is_none() {
        return false;
    }
    for k in 0..N {
        free[k] = torques[k] - kin.coriolis[k];
    }
    cholesky_solve(&chol, N, &mut free[..N]);
    for (col, row) in cols.iter_mut().zip(rows) {
        col[..N].copy_from_slice(&row[..N]);
        cholesky_solve(&chol, N, &mut col[..N]);
    }
    true
}

/// Factors `Aᵀ M_s⁻¹ A` and solves it for `rhs` in place; returns the relative pivot.
fn solve_schur(
    mut k: [[f64; N_CONSTRAINTS]; N_CONSTRAINTS],
    rhs: &mut [f64; N_CONSTRAINTS],
) -> Result<f64, DynamicsError> {
    let pivot =
        cholesky_in_place(&mut k, N_CONSTRAINTS).ok_or(DynamicsError::SingularConstraints {
            relative_pivot: 0.0,
        })?;
    if pivot < SINGULAR_RELATIVE_PIVOT {
        return Err(DynamicsError::SingularConstraints {
            relative_pivot: pivot,
        });
    }
    cholesky_solve(&k, N_CONSTRAINTS, rhs);
    Ok(pivot)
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
    let columns = InverseMassColumns::new(model, fingers, contact, torques)?;
    let (k, image) = columns.schur(model, contact);
    let omega = model.stabilization().omega_rad_per_s;
    let mut rhs = [0.0; N_CONSTRAINTS];
    for a in 0..N_CONSTRAINTS {
        rhs[a] = image[a]
            + contact.bias[a]
            + 2.0 * omega * contact.velocity_residual_m_per_s[a]
            + omega * omega * contact.position_residual_m[a];
    }
    out.constraint_pivot = solve_schur(k, &mut rhs)?;
    out.multipliers_n = rhs;
    columns.accelerations(model, &rhs, &mut out.xddot);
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
    let mut columns = InverseMassColumns::new(model, fingers, contact, &no_torque)?;
    let (k, _) = columns.schur(model, contact);
    let mut w = contact.velocity_residual_m_per_s;
    solve_schur(k, &mut w)?;
    // With no free acceleration, `accelerations` gives −M_s⁻¹ A w: the correction.
    columns.free = [[0.0; MAX_LINKS]; 2];
    let mut correction = [0.0; MAX_DOF];
    columns.accelerations(model, &w, &mut correction);
    for (v, c) in xdot.iter_mut().zip(correction.iter()).take(model.n_dof()) {
        *v += c;
    }
    Ok(())
}
