//! A run's artifacts: its figures (SVG) and, with the `rerun` feature, its Rerun recording;
//! made on first request, then kept.

use std::collections::HashMap;

use axum::Json;
use axum::extract::{Path, State};
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::openapi::RefOr;
use utoipa::openapi::schema::{ObjectBuilder, Schema, Type};
use utoipa::{PartialSchema, ToSchema};

use crate::service::error::{ApiError, ErrorBody};
use crate::service::jobs::artifacts;
use crate::service::state::AppState;

/// The file name of a figure: `<name>.svg` for each name of [`artifacts::names`] (an `enum`
/// in the document, so that a client, Schemathesis included, can ask for a real one).
pub struct FigureFile;

impl PartialSchema for FigureFile {
    fn schema() -> RefOr<Schema> {
        ObjectBuilder::new()
            .schema_type(Type::String)
            .enum_values(Some(artifacts::names().map(|n| format!("{n}.svg"))))
            .into()
    }
}

impl ToSchema for FigureFile {}

/// The figures a run job offers.
#[derive(Serialize, utoipa::ToSchema)]
pub struct FigureList {
    /// `{name, href}` of each figure.
    pub(super) figures: Vec<HashMap<&'static str, String>>,
}

/// The figures of a run (the plots of `grasplab reproduce`).
#[utoipa::path(get, path = "/api/v1/jobs/{id}/figures", tag = "results",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 200, description = "Names and links", body = FigureList),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not a succeeded run", body = ErrorBody)))]
pub(super) async fn list_figures(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<FigureList>, ApiError> {
    succeeded_run(&state, &id, "figures").await?;
    Ok(Json(FigureList {
        figures: artifacts::names()
            .map(|n| {
                HashMap::from([
                    ("name", n.to_owned()),
                    ("href", format!("/api/v1/jobs/{id}/figures/{n}.svg")),
                ])
            })
            .collect(),
    }))
}

/// One figure of a run, as SVG (rendered on first request, then kept).
#[utoipa::path(get, path = "/api/v1/jobs/{id}/figures/{file}", tag = "results",
    params(("id" = String, Path, description = "Job id"),
           ("file" = FigureFile, Path, description = "`<name>.svg`, a name from `/figures`")),
    responses((status = 200, description = "SVG", content_type = "image/svg+xml", body = String),
              (status = 404, description = "No such job or figure", body = ErrorBody),
              (status = 409, description = "Not a succeeded run", body = ErrorBody),
              (status = 503, description = "Too many of these at once (`Retry-After`)", body = ErrorBody)))]
pub(super) async fn get_figure(
    State(state): State<AppState>,
    Path((id, file)): Path<(String, String)>,
) -> Result<Response, ApiError> {
    let name = file
        .strip_suffix(".svg")
        .filter(|n| artifacts::names().any(|known| known == *n))
        .ok_or_else(|| ApiError::not_found(format!("figure {file}")))?
        .to_owned();
    let job = succeeded_run(&state, &id, "figures").await?;
    let store = state.jobs.store();
    let svg = tokio::task::spawn_blocking(move || artifacts::figure(store.as_ref(), &job, &name))
        .await
        .map_err(ApiError::internal)??;
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("image/svg+xml"),
        )],
        svg,
    )
        .into_response())
}

/// A succeeded run job, for results only runs have (`what`: e.g. `figures`).
///
/// # Errors
/// 404 unknown; 409 not succeeded, or a sweep.
pub(super) async fn succeeded_run(
    state: &AppState,
    id: &str,
    what: &str,
) -> Result<crate::service::store::StoredJob, ApiError> {
    let job = state.jobs.require_succeeded(id).await?;
    if job.kind != crate::service::store::JobKind::Run {
        return Err(ApiError::Conflict(format!(
            "{what} exist for runs, not sweeps"
        )));
    }
    Ok(job)
}

/// The bytes of an `.rrd` file (Rerun 0.33).
#[cfg(feature = "rerun")]
#[derive(utoipa::ToSchema)]
#[schema(value_type = String, format = Binary)]
pub struct RrdFile(Vec<u8>);

#[cfg(feature = "rerun")]
impl IntoResponse for RrdFile {
    fn into_response(self) -> Response {
        (
            [(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/octet-stream"),
            )],
            self.0,
        )
            .into_response()
    }
}

/// A run's Rerun recording (`.rrd`, Rerun 0.33; see docs/rerun.md): the scene on a `sim_time`
/// timeline, every observable as scalars, a blueprint, the scenario and the equilibrium report.
/// Made on first request by re-running the job's scenario (runs are deterministic), at most
/// 20 000 samples and 2 000 scenes (longer runs are thinned), then kept.
#[cfg_attr(feature = "rerun", utoipa::path(get, path = "/api/v1/jobs/{id}/recording.rrd", tag = "results",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 200, description = "The recording", content_type = "application/octet-stream", body = RrdFile),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not a succeeded run", body = ErrorBody),
              (status = 503, description = "Too many of these at once (`Retry-After`)", body = ErrorBody))))]
pub(super) async fn get_recording(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    #[cfg(feature = "rerun")]
    {
        let job = succeeded_run(&state, &id, "recordings").await?;
        let store = state.jobs.store();
        let bytes = tokio::task::spawn_blocking(move || artifacts::recording(store.as_ref(), &job))
            .await
            .map_err(ApiError::internal)??;
        Ok(RrdFile(bytes).into_response())
    }
    #[cfg(not(feature = "rerun"))]
    {
        let _ = (state, id);
        Err(ApiError::NotImplemented(
            "Rerun recordings: this server was built without the `rerun` feature \
             (cargo build --release -p grasplab --features rerun)"
                .into(),
        ))
    }
}
