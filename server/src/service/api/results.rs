//! A succeeded job's results: the summary, and the samples (or a sweep's table) streamed as CSV
//! or JSON, chunk by chunk from the store.

use std::sync::Arc;

use axum::body::{Body, Bytes};
use axum::extract::{Path, State};
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use tokio::sync::mpsc;

use super::json_text;
use crate::service::error::{ApiError, ErrorBody};
use crate::service::state::AppState;
use crate::service::store::JobStore;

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
    format: fn(&str, bool) -> String,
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
            for (k, line) in rows.iter().enumerate() {
                chunk.push_str(&format(line, from == 0 && k == 0));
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
    let header = result_header(&state, &id).await?;
    let head = format!("{header}\n");
    let body = stream_rows(
        state.jobs.store(),
        id.clone(),
        |line, _| format!("{line}\n"),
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

pub(super) async fn result_header(state: &AppState, id: &str) -> Result<String, ApiError> {
    let store = state.jobs.store();
    let key = id.to_owned();
    tokio::task::spawn_blocking(move || store.header(&key))
        .await
        .map_err(ApiError::internal)??
        .ok_or_else(|| ApiError::not_found(format!("results of job {id}")))
}

/// Splits one CSV line (cells quoted with `"` may hold commas; `""` is a quote).
pub(super) fn csv_cells(line: &str) -> Vec<String> {
    let mut cells = Vec::new();
    let mut cell = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => cells.push(std::mem::take(&mut cell)),
            (c, _) => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

/// A CSV line as a JSON array: numbers as numbers, empty cells as null, other text as strings.
pub(super) fn json_row(line: &str, first: bool) -> String {
    let values: Vec<serde_json::Value> = csv_cells(line)
        .into_iter()
        .map(|c| {
            if c.is_empty() {
                serde_json::Value::Null
            } else if let Some(n) = c.parse::<f64>().ok().and_then(serde_json::Number::from_f64) {
                serde_json::Value::Number(n)
            } else {
                serde_json::Value::String(c)
            }
        })
        .collect();
    let sep = if first { "" } else { "," };
    format!("{sep}\n{}", serde_json::Value::Array(values))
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
    let header = result_header(&state, &id).await?;
    let columns = serde_json::Value::from(csv_cells(&header));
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
    fn csv_cells_respect_quotes_and_json_rows_type_their_cells() {
        assert_eq!(csv_cells("1,\"a, b\",,x"), vec!["1", "a, b", "", "x"]);
        assert_eq!(csv_cells("\"say \"\"hi\"\"\""), vec!["say \"hi\""]);
        assert_eq!(json_row("1.5,,finished", true), "\n[1.5,null,\"finished\"]");
        assert_eq!(json_row("2", false), ",\n[2.0]");
    }
}
