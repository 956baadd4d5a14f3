//! The search's problem: the scaled coordinates, the points it evaluates (stages 1–2 at rest: potential, residuals, exact constraint Jacobian, gradient) and the frames of the manifold's tangent and normal spaces at them.

use super::{EquilibriumError, EquilibriumOptions, MAX_REDUCED};
use crate::control::{ControlOutput, Controller, ShapingController};
use crate::math::PI;
use crate::model::{MAX_DOF, Model, N_CONSTRAINTS};
use crate::pipeline::{Data, State, control_inputs, joint_sensors, kinematics_and_contact};
use nalgebra::{Matrix4, Vector4};

/// A configuration with what the search needs from it; gradients and Jacobians are in scaled
/// coordinates `z = W x` (m).
#[derive(Clone, Copy, Debug)]
pub(super) struct Point {
    pub(super) x: [f64; MAX_DOF],
    /// The potential `V` (J).
    pub(super) v_j: f64,
    /// Position residuals `e` (m).
    pub(super) residual: [f64; N_CONSTRAINTS],
    /// `∂e/∂z`: the exact constraint Jacobian, scaled.
    pub(super) jac: [[f64; MAX_DOF]; N_CONSTRAINTS],
    /// `∂V/∂z` (N).
    pub(super) grad: [f64; MAX_DOF],
    /// Contact parameters (warm starts for nearby points).
    pub(super) hints: [Option<f64>; 2],
}

/// Orthonormal bases (columns) of the row space `Y` and the null space `Z` of `∂e/∂z` at a
/// point, and the triangular factor `R` of `(∂e/∂z)ᵀ = Y R`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Frame {
    /// `q[j][c]`: columns 0..4 are `Y`, columns 4..n are `Z`.
    pub(super) q: [[f64; MAX_DOF]; MAX_DOF],
    pub(super) r: Matrix4<f64>,
    pub(super) n: usize,
}

impl Frame {
    /// `Zᵀ ∂V/∂z`: the reduced gradient at the frame's own point.
    pub(super) fn tangent_gradient(&self, p: &Point, m: usize) -> [f64; MAX_REDUCED] {
        let mut g = [0.0; MAX_REDUCED];
        for (a, ga) in g.iter_mut().enumerate().take(m) {
            *ga = (0..self.n)
                .map(|j| self.q[j][N_CONSTRAINTS + a] * p.grad[j])
                .sum();
        }
        g
    }

    /// Least-squares multipliers of `∂V/∂z = −(∂e/∂z)ᵀ λ`: `R λ = −Yᵀ ∂V/∂z` (NaN if `R` is
    /// singular, which [`Problem::frame`] refuses).
    pub(super) fn multipliers(&self, p: &Point) -> [f64; N_CONSTRAINTS] {
        let b =
            Vector4::from_fn(|c, _| -(0..self.n).map(|j| self.q[j][c] * p.grad[j]).sum::<f64>());
        self.r
            .solve_upper_triangular(&b)
            .map_or([f64::NAN; N_CONSTRAINTS], Into::into)
    }
}

pub(super) struct Problem<'a> {
    pub(super) model: &'a Model,
    pub(super) controller: &'a ShapingController,
    pub(super) initial: &'a State,
    pub(super) n: usize,
    /// Dimension of the manifold, `n − 4`.
    pub(super) m: usize,
    /// Scale of each coordinate (m per unit).
    pub(super) weight: [f64; MAX_DOF],
    pub(super) length_m: f64,
    pub(super) gradient_tol_n: f64,
    pub(super) constraint_tol_m: f64,
}

impl<'a> Problem<'a> {
    pub(super) fn new(
        model: &'a Model,
        controller: &'a ShapingController,
        initial: &'a State,
        options: &EquilibriumOptions,
    ) -> Self {
        let n = model.n_dof();
        let o = model.object_offset();
        let length_m = model.length_scale_m();
        let mut weight = [1.0; MAX_DOF];
        for (j, w) in weight.iter_mut().enumerate().take(o) {
            let finger = usize::from(j >= model.joint_offset(1));
            *w = model.fingers()[finger].reach_m();
        }
        weight[o + 2] = length_m;
        Self {
            model,
            controller,
            initial,
            n,
            m: n - N_CONSTRAINTS,
            weight,
            length_m,
            gradient_tol_n: options.gradient_tolerance_rel * controller.f_d_n,
            constraint_tol_m: options.constraint_tolerance_rel * length_m,
        }
    }

    pub(super) fn kinetic_energy_j(&self, state: &State) -> f64 {
        let mut data = Data::default();
        kinematics_and_contact(self.model, &state.x, &state.xdot, &state.anchors, &mut data);
        data.kinetic_energy_j(self.model, &state.xdot)
    }

    /// Stages 1–2 at `x` at rest: potential, residuals, exact Jacobian, gradient. Refuses
    /// configurations where the grasp is not healthy.
    pub(super) fn evaluate(
        &self,
        x: &[f64; MAX_DOF],
        hints: [Option<f64>; 2],
    ) -> Result<Point, EquilibriumError> {
        let model = self.model;
        let n = self.n;
        if let Some(index) = x[..n].iter().position(|v| !v.is_finite()) {
            return Err(EquilibriumError::NonFinite { index });
        }
        let zero = [0.0; MAX_DOF];
        let mut data = Data {
            hints,
            ..Data::default()
        };
        let anchors = &self.initial.anchors;
        kinematics_and_contact(model, x, &zero, anchors, &mut data);
        let r = model.tip_radius_m();
        for (i, f) in data.contact.frames.iter().enumerate() {
            if let Some(corner) = f.corner {
                return Err(EquilibriumError::LeftSmoothRegion {
                    finger: i + 1,
                    corner,
                });
            }
            if !(f.phi_t_rad.abs() < 0.5 * PI) {
                return Err(EquilibriumError::ContactOffFingertip {
                    finger: i + 1,
                    phi_t_rad: f.phi_t_rad,
                });
            }
        }
        let clearance_m = (data.fingers[1].tip_m() - data.fingers[0].tip_m()).norm() - 2.0 * r;
        if !(clearance_m > 0.0) {
            return Err(EquilibriumError::FingertipsCollide { clearance_m });
        }
        let inputs = control_inputs(
            model,
            self.initial.t_secs,
            &zero,
            &self.initial.memory,
            &data,
        );
        let v_j = self.controller.potential_j(&inputs).unwrap_or(f64::NAN);
        // ∇_q V = −u at rest (eq. 9 is −∂V/∂q plus damping); ∂V/∂(p_o, θ_o) = 0.
        let mut control = ControlOutput::default();
        self.controller.torques(
            &joint_sensors(model, self.initial.t_secs, &zero, &data),
            &mut control,
        );
        let mut grad = [0.0; MAX_DOF];
        for i in 0..2 {
            let off = model.joint_offset(i);
            for k in 0..data.fingers[i].n {
                grad[off + k] = -control.torques[i][k];
            }
        }
        // Normal rows are ∂e/∂x everywhere; the rolling rows of the contact stage are exact on
        // the manifold only. Off it (d ≠ r), from ṡ = −t·v/(1 + dκ) and φ̇_t = θ̇ + κṡ − ω:
        // ė_r = ρ t·v + r ω − r θ̇ with ρ = (1 + rκ)/(1 + dκ), v the tip centre's velocity
        // relative to the object frame.
        let mut jac = data.contact.rows;
        let o = model.object_offset();
        let p_o = crate::math::Vec2::new(x[o], x[o + 1]);
        for i in 0..2 {
            let f = &data.contact.frames[i];
            let kin = &data.fingers[i];
            let t = f.tangent;
            let rho =
                (1.0 + r * f.curvature_per_m) / (1.0 + f.center_distance_m * f.curvature_per_m);
            let row = &mut jac[2 + i];
            *row = [0.0; MAX_DOF];
            let off = model.joint_offset(i);
            for k in 0..kin.n {
                row[off + k] = rho * t.dot(kin.jv[k]) + r;
            }
            row[o] = -rho * t.x;
            row[o + 1] = -rho * t.y;
            row[o + 2] = -rho * t.dot((kin.tip_m() - p_o).perp()) - r;
        }
        for row in &mut jac {
            for j in 0..n {
                row[j] /= self.weight[j];
            }
        }
        for j in 0..n {
            grad[j] /= self.weight[j];
        }
        Ok(Point {
            x: *x,
            v_j,
            residual: data.contact.position_residual_m,
            jac,
            grad,
            hints: data.hints,
        })
    }
}
