//! The run's health events as text events on [`EVENTS`], each at its own located time.

use rerun::log::{Chunk, RowId};
use rerun::{RecordingStream, TextLog, TextLogLevel, TimeCell, TimePoint};
use sim_core::health::MAX_RECORDED_PER_KIND;

use super::{EVENTS, RerunError, TIMELINE, nanos};
use crate::outputs::summary::{EventEntry, Summary};

/// The text of a health event on [`EVENTS`], e.g. `finger_singular (finger 1) at t =
/// 0.121167610 s: recorded`, or `…: stopped the run` for the stop.
pub fn event_text(e: &EventEntry) -> String {
    let place = match (e.finger, e.corner) {
        (Some(k), Some(c)) => format!(" (finger {k}, corner {c})"),
        (Some(k), None) => format!(" (finger {k})"),
        (None, Some(c)) => format!(" (corner {c})"),
        (None, None) => String::new(),
    };
    let outcome = if e.action == "stop" {
        "stopped the run"
    } else {
        "recorded"
    };
    format!("{}{place} at t = {:.9} s: {outcome}", e.kind, e.time_secs)
}

/// The level of a health event's text: `ERROR` for the stop, `WARN` for a recorded event.
pub fn event_level(e: &EventEntry) -> &'static str {
    if e.action == "stop" {
        TextLogLevel::ERROR
    } else {
        TextLogLevel::WARN
    }
}

/// The text, at the end of the run, for `n` recorded events of `kind` beyond the kept ones.
pub fn suppressed_text(kind: &str, n: u64) -> String {
    format!(
        "{n} more {kind} recorded, not listed (at most {MAX_RECORDED_PER_KIND} of a kind are kept)"
    )
}

/// Logs the run's health events on [`EVENTS`] as one chunk of text events, each at its own time
/// (and, at the end of the run, a `WARN` per kind with recorded events beyond the kept ones).
/// Returns how many were logged.
pub(super) fn log_events(rec: &RecordingStream, summary: &Summary) -> Result<usize, RerunError> {
    let at =
        |t_secs: f64| TimePoint::from([(TIMELINE, TimeCell::from_duration_nanos(nanos(t_secs)))]);
    let mut rows: Vec<(TimePoint, TextLog)> = summary
        .events
        .iter()
        .map(|e| {
            (
                at(e.time_secs),
                TextLog::new(event_text(e)).with_level(event_level(e)),
            )
        })
        .collect();
    if summary.end_time_secs.is_finite() {
        for (kind, n) in &summary.events_suppressed {
            rows.push((
                at(summary.end_time_secs),
                TextLog::new(suppressed_text(kind, *n)).with_level(TextLogLevel::WARN),
            ));
        }
    }
    if rows.is_empty() {
        return Ok(0);
    }
    let n = rows.len();
    let chunk = rows
        .iter()
        .fold(Chunk::builder(EVENTS), |b, (time, log)| {
            b.with_archetype(RowId::new(), time.clone(), log)
        })
        .build()
        .map_err(RerunError::log)?;
    rec.send_chunk(chunk);
    Ok(n)
}
