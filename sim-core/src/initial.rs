//! Consistent initial state: projects an approximate pose onto the contact manifold (both tips at distance `r` from the object) with the smallest change, object pose first, then the velocities onto `Aᵀẋ = 0`, and anchors the rolling constraints there.

use crate::contact::RollingAnchors;
use crate::dynamics::{DynamicsError, project_velocity};
use crate::math::Vec2;
use crate::model::{MAX_DOF, MAX_LINKS, Model};
use crate::pipeline::{Data, State, kinematics_and_contact};

/// The projection stops when both contact gaps are below this (m).
pub const PROJECTION_TOLERANCE_M: f64 = 1e-14;
const MAX_ITERATIONS: usize = 50;

/// What the projection changed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialAdjustment {
    /// Gap `d_i − r` of each fingertip before the projection (m); negative = penetration.
    pub gap_before_m: [f64; 2],
    /// Change of the object position (m).
    pub object_shift_m: Vec2,
    /// Change of the object orientation (rad).
    pub object_rotation_rad: f64,
    /// Change of each joint angle (rad); zero unless moving the object alone was not enough.
    pub joint_change_rad: [[f64; MAX_LINKS]; 2],
    /// Newton iterations used.
    pub iterations: usize,
    /// Size of the velocity correction `‖Δẋ‖` (mixed units; zero for a state at rest).
    pub velocity_correction: f64,
}

/// Why an initial state could not be made consistent.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum InitialStateError {
    /// A fingertip is too far from (or too deep in) the object to call it a contact.
    #[error(
        "finger {finger}: the fingertip is {gap_m:.4} m from contact (|gap| must be <= {limit_m} m); move it onto the object"
    )]
    FarFromContact {
        /// Finger number as in the paper (1 or 2).
        finger: usize,
        /// Gap `d − r` (m); negative = penetration.
        gap_m: f64,
        /// The largest gap accepted (m).
        limit_m: f64,
    },
    /// Newton's method did not reach the tolerance.
    #[error("the initial pose could not be projected onto contact (residual {residual_m:.3e} m)")]
    NotConverged {
        /// Largest remaining gap (m).
        residual_m: f64,
    },
    /// The state is not finite.
    #[error("the initial state has a non-finite entry at x[{index}]")]
    NonFinite {
        /// Index into `x` or `ẋ`.
        index: usize,
    },
    /// Velocity projection failed.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
}

/// `det(J Jᵀ) / (g₁₁ g₂₂)` at or below which the Newton system counts as singular: a
/// condition number of `J` above about 1e4. A nearly singular object-only system (the two
/// normals nearly opposite and through the centre of mass, so that a rotation hardly changes
/// the gaps) would otherwise take a huge rotation to close nanometre gaps; the joints then join
/// the projection instead.
const ILL_CONDITIONED: f64 = 1e-8;

/// Minimum-norm Newton step over the coordinates selected by `columns`, with per-column
/// scales, for the two normal constraints `d_i − r = 0`. Returns `false` when the 2 × 2 system
/// is singular or ill-conditioned ([`ILL_CONDITIONED`]).
fn newton_step(
    data: &Data,
    gaps: [f64; 2],
    columns: &[(usize, f64)],
    x: &mut [f64; MAX_DOF],
) -> bool {
    // ∂d_i/∂x = −D_i (rows 0 and 1 of Aᵀ). Scaled columns: J = −D S.
    let rows = &data.contact.rows;
    let mut g = [[0.0; 2]; 2];
    for a in 0..2 {
        for b in 0..2 {
            g[a][b] = columns
                .iter()
                .map(|&(j, s)| rows[a][j] * rows[b][j] * s * s)
                .sum();
        }
    }
    let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
    let scale = (g[0][0] * g[1][1]).max(f64::MIN_POSITIVE);
    if det.is_nan() || det.abs() <= ILL_CONDITIONED * scale {
        return false;
    }
    // y = (J Jᵀ)⁻¹ gaps; Δz = −Jᵀ y; Δx = S Δz = S² Dᵀ y.
    let y0 = (g[1][1] * gaps[0] - g[0][1] * gaps[1]) / det;
    let y1 = (g[0][0] * gaps[1] - g[1][0] * gaps[0]) / det;
    for &(j, s) in columns {
        x[j] += s * s * (rows[0][j] * y0 + rows[1][j] * y1);
    }
    true
}

/// Projects `state` onto the constraint manifold and anchors the rolling constraints.
///
/// `max_gap_m` bounds how far from contact a fingertip may start.
///
/// # Errors
/// [`InitialStateError`] saying which finger is how far off, or why the projection failed.
pub fn make_consistent(
    model: &Model,
    state: &mut State,
    max_gap_m: f64,
) -> Result<InitialAdjustment, InitialStateError> {
    let n_dof = model.n_dof();
    for j in 0..n_dof {
        if !state.x[j].is_finite() || !state.xdot[j].is_finite() {
            return Err(InitialStateError::NonFinite { index: j });
        }
    }
    let r = model.tip_radius_m();
    let mut data = Data::default();
    // Stages 1–2 at the positions `x` (at rest, not anchored), and the two gaps there.
    let gaps_at = |x: &[f64], data: &mut Data| {
        kinematics_and_contact(model, x, &[0.0; MAX_DOF], &RollingAnchors::default(), data);
        [
            data.contact.frames[0].center_distance_m - r,
            data.contact.frames[1].center_distance_m - r,
        ]
    };
    let x_before = state.x;
    let gap_before_m = gaps_at(&state.x, &mut data);
    for (i, gap) in gap_before_m.iter().enumerate() {
        if gap.is_nan() || gap.abs() > max_gap_m {
            return Err(InitialStateError::FarFromContact {
                finger: i + 1,
                gap_m: *gap,
                limit_m: max_gap_m,
            });
        }
    }
    let o = model.object_offset();
    let length = model.length_scale_m();
    let object_columns = [(o, 1.0), (o + 1, 1.0), (o + 2, 1.0 / length)];
    let mut all_columns = [(0, 0.0); MAX_DOF];
    for (j, col) in all_columns.iter_mut().enumerate().take(n_dof) {
        let scale = if j < o {
            let finger = usize::from(j >= model.joint_offset(1));
            1.0 / model.fingers()[finger].reach_m()
        } else {
            object_columns[j - o].1
        };
        *col = (j, scale);
    }
    let mut iterations = 0;
    let mut gaps = gap_before_m;
    let mut use_joints = false;
    let residual = |gaps: [f64; 2]| gaps[0].abs().max(gaps[1].abs());
    // Moving the object alone stalled: move every coordinate from here, unless they already were.
    let widen = |use_joints: &mut bool, iterations: &mut usize, gaps: [f64; 2]| {
        if *use_joints {
            return Err(InitialStateError::NotConverged {
                residual_m: residual(gaps),
            });
        }
        *use_joints = true;
        *iterations = 0;
        Ok(())
    };
    while residual(gaps) > PROJECTION_TOLERANCE_M {
        if iterations == MAX_ITERATIONS {
            widen(&mut use_joints, &mut iterations, gaps)?;
        }
        let columns: &[(usize, f64)] = if use_joints {
            &all_columns[..n_dof]
        } else {
            &object_columns
        };
        if !newton_step(&data, gaps, columns, &mut state.x) {
            widen(&mut use_joints, &mut iterations, gaps)?;
            continue;
        }
        iterations += 1;
        gaps = gaps_at(&state.x, &mut data);
    }
    // Velocities onto Aᵀẋ = 0.
    let xdot_before = state.xdot;
    kinematics_and_contact(
        model,
        &state.x,
        &state.xdot,
        &RollingAnchors::default(),
        &mut data,
    );
    project_velocity(model, &data.fingers, &data.contact, &mut state.xdot)?;
    let velocity_correction = libm::sqrt(
        (0..n_dof)
            .map(|j| (state.xdot[j] - xdot_before[j]) * (state.xdot[j] - xdot_before[j]))
            .sum::<f64>(),
    );
    state.anchors = RollingAnchors {
        arc_length_m: [
            data.contact.frames[0].arc_length_m,
            data.contact.frames[1].arc_length_m,
        ],
        phi_t_rad: [
            data.contact.frames[0].phi_t_rad,
            data.contact.frames[1].phi_t_rad,
        ],
    };
    let mut joint_change_rad = [[0.0; MAX_LINKS]; 2];
    for (i, change) in joint_change_rad.iter_mut().enumerate() {
        let off = model.joint_offset(i);
        for (k, c) in change
            .iter_mut()
            .enumerate()
            .take(model.fingers()[i].n_joints())
        {
            *c = state.x[off + k] - x_before[off + k];
        }
    }
    Ok(InitialAdjustment {
        gap_before_m,
        object_shift_m: Vec2::new(state.x[o] - x_before[o], state.x[o + 1] - x_before[o + 1]),
        object_rotation_rad: state.x[o + 2] - x_before[o + 2],
        joint_change_rad,
        iterations,
        velocity_correction,
    })
}
