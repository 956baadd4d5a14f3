//! Automatic initial placement: with the object where the scenario puts it, each finger's joint angles are solved, from the given ones, so that its hemispherical tip touches the boundary (tip centre at distance `r` from it, the contact model's normal constraint) — for poses far from contact, where the projection of [`crate::initial`] refuses gaps above `max_initial_gap_m`.
//!
//! Per finger, two equations in the finger's joints: the gap `d(q) − r = 0` (`d` the signed
//! distance from the tip centre to the boundary, positive outside; its gradient is `−D_i`, the
//! normal row of the contact stage) and `r φ_ti(q) = 0`, the contact on the tip's axis, which
//! leaves the most room to roll before the contact leaves the hemisphere (`|φ_ti| = 90°`).
//! Damped minimum-norm Gauss–Newton steps `Δq = −Gᵀ(GGᵀ)⁻¹g`, at most 0.3 rad long,
//! with a backtracking line search on `max |g|`, reach [`PLACEMENT_TOLERANCE_M`] near the given
//! angles. If that fails (a finger of one joint, or the centred contact out of reach), the gap
//! alone is solved. Deterministic: the same input gives the same bits.

use crate::contact::RollingAnchors;
use crate::geometry::ConvexShape;
use crate::math::Vec2;
use crate::model::{MAX_DOF, MAX_LINKS, Model};
use crate::pipeline::{Data, kinematics_and_contact};

/// The placement stops when the gap is at or below this (m).
pub const PLACEMENT_TOLERANCE_M: f64 = 1e-14;
/// Most Newton steps per finger.
const MAX_ITERATIONS: usize = 200;
/// Largest joint-space step of one Newton iteration (rad).
const MAX_STEP_RAD: f64 = 0.3;
/// Most halvings of one step in the line search.
const MAX_HALVINGS: usize = 40;

/// What the placement did for one finger.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerPlacement {
    /// Gap `d − r` before (m); negative = penetration.
    pub gap_before_m: f64,
    /// Gap `d − r` after (m), at most [`PLACEMENT_TOLERANCE_M`] in magnitude.
    pub gap_after_m: f64,
    /// Change of each joint angle (rad).
    pub joint_change_rad: [f64; MAX_LINKS],
    /// Newton steps taken.
    pub iterations: usize,
    /// Whether the contact also sits on the tip's axis (`φ_ti = 0`, the most room to roll
    /// either way); `false` when only the gap could be closed.
    pub contact_centred: bool,
}

/// Why no touching configuration was found.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum PlacementError {
    /// Newton's method stalled: the fingertip cannot reach the object from the given angles
    /// (out of reach, or a singular finger).
    #[error(
        "finger {finger}: no joint angles near the given ones put the fingertip on the object (gap {gap_m:.3e} m left after {iterations} Newton steps); move the object within reach or start the finger closer"
    )]
    Unreachable {
        /// Finger number as in the paper (1 or 2).
        finger: usize,
        /// The smallest gap reached (m).
        gap_m: f64,
        /// Newton steps taken.
        iterations: usize,
    },
    /// The tip touches, but a joint of the finger is inside the object.
    #[error(
        "finger {finger}: joint {joint} lies inside the object once the fingertip touches it; start the finger outside the object"
    )]
    JointInside {
        /// Finger number as in the paper (1 or 2).
        finger: usize,
        /// Joint number, 1 at the base.
        joint: usize,
    },
    /// A coordinate is not finite.
    #[error("the initial state has a non-finite entry at x[{index}]")]
    NonFinite {
        /// Index into `x`.
        index: usize,
    },
}

/// Solves both fingers' joint angles in `x` (object pose fixed) so that both tips touch.
///
/// # Errors
/// [`PlacementError`] naming the finger that cannot reach, or the non-finite entry.
pub fn place_fingers(
    model: &Model,
    x: &mut [f64; MAX_DOF],
) -> Result<[FingerPlacement; 2], PlacementError> {
    if let Some(index) = x[..model.n_dof()].iter().position(|v| !v.is_finite()) {
        return Err(PlacementError::NonFinite { index });
    }
    let mut data = Data::default();
    let first = place_finger(model, 0, x, &mut data)?;
    let second = place_finger(model, 1, x, &mut data)?;
    Ok([first, second])
}

/// The residuals of finger `i` at `x` and their gradients over the finger's joints
/// (stages 1–2 at rest): the gap `d − r` (m), and `r φ_ti` (m), the contact's distance along
/// the tip from its axis. With `d = r`, `∂s/∂q_k = −t·J_vk / (1 + dκ)` moves the contact along
/// the boundary, whose normal turns by `κ ds`, while the tip turns by `dq_k`.
fn residuals_at(model: &Model, i: usize, x: &[f64], data: &mut Data) -> Residuals {
    kinematics_and_contact(model, x, &[0.0; MAX_DOF], &RollingAnchors::default(), data);
    let off = model.joint_offset(i);
    let r = model.tip_radius_m();
    let frame = &data.contact.frames[i];
    let kin = &data.fingers[i];
    let mut gradients = [[0.0; MAX_LINKS]; 2];
    let stretch = 1.0 + frame.center_distance_m * frame.curvature_per_m;
    for k in 0..kin.n {
        gradients[0][k] = -data.contact.rows[i][off + k];
        let ds = -frame.tangent.dot(kin.jv[k]) / stretch;
        gradients[1][k] = r * (frame.curvature_per_m * ds - 1.0);
    }
    Residuals {
        values: [frame.center_distance_m - r, r * frame.phi_t_rad],
        gradients,
    }
}

/// The residuals of one finger and their gradients.
#[derive(Clone, Copy, Debug)]
struct Residuals {
    values: [f64; 2],
    gradients: [[f64; MAX_LINKS]; 2],
}

/// Damped Gauss–Newton on the first `m` residuals (1: the gap; 2: the gap and the contact
/// centred on the tip) over finger `i`'s joints, from `x`. `Err` carries the iterations taken.
fn solve(
    model: &Model,
    i: usize,
    m: usize,
    x: &mut [f64; MAX_DOF],
    data: &mut Data,
) -> Result<usize, usize> {
    let n = model.fingers()[i].n_joints();
    let off = model.joint_offset(i);
    let norm = |r: &Residuals| r.values[..m].iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let mut res = residuals_at(model, i, x, data);
    let mut iterations = 0;
    while norm(&res).is_nan() || norm(&res) > PLACEMENT_TOLERANCE_M {
        if iterations == MAX_ITERATIONS || norm(&res).is_nan() {
            return Err(iterations);
        }
        iterations += 1;
        let step = gauss_newton_step(&res, m, n).ok_or(iterations)?;
        let length = libm::sqrt(step[..n].iter().map(|s| s * s).sum::<f64>());
        let mut factor = if length > MAX_STEP_RAD {
            MAX_STEP_RAD / length
        } else {
            1.0
        };
        let start = *x;
        let mut accepted = false;
        for _ in 0..=MAX_HALVINGS {
            for k in 0..n {
                x[off + k] = start[off + k] + factor * step[k];
            }
            let trial = residuals_at(model, i, x, data);
            if norm(&trial) < norm(&res) {
                res = trial;
                accepted = true;
                break;
            }
            factor *= 0.5;
        }
        if !accepted {
            *x = start;
            return Err(iterations);
        }
    }
    Ok(iterations)
}

/// The minimum-norm step `−Gᵀ (G Gᵀ)⁻¹ g` for the first `m` residuals; `None` when `G Gᵀ` is
/// singular (condition number of `G` above about 1e6).
fn gauss_newton_step(res: &Residuals, m: usize, n: usize) -> Option<[f64; MAX_LINKS]> {
    let g = &res.gradients;
    let dot = |a: usize, b: usize| (0..n).map(|k| g[a][k] * g[b][k]).sum::<f64>();
    let mut step = [0.0; MAX_LINKS];
    let (y0, y1) = if m == 1 {
        let g00 = dot(0, 0);
        if g00.is_nan() || g00 <= f64::MIN_POSITIVE {
            return None;
        }
        (res.values[0] / g00, 0.0)
    } else {
        let (g00, g01, g11) = (dot(0, 0), dot(0, 1), dot(1, 1));
        let det = g00 * g11 - g01 * g01;
        if det.is_nan() || det <= 1e-12 * g00 * g11 {
            return None;
        }
        (
            (g11 * res.values[0] - g01 * res.values[1]) / det,
            (g00 * res.values[1] - g01 * res.values[0]) / det,
        )
    };
    for k in 0..n {
        step[k] = -(g[0][k] * y0 + g[1][k] * y1);
    }
    Some(step)
}

fn place_finger(
    model: &Model,
    i: usize,
    x: &mut [f64; MAX_DOF],
    data: &mut Data,
) -> Result<FingerPlacement, PlacementError> {
    let n = model.fingers()[i].n_joints();
    let off = model.joint_offset(i);
    let before = *x;
    let gap_before_m = residuals_at(model, i, x, data).values[0];
    // The contact centred on the tip (most rolling room) when the finger has the joints for
    // it; else, or if that fails, only the gap.
    let centred = if n >= 2 {
        solve(model, i, 2, x, data).ok()
    } else {
        None
    };
    let (iterations, contact_centred) = if let Some(it) = centred {
        (it, true)
    } else {
        *x = before;
        let it = solve(model, i, 1, x, data).map_err(|iterations| {
            let gap_m = residuals_at(model, i, x, data).values[0];
            PlacementError::Unreachable {
                finger: i + 1,
                gap_m,
                iterations,
            }
        })?;
        (it, false)
    };
    let gap_after_m = residuals_at(model, i, x, data).values[0];
    check_joints_outside(model, i, x, data)?;
    let mut joint_change_rad = [0.0; MAX_LINKS];
    for k in 0..n {
        joint_change_rad[k] = x[off + k] - before[off + k];
    }
    Ok(FingerPlacement {
        gap_before_m,
        gap_after_m,
        joint_change_rad,
        iterations,
        contact_centred,
    })
}

/// Refuses a placement with a joint of finger `i` (its base included) inside the object;
/// `data` holds stages 1–2 at `x`.
fn check_joints_outside(
    model: &Model,
    i: usize,
    x: &[f64],
    data: &Data,
) -> Result<(), PlacementError> {
    let o = model.object_offset();
    let (position, angle) = (Vec2::new(x[o], x[o + 1]), x[o + 2]);
    let kin = &data.fingers[i];
    for joint in 0..kin.n {
        let query = (kin.joints_m[joint] - position).rotated(-angle);
        if model.shape().closest_point(query, None).signed_distance_m <= 0.0 {
            return Err(PlacementError::JointInside {
                finger: i + 1,
                joint: joint + 1,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::RandomConvex;
    use crate::paper;

    fn model(seed: u64) -> Model {
        let shape = RandomConvex::new(seed, 0.02, 0.5, 6).unwrap();
        paper::model_with_shape(shape.into()).unwrap()
    }

    /// Table II's angles around an object midway between the fingers.
    fn start() -> [f64; MAX_DOF] {
        let mut x = [0.0; MAX_DOF];
        x[..9].copy_from_slice(&paper::table_ii_x());
        (x[6], x[7], x[8]) = (0.01, 0.06, 0.3);
        x
    }

    #[test]
    fn gradients_match_central_differences() {
        // Away from the manifold too (d ≠ r): the gap's and φ_t's gradients are exact there.
        let m = model(3);
        let mut data = Data::default();
        let x = start();
        for i in 0..2 {
            let res = residuals_at(&m, i, &x, &mut data);
            for k in 0..3 {
                let h = 1e-6;
                let (mut xp, mut xm) = (x, x);
                xp[m.joint_offset(i) + k] += h;
                xm[m.joint_offset(i) + k] -= h;
                let (p, q) = (
                    residuals_at(&m, i, &xp, &mut data),
                    residuals_at(&m, i, &xm, &mut data),
                );
                for e in 0..2 {
                    let fd = (p.values[e] - q.values[e]) / (2.0 * h);
                    let exact = res.gradients[e][k];
                    assert!(
                        (fd - exact).abs() <= 1e-7 * exact.abs().max(1e-3),
                        "finger {i} joint {k} residual {e}: {exact} vs {fd}"
                    );
                }
            }
        }
    }

    #[test]
    fn both_fingers_touch_with_centred_contacts() {
        for seed in 0..8 {
            let m = model(seed);
            let mut x = start();
            let placed = place_fingers(&m, &mut x).unwrap();
            let mut data = Data::default();
            for (i, p) in placed.iter().enumerate() {
                assert!(p.contact_centred, "seed {seed} finger {i}");
                assert!(
                    p.gap_before_m.abs() > 1e-4,
                    "seed {seed}: started off contact"
                );
                let res = residuals_at(&m, i, &x, &mut data);
                assert!(res.values[0].abs() <= PLACEMENT_TOLERANCE_M, "{res:?}");
                assert!(res.values[1].abs() <= 1e-13, "{res:?}");
                assert!(p.iterations < 30, "seed {seed}: {} steps", p.iterations);
            }
            // The object did not move.
            assert_eq!((x[6], x[7], x[8]), (0.01, 0.06, 0.3));
        }
    }

    #[test]
    fn unreachable_and_non_finite_poses_are_refused() {
        let m = model(1);
        let mut x = start();
        x[7] = 0.3;
        let e = place_fingers(&m, &mut x).unwrap_err();
        assert!(
            matches!(e, PlacementError::Unreachable { finger: 1, .. }),
            "{e}"
        );
        assert!(
            e.to_string().starts_with("finger 1: no joint angles"),
            "{e}"
        );
        let mut x = start();
        x[4] = f64::NAN;
        assert_eq!(
            place_fingers(&m, &mut x).unwrap_err(),
            PlacementError::NonFinite { index: 4 }
        );
    }
}
