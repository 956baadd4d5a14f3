//! A succeeded job's results: the summary, and the samples (or a sweep's table) streamed as CSV
//! or JSON, chunk by chunk from the store's typed rows (each row formatted by the one code path
//! of [`Row`]: its cells, as a CSV line or a JSON array).

use std::sync::Arc;

use axum::body::{Body, Bytes};
use axum::extract::{Path, State};
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use tokio::sync::mpsc;

use super::json_text;
use crate::service::error::{ApiError, ErrorBody};
use crate::service::state::AppState;
use crate::service::store::{JobStore, Row};

/// The summary: for a run, what `grasplab run --json` prints; for a sweep, one row per run.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/summary", tag = "results",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 200, description = "The summary", body = Object),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not succeeded (yet)", body = ErrorBody)))]
pub(super) async fn job_summary(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    Ok(json_text(state.jobs.summary(&id).await?))
}

/// Rows read from the store per chunk of a streamed download.
pub(super) const ROWS_PER_CHUNK: u32 = 500;

/// Streams a job's rows, formatted chunk by chunk on a blocking thread; memory stays bounded
/// by a few chunks whatever the size of the result.
pub(super) fn stream_rows(
    store: Arc<dyn JobStore>,
    id: String,
    format: fn(Row<'_>, bool) -> String,
    head: String,
    tail: &'static str,
) -> Body {
    let (tx, rx) = mpsc::channel::<Result<Bytes, std::io::Error>>(4);
    tokio::task::spawn_blocking(move || {
        if tx.blocking_send(Ok(Bytes::from(head))).is_err() {
            return;
        }
        let mut from = 0_u64;
        loop {
            let rows = match store.rows(&id, from, ROWS_PER_CHUNK) {
                Ok(rows) => rows,
                Err(e) => {
                    tracing::error!(job = %id, error = %e, "cannot read rows");
                    let _ = tx.blocking_send(Err(std::io::Error::other("storage failure")));
                    return;
                }
            };
            if rows.is_empty() {
                break;
            }
            let mut chunk = String::new();
            for (k, row) in rows.iter().enumerate() {
                chunk.push_str(&format(row, from == 0 && k == 0));
            }
            from += rows.len() as u64;
            if tx.blocking_send(Ok(Bytes::from(chunk))).is_err() {
                return;
            }
        }
        let _ = tx.blocking_send(Ok(Bytes::from_static(tail.as_bytes())));
    });
    Body::from_stream(futures_util::stream::unfold(rx, |mut rx| async move {
        rx.recv().await.map(|item| (item, rx))
    }))
}

/// The samples of a run (one row per sample, one column per observable, units in the header),
/// or the table of a sweep (one row per run), as CSV. Streamed.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/samples.csv", tag = "results",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 200, description = "CSV", content_type = "text/csv", body = String),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not succeeded (yet)", body = ErrorBody)))]
pub(super) async fn samples_csv(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    state.jobs.require_succeeded(&id).await?;
    let columns = result_columns(&state, &id).await?;
    let head = format!("{}\n", columns.join(","));
    let body = stream_rows(
        state.jobs.store(),
        id.clone(),
        |row, _| format!("{}\n", row.csv_line()),
        head,
        "",
    );
    Ok((
        [
            (
                header::CONTENT_TYPE,
                HeaderValue::from_static("text/csv; charset=utf-8"),
            ),
            (
                header::CONTENT_DISPOSITION,
                HeaderValue::from_str(&format!("attachment; filename=\"{id}.csv\""))
                    .unwrap_or_else(|_| HeaderValue::from_static("attachment")),
            ),
        ],
        body,
    )
        .into_response())
}

/// The column keys of a succeeded job's result table.
pub(super) async fn result_columns(state: &AppState, id: &str) -> Result<Vec<String>, ApiError> {
    let store = state.jobs.store();
    let key = id.to_owned();
    tokio::task::spawn_blocking(move || store.columns(&key))
        .await
        .map_err(ApiError::internal)??
        .ok_or_else(|| ApiError::not_found(format!("results of job {id}")))
}

/// A row as a line of the JSON array of rows (after a comma but for the first).
fn json_row(row: Row<'_>, first: bool) -> String {
    let sep = if first { "" } else { "," };
    format!("{sep}\n{}", row.json())
}

/// The same rows as `samples.csv`, as JSON: `{"columns": [...], "rows": [[...], ...]}`.
/// Streamed.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/samples.json", tag = "results",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 200, description = "`{\"columns\": [...], \"rows\": [[...]]}`", body = Object),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not succeeded (yet)", body = ErrorBody)))]
pub(super) async fn samples_json(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    state.jobs.require_succeeded(&id).await?;
    let columns = serde_json::Value::from(result_columns(&state, &id).await?);
    let head = format!("{{\"columns\":{columns},\"rows\":[");
    let body = stream_rows(state.jobs.store(), id, json_row, head, "\n]}\n");
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        body,
    )
        .into_response())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_rows_are_separated_by_commas() {
        assert_eq!(
            json_row(Row::Sample(&[1.5, f64::NAN]), true),
            "\n[1.5,null]"
        );
        assert_eq!(json_row(Row::Sample(&[2.0]), false), ",\n[2.0]");
    }
}
