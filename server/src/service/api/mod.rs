//! The REST API under `/api/v1`: presets, schemas, jobs and their results (a sweep's plot too), the equilibrium
//! predictor, and the job events WebSocket; its OpenAPI 3 document is generated from these
//! handlers. Invariant: every failure leaves as an [`ApiError`] (one JSON shape, logged once).

mod artifacts;
mod auth;
mod body;
mod catalog;
mod contract;
mod equilibrium;
mod events;
mod jobs;
mod openapi;
mod results;
mod sweep_plot;
mod upgrade;

pub use auth::{WriteAccess, bearer_matches};
pub use body::parse_job_input;
pub use openapi::{ApiDoc, openapi_doc};
pub(crate) use upgrade::checked as checked_upgrade;

use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use axum::{Router, routing};

use crate::service::error::ApiError;
use crate::service::shed::{Costly, RunAccess, Shedding};
use crate::service::state::AppState;
use artifacts::{get_figure, get_recording, list_figures};
use catalog::{columns_schema, get_preset, list_presets, scenario_schema, sweep_schema};
use events::job_events;
use jobs::{cancel_job, delete_job, get_job, list_jobs, submit_job};
use openapi::openapi;
use results::{job_summary, samples_csv, samples_json};
use sweep_plot::{plot_png, plot_svg};

/// The API's routes, to be nested under `/api/v1`; the costly ones bounded by `shed`, the
/// equilibrium predictor behind `access`.
pub fn routes(shed: &Shedding, access: &RunAccess) -> Router<AppState> {
    use routing::{get, post};
    let render = |route: routing::MethodRouter<AppState>| shed.limit(Costly::Render, route);
    let anonymous_runs = access.token.is_none() || access.anonymous;
    Router::new()
        .route(
            "/openapi.json",
            get(move |state| openapi(state, anonymous_runs)),
        )
        .route("/schema/scenario.json", get(scenario_schema))
        .route("/schema/sweep.json", get(sweep_schema))
        .route("/schema/columns.json", get(columns_schema))
        .route("/presets", get(list_presets))
        .route("/presets/{name}", get(get_preset))
        .route("/jobs", get(list_jobs).post(submit_job))
        .route("/jobs/{id}", get(get_job).delete(delete_job))
        .route("/jobs/{id}/cancel", post(cancel_job))
        .route("/jobs/{id}/summary", get(job_summary))
        .route("/jobs/{id}/samples.csv", get(samples_csv))
        .route("/jobs/{id}/samples.json", get(samples_json))
        .route("/jobs/{id}/figures", get(list_figures))
        .route("/jobs/{id}/figures/{file}", render(get(get_figure)))
        .route("/jobs/{id}/recording.rrd", render(get(get_recording)))
        .route("/jobs/{id}/plot.svg", render(get(plot_svg)))
        .route("/jobs/{id}/plot.png", render(get(plot_png)))
        .route("/jobs/{id}/events", get(job_events))
        .route(
            "/equilibrium",
            access.guard(shed.limit(Costly::Equilibrium, post(equilibrium::equilibrium))),
        )
        .fallback(not_found)
}

async fn not_found() -> ApiError {
    ApiError::not_found("route")
}

/// The answer to a method a route does not have: 405 (axum adds the `Allow` header). Set on
/// the whole `/api/v1` router, live sessions included, once they are merged (`app`).
pub async fn method_not_allowed() -> ApiError {
    ApiError::MethodNotAllowed
}

pub(super) fn json_text(text: String) -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        text,
    )
        .into_response()
}
