//! Equilibrium predictor for the shaping controller (eqs. 9–10): the resting state a run settles in, found without integrating the dynamics, as the minimum of the closed-loop potential (eq. 30 without the kinetic part) on the contact manifold fixed by the initial state's rolling anchors.
//!
//! Planar rolling is holonomic (`docs/model.md`): with the anchors of the initial state, the
//! four constraints `e(x) = 0` (two contact distances, two integrated rolling constraints)
//! define a manifold of dimension `n − 4` in `x = [q1ᵀ q2ᵀ x_o y_o θ_o]ᵀ` (5 for the paper's
//! 3-link fingers). At rest the dynamics (eq. 28) reduce to `∇V = −A λ`, the KKT conditions of
//! `V(x) = f_d ‖p_t1 − p_t2‖ + f_d r (1 − cos φ)` on that manifold; a damped run descends `V`
//! (`V̇ = −W`), so it comes to rest in a constrained minimum.
//!
//! The method is a trust-region Newton method in local charts of the manifold:
//!
//! - coordinates are scaled to lengths (joint angles by the finger's reach, `θ_o` by the
//!   object's size) so that the trust region and the tolerances have one unit, the metre;
//! - at an iterate `x_k` a Householder QR of the scaled constraint Jacobian `Aᵀ W⁻¹` gives an
//!   orthonormal basis `Y` of its row space and `Z` of the tangent space; the chart
//!   `y ↦ x_k + W⁻¹(Z y + Y w(y))` solves `e = 0` for `w` by Newton's method (the normal space is
//!   fixed, so the chart is smooth); its gradient is exact, from `J_v`, the rows of `Aᵀ`
//!   (contact stage) and the controller's torques (`∇_q V = −u` at rest), through the implicit
//!   function theorem;
//! - the reduced Hessian is the central difference of that analytic gradient (`n − 4` pairs of
//!   chart evaluations): the exact one would need second derivatives of the closest-point
//!   geometry of every shape; a difference Hessian only changes the rate of convergence, not
//!   the point converged to, which is fixed by the analytic gradient;
//! - the trust-region subproblem is solved exactly on the eigen-decomposition (Jacobi) of the
//!   reduced Hessian, so indefinite Hessians far from the minimum are handled; steps whose
//!   chart reaches a sharp corner, the side of a fingertip or the other tip are refused, and
//!   the region shrinks.
//!
//! Convergence: the reduced gradient `‖Zᵀ W⁻¹ ∇V‖ ≤ tol · f_d` (N) with the constraints met to
//! `tol_c · L` (m). The contact forces at rest are the KKT multipliers `λ = [f1 f2 λ1 λ2]`; by
//! section III-A they have magnitude `f_d` along the fingertip line.
//!
//! **The minimum is a family, not a point.** `V` and the constraints do not change when the
//! whole grasp (tips and object) moves rigidly, as far as the fingers can follow (3 directions
//! for two 3-link fingers): these are the *neutral* modes of the reduced Hessian
//! ([`EquilibriumPrediction::neutral_directions`]). Where along them a run stops depends on its
//! transient (inertia, damping), so the resting pose is not determined by `V`; everything
//! invariant along the family is (forces, `α`, `φ0`, `φ`, `φ2 − φ1`, `φ_ti`, the contact arc
//! lengths, `l`, the tip distance, `V`), and that is what agrees with long runs to round-off.
//! The returned state is the member of the family nearest to the (projected) start in the
//! scaled metric: Gauss–Newton steps along the neutral modes, each followed by a descent.
//!
//! A γs schedule is replaced by its final value (the run settles after γs stops changing,
//! Remark 1). Initial velocities are ignored: the prediction is the minimum reached by descent
//! from the initial configuration, which is where the run settles when `V` has one family of
//! minima in the region the run explores (true of the paper's cases; a fast initial motion
//! could carry a run over a ridge of `V` into another). The transient is not checked: a run
//! that leaves the fingertip on the way is not predicted to.

#![expect(
    clippy::neg_cmp_op_on_partial_ord,
    reason = "`!(v > limit)` is meant to be true for NaN: a NaN residual or pivot is a failure"
)]

use crate::control::{
    ControlLaw, ControlOutput, Controller, EquilibriumTheory, GammaSchedule, ShapingController,
};
use crate::dynamics::DynamicsError;
use crate::initial::InitialStateError;
use crate::math::PI;
use crate::model::{MAX_DOF, Model, N_CONSTRAINTS};
use crate::observe::{EquilibriumReport, Observables, SettleBands};
use crate::pipeline::{
    Data, State, control_inputs, forward, joint_sensors, kinematics_and_contact,
};
use crate::simulation::SampleView;

/// The largest dimension of the contact manifold: `MAX_DOF − 4`.
const MAX_REDUCED: usize = MAX_DOF - N_CONSTRAINTS;
/// Newton iterations of one chart evaluation.
const MAX_CHART_ITERATIONS: usize = 30;
/// Difference step of the reduced Hessian, relative to the length scale.
const HESSIAN_STEP_REL: f64 = 1e-4;
/// Initial and largest trust radius, relative to the length scale.
const INITIAL_RADIUS_REL: f64 = 0.1;
const MAX_RADIUS_REL: f64 = 2.0;
/// The search gives up when the trust radius falls below this, relative to the length scale.
const MIN_RADIUS_REL: f64 = 1e-13;
/// Eigenvalues of the reduced Hessian below this fraction of the largest count as neutral.
const NEUTRAL_REL: f64 = 1e-6;
/// Steps towards the equilibrium nearest to the start, and when they stop (relative to the
/// length scale).
const MAX_RECENTRE_STEPS: usize = 50;
const RECENTRE_TOLERANCE_REL: f64 = 1e-10;
/// A relative pivot below this makes a 4 × 4 system or the constraint Jacobian singular.
const SINGULAR_PIVOT_REL: f64 = 1e-12;

/// Settings of [`predict_equilibrium`]. Defaults reach round-off for the paper's cases.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EquilibriumOptions {
    /// Most trust-region trials (accepted or refused steps). Default 500.
    pub max_iterations: usize,
    /// Stop when the reduced gradient (N: J per metre of scaled coordinate) is at most this
    /// times `f_d`. Default 1e-11.
    pub gradient_tolerance_rel: f64,
    /// Constraint residuals are driven below this times the model's length scale (m).
    /// Default 1e-12.
    pub constraint_tolerance_rel: f64,
    /// The initial state may be this far off its contact and rolling constraints (m); it is
    /// projected back first. Default 1e-6.
    pub max_initial_residual_m: f64,
}

impl Default for EquilibriumOptions {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            gradient_tolerance_rel: 1e-11,
            constraint_tolerance_rel: 1e-12,
            max_initial_residual_m: 1e-6,
        }
    }
}

/// Why no equilibrium was predicted. Fingers are numbered as in the paper (1, 2).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum EquilibriumError {
    /// The law is not the shaping controller.
    #[error(
        "the equilibrium predictor needs the shaping controller (eqs. 9–10); the law is the {law}"
    )]
    NotShaping {
        /// The law in charge.
        law: &'static str,
    },
    /// An option or a controller parameter is out of range.
    #[error("{field}: {reason}, got {value}")]
    InvalidInput {
        /// The field.
        field: &'static str,
        /// What it must satisfy.
        reason: &'static str,
        /// The value given.
        value: f64,
    },
    /// A coordinate is not finite.
    #[error("the state has a non-finite entry at x[{index}]")]
    NonFinite {
        /// Index into `x`.
        index: usize,
    },
    /// The initial state is too far off its constraints (make it consistent first).
    #[error(
        "the initial state is {residual_m:e} m off its contact and rolling constraints (at most {limit_m:e} m); make it consistent first"
    )]
    Inconsistent {
        /// Largest position residual (m).
        residual_m: f64,
        /// The largest accepted (m).
        limit_m: f64,
    },
    /// The initial state could not be made consistent.
    #[error(transparent)]
    InitialState(#[from] InitialStateError),
    /// The constraints could not be met at a trial point.
    #[error("the contact and rolling constraints could not be met (residual {residual_m:e} m)")]
    ProjectionFailed {
        /// Largest remaining residual (m).
        residual_m: f64,
    },
    /// The minimum lies beyond a sharp corner of the shape.
    #[error(
        "finger {finger}: the contact reaches the sharp corner {corner} of the shape (the end of its smooth region)"
    )]
    LeftSmoothRegion {
        /// The finger.
        finger: usize,
        /// The corner's index on the shape.
        corner: usize,
    },
    /// The minimum lies beyond `|φ_ti| = 90°`: the contact would leave the hemisphere.
    #[error("finger {finger}: the contact leaves the fingertip (φ_t = {phi_t_rad} rad)")]
    ContactOffFingertip {
        /// The finger.
        finger: usize,
        /// Its contact angle (rad).
        phi_t_rad: f64,
    },
    /// The fingertips touch each other.
    #[error("the fingertips collide (clearance {clearance_m:e} m)")]
    FingertipsCollide {
        /// Tip distance minus `2r` (m).
        clearance_m: f64,
    },
    /// At the minimum a normal force is not positive: the contact would separate.
    #[error(
        "finger {finger}: the normal force at rest is {normal_force_n} N; the contact separates"
    )]
    ContactLost {
        /// The finger.
        finger: usize,
        /// `f_i` (N).
        normal_force_n: f64,
    },
    /// The constraint Jacobian lost rank.
    #[error("the contact constraints are singular (relative pivot {relative_pivot:e})")]
    SingularConstraints {
        /// The smallest relative pivot.
        relative_pivot: f64,
    },
    /// The stationary point found is not a minimum.
    #[error(
        "the stationary point found is not a minimum (reduced stiffness {min_stiffness_n_per_m} N/m)"
    )]
    Unstable {
        /// The smallest eigenvalue of the reduced Hessian (N/m).
        min_stiffness_n_per_m: f64,
    },
    /// The iteration limit was reached.
    #[error(
        "no convergence in {iterations} iterations (reduced gradient {gradient_norm_n:e} N, constraint residual {constraint_residual_m:e} m)"
    )]
    NotConverged {
        /// Trust-region trials made.
        iterations: usize,
        /// The reduced gradient at the best point (N).
        gradient_norm_n: f64,
        /// Its constraint residual (m).
        constraint_residual_m: f64,
    },
    /// Stage 4 failed at the resting state.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
}

/// The predicted resting state and how it was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EquilibriumPrediction {
    /// The resting state: `x` at the minimum, `ẋ = 0`, the initial anchors, time and memory;
    /// `dissipated_j` and `actuator_work_j` are what a run would have accumulated on reaching
    /// it (`∫W = V(0) + T(0) − V_eq`, `∫uᵀq̇ = −T(0)`).
    pub state: State,
    /// The controller at rest: the given one with γs fixed at its final value.
    pub controller: ShapingController,
    /// Trust-region trials made.
    pub iterations: usize,
    /// Evaluations of stages 1–2 made.
    pub evaluations: usize,
    /// The reduced gradient at the resting state (N).
    pub gradient_norm_n: f64,
    /// The largest constraint residual at the resting state (m).
    pub constraint_residual_m: f64,
    /// The potential at the resting state (J).
    pub potential_j: f64,
    /// `V` at the initial state, kinetic energy included (J).
    pub initial_energy_j: f64,
    /// The contact forces at rest, `[f1 f2 λ1 λ2]` (N), from the KKT conditions `∇V = −A λ`.
    pub multipliers_n: [f64; N_CONSTRAINTS],
    /// The smallest non-neutral eigenvalue of the reduced Hessian (N/m).
    pub min_stiffness_n_per_m: f64,
    /// Neutral modes: directions of the contact manifold along which `V` does not change (the
    /// whole grasp moving rigidly, where the fingers allow it: 3 for two 3-link fingers).
    /// Along them the equilibria form a family, and the prediction is its member nearest to
    /// the start.
    pub neutral_directions: usize,
    /// Steps taken along the neutral modes towards the start.
    pub recentre_steps: usize,
    /// Scaled distance `‖W (x − x_0)‖` from the (projected) initial state (m).
    pub distance_from_initial_m: f64,
}

impl EquilibriumPrediction {
    /// Stages 1–4 at the resting state (zero velocity), with the controller at rest.
    ///
    /// # Errors
    /// [`EquilibriumError::Dynamics`] when stage 4 fails.
    pub fn data(&self, model: &Model) -> Result<Data, EquilibriumError> {
        let mut data = Data::default();
        let s = &self.state;
        forward(
            model,
            &self.controller,
            s.t_secs,
            &s.x,
            &s.xdot,
            &s.anchors,
            &s.memory,
            &mut data,
        )?;
        Ok(data)
    }

    /// The paper's observables at the resting state; the contact forces are those of the
    /// constrained dynamics at zero velocity (they equal [`Self::multipliers_n`]).
    ///
    /// # Errors
    /// [`EquilibriumError::Dynamics`] when stage 4 fails.
    pub fn observables(&self, model: &Model) -> Result<Observables, EquilibriumError> {
        let data = self.data(model)?;
        Ok(Observables::from_view(&SampleView {
            model,
            controller: &self.controller,
            state: &self.state,
            data: &data,
        }))
    }

    /// The statements of section III-A checked at the resting state.
    ///
    /// # Errors
    /// [`EquilibriumError::Dynamics`] when stage 4 fails.
    pub fn report(
        &self,
        model: &Model,
        bands: SettleBands,
    ) -> Result<EquilibriumReport, EquilibriumError> {
        let o = self.observables(model)?;
        Ok(EquilibriumReport::new(
            EquilibriumTheory::Shaping {
                f_d_n: self.controller.f_d_n,
            },
            model.tip_radius_m(),
            &[o],
            bands,
        ))
    }
}

/// [`predict_equilibrium`] for any law: refuses the laws without a potential.
///
/// # Errors
/// [`EquilibriumError::NotShaping`] for the tactile and estimator laws; otherwise as
/// [`predict_equilibrium`].
pub fn predict_for_law(
    model: &Model,
    law: &ControlLaw,
    initial: &State,
    options: &EquilibriumOptions,
) -> Result<EquilibriumPrediction, EquilibriumError> {
    match law {
        ControlLaw::Shaping(c) => predict_equilibrium(model, c, initial, options),
        ControlLaw::Tactile(_) => Err(EquilibriumError::NotShaping {
            law: "tactile controller [24]",
        }),
        ControlLaw::Estimator(_) => Err(EquilibriumError::NotShaping {
            law: "estimator controller [23]",
        }),
    }
}

/// The resting state of `controller` from the consistent state `initial` (its rolling anchors
/// fix the contact manifold), without integrating the dynamics; see the module documentation.
///
/// # Errors
/// [`EquilibriumError`] with the reason: bad options, a state off its constraints, a minimum
/// beyond the shape's smooth region, the fingertip or the other tip, singular constraints, a
/// separating contact, a stationary point that is no minimum, or no convergence.
pub fn predict_equilibrium(
    model: &Model,
    controller: &ShapingController,
    initial: &State,
    options: &EquilibriumOptions,
) -> Result<EquilibriumPrediction, EquilibriumError> {
    validate(controller, options)?;
    let n = model.n_dof();
    for j in 0..n {
        if !initial.x[j].is_finite() {
            return Err(EquilibriumError::NonFinite { index: j });
        }
    }
    let rest = ShapingController {
        gamma_s: GammaSchedule::Constant {
            value_rad: controller.gamma_s.final_rad(),
        },
        ..*controller
    };
    let problem = Problem::new(model, &rest, initial, options);
    let start = problem.evaluate(&initial.x, [None; 2])?;
    let start_residual = max_abs(&start.residual);
    if start_residual.is_nan() || start_residual > options.max_initial_residual_m {
        return Err(EquilibriumError::Inconsistent {
            residual_m: start_residual,
            limit_m: options.max_initial_residual_m,
        });
    }
    let initial_energy_j = start.v_j + problem.kinetic_energy_j(initial);
    let mut counts = Counts {
        iterations: 0,
        evaluations: 1,
        max_iterations: options.max_iterations,
    };
    let frame = problem.frame(&start)?;
    let (projected, _) =
        problem.chart(&start, &frame, &[0.0; MAX_REDUCED], &mut counts.evaluations)?;
    let origin = projected.x;
    let mut best = problem.descend(&projected, &mut counts)?;
    // Along the neutral modes V is constant: move to the equilibrium nearest to the start.
    let mut recentre_steps = 0;
    let mut spectrum = symmetric_eigen(&best.hessian, problem.m);
    for _ in 0..MAX_RECENTRE_STEPS {
        let (sigma, v) = &spectrum;
        let neutral = neutral_modes(sigma, problem.m);
        let mut d = [0.0; MAX_REDUCED];
        for (a, da) in d.iter_mut().enumerate().take(problem.m) {
            *da = (0..problem.n)
                .map(|j| {
                    best.frame.q[j][N_CONSTRAINTS + a]
                        * problem.weight[j]
                        * (origin[j] - best.point.x[j])
                })
                .sum();
        }
        let mut y = [0.0; MAX_REDUCED];
        for k in (0..problem.m).filter(|k| neutral[*k]) {
            let c: f64 = (0..problem.m).map(|a| v[a][k] * d[a]).sum();
            for a in 0..problem.m {
                y[a] += c * v[a][k];
            }
        }
        let len = norm(&y[..problem.m]);
        if !(len > RECENTRE_TOLERANCE_REL * problem.length_m) {
            break;
        }
        let limit = MAX_RADIUS_REL * problem.length_m;
        if len > limit {
            for ya in &mut y {
                *ya *= limit / len;
            }
        }
        let Ok((moved, _)) = problem.chart(&best.point, &best.frame, &y, &mut counts.evaluations)
        else {
            break;
        };
        let Ok(next) = problem.descend(&moved, &mut counts) else {
            break;
        };
        best = next;
        spectrum = symmetric_eigen(&best.hessian, problem.m);
        recentre_steps += 1;
    }
    // The resting state: stiffness, forces and the health of the grasp there.
    let (sigma, _) = &spectrum;
    let neutral = neutral_modes(sigma, problem.m);
    let max_stiffness = sigma[..problem.m]
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut min_stiffness = f64::INFINITY;
    let mut neutral_directions = 0;
    for k in 0..problem.m {
        if neutral[k] {
            neutral_directions += 1;
        } else {
            min_stiffness = min_stiffness.min(sigma[k]);
        }
    }
    if min_stiffness == f64::INFINITY {
        min_stiffness = 0.0;
    }
    if min_stiffness.is_nan() || min_stiffness < 0.0 || max_stiffness.is_nan() {
        return Err(EquilibriumError::Unstable {
            min_stiffness_n_per_m: min_stiffness,
        });
    }
    let current = best.point;
    let multipliers_n = best.frame.multipliers(&current);
    for i in 0..2 {
        if !(multipliers_n[i] > 0.0) {
            return Err(EquilibriumError::ContactLost {
                finger: i + 1,
                normal_force_n: multipliers_n[i],
            });
        }
    }
    let mut state = *initial;
    state.x = current.x;
    state.xdot = [0.0; MAX_DOF];
    state.dissipated_j = initial.dissipated_j + initial_energy_j - current.v_j;
    state.actuator_work_j = initial.actuator_work_j - problem.kinetic_energy_j(initial);
    let distance = libm::sqrt(
        (0..problem.n)
            .map(|j| {
                let d = problem.weight[j] * (current.x[j] - origin[j]);
                d * d
            })
            .sum(),
    );
    Ok(EquilibriumPrediction {
        state,
        controller: rest,
        iterations: counts.iterations,
        recentre_steps,
        evaluations: counts.evaluations,
        gradient_norm_n: norm(&best.gradient[..problem.m]),
        constraint_residual_m: max_abs(&current.residual),
        potential_j: current.v_j,
        initial_energy_j,
        multipliers_n,
        min_stiffness_n_per_m: min_stiffness,
        neutral_directions,
        distance_from_initial_m: distance,
    })
}

/// Which eigenvalues of the reduced Hessian belong to neutral modes (`|σ| ≤ 1e-6 max |σ|`).
fn neutral_modes(sigma: &[f64; MAX_REDUCED], m: usize) -> [bool; MAX_REDUCED] {
    let max = sigma[..m].iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let mut out = [false; MAX_REDUCED];
    for k in 0..m {
        out[k] = sigma[k].abs() <= NEUTRAL_REL * max;
    }
    out
}

/// Work done so far, shared by the descents.
struct Counts {
    iterations: usize,
    evaluations: usize,
    max_iterations: usize,
}

/// A converged descent: the point, its frame, reduced gradient and Hessian.
struct Minimum {
    point: Point,
    frame: Frame,
    gradient: [f64; MAX_REDUCED],
    hessian: [[f64; MAX_REDUCED]; MAX_REDUCED],
}

fn validate(
    controller: &ShapingController,
    options: &EquilibriumOptions,
) -> Result<(), EquilibriumError> {
    let checks = [
        (
            "controller.f_d_n",
            controller.f_d_n,
            controller.f_d_n > 0.0,
            "must be finite and > 0",
        ),
        (
            "controller.gamma_s (final value)",
            controller.gamma_s.final_rad(),
            true,
            "must be finite",
        ),
        (
            "gradient_tolerance_rel",
            options.gradient_tolerance_rel,
            options.gradient_tolerance_rel > 0.0,
            "must be finite and > 0",
        ),
        (
            "constraint_tolerance_rel",
            options.constraint_tolerance_rel,
            options.constraint_tolerance_rel > 0.0,
            "must be finite and > 0",
        ),
        (
            "max_initial_residual_m",
            options.max_initial_residual_m,
            options.max_initial_residual_m >= 0.0,
            "must be finite and >= 0",
        ),
    ];
    for (field, value, ok, reason) in checks {
        if !(ok && value.is_finite()) {
            return Err(EquilibriumError::InvalidInput {
                field,
                reason,
                value,
            });
        }
    }
    Ok(())
}

/// A configuration with what the search needs from it; gradients and Jacobians are in scaled
/// coordinates `z = W x` (m).
#[derive(Clone, Copy, Debug)]
struct Point {
    x: [f64; MAX_DOF],
    /// The potential `V` (J).
    v_j: f64,
    /// Position residuals `e` (m).
    residual: [f64; N_CONSTRAINTS],
    /// `∂e/∂z`: the exact constraint Jacobian, scaled.
    jac: [[f64; MAX_DOF]; N_CONSTRAINTS],
    /// `∂V/∂z` (N).
    grad: [f64; MAX_DOF],
    /// Contact parameters (warm starts for nearby points).
    hints: [Option<f64>; 2],
}

/// Orthonormal bases (columns) of the row space `Y` and the null space `Z` of `∂e/∂z` at a
/// point, and the triangular factor `R` of `(∂e/∂z)ᵀ = Y R`.
#[derive(Clone, Copy, Debug)]
struct Frame {
    /// `q[j][c]`: columns 0..4 are `Y`, columns 4..n are `Z`.
    q: [[f64; MAX_DOF]; MAX_DOF],
    r: [[f64; N_CONSTRAINTS]; N_CONSTRAINTS],
    n: usize,
}

impl Frame {
    /// `Zᵀ ∂V/∂z`: the reduced gradient at the frame's own point.
    fn tangent_gradient(&self, p: &Point, m: usize) -> [f64; MAX_REDUCED] {
        let mut g = [0.0; MAX_REDUCED];
        for (a, ga) in g.iter_mut().enumerate().take(m) {
            *ga = (0..self.n)
                .map(|j| self.q[j][N_CONSTRAINTS + a] * p.grad[j])
                .sum();
        }
        g
    }

    /// Least-squares multipliers of `∂V/∂z = −(∂e/∂z)ᵀ λ`: `R λ = −Yᵀ ∂V/∂z`.
    fn multipliers(&self, p: &Point) -> [f64; N_CONSTRAINTS] {
        let mut b = [0.0; N_CONSTRAINTS];
        for (c, bc) in b.iter_mut().enumerate() {
            *bc = -(0..self.n).map(|j| self.q[j][c] * p.grad[j]).sum::<f64>();
        }
        for c in (0..N_CONSTRAINTS).rev() {
            let mut s = b[c];
            for k in (c + 1)..N_CONSTRAINTS {
                s -= self.r[c][k] * b[k];
            }
            b[c] = s / self.r[c][c];
        }
        b
    }
}

struct Problem<'a> {
    model: &'a Model,
    controller: &'a ShapingController,
    initial: &'a State,
    n: usize,
    /// Dimension of the manifold, `n − 4`.
    m: usize,
    /// Scale of each coordinate (m per unit).
    weight: [f64; MAX_DOF],
    length_m: f64,
    gradient_tol_n: f64,
    constraint_tol_m: f64,
}

impl<'a> Problem<'a> {
    fn new(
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

    fn kinetic_energy_j(&self, state: &State) -> f64 {
        let mut data = Data::default();
        kinematics_and_contact(self.model, &state.x, &state.xdot, &state.anchors, &mut data);
        data.kinetic_energy_j(self.model, &state.xdot)
    }

    /// Stages 1–2 at `x` at rest: potential, residuals, exact Jacobian, gradient. Refuses
    /// configurations where the grasp is not healthy.
    fn evaluate(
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

    /// The bases at `p` by Householder QR of `(∂e/∂z)ᵀ` (n × 4).
    fn frame(&self, p: &Point) -> Result<Frame, EquilibriumError> {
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
    fn chart(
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
    fn hessian(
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

    /// Trust-region Newton descent from `start` (on the manifold) to a stationary point.
    fn descend(&self, start: &Point, counts: &mut Counts) -> Result<Minimum, EquilibriumError> {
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

fn norm(v: &[f64]) -> f64 {
    libm::sqrt(v.iter().map(|a| a * a).sum())
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(
        0.0_f64,
        |m, a| {
            if a.is_nan() { f64::NAN } else { m.max(a.abs()) }
        },
    )
}

/// Solves the 4 × 4 system `a x = b` by Gaussian elimination with partial pivoting.
fn solve4(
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
fn symmetric_eigen(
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

/// The minimiser of `gᵀs + ½ sᵀHs` over `‖s‖ ≤ radius`, from the eigen-decomposition of `H`.
fn trust_region_step(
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

#[cfg(test)]
mod tests;
