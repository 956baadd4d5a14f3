//! The OpenAPI 3 document of the REST API, generated from the handlers' annotations (utoipa),
//! with the recording route only in a build with the `rerun` feature.

use axum::response::Response;
use utoipa::OpenApi;

use super::artifacts::FigureList;
#[cfg(feature = "rerun")]
use super::artifacts::RrdFile;
use super::body::JobRequest;
use super::catalog::PresetInfo;
use super::jobs::JobList;
use super::json_text;
use super::{artifacts, catalog, equilibrium, events, jobs, results, sweep_plot};
use crate::service::error::ErrorBody;
use crate::service::jobs::Job;

/// The OpenAPI document.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "grasplab",
        description = "Simulation service for the sensorless two-finger grasp of `shared/paper.md`: batch jobs (runs and sweeps), results, figures, the equilibrium predictor. Live sessions: the WebSocket `GET /api/v1/live` (see docs/live-protocol.md).",
    ),
    paths(
        catalog::list_presets,
        catalog::get_preset,
        catalog::scenario_schema,
        catalog::sweep_schema,
        catalog::columns_schema,
        jobs::submit_job,
        jobs::list_jobs,
        jobs::get_job,
        jobs::cancel_job,
        jobs::delete_job,
        results::job_summary,
        results::samples_csv,
        results::samples_json,
        artifacts::list_figures,
        artifacts::get_figure,
        sweep_plot::plot_svg,
        sweep_plot::plot_png,
        events::job_events,
        equilibrium::equilibrium
    ),
    components(schemas(Job, ErrorBody, PresetInfo, JobList, JobRequest, FigureList))
)]
pub struct ApiDoc;

/// The paths that only a build with the `rerun` feature has.
#[cfg(feature = "rerun")]
#[derive(OpenApi)]
#[openapi(paths(artifacts::get_recording), components(schemas(RrdFile)))]
pub(super) struct RerunApiDoc;

/// The OpenAPI document of this build (with the recording route when it has the `rerun`
/// feature).
pub fn openapi_doc() -> utoipa::openapi::OpenApi {
    #[cfg_attr(
        not(feature = "rerun"),
        expect(unused_mut, reason = "merged with the feature")
    )]
    let mut doc = ApiDoc::openapi();
    #[cfg(feature = "rerun")]
    doc.merge(RerunApiDoc::openapi());
    doc
}

pub(super) async fn openapi() -> Response {
    json_text(openapi_doc().to_pretty_json().unwrap_or_default())
}

#[cfg(test)]
mod tests {
    /// The document as served at `/api/v1/openapi.json` (without the `rerun` feature's route).
    #[cfg(not(feature = "rerun"))]
    #[test]
    fn the_openapi_document_is_pinned() {
        insta::assert_json_snapshot!("openapi", super::openapi_doc());
    }
}
