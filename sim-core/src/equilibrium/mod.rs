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
//!   function theorem; the QR, the 4 × 4 solves (LU) and the eigen-decomposition are
//!   nalgebra's (`linalg.rs`);
//! - the reduced Hessian is the central difference of that analytic gradient (`n − 4` pairs of
//!   chart evaluations): the exact one would need second derivatives of the closest-point
//!   geometry of every shape; a difference Hessian only changes the rate of convergence, not
//!   the point converged to, which is fixed by the analytic gradient;
//! - the trust-region subproblem is solved exactly on the symmetric eigen-decomposition of the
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
//! scaled metric: Gauss–Newton steps along the neutral modes, each followed by a descent. It is
//! nearest to round-off of the neutral modes only, which come from the difference Hessian: along
//! the family the pose is fixed to about 1e-10 of its distance from the start (measured in
//! `pinned.rs`), everything off the family to round-off.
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

use crate::control::{ControlLaw, EquilibriumTheory, GammaSchedule, ShapingController};
use crate::model::{MAX_DOF, Model, N_CONSTRAINTS};
use crate::observe::{EquilibriumReport, Observables, SettleBands};
use crate::pipeline::{Data, State, forward};
use crate::simulation::SampleView;

mod chart;
mod error;
mod linalg;
mod problem;
mod trust_region;

pub use error::EquilibriumError;
use linalg::{max_abs, norm, symmetric_eigen};
use problem::{Frame, Point, Problem};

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

#[cfg(test)]
mod pinned;
#[cfg(test)]
mod tests;
