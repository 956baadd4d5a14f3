//! Why no equilibrium was predicted.

use crate::dynamics::DynamicsError;
use crate::initial::InitialStateError;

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
