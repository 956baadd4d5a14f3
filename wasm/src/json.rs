//! The JSON texts the bindings hand over: the health events (the keys of the server's run
//! summary and of the live `event` message) and the checks of section III-A.

use sim_core::health::{EventKind, EventLog};
use sim_core::observe::EquilibriumReport;

/// The log's events in time order: `[{"kind", "finger", "corner", "time_secs", "action"}]`.
pub(crate) fn events(log: &EventLog) -> String {
    let events: Vec<serde_json::Value> = log
        .events()
        .iter()
        .map(|e| {
            serde_json::json!({
                "kind": e.event.key(),
                "finger": e.event.finger(),
                "corner": e.event.corner(),
                "time_secs": e.time_secs,
                "action": e.action.key(),
            })
        })
        .collect();
    serde_json::Value::from(events).to_string()
}

/// The counts of the events of a kind the log did not keep, `{kind: count}` (kinds with a
/// count only).
pub(crate) fn events_suppressed(log: &EventLog) -> String {
    let counts: serde_json::Map<String, serde_json::Value> = EventKind::ALL
        .into_iter()
        .zip(log.suppressed())
        .filter(|(_, n)| **n > 0)
        .map(|(kind, n)| (kind.key().to_owned(), (*n).into()))
        .collect();
    serde_json::Value::Object(counts).to_string()
}

/// The report's checks: `[{"statement", "unit", "measured", "predicted", "difference",
/// "tolerance", "holds"}]`.
pub(crate) fn checks(report: &EquilibriumReport) -> String {
    let checks: Vec<serde_json::Value> = report
        .checks
        .iter()
        .map(|c| {
            serde_json::json!({
                "statement": c.statement,
                "unit": c.unit,
                "measured": c.measured,
                "predicted": c.predicted,
                "difference": c.difference,
                "tolerance": c.tolerance,
                "holds": c.holds(),
            })
        })
        .collect();
    serde_json::Value::from(checks).to_string()
}
