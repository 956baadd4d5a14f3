//! The OpenAPI 3.1 document of the API, generated from the handlers' annotations (utoipa) and
//! completed by [`contract`](super::contract) (security, WebSocket headers and messages, links,
//! the scenario and sweep schemas), with the recording route only in a build with the `rerun`
//! feature.

use axum::extract::State;
use axum::response::Response;
use utoipa::OpenApi;

#[cfg(feature = "rerun")]
use super::artifacts::RrdFile;
use super::artifacts::{FigureFile, FigureList};
use super::body::{EquilibriumRequest, JobRequest};
use super::catalog::PresetInfo;
use super::jobs::JobList;
use super::json_text;
use super::{artifacts, catalog, contract, equilibrium, events, jobs, results, sweep_plot};
use crate::service::error::ErrorBody;
use crate::service::jobs::{Job, JobEventMessage};
use crate::service::state::AppState;

/// The OpenAPI document.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "grasplab",
        description = "Simulation service for the sensorless two-finger grasp of `shared/paper.md`: batch jobs (runs and sweeps), results, figures, the equilibrium predictor, live sessions (the WebSocket `GET /api/v1/live`, docs/live-protocol.md). Every failure answers `ErrorBody`; a method a path does not have answers 405 with `Allow`; a request that takes longer than the server's request timeout answers 408.",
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
        equilibrium::equilibrium,
        crate::service::live::upgrade
    ),
    components(schemas(
        Job,
        ErrorBody,
        PresetInfo,
        JobList,
        JobRequest,
        EquilibriumRequest,
        FigureList,
        FigureFile,
        JobEventMessage
    ))
)]
pub struct ApiDoc;

/// The paths that only a build with the `rerun` feature has.
#[cfg(feature = "rerun")]
#[derive(OpenApi)]
#[openapi(paths(artifacts::get_recording), components(schemas(RrdFile)))]
pub(super) struct RerunApiDoc;

/// The OpenAPI document of this build (with the recording route when it has the `rerun`
/// feature), for a server with a token (`token_required`) or without one.
pub fn openapi_doc(token_required: bool) -> serde_json::Value {
    let mut doc = ApiDoc::openapi();
    #[cfg(feature = "rerun")]
    doc.merge(RerunApiDoc::openapi());
    contract::security(&mut doc, token_required);
    contract::websockets(&mut doc);
    contract::to_json(&doc)
}

pub(super) async fn openapi(State(state): State<AppState>) -> Response {
    let doc = openapi_doc(state.token.is_some());
    json_text(serde_json::to_string_pretty(&doc).unwrap_or_default())
}

#[cfg(test)]
mod tests {
    /// The document as a server with a token serves it at `/api/v1/openapi.json` (without the
    /// `rerun` feature's route).
    #[cfg(not(feature = "rerun"))]
    #[test]
    fn the_openapi_document_is_pinned() {
        insta::assert_json_snapshot!("openapi", super::openapi_doc(true));
    }

    /// Without a token no operation asks for one.
    #[test]
    fn a_server_without_a_token_asks_for_none() {
        let doc = super::openapi_doc(false).to_string();
        assert!(!doc.contains(r#""security""#), "{doc}");
        assert!(
            super::openapi_doc(true)
                .to_string()
                .contains(r#""security""#)
        );
    }
}
