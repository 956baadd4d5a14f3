//! The comparison of the three controllers on one scenario (sim-core's
//! [`Scenario::comparison`]): the sweep file the page exports and the command line runs, and
//! its three scenarios, which the page runs side by side.

use sim_core::scenario::{COMPARED_LAWS, ComparisonConfig, Scenario};
use wasm_bindgen::prelude::*;

use crate::{Error, error};

fn parse(scenario_json: &str, config_json: &str) -> Result<(Scenario, ComparisonConfig), Error> {
    let scenario = Scenario::from_json(scenario_json).map_err(error)?;
    let config =
        ComparisonConfig::from_json(config_json).map_err(|e| error(e.under("comparison")))?;
    Ok((scenario, config))
}

/// The laws of a comparison, in the order of its runs: `["shaping", "tactile", "estimator"]`.
#[wasm_bindgen(js_name = comparedLaws)]
pub fn compared_laws() -> Vec<String> {
    COMPARED_LAWS.iter().map(|&l| l.to_owned()).collect()
}

/// The comparison of the three controllers on `scenario_json` with the options `config_json`
/// (`{"gamma_s_deg", "sensor_error_deg": [e1, e2], "estimator_gain"}`, each optional) as a
/// sweep file (pretty JSON): its runs 0, 1, 2 are the laws of [`compared_laws`];
/// `grasplab sweep FILE` runs it.
///
/// # Errors
/// The scenario's or the options' error (`comparison.gamma_s_deg: …`), field path first.
#[wasm_bindgen(js_name = comparisonSweep)]
pub fn comparison_sweep(scenario_json: &str, config_json: &str) -> Result<String, Error> {
    let (scenario, config) = parse(scenario_json, config_json)?;
    scenario.comparison_scenarios(&config).map_err(error)?;
    Ok(scenario.comparison(&config).to_json_pretty())
}

/// The three scenarios of [`comparison_sweep`] as JSON texts, in the order of
/// [`compared_laws`], each checked (it builds): what `new Sim(text)` reads.
///
/// # Errors
/// As [`comparison_sweep`].
#[wasm_bindgen(js_name = comparisonScenarios)]
pub fn comparison_scenarios(scenario_json: &str, config_json: &str) -> Result<Vec<String>, Error> {
    let (scenario, config) = parse(scenario_json, config_json)?;
    let set = scenario.comparison_scenarios(&config).map_err(error)?;
    Ok(set.iter().map(Scenario::to_json_pretty).collect())
}
