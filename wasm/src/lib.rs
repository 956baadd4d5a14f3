//! grasplab-wasm: wasm-bindgen bindings over sim-core for the browser playground. No logic of its own: a [`Sim`] holds a sim-core [`LiveSimulation`](sim_core::live::LiveSimulation) built from a scenario, a [`Geometry`] holds a scenario's model for drawing any state, and their readers copy sim-core's numbers into flat `Float64Array`s, one crossing per frame.
//!
//! The JS API (`wasm-bindgen --target web`; every method is documented on its Rust item):
//!
//! ```js
//! import init, { Sim, Geometry, presets, presetJson, columnNames, comparisonScenarios, comparisonSweep } from "./pkg/grasplab_wasm.js";
//! await init();
//! const sim = Sim.fromPreset("fig7_shaping_90");   // or new Sim(scenarioJsonText)
//! while (sim.status() === "running") sim.advance(1 / 60);
//! sim.state();          // Float64Array [t, x…, ẋ…]
//! sim.observables();    // Float64Array in the order of sim.columnNames()
//! sim.samplesSince(0);  // every kept sample, row after row
//! sim.scene(64);        // what to draw (layout on `Sim::scene`)
//! sim.set('{"gamma_s_deg": 45, "gamma_s_ramp_secs": 0.5}'); // live change (Remark 1)
//! sim.sceneAt(k, 64);   // what was drawn at kept sample k (timeline scrub)
//! JSON.parse(sim.events()); // health events: [{kind, finger, corner, time_secs, action}]
//! sim.equilibriumChecks(sim.observables()); // section III-A's statements, checked
//! sim.trajectoryHash(); // 16 hex digits, equal to the native hash of the same run
//! const g = new Geometry(scenarioJsonText);       // the model only (e.g. a server session's)
//! g.sceneOf(t, x, [f1, f2, λ1, λ2], 64);          // what to draw at any state x (as sim.sceneOf)
//! JSON.parse(importShape("cup.svg", bytes));       // a dropped file: {shape, convex, pockets, …}
//! JSON.parse(fitContour([x0, y0, x1, y1, …]));     // a drawn contour, the same report
//! comparisonScenarios(text, '{"gamma_s_deg": 90, "sensor_error_deg": [5, -5]}'); // the three laws' scenarios
//! comparisonSweep(text, "{}");                    // the same as a sweep file (grasplab sweep runs it)
//! ```
//!
//! Errors are thrown as JS `Error`s whose message is sim-core's, starting with the field path
//! (`controller.kv: must be > 0, got -1`). Nothing here panics on bad input.
//!
//! The Rust methods return plain values (`Vec<f64>` becomes a `Float64Array`, [`Error`] a JS
//! `Error`), so the native tests call the very same API.
//!
//! Modules: `sim` (the [`Sim`] class), `scene` (the flat scene layout and [`Geometry`]),
//! `shape` (the shape importer and the convex fit of a drawn contour: [`import_shape`], [`fit_contour`]),
//! `comparison` (the three controllers' scenarios of one scenario: [`comparison_sweep`],
//! [`comparison_scenarios`]), `json` (the JSON texts of events and checks).

mod comparison;
mod json;
mod scene;
mod shape;
mod sim;

pub use comparison::{compared_laws, comparison_scenarios, comparison_sweep};
pub use scene::Geometry;
pub use shape::{fit_contour, import_shape};
pub use sim::{DEFAULT_HISTORY_LIMIT, Sim};

use sim_core::columns::ColumnTable;
use sim_core::scenario::presets;
use wasm_bindgen::prelude::*;

/// An error for JS: thrown as an `Error` whose message is the text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error(pub String);

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<Error> for JsValue {
    fn from(e: Error) -> Self {
        JsError::new(&e.0).into()
    }
}

fn error(e: impl core::fmt::Display) -> Error {
    Error(e.to_string())
}

/// The names of the built-in scenarios (the paper's figures).
#[wasm_bindgen]
pub fn presets() -> Vec<String> {
    presets::names().iter().map(|&n| n.to_owned()).collect()
}

/// The preset `name` as scenario JSON (what `new Sim(text)` reads), e.g. to edit it.
///
/// # Errors
/// When there is no such preset.
#[wasm_bindgen(js_name = presetJson)]
pub fn preset_json(name: &str) -> Result<String, Error> {
    presets::get(name)
        .map(|s| s.to_json_pretty())
        .ok_or_else(|| unknown_preset(name))
}

/// The observables' column names for a hand with `joints1` and `joints2` joints per finger
/// (`t_s`, `q_1_1_rad`, …): the order of [`Sim::observables`] and [`Sim::samples_since`] rows,
/// the same as the server's samples CSV.
#[wasm_bindgen(js_name = columnNames)]
pub fn column_names_for(joints1: usize, joints2: usize) -> Vec<String> {
    sim_core::columns::column_names([joints1, joints2])
}

/// The column table for a hand with `joints1` and `joints2` joints per finger, as JSON (see
/// [`Sim::column_table`]).
#[wasm_bindgen(js_name = columnTable)]
pub fn column_table_for(joints1: usize, joints2: usize) -> String {
    json::to_text(&ColumnTable::new([joints1, joints2]).document())
}

fn unknown_preset(name: &str) -> Error {
    Error(format!(
        "preset: no preset called {name:?}; the presets are {}",
        presets::names().join(", ")
    ))
}
