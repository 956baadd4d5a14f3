//! A succeeded sweep's picture: `GET /jobs/{id}/plot.svg` (and `.png`) `?x=…&y=…&value=…`, the
//! same figure as `grasplab sweep plot`, drawn from the job's stored rows (read as the JSON rows
//! of `samples.json` are) on a blocking thread.

use std::collections::HashMap;

use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};

use super::results::ROWS_PER_CHUNK;
use crate::outputs::sweep_plot::{self, PlotRequest, SweepTable, TableCell};
use crate::service::error::{ApiError, ErrorBody};
use crate::service::state::AppState;
use crate::service::store::{JobKind, JobStore};

/// The query of a plot: `x`, optional `y`, `value`.
struct PlotQuery {
    x: String,
    y: Option<String>,
    value: String,
}

fn parse_query(
    query: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<PlotQuery, ApiError> {
    let Query(mut q) = query.map_err(|e| ApiError::Malformed {
        message: e.body_text(),
    })?;
    if let Some(k) = q
        .keys()
        .find(|k| !["x", "y", "value"].contains(&k.as_str()))
    {
        return Err(ApiError::InvalidField {
            field: k.clone(),
            reason: "unknown query parameter (x, y, value)".into(),
        });
    }
    let mut required = |field: &str, what: &str| {
        q.remove(field)
            .filter(|v| !v.is_empty())
            .ok_or_else(|| ApiError::InvalidField {
                field: field.to_owned(),
                reason: format!("required: {what}"),
            })
    };
    let x = required("x", "the swept parameter on the x axis")?;
    let value = required("value", "the column whose final values are drawn")?;
    let y = q.remove("y").filter(|v| !v.is_empty());
    Ok(PlotQuery { x, y, value })
}

/// The sweep's table from the store: its columns, and every row as its JSON cells.
fn load_table(store: &dyn JobStore, id: &str) -> Result<SweepTable, ApiError> {
    let columns = store
        .columns(id)?
        .ok_or_else(|| ApiError::not_found(format!("results of job {id}")))?;
    let mut rows = Vec::new();
    let mut from = 0_u64;
    loop {
        let chunk = store.rows(id, from, ROWS_PER_CHUNK)?;
        if chunk.is_empty() {
            break;
        }
        for row in chunk.iter() {
            let cells = match row.json() {
                serde_json::Value::Array(cells) => cells.iter().map(TableCell::from_json).collect(),
                other => vec![TableCell::from_json(&other)],
            };
            rows.push(cells);
        }
        from += chunk.len() as u64;
    }
    Ok(SweepTable::new(columns, rows)?)
}

/// The figure as SVG or PNG.
async fn plot(
    state: AppState,
    id: String,
    query: Result<Query<HashMap<String, String>>, QueryRejection>,
    png: bool,
) -> Result<Response, ApiError> {
    let job = state.jobs.require_succeeded(&id).await?;
    if job.kind != JobKind::Sweep {
        return Err(ApiError::Conflict(
            "plots exist for sweeps, not runs (a run's figures are at /figures)".into(),
        ));
    }
    let q = parse_query(query)?;
    let store = state.jobs.store();
    let (body, content_type) = tokio::task::spawn_blocking(move || {
        let table = load_table(store.as_ref(), &id)?;
        let request = PlotRequest {
            x: &q.x,
            y: q.y.as_deref(),
            value: &q.value,
        };
        Ok::<_, ApiError>(if png {
            (sweep_plot::render(&table, &request)?.png, "image/png")
        } else {
            (
                sweep_plot::svg(&table, &request)?.into_bytes(),
                "image/svg+xml",
            )
        })
    })
    .await
    .map_err(ApiError::internal)??;
    Ok((
        [(header::CONTENT_TYPE, HeaderValue::from_static(content_type))],
        body,
    )
        .into_response())
}

/// A sweep's final values as a picture, as `grasplab sweep plot` draws it: over one swept
/// parameter a line (every run a marker, the line through the means of the finished runs at
/// each x), over two a heatmap (a cell's colour: the mean of its finished runs); the runs that
/// stopped early coloured by their stop reason. Numeric parameters give numeric axes, others
/// categorical ones (in first-appearance order); angles are shown in degrees.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/plot.svg", tag = "results",
    params(("id" = String, Path, description = "Job id"),
           ("x" = String, Query, description = "The swept parameter on x (its column, e.g. `controller.gamma_s_deg`)"),
           ("y" = Option<String>, Query, description = "A second swept parameter: a heatmap"),
           ("value" = String, Query, description = "The column drawn, e.g. `phi0_rad`")),
    responses((status = 200, description = "SVG", content_type = "image/svg+xml", body = String),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not a succeeded sweep", body = ErrorBody),
              (status = 422, description = "A column the sweep does not have (the field says which, the message lists those it has)", body = ErrorBody),
              (status = 503, description = "Too many of these at once (`Retry-After`)", body = ErrorBody)))]
pub(super) async fn plot_svg(
    State(state): State<AppState>,
    Path(id): Path<String>,
    query: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<Response, ApiError> {
    plot(state, id, query, false).await
}

/// The same picture as `plot.svg`, as PNG (1200 × 800).
#[utoipa::path(get, path = "/api/v1/jobs/{id}/plot.png", tag = "results",
    params(("id" = String, Path, description = "Job id"),
           ("x" = String, Query, description = "The swept parameter on x"),
           ("y" = Option<String>, Query, description = "A second swept parameter: a heatmap"),
           ("value" = String, Query, description = "The column drawn")),
    responses((status = 200, description = "PNG", content_type = "image/png", body = Vec<u8>),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not a succeeded sweep", body = ErrorBody),
              (status = 422, description = "A column the sweep does not have", body = ErrorBody),
              (status = 503, description = "Too many of these at once (`Retry-After`)", body = ErrorBody)))]
pub(super) async fn plot_png(
    State(state): State<AppState>,
    Path(id): Path<String>,
    query: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<Response, ApiError> {
    plot(state, id, query, true).await
}
