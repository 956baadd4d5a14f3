//! What the API describes of itself: the presets (the paper's simulated figures), the JSON
//! Schemas of scenario and sweep files, and the column table of every data output.

use std::collections::HashMap;

use axum::Json;
use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query};
use axum::response::Response;
use serde::Serialize;
use sim_core::columns::ColumnTable;
use sim_core::scenario::{presets, schema};

use crate::outputs::sweep_rows::hand_joints;

use super::json_text;
use crate::service::error::{ApiError, ErrorBody};

/// JSON Schema (2020-12) of a scenario file.
///
/// Its `$id` is this path; it is the committed `schemas/scenario.schema.json`, byte for byte.
#[utoipa::path(get, path = "/api/v1/schema/scenario.json", tag = "schemas",
    responses((status = 200, description = "JSON Schema of a scenario", body = Object)))]
pub(super) async fn scenario_schema() -> Response {
    json_text(schema::schema_text(&schema::scenario_schema()))
}

/// JSON Schema (2020-12) of a sweep file.
///
/// Its `$id` is this path; it is the committed `schemas/sweep.schema.json`, byte for byte.
#[utoipa::path(get, path = "/api/v1/schema/sweep.json", tag = "schemas",
    responses((status = 200, description = "JSON Schema of a sweep", body = Object)))]
pub(super) async fn sweep_schema() -> Response {
    json_text(schema::schema_text(&schema::sweep_schema()))
}

/// The column table (sim-core's `TableDocument`): every per-sample column's key, unit, label,
/// description and panel, the run-wide quantities, the plot panels and the paper's figures, for
/// the paper's hand or, with `?preset=NAME`, for that preset's hand.
#[utoipa::path(get, path = "/api/v1/schema/columns.json", tag = "schemas",
    params(("preset" = Option<String>, Query, description = "A preset whose hand to describe; default the paper's")),
    responses((status = 200, description = "The column table", body = Object),
              (status = 404, description = "No such preset", body = ErrorBody),
              (status = 422, description = "Unknown query parameter", body = ErrorBody)))]
pub(super) async fn columns_schema(
    query: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(q) = query.map_err(|e| ApiError::Malformed {
        message: e.body_text(),
    })?;
    if let Some(k) = q.keys().find(|k| k.as_str() != "preset") {
        return Err(ApiError::InvalidField {
            field: k.clone(),
            reason: "unknown query parameter (preset)".into(),
        });
    }
    let name = q.get("preset").map_or(PAPERS_HAND, String::as_str);
    let scenario =
        presets::get(name).ok_or_else(|| ApiError::not_found(format!("preset {name}")))?;
    let doc = ColumnTable::new(hand_joints(&scenario)).document();
    Ok(json_text(
        serde_json::to_string_pretty(&doc).map_err(ApiError::internal)?,
    ))
}

/// The preset whose hand `columns.json` describes by default: the paper's (Table I).
const PAPERS_HAND: &str = "fig7_shaping_90";

/// A built-in scenario.
#[derive(Serialize, utoipa::ToSchema)]
pub struct PresetInfo {
    /// Its name, e.g. `fig7_shaping_90`.
    pub(super) name: String,
    /// What it shows.
    pub(super) description: Option<String>,
    /// Where its scenario is.
    pub(super) href: String,
}

/// The built-in scenarios (the paper's simulated figures).
#[utoipa::path(get, path = "/api/v1/presets", tag = "presets",
    responses((status = 200, description = "The presets", body = [PresetInfo])))]
pub(super) async fn list_presets() -> Json<Vec<PresetInfo>> {
    Json(
        presets::names()
            .iter()
            .filter_map(|name| presets::get(name))
            .map(|s| PresetInfo {
                href: format!("/api/v1/presets/{}", s.name),
                name: s.name,
                description: s.description,
            })
            .collect(),
    )
}

/// One preset, as a scenario.
#[utoipa::path(get, path = "/api/v1/presets/{name}", tag = "presets",
    params(("name" = String, Path, description = "Preset name")),
    responses((status = 200, description = "The scenario", body = Object),
              (status = 404, description = "No such preset", body = ErrorBody)))]
pub(super) async fn get_preset(Path(name): Path<String>) -> Result<Response, ApiError> {
    let s = presets::get(&name).ok_or_else(|| ApiError::not_found(format!("preset {name}")))?;
    Ok(json_text(s.to_json_pretty()))
}
