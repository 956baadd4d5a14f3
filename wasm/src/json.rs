//! The JSON texts the bindings hand over: any document ([`to_text`]), the health events (`grasplab-outputs`' `EventEntry`,
//! the very code of the server's run summary and of the live `event` message) and the checks of
//! section III-A.

use grasplab_outputs::summary::{Check, EventEntry};
use sim_core::health::EventLog;
use sim_core::observe::EquilibriumReport;

/// Any serializable value as JSON text (`null` if it cannot be written, which sim-core's
/// documents never are: they hold no maps with non-string keys).
pub(crate) fn to_text(value: &impl serde::Serialize) -> String {
    serde_json::to_string(value).unwrap_or_else(|_| "null".to_owned())
}

/// The log's events in time order: `[{"kind", "finger", "corner", "time_secs", "action"}]`.
pub(crate) fn events(log: &EventLog) -> String {
    let events: Vec<EventEntry> = log.events().iter().map(EventEntry::of).collect();
    serde_json::to_string(&events).unwrap_or_else(|_| "[]".to_owned())
}

/// The counts of the events of a kind the log did not keep, `{kind: count}` (kinds with a
/// count only, by name, as in the run summary's `events_suppressed`).
pub(crate) fn events_suppressed(log: &EventLog) -> String {
    let (_, counts) = EventEntry::all_of(log);
    serde_json::to_string(&counts).unwrap_or_else(|_| "{}".to_owned())
}

/// The report's checks in sim-core's units (`N`, `rad`, `m`): `[{"statement", "unit",
/// "measured", "predicted", "difference", "tolerance", "settled_at_secs", "holds"}]`, the run
/// summary's `Check` (`grasplab-outputs`) in SI units.
pub(crate) fn checks(report: &EquilibriumReport) -> String {
    to_text(&Check::all_si(report))
}
