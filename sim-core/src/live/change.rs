//! Live changes of a running simulation's control parameters (γs, `f_d`, `k_v`, the tactile sensor's error); invariant: a change is validated in full before anything is installed (all or nothing).
//!
//! A [`ParameterChange`] names the parameters to change; every field is optional.
//! [`ParameterChange::apply_to`] checks it against the law in charge and returns the updated
//! law; [`LiveSimulation::apply`](super::LiveSimulation::apply) installs it with
//! [`Simulation::set_controller`](crate::simulation::Simulation::set_controller) at the current
//! time. A γs change follows Remark 1 of the paper: γs moves from its current value at the
//! current time to the new value over `gamma_s_ramp_secs` (default
//! [`DEFAULT_GAMMA_RAMP_SECS`]; `0` is a step), along a smooth (cosine, zero rate at both ends)
//! or a linear ramp, so that `γ̇s` stays bounded and is zero once the new shaping is reached.

use serde::{Deserialize, Serialize};

use crate::control::{ControlLaw, GammaSchedule};
use crate::math::{deg_to_rad, rad_to_deg};
use crate::scenario::{MAX_ANGLE_DEG, MAX_DURATION_SECS, MAX_GAIN, PerFinger};

/// Ramp time of a γs change when none is given (s).
pub const DEFAULT_GAMMA_RAMP_SECS: f64 = 0.5;

/// Largest tactile angle error accepted (deg).
const MAX_SENSOR_ERROR_DEG: f64 = 180.0;

/// The shape of a γs ramp.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RampProfile {
    /// Cosine ramp ([`GammaSchedule::SmoothRamp`]): zero rate at both ends.
    Smooth,
    /// Constant rate ([`GammaSchedule::LinearRamp`]).
    Linear,
}

/// A change of the control parameters of a running simulation; `None` leaves a parameter as
/// it is. JSON: `{"gamma_s_deg": 45, "gamma_s_ramp_secs": 0.5, "f_d_n": 3, "kv": 0.006,
/// "sensor_error_deg": [1, -1]}` (any subset, at least one parameter).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterChange {
    /// New finger shaping γs (deg); shaping law only. Not together with `gamma_s_rad`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_s_deg: Option<f64>,
    /// New finger shaping γs (rad); shaping law only. Not together with `gamma_s_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_s_rad: Option<f64>,
    /// Time over which γs moves to its new value (s), >= 0 (0 = a step). Default
    /// [`DEFAULT_GAMMA_RAMP_SECS`]. Only with a new γs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_s_ramp_secs: Option<f64>,
    /// The ramp's profile. Default: linear if the law's current schedule is a linear ramp,
    /// smooth otherwise. Only with a new γs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_s_profile: Option<RampProfile>,
    /// New desired grasping force `f_d` (N), > 0; every law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_d_n: Option<f64>,
    /// New joint damping `k_vi` (N·m·s/rad), > 0: one number or `[k1, k2]`; every law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kv: Option<PerFinger>,
    /// New fixed error of the tactile sensor per finger (deg), within ±180; tactile law only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_error_deg: Option<[f64; 2]>,
}

/// Why a change was refused: the field and the reason, shown as `field: reason`
/// (e.g. `gamma_s_deg: must be finite, got NaN`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct ParameterError {
    /// The offending field, e.g. `gamma_s_deg` or `kv[1]`; `.` for the change as a whole.
    pub field: String,
    /// What it must satisfy and what was given.
    pub reason: String,
}

impl ParameterError {
    pub(super) fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Checks that `v` is finite and within `[low, high]` (`low` excluded when `open`).
fn check(field: &str, v: f64, low: f64, open: bool, high: f64) -> Result<f64, ParameterError> {
    let reason = if !v.is_finite() {
        "must be finite".to_owned()
    } else if open && v <= low {
        format!("must be > {low}")
    } else if v < low {
        format!("must be >= {low}")
    } else if v > high {
        format!("must be <= {high:e}")
    } else {
        return Ok(v);
    };
    Err(ParameterError::new(field, format!("{reason}, got {v}")))
}

/// The name of a law in messages and JSON.
pub fn law_name(law: &ControlLaw) -> &'static str {
    match law {
        ControlLaw::Shaping(_) => "shaping",
        ControlLaw::Tactile(_) => "tactile",
        ControlLaw::Estimator(_) => "estimator",
    }
}

impl ParameterChange {
    /// Parses a change from JSON text (an object of the fields above).
    ///
    /// # Errors
    /// [`ParameterError`] naming the field of a syntax error, a wrong type or an unknown field.
    pub fn from_json(text: &str) -> Result<Self, ParameterError> {
        crate::json::parse_with_path(text).map_err(|e| {
            // An unknown field is reported at its parent; name the field itself.
            let field = e.unknown_field().unwrap_or(e.path);
            ParameterError::new(field, e.message)
        })
    }

    /// Whether the change names no parameter.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

    /// The new γs (rad), if one is given: checks the deg/rad exclusivity and the range.
    fn gamma_target_rad(&self) -> Result<Option<f64>, ParameterError> {
        match (self.gamma_s_deg, self.gamma_s_rad) {
            (Some(_), Some(_)) => Err(ParameterError::new(
                "gamma_s_rad",
                "give gamma_s_deg or gamma_s_rad, not both",
            )),
            (Some(deg), None) => Ok(Some(deg_to_rad(check(
                "gamma_s_deg",
                deg,
                -MAX_ANGLE_DEG,
                false,
                MAX_ANGLE_DEG,
            )?))),
            (None, Some(rad)) => {
                let max = deg_to_rad(MAX_ANGLE_DEG);
                Ok(Some(check("gamma_s_rad", rad, -max, false, max)?))
            }
            (None, None) => Ok(None),
        }
    }

    /// The law after this change at time `t_secs`: validates every field against `law` and
    /// builds the updated law, leaving `law` as it is.
    ///
    /// # Errors
    /// [`ParameterError`] naming the first offending field: a non-finite or out-of-range
    /// value, a parameter the law does not have (γs for the tactile law), a ramp option
    /// without a new γs, or a change that names nothing.
    pub fn apply_to(&self, law: &ControlLaw, t_secs: f64) -> Result<ControlLaw, ParameterError> {
        if self.is_empty() {
            return Err(ParameterError::new(
                ".",
                "names no parameter (gamma_s_deg, gamma_s_rad, f_d_n, kv, sensor_error_deg)",
            ));
        }
        let gamma = self.gamma_target_rad()?;
        let ramp_secs = match self.gamma_s_ramp_secs {
            Some(r) => Some(check(
                "gamma_s_ramp_secs",
                r,
                0.0,
                false,
                MAX_DURATION_SECS,
            )?),
            None => None,
        };
        if gamma.is_none() {
            if ramp_secs.is_some() {
                return Err(ParameterError::new(
                    "gamma_s_ramp_secs",
                    "only with a new γs (gamma_s_deg or gamma_s_rad)",
                ));
            }
            if self.gamma_s_profile.is_some() {
                return Err(ParameterError::new(
                    "gamma_s_profile",
                    "only with a new γs (gamma_s_deg or gamma_s_rad)",
                ));
            }
        }
        let f_d = self
            .f_d_n
            .map(|v| check("f_d_n", v, 0.0, true, MAX_GAIN))
            .transpose()?;
        let kv = match self.kv {
            None => None,
            Some(k) => {
                let field = |i: usize| match k {
                    PerFinger::Both(_) => "kv".to_owned(),
                    PerFinger::Each(_) => format!("kv[{i}]"),
                };
                let v = k.values();
                Some([
                    check(&field(0), v[0], 0.0, true, MAX_GAIN)?,
                    check(&field(1), v[1], 0.0, true, MAX_GAIN)?,
                ])
            }
        };
        let sensor = match self.sensor_error_deg {
            None => None,
            Some(e) => {
                let m = MAX_SENSOR_ERROR_DEG;
                Some([
                    deg_to_rad(check("sensor_error_deg[0]", e[0], -m, false, m)?),
                    deg_to_rad(check("sensor_error_deg[1]", e[1], -m, false, m)?),
                ])
            }
        };
        let lacks = |field: &str, what: &str| {
            ParameterError::new(field, format!("the {} law has no {what}", law_name(law)))
        };
        let mut out = *law;
        match &mut out {
            ControlLaw::Shaping(c) => {
                if sensor.is_some() {
                    return Err(lacks("sensor_error_deg", "tactile sensor"));
                }
                if let Some(target) = gamma {
                    c.gamma_s = ramp(
                        &c.gamma_s,
                        t_secs,
                        target,
                        ramp_secs.unwrap_or(DEFAULT_GAMMA_RAMP_SECS),
                        self.gamma_s_profile,
                    );
                }
                if let Some(k) = kv {
                    c.kv = k;
                }
                if let Some(f) = f_d {
                    c.f_d_n = f;
                }
            }
            ControlLaw::Tactile(c) => {
                if gamma.is_some() {
                    return Err(lacks(self.gamma_field(), "finger shaping γs"));
                }
                if let Some(e) = sensor {
                    c.sensor.angle_error_rad = e;
                }
                if let Some(k) = kv {
                    c.kv = k;
                }
                if let Some(f) = f_d {
                    c.f_d_n = f;
                }
            }
            ControlLaw::Estimator(c) => {
                if gamma.is_some() {
                    return Err(lacks(self.gamma_field(), "finger shaping γs"));
                }
                if sensor.is_some() {
                    return Err(lacks("sensor_error_deg", "tactile sensor"));
                }
                if let Some(k) = kv {
                    c.kv = k;
                }
                if let Some(f) = f_d {
                    c.f_d_n = f;
                }
            }
        }
        Ok(out)
    }

    fn gamma_field(&self) -> &'static str {
        if self.gamma_s_rad.is_some() {
            "gamma_s_rad"
        } else {
            "gamma_s_deg"
        }
    }
}

/// The schedule that moves γs from its value under `current` at `t_secs` to `target_rad`
/// over `ramp_secs` (a step when 0), per Remark 1.
pub fn ramp(
    current: &GammaSchedule,
    t_secs: f64,
    target_rad: f64,
    ramp_secs: f64,
    profile: Option<RampProfile>,
) -> GammaSchedule {
    let (initial_rad, _) = current.at(t_secs);
    if ramp_secs <= 0.0 {
        return GammaSchedule::Step {
            initial_rad,
            final_rad: target_rad,
            at_secs: t_secs,
        };
    }
    let profile = profile.unwrap_or(match current {
        GammaSchedule::LinearRamp { .. } => RampProfile::Linear,
        _ => RampProfile::Smooth,
    });
    match profile {
        RampProfile::Smooth => GammaSchedule::SmoothRamp {
            initial_rad,
            final_rad: target_rad,
            start_secs: t_secs,
            duration_secs: ramp_secs,
        },
        RampProfile::Linear => GammaSchedule::LinearRamp {
            initial_rad,
            final_rad: target_rad,
            start_secs: t_secs,
            duration_secs: ramp_secs,
        },
    }
}

/// The parameters of a law at one time, for acknowledgements and displays (degrees at this
/// edge, as in scenario files).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LawParameters {
    /// `shaping`, `tactile` or `estimator`.
    pub law: &'static str,
    /// `f_d` (N).
    pub f_d_n: f64,
    /// `k_vi` per finger (N·m·s/rad).
    pub kv: [f64; 2],
    /// γs now (deg); shaping law only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gamma_s_deg: Option<f64>,
    /// The value γs ends at (deg); shaping law only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gamma_s_target_deg: Option<f64>,
    /// When γs reaches its target (s), while it is still moving.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gamma_s_settles_at_secs: Option<f64>,
    /// The tactile sensor's fixed error per finger (deg); tactile law only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_error_deg: Option<[f64; 2]>,
}

impl LawParameters {
    /// The parameters of `law` at `t_secs`.
    pub fn of(law: &ControlLaw, t_secs: f64) -> Self {
        let (kv, f_d_n) = match law {
            ControlLaw::Shaping(c) => (c.kv, c.f_d_n),
            ControlLaw::Tactile(c) => (c.kv, c.f_d_n),
            ControlLaw::Estimator(c) => (c.kv, c.f_d_n),
        };
        let (gamma_now, gamma_target, settles) = match law {
            ControlLaw::Shaping(c) => (
                Some(rad_to_deg(c.gamma_s.at(t_secs).0)),
                Some(rad_to_deg(c.gamma_s.final_rad())),
                c.gamma_s.settles_at_secs().filter(|s| *s > t_secs),
            ),
            _ => (None, None, None),
        };
        Self {
            law: law_name(law),
            f_d_n,
            kv,
            gamma_s_deg: gamma_now,
            gamma_s_target_deg: gamma_target,
            gamma_s_settles_at_secs: settles,
            sensor_error_deg: match law {
                ControlLaw::Tactile(c) => Some(c.sensor.angle_error_rad.map(rad_to_deg)),
                _ => None,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_change_and_the_linear_profile_give_the_schedules_they_say() {
        let g = GammaSchedule::Constant { value_rad: 1.0 };
        assert_eq!(
            ramp(&g, 2.0, 0.5, 0.0, None),
            GammaSchedule::Step {
                initial_rad: 1.0,
                final_rad: 0.5,
                at_secs: 2.0
            }
        );
        let lin = ramp(&g, 2.0, 0.5, 1.0, Some(RampProfile::Linear));
        assert_eq!(lin.at(2.5).0, 0.75);
        // A linear schedule keeps its profile; a new ramp starts from the value now.
        let again = ramp(&lin, 2.5, 0.0, 1.0, None);
        assert!(matches!(again, GammaSchedule::LinearRamp { .. }));
        assert_eq!(again.at(2.5).0, 0.75);
    }

    #[test]
    fn changes_parse_from_json_with_the_field_named() {
        let c = ParameterChange::from_json(r#"{"gamma_s_deg": 45, "kv": [0.006, 0.007]}"#)
            .expect("parse");
        assert_eq!(c.gamma_s_deg, Some(45.0));
        assert_eq!(c.kv, Some(PerFinger::Each([0.006, 0.007])));
        let e = ParameterChange::from_json(r#"{"gamma_s_deg": "x"}"#).expect_err("type");
        assert_eq!(e.field, "gamma_s_deg");
        let e = ParameterChange::from_json(r#"{"gama_s_deg": 1}"#).expect_err("unknown");
        assert_eq!(e.field, "gama_s_deg");
        let e = ParameterChange::from_json(r#"{"gamma_s_deg": NaN}"#).expect_err("NaN");
        assert_eq!(e.field, "gamma_s_deg");
        let c = ParameterChange::from_json(r#"{"gamma_s_profile": "linear", "gamma_s_rad": 1}"#)
            .expect("profile");
        assert_eq!(c.gamma_s_profile, Some(RampProfile::Linear));
    }
}
