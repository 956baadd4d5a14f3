//! The `"$schema"` key a scenario or sweep file may carry, so that editors validate and
//! complete it (`schemas/`, served at `/api/v1/schema/scenario.json` and `sweep.json`): any
//! string, read and forgotten.

use serde::de::{self, Deserialize, Deserializer, Visitor};

/// The `"$schema"` key of a scenario or sweep file: the URL or path of the file's JSON Schema,
/// for editors. Any string is accepted and none is kept: it is never written back, compared,
/// hashed or part of a run (every `EditorSchema` equals every other).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EditorSchema;

impl<'de> Deserialize<'de> for EditorSchema {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct AnyString;
        impl Visitor<'_> for AnyString {
            type Value = EditorSchema;
            fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str("a string (the URL or path of the file's JSON Schema)")
            }
            fn visit_str<E: de::Error>(self, _: &str) -> Result<EditorSchema, E> {
                Ok(EditorSchema)
            }
        }
        d.deserialize_str(AnyString)
    }
}

#[cfg(feature = "schema")]
impl schemars::JsonSchema for EditorSchema {
    fn inline_schema() -> bool {
        true
    }

    fn schema_name() -> std::borrow::Cow<'static, str> {
        "EditorSchema".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({ "type": "string" })
    }
}

#[cfg(test)]
mod tests {
    use crate::scenario::{Scenario, ScenarioError, Sweep, presets};

    /// `text` with `"$schema": schema` as its first key.
    fn with_schema(text: &str, schema: &str) -> String {
        let body = text.trim_start().strip_prefix('{').expect("an object");
        format!("{{\"$schema\": {schema},{body}")
    }

    #[test]
    fn a_scenario_may_name_its_schema_and_it_is_ignored() {
        let preset = presets::get("fig7_shaping_90").expect("preset");
        let text = with_schema(&preset.to_json_pretty(), "\"/api/v1/schema/scenario.json\"");
        let read = Scenario::from_json(&text).expect("accepted");
        assert_eq!(read, preset);
        assert!(
            !read.to_json_pretty().contains("$schema"),
            "never written back"
        );
        let read = Scenario::from_json(&with_schema(&preset.to_json_pretty(), "\"\""))
            .expect("any string");
        assert_eq!(read, preset);
    }

    #[test]
    fn a_schema_that_is_not_a_string_is_refused_at_its_key() {
        let preset = presets::get("fig4_tactile").expect("preset");
        for bad in ["1", "null", "{}", "[\"a\"]"] {
            let err = Scenario::from_json(&with_schema(&preset.to_json_pretty(), bad))
                .expect_err("refused");
            assert_eq!(err.field(), "$schema", "{err}");
            assert!(matches!(err, ScenarioError::Json { .. }), "{err}");
        }
    }

    #[test]
    fn a_sweep_may_name_its_schema_and_so_may_its_base() {
        let text = r#"{"$schema": "/api/v1/schema/sweep.json", "preset": "fig7_shaping_90",
            "parameters": [{"path": "controller.kv", "values": [0.006]}]}"#;
        let sweep = Sweep::from_json(text).expect("accepted");
        assert_eq!(sweep.preset.as_deref(), Some("fig7_shaping_90"));
        assert!(!sweep.to_json_pretty().contains("$schema"));
        let base = with_schema(
            &presets::get("fig7_shaping_90")
                .expect("preset")
                .to_json_pretty(),
            "\"scenario.schema.json\"",
        );
        let text = format!(
            r#"{{"$schema": "x", "base": {base}, "parameters": [{{"path": "duration_secs", "values": [1]}}]}}"#
        );
        Sweep::from_json(&text).expect("accepted inline");
        let err =
            Sweep::from_json(r#"{"$schema": 2, "preset": "fig7_shaping_90", "parameters": []}"#)
                .expect_err("refused");
        assert_eq!(err.field(), "$schema", "{err}");
    }
}
