//! Request bodies: the body of `POST /jobs` and `POST /equilibrium` (a scenario, a preset or a
//! sweep), read within the size limit and parsed with the field path of a refusal.

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::http::StatusCode;
use sim_core::scenario::{ControllerConfig, Scenario, Sweep, presets};
use utoipa::openapi::schema::{AdditionalProperties, AllOfBuilder, OneOfBuilder, Schema, Type};
use utoipa::openapi::{ObjectBuilder, Ref, RefOr};
use utoipa::{PartialSchema, ToSchema};

use crate::service::error::ApiError;
use crate::service::jobs::JobInput;

/// The body of `POST /jobs`: exactly one of `{"scenario": …}`, `{"preset": "…"}` and
/// `{"sweep": …}` (a `oneOf` of three one-key objects; the scenario and the sweep are the
/// schemars schemas of sim-core's types, `#/components/schemas/Scenario` and `…/Sweep`).
pub struct JobRequest;

/// The body of `POST /equilibrium`: `{"scenario": …}` or `{"preset": "…"}` (no sweep), with
/// the shaping controller.
pub struct EquilibriumRequest;

/// `{key: schema}` with nothing else.
fn only(key: &str, schema: impl Into<RefOr<Schema>>) -> Schema {
    ObjectBuilder::new()
        .property(key, schema)
        .required(key)
        .additional_properties(Some(AdditionalProperties::<Schema>::FreeForm(false)))
        .into()
}

/// `{"preset": name}`, a name of the presets that `keep` keeps.
fn preset(keep: impl Fn(&Scenario) -> bool) -> Schema {
    let names = presets::names()
        .iter()
        .copied()
        .filter(|n| presets::get(n).is_some_and(|s| keep(&s)));
    only(
        "preset",
        ObjectBuilder::new()
            .schema_type(Type::String)
            .description(Some("A preset's name (see GET /api/v1/presets)"))
            .enum_values(Some(names)),
    )
}

fn is_shaping(s: &Scenario) -> bool {
    matches!(s.controller, ControllerConfig::Shaping(_))
}

impl PartialSchema for JobRequest {
    fn schema() -> RefOr<Schema> {
        OneOfBuilder::new()
            .item(only("scenario", Ref::from_schema_name("Scenario")))
            .item(preset(|_| true))
            .item(only("sweep", Ref::from_schema_name("Sweep")))
            .into()
    }
}

impl ToSchema for JobRequest {}

impl PartialSchema for EquilibriumRequest {
    fn schema() -> RefOr<Schema> {
        // A scenario with the shaping controller: `controller.law` is `shaping`.
        let law = ObjectBuilder::new().property(
            "controller",
            ObjectBuilder::new().property(
                "law",
                ObjectBuilder::new()
                    .schema_type(Type::String)
                    .enum_values(Some(["shaping"])),
            ),
        );
        let shaping = AllOfBuilder::new()
            .item(Ref::from_schema_name("Scenario"))
            .item(law);
        OneOfBuilder::new()
            .item(only("scenario", shaping))
            .item(preset(is_shaping))
            .into()
    }
}

impl ToSchema for EquilibriumRequest {}

pub(super) fn body_bytes(
    body: Result<Bytes, BytesRejection>,
    limit: usize,
) -> Result<Bytes, ApiError> {
    body.map_err(|e| {
        if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::TooLarge { limit_bytes: limit }
        } else {
            ApiError::Malformed {
                message: e.body_text(),
            }
        }
    })
}

/// Parses the body of `POST /jobs`: `{"scenario": {...}}`, `{"preset": "name"}` or
/// `{"sweep": {...}}` — exactly one of them.
///
/// # Errors
/// 400 for a body that is not a JSON object with one of these keys; 422 (with the field path
/// inside the scenario or sweep) for one that does not validate; 404 for an unknown preset.
pub fn parse_job_input(body: &[u8]) -> Result<JobInput, ApiError> {
    parse_input(body, true)
}

/// Parses the body of `POST /equilibrium`: `{"scenario": {...}}` or `{"preset": "name"}`.
///
/// # Errors
/// As [`parse_job_input`]; 400 for a sweep, before it is parsed.
pub(super) fn parse_scenario_input(body: &[u8]) -> Result<Box<Scenario>, ApiError> {
    match parse_input(body, false)? {
        JobInput::Scenario(s) => Ok(s),
        JobInput::Sweep(_) => Err(no_sweep()),
    }
}

fn no_sweep() -> ApiError {
    ApiError::Malformed {
        message: "the body must have `scenario` or `preset` (a sweep has no single equilibrium)"
            .into(),
    }
}

/// [`parse_job_input`], with `{"sweep": …}` refused unless `sweeps`.
fn parse_input(body: &[u8], sweeps: bool) -> Result<JobInput, ApiError> {
    let value: serde_json::Value =
        serde_json::from_slice(body).map_err(|e| ApiError::Malformed {
            message: format!("the body is not JSON: {e}"),
        })?;
    let serde_json::Value::Object(map) = value else {
        return Err(ApiError::Malformed {
            message: "the body must be a JSON object with `scenario`, `preset` or `sweep`".into(),
        });
    };
    let keys: Vec<&str> = map.keys().map(String::as_str).collect();
    match keys.as_slice() {
        ["scenario"] => {
            let text = map["scenario"].to_string();
            let s =
                Scenario::from_json(&text).map_err(|e| ApiError::Invalid(e.under("scenario")))?;
            Ok(JobInput::Scenario(Box::new(s)))
        }
        ["preset"] => {
            let name = map["preset"]
                .as_str()
                .ok_or_else(|| ApiError::InvalidField {
                    field: "preset".into(),
                    reason: "must be a string (see GET /api/v1/presets)".into(),
                })?;
            let s =
                presets::get(name).ok_or_else(|| ApiError::not_found(format!("preset {name}")))?;
            Ok(JobInput::Scenario(Box::new(s)))
        }
        ["sweep"] if !sweeps => Err(no_sweep()),
        ["sweep"] => {
            let text = map["sweep"].to_string();
            let s = Sweep::from_json(&text).map_err(|e| ApiError::Invalid(e.under("sweep")))?;
            Ok(JobInput::Sweep(Box::new(s)))
        }
        _ => Err(ApiError::Malformed {
            message: format!(
                "the body must have exactly one of `scenario`, `preset` or `sweep`; it has {keys:?}"
            ),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_job_body_needs_exactly_one_of_scenario_preset_sweep() {
        assert!(matches!(
            parse_job_input(b"[1]"),
            Err(ApiError::Malformed { .. })
        ));
        assert!(matches!(
            parse_job_input(b"{\"preset\":\"fig7_shaping_90\",\"sweep\":{}}"),
            Err(ApiError::Malformed { .. })
        ));
        assert!(matches!(
            parse_job_input(b"{\"preset\":\"nope\"}"),
            Err(ApiError::NotFound { .. })
        ));
        assert!(matches!(
            parse_job_input(b"{\"preset\":\"fig7_shaping_90\"}"),
            Ok(JobInput::Scenario(_))
        ));
        assert!(matches!(
            parse_scenario_input(b"{\"sweep\":{}}"),
            Err(ApiError::Malformed { .. })
        ));
        assert!(parse_scenario_input(b"{\"preset\":\"fig7_shaping_90\"}").is_ok());
    }
}
