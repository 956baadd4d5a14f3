//! The committed JSON Schemas of scenario and sweep files (`schemas/`) are the generated ones,
//! byte for byte, each with `$id` the path the service serves it at and a `"$schema"` property
//! (a file may name its schema). Regenerate them with `cargo run -p sim-core --features schema
//! --example write_schemas`; the service serves the same text (`service/app.rs`' tests).

#![expect(
    clippy::expect_used,
    reason = "tests: a failed expectation is a failed test, with its message"
)]

#[expect(
    dead_code,
    reason = "this test uses only `repo()` of the shared helpers"
)]
mod common;

use serde_json::Value;
use sim_core::scenario::schema;

fn committed(name: &str) -> String {
    let path = common::repo().join("schemas").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn check(name: &str, generated: &Value, id: &str) {
    let text = committed(name);
    assert!(
        text == schema::schema_text(generated),
        "schemas/{name} differs from the generated schema: run `cargo run -p sim-core --features \
         schema --example write_schemas` and commit the result"
    );
    let value: Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(value["$id"], id, "{name}: $id is the served path");
    assert_eq!(
        value["$schema"], "https://json-schema.org/draft/2020-12/schema",
        "{name}: the dialect"
    );
    assert_eq!(
        value["properties"]["$schema"]["type"], "string",
        "{name}: a file may name its schema"
    );
}

#[test]
fn the_committed_scenario_schema_is_the_generated_one() {
    check(
        "scenario.schema.json",
        &schema::scenario_schema(),
        "/api/v1/schema/scenario.json",
    );
}

#[test]
fn the_committed_sweep_schema_is_the_generated_one() {
    check(
        "sweep.schema.json",
        &schema::sweep_schema(),
        "/api/v1/schema/sweep.json",
    );
}
