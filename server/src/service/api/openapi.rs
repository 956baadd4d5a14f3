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
/// feature), for a server with a token (`token_required`) or without one, and that lets anyone
/// start runs (`anonymous_runs`, `--anonymous-live`) or not.
pub fn openapi_doc(token_required: bool, anonymous_runs: bool) -> serde_json::Value {
    let mut doc = ApiDoc::openapi();
    #[cfg(feature = "rerun")]
    doc.merge(RerunApiDoc::openapi());
    contract::security(&mut doc, token_required, anonymous_runs);
    contract::websockets(&mut doc);
    contract::to_json(&doc)
}

/// `/openapi.json` of a server that lets anyone start runs (`anonymous_runs`) or not.
pub(super) async fn openapi(State(state): State<AppState>, anonymous_runs: bool) -> Response {
    let doc = openapi_doc(state.token.is_some(), anonymous_runs);
    json_text(serde_json::to_string_pretty(&doc).unwrap_or_default())
}

#[cfg(test)]
mod tests {
    /// The document as a server with a token serves it at `/api/v1/openapi.json` (without the
    /// `rerun` feature's route).
    #[cfg(not(feature = "rerun"))]
    #[test]
    fn the_openapi_document_is_pinned() {
        insta::assert_json_snapshot!("openapi", super::openapi_doc(true, false));
    }

    /// Without a token no operation asks for one; with one, runs need it unless anyone may
    /// start them.
    #[test]
    fn a_server_without_a_token_asks_for_none() {
        let doc = super::openapi_doc(false, true).to_string();
        assert!(!doc.contains(r#""security""#), "{doc}");
        let security = |anonymous: bool| {
            super::openapi_doc(true, anonymous)["paths"]["/api/v1/equilibrium"]["post"]["security"]
                .clone()
        };
        assert_eq!(security(false), serde_json::json!([{ "bearer": [] }]));
        assert_eq!(security(true), serde_json::json!([{}, { "bearer": [] }]));
    }
}
