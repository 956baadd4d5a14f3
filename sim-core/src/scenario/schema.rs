//! The JSON Schemas (2020-12, schemars) of scenario and sweep files, each with its `$id`: the
//! path the service serves it at, which a served copy resolves to its own URL. One text for the
//! service's `/api/v1/schema/…`, the Python package and the committed `schemas/` files.

use serde_json::Value;

use super::{Scenario, Sweep};

/// Where the service serves the scenario file's schema: its `$id`.
pub const SCENARIO_SCHEMA_ID: &str = "/api/v1/schema/scenario.json";

/// Where the service serves the sweep file's schema: its `$id`.
pub const SWEEP_SCHEMA_ID: &str = "/api/v1/schema/sweep.json";

/// The JSON Schema of a scenario file, with `$id` [`SCENARIO_SCHEMA_ID`].
pub fn scenario_schema() -> Value {
    with_id(schemars::schema_for!(Scenario), SCENARIO_SCHEMA_ID)
}

/// The JSON Schema of a sweep file, with `$id` [`SWEEP_SCHEMA_ID`].
pub fn sweep_schema() -> Value {
    with_id(schemars::schema_for!(Sweep), SWEEP_SCHEMA_ID)
}

/// A schema as the text served and committed: pretty JSON (`serde_json`'s two-space form)
/// ending in a newline.
pub fn schema_text(schema: &Value) -> String {
    let mut text = serde_json::to_string_pretty(schema).unwrap_or_default();
    text.push('\n');
    text
}

/// `schema` with `$schema` (the dialect) and `$id` first, then the rest in schemars' order.
fn with_id(schema: schemars::Schema, id: &str) -> Value {
    match schema.to_value() {
        Value::Object(mut map) => {
            let mut out = serde_json::Map::new();
            if let Some(dialect) = map.shift_remove("$schema") {
                out.insert("$schema".into(), dialect);
            }
            out.insert("$id".into(), Value::String(id.to_owned()));
            map.shift_remove("$id");
            out.extend(map);
            Value::Object(out)
        }
        other => other,
    }
}
