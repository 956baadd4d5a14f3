//! The three controllers on one object: a scenario made into the sweep of its `controller` over
//! the proposed law, the tactile law \[24\] and the estimator law \[23\], the same hand, object,
//! initial state, integrator and sampling in all three. One code path for the playground's
//! side-by-side runs (through wasm) and the command line (`grasplab sweep` runs the file).
//!
//! ```json
//! { "gamma_s_deg": 90, "sensor_error_deg": [5, -5], "estimator_gain": 0.001 }
//! ```
//!
//! Every field is optional; what is not given is the scenario's own value when its law has
//! it, else the paper's (γs = 90° of Fig. 7, a perfect sensor, `γ_i` = 0.001). `kv` and
//! `f_d_n` are the scenario's for all three laws.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{
    ControllerConfig, EditorSchema, EstimatorConfig, PerFinger, Scenario, ScenarioError,
    SensorConfig, ShapingConfig, Sweep, SweepMode, SweepParameter, SweepPlan, TactileConfig, json,
};
use crate::paper;

/// The laws of a comparison, in the order of its runs (the `law` tags of scenario files).
pub const COMPARED_LAWS: [&str; 3] = ["shaping", "tactile", "estimator"];

/// γs of the proposed law (deg) when neither the comparison nor the scenario gives one:
/// Fig. 7's.
pub const DEFAULT_GAMMA_S_DEG: f64 = 90.0;

/// The sweep path a comparison varies.
pub const COMPARED_PATH: &str = "controller";

/// What the three runs of a comparison are given besides the scenario.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ComparisonConfig {
    /// Constant γs of the proposed law (deg). Optional: the scenario's γs (or schedule) when
    /// its law is the shaping law, else [`DEFAULT_GAMMA_S_DEG`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_s_deg: Option<f64>,
    /// The tactile sensor's fixed errors `[finger 1, finger 2]` (deg) of \[24\]. Optional: the
    /// scenario's sensor when its law is \[24\], else a perfect sensor; given, it replaces only
    /// the fixed errors of the scenario's sensor (its noise stays).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor_error_deg: Option<[f64; 2]>,
    /// The estimator gain `γ_i` of \[23\]: one number or `[γ1, γ2]`. Optional: the scenario's
    /// when its law is \[23\], else the paper's 0.001.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator_gain: Option<PerFinger>,
}

impl ComparisonConfig {
    /// Parses a comparison's options.
    ///
    /// # Errors
    /// [`ScenarioError::Json`] naming the field, for bad syntax, a wrong type or an unknown
    /// field.
    pub fn from_json(text: &str) -> Result<Self, ScenarioError> {
        json::parse(text)
    }

    /// The three controllers, in the order of [`COMPARED_LAWS`], with `base`'s gains.
    pub fn controllers(&self, base: &ControllerConfig) -> [ControllerConfig; 3] {
        let (kv, f_d_n) = match base {
            ControllerConfig::Shaping(c) => (c.kv, c.f_d_n),
            ControllerConfig::Tactile(c) => (c.kv, c.f_d_n),
            ControllerConfig::Estimator(c) => (c.kv, c.f_d_n),
        };
        let shaping = match (self.gamma_s_deg, base) {
            (None, ControllerConfig::Shaping(c)) => c.clone(),
            (gamma, _) => ShapingConfig {
                kv,
                f_d_n,
                gamma_s_deg: Some(gamma.unwrap_or(DEFAULT_GAMMA_S_DEG)),
                gamma_s: None,
            },
        };
        let mut sensor = match base {
            ControllerConfig::Tactile(c) => c.sensor.clone(),
            _ => SensorConfig::default(),
        };
        if let Some(e) = self.sensor_error_deg {
            sensor.angle_error_deg = e;
        }
        let gain = match (self.estimator_gain, base) {
            (Some(g), _) => g,
            (None, ControllerConfig::Estimator(c)) => c.gain,
            (None, _) => PerFinger::Both(paper::ESTIMATOR_GAIN),
        };
        [
            ControllerConfig::Shaping(shaping),
            ControllerConfig::Tactile(TactileConfig { kv, f_d_n, sensor }),
            ControllerConfig::Estimator(EstimatorConfig { kv, f_d_n, gain }),
        ]
    }
}

impl Scenario {
    /// The comparison of the three controllers on this scenario: a grid sweep of
    /// [`COMPARED_PATH`] over [`ComparisonConfig::controllers`], whose runs 0, 1, 2 are the
    /// laws of [`COMPARED_LAWS`] (see [`Sweep::plan`]; `grasplab sweep` runs the file).
    pub fn comparison(&self, config: &ComparisonConfig) -> Sweep {
        let values: Vec<Value> = config
            .controllers(&self.controller)
            .iter()
            .map(json::to_value)
            .collect();
        Sweep {
            schema: EditorSchema,
            base: Some(self.clone()),
            preset: None,
            parameters: vec![SweepParameter {
                path: COMPARED_PATH.to_owned(),
                values: Some(values),
                from: None,
                to: None,
                steps: None,
            }],
            mode: SweepMode::Grid,
        }
    }

    /// The three scenarios of [`Scenario::comparison`], checked (each builds), in the order of
    /// [`COMPARED_LAWS`]: the runs of its sweep plan.
    ///
    /// # Errors
    /// The first scenario's error that does not build, at its field path (a bad γs at
    /// `controller.gamma_s_deg`, with the run and the law in the message).
    pub fn comparison_scenarios(
        &self,
        config: &ComparisonConfig,
    ) -> Result<[Scenario; 3], ScenarioError> {
        let plan: SweepPlan = self.comparison(config).plan()?;
        let run = |i: usize| -> Result<Scenario, ScenarioError> {
            let scenario = plan.run(i)?.scenario;
            scenario.build()?;
            Ok(scenario)
        };
        Ok([run(0)?, run(1)?, run(2)?])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::presets;
    use serde_json::json;

    fn fig7() -> Scenario {
        presets::get("fig7_shaping_90").unwrap()
    }

    #[test]
    fn the_set_keeps_everything_but_the_controller_and_follows_compared_laws() {
        let base = fig7();
        let config = ComparisonConfig {
            gamma_s_deg: Some(45.0),
            sensor_error_deg: Some([5.0, -5.0]),
            estimator_gain: None,
        };
        let set = base.comparison_scenarios(&config).unwrap();
        for (s, law) in set.iter().zip(COMPARED_LAWS) {
            let v = json::to_value(s);
            assert_eq!(v["controller"]["law"], law);
            assert_eq!(v["controller"]["kv"], json!(0.006));
            assert_eq!(v["controller"]["f_d_n"], json!(4.0));
            let mut same = s.clone();
            same.controller = base.controller.clone();
            assert_eq!(same, base, "{law}: only the controller differs");
        }
        let v: Vec<Value> = set.iter().map(json::to_value).collect();
        assert_eq!(v[0]["controller"]["gamma_s_deg"], json!(45.0));
        assert_eq!(
            v[1]["controller"]["sensor"]["angle_error_deg"],
            json!([5.0, -5.0])
        );
        assert_eq!(v[2]["controller"]["gain"], json!(paper::ESTIMATOR_GAIN));
    }

    #[test]
    fn a_tactile_preset_gives_the_same_runs_as_the_paper_presets() {
        // From Fig. 14's scenario with nothing chosen: its own sensor, γs = 90°, γ_i = 0.001,
        // i.e. the controllers of fig7_shaping_90, fig14 itself and fig5_estimator.
        let base = presets::get("fig14_tactile_error_5deg").unwrap();
        let set = base
            .comparison_scenarios(&ComparisonConfig::default())
            .unwrap();
        let expected = [
            "fig7_shaping_90",
            "fig14_tactile_error_5deg",
            "fig5_estimator",
        ];
        for (s, name) in set.iter().zip(expected) {
            assert_eq!(
                s.controller,
                presets::get(name).unwrap().controller,
                "{name}"
            );
        }
    }

    #[test]
    fn a_shaping_schedule_is_kept_unless_a_gamma_is_chosen() {
        let mut base = fig7();
        let schedule: ControllerConfig = json::from_value(json!({"law": "shaping", "kv": 0.006,
            "f_d_n": 4, "gamma_s": {"type": "step", "initial_deg": 90, "final_deg": 45,
            "at_secs": 1}}))
        .unwrap();
        base.controller = schedule.clone();
        let kept = base
            .comparison_scenarios(&ComparisonConfig::default())
            .unwrap();
        assert_eq!(kept[0].controller, schedule);
        let chosen = ComparisonConfig {
            gamma_s_deg: Some(140.0),
            ..ComparisonConfig::default()
        };
        let v = json::to_value(&base.comparison_scenarios(&chosen).unwrap()[0]);
        assert_eq!(v["controller"]["gamma_s_deg"], json!(140.0));
        assert!(v["controller"].get("gamma_s").is_none());
    }

    #[test]
    fn the_sweep_file_round_trips_and_its_runs_are_the_set() {
        let base = fig7();
        let config = ComparisonConfig::from_json(r#"{"sensor_error_deg": [1, -1]}"#).unwrap();
        let sweep = base.comparison(&config);
        let text = sweep.to_json_pretty();
        // Read back, it writes the same text (whole numbers are written without a decimal
        // point, so the listed values come back as JSON integers: compare the texts).
        let again = Sweep::from_json(&text).unwrap();
        assert_eq!(again.to_json_pretty(), text);
        let plan = again.plan().unwrap();
        assert_eq!(plan.len(), 3);
        let set = base.comparison_scenarios(&config).unwrap();
        for (i, s) in set.iter().enumerate() {
            assert_eq!(&plan.run(i).unwrap().scenario, s, "run {i}");
        }
    }

    #[test]
    fn bad_options_are_refused_with_the_field() {
        let e = ComparisonConfig::from_json(r#"{"gamma": 3}"#).unwrap_err();
        assert!(
            e.field() == "gamma" || e.to_string().contains("gamma"),
            "{e}"
        );
        let e = ComparisonConfig::from_json(r#"{"sensor_error_deg": [1]}"#).unwrap_err();
        assert!(e.field().starts_with("sensor_error_deg"), "{e}");
        let config = ComparisonConfig {
            sensor_error_deg: Some([500.0, 0.0]),
            ..ComparisonConfig::default()
        };
        let e = fig7().comparison_scenarios(&config).unwrap_err();
        assert!(
            e.field().starts_with("controller.sensor.angle_error_deg"),
            "{e}"
        );
        let config = ComparisonConfig {
            estimator_gain: Some(PerFinger::Both(-1.0)),
            ..ComparisonConfig::default()
        };
        let e = fig7().comparison_scenarios(&config).unwrap_err();
        assert!(e.field().starts_with("controller.gain"), "{e}");
    }
}
