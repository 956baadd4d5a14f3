//! The control law of a scenario: the γs schedule and the three controllers.

use crate::control::{
    ControlLaw, EstimatorController, GammaSchedule, ShapingController, TactileController,
    TactileSensor,
};
use crate::math::deg_to_rad;

use super::{
    MAX_ANGLE_DEG, MAX_DURATION_SECS, MAX_GAIN, MAX_RATE_HZ, bounded, non_negative, per_finger,
    positive,
};
use crate::scenario::{ControllerConfig, GammaConfig, ScenarioError};

pub(super) fn build_gamma(
    shaping: &crate::scenario::ShapingConfig,
) -> Result<GammaSchedule, ScenarioError> {
    const P: &str = "controller";
    let angle = |name: &str, v: f64| bounded(&format!("{P}.gamma_s.{name}"), v, MAX_ANGLE_DEG);
    let time =
        |name: &str, v: f64| non_negative(&format!("{P}.gamma_s.{name}"), v, MAX_DURATION_SECS);
    match (shaping.gamma_s_deg, &shaping.gamma_s) {
        (Some(_), Some(_)) => Err(ScenarioError::invalid(
            format!("{P}.gamma_s"),
            "gamma_s_deg is given too; give exactly one of gamma_s_deg (a constant) and \
             gamma_s (a schedule)",
        )),
        (None, None) => Err(ScenarioError::invalid(
            format!("{P}.gamma_s_deg"),
            "missing: give gamma_s_deg (a constant, deg) or gamma_s (a schedule)",
        )),
        (Some(g), None) => Ok(GammaSchedule::Constant {
            value_rad: deg_to_rad(bounded(&format!("{P}.gamma_s_deg"), g, MAX_ANGLE_DEG)?),
        }),
        (None, Some(GammaConfig::Constant(c))) => Ok(GammaSchedule::Constant {
            value_rad: deg_to_rad(angle("value_deg", c.value_deg)?),
        }),
        (None, Some(GammaConfig::Step(s))) => Ok(GammaSchedule::Step {
            initial_rad: deg_to_rad(angle("initial_deg", s.initial_deg)?),
            final_rad: deg_to_rad(angle("final_deg", s.final_deg)?),
            at_secs: time("at_secs", s.at_secs)?,
        }),
        (None, Some(GammaConfig::LinearRamp(r) | GammaConfig::SmoothRamp(r))) => {
            let initial_rad = deg_to_rad(angle("initial_deg", r.initial_deg)?);
            let final_rad = deg_to_rad(angle("final_deg", r.final_deg)?);
            let start_secs = time("start_secs", r.start_secs)?;
            let duration_secs = positive(
                &format!("{P}.gamma_s.duration_secs"),
                r.duration_secs,
                MAX_DURATION_SECS,
            )?;
            Ok(
                if matches!(shaping.gamma_s, Some(GammaConfig::LinearRamp(_))) {
                    GammaSchedule::LinearRamp {
                        initial_rad,
                        final_rad,
                        start_secs,
                        duration_secs,
                    }
                } else {
                    GammaSchedule::SmoothRamp {
                        initial_rad,
                        final_rad,
                        start_secs,
                        duration_secs,
                    }
                },
            )
        }
    }
}

pub(super) fn build_law(c: &ControllerConfig) -> Result<ControlLaw, ScenarioError> {
    let f_d = |v: f64| positive("controller.f_d_n", v, MAX_GAIN);
    Ok(match c {
        ControllerConfig::Shaping(s) => ControlLaw::Shaping(ShapingController {
            kv: per_finger("controller.kv", s.kv, MAX_GAIN)?,
            f_d_n: f_d(s.f_d_n)?,
            gamma_s: build_gamma(s)?,
        }),
        ControllerConfig::Tactile(t) => {
            let p = "controller.sensor";
            let e = &t.sensor;
            ControlLaw::Tactile(TactileController {
                kv: per_finger("controller.kv", t.kv, MAX_GAIN)?,
                f_d_n: f_d(t.f_d_n)?,
                sensor: TactileSensor {
                    angle_error_rad: [
                        deg_to_rad(bounded(
                            &format!("{p}.angle_error_deg[0]"),
                            e.angle_error_deg[0],
                            180.0,
                        )?),
                        deg_to_rad(bounded(
                            &format!("{p}.angle_error_deg[1]"),
                            e.angle_error_deg[1],
                            180.0,
                        )?),
                    ],
                    noise_std_rad: deg_to_rad(non_negative(
                        &format!("{p}.noise_std_deg"),
                        e.noise_std_deg,
                        180.0,
                    )?),
                    noise_rate_hz: positive(
                        &format!("{p}.noise_rate_hz"),
                        e.noise_rate_hz,
                        MAX_RATE_HZ,
                    )?,
                    seed: e.seed,
                },
            })
        }
        ControllerConfig::Estimator(s) => ControlLaw::Estimator(EstimatorController {
            kv: per_finger("controller.kv", s.kv, MAX_GAIN)?,
            f_d_n: f_d(s.f_d_n)?,
            gain: per_finger("controller.gain", s.gain, MAX_GAIN)?,
        }),
    })
}
