//! The initial state of a scenario: each finger's joint angles (given, or solved so that the tips touch with `"placement": "auto"`) and the object's pose and velocity.

use crate::math::deg_to_rad;
use crate::model::{MAX_DOF, Model};
use crate::pipeline::State;

use super::{MAX_ANGLE_DEG, MAX_LENGTH_M, MAX_SPEED, bounded};
use crate::placement::place_fingers;
use crate::scenario::{FingerStart, Placement, Scenario, ScenarioError};

/// Exactly one of two alternative fields.
pub(super) fn one_of<'a, T>(
    path: &str,
    (a_name, a): (&str, Option<&'a T>),
    (b_name, b): (&str, Option<&'a T>),
    hint: &str,
) -> Result<(bool, &'a T), ScenarioError> {
    match (a, b) {
        (Some(a), None) => Ok((true, a)),
        (None, Some(b)) => Ok((false, b)),
        (Some(_), Some(_)) => Err(ScenarioError::invalid(
            format!("{path}.{b_name}"),
            format!("{a_name} is given too; give exactly one of {a_name} and {b_name}"),
        )),
        (None, None) => Err(ScenarioError::invalid(
            format!("{path}.{a_name}"),
            format!("missing: give {a_name} or {b_name} ({hint})"),
        )),
    }
}

pub(super) fn finger_angles(
    i: usize,
    start: &FingerStart,
    n_links: usize,
) -> Result<(Vec<f64>, Vec<f64>), ScenarioError> {
    let path = format!("initial.fingers[{i}]");
    let (in_deg, q) = one_of(
        &path,
        ("q_deg", start.q_deg.as_ref()),
        ("q_rad", start.q_rad.as_ref()),
        "one joint angle per link",
    )?;
    let name = if in_deg { "q_deg" } else { "q_rad" };
    let count = |(one, many): (&str, &str), name: &str, got: usize| {
        let (noun, verb) = if got == 1 {
            (one, "was")
        } else {
            (many, "were")
        };
        ScenarioError::invalid(
            format!("{path}.{name}"),
            format!(
                "finger {} has {n_links} links but {got} {noun} {verb} given",
                i + 1
            ),
        )
    };
    if q.len() != n_links {
        return Err(count(("angle", "angles"), name, q.len()));
    }
    let bound = if in_deg {
        MAX_ANGLE_DEG
    } else {
        deg_to_rad(MAX_ANGLE_DEG)
    };
    let mut angles = Vec::with_capacity(n_links);
    for (k, v) in q.iter().enumerate() {
        let v = bounded(&format!("{path}.{name}[{k}]"), *v, bound)?;
        angles.push(if in_deg { deg_to_rad(v) } else { v });
    }
    let rates = match &start.qdot_rad_per_s {
        None => vec![0.0; n_links],
        Some(r) => {
            if r.len() != n_links {
                return Err(count(("rate", "rates"), "qdot_rad_per_s", r.len()));
            }
            r.iter()
                .enumerate()
                .map(|(k, v)| bounded(&format!("{path}.qdot_rad_per_s[{k}]"), *v, MAX_SPEED))
                .collect::<Result<_, _>>()?
        }
    };
    Ok((angles, rates))
}

pub(super) fn build_state(sc: &Scenario, model: &Model) -> Result<State, ScenarioError> {
    let mut x = [0.0; MAX_DOF];
    let mut xdot = [0.0; MAX_DOF];
    for i in 0..2 {
        let n = model.fingers()[i].n_joints();
        let (q, qdot) = finger_angles(i, &sc.initial.fingers[i], n)?;
        let off = model.joint_offset(i);
        x[off..off + n].copy_from_slice(&q);
        xdot[off..off + n].copy_from_slice(&qdot);
    }
    let o = &sc.initial.object;
    let p = "initial.object";
    let (in_deg, theta) = one_of(
        p,
        ("theta_deg", o.theta_deg.as_ref()),
        ("theta_rad", o.theta_rad.as_ref()),
        "the object's orientation",
    )?;
    let theta = if in_deg {
        deg_to_rad(bounded(&format!("{p}.theta_deg"), *theta, MAX_ANGLE_DEG)?)
    } else {
        bounded(&format!("{p}.theta_rad"), *theta, deg_to_rad(MAX_ANGLE_DEG))?
    };
    let off = model.object_offset();
    x[off] = bounded(&format!("{p}.x_m"), o.x_m, MAX_LENGTH_M)?;
    x[off + 1] = bounded(&format!("{p}.y_m"), o.y_m, MAX_LENGTH_M)?;
    x[off + 2] = theta;
    let speeds = [
        ("x_dot_m_per_s", o.x_dot_m_per_s),
        ("y_dot_m_per_s", o.y_dot_m_per_s),
        ("theta_dot_rad_per_s", o.theta_dot_rad_per_s),
    ];
    for (k, (name, v)) in speeds.into_iter().enumerate() {
        if let Some(v) = v {
            xdot[off + k] = bounded(&format!("{p}.{name}"), v, MAX_SPEED)?;
        }
    }
    if sc.initial.placement == Some(Placement::Auto) {
        place_fingers(model, &mut x)
            .map_err(|e| ScenarioError::invalid("initial.placement", e.to_string()))?;
    }
    let mut state = State::at_rest(&x[..model.n_dof()]);
    state.xdot = xdot;
    Ok(state)
}
