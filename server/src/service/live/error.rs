//! `LiveError`: why a live session refused a message or an upgrade. Each variant carries what
//! the client needs to know; `From<LiveError> for ApiError` (in `service::error`) gives the
//! status and the `{"error": {code, message, field}}` body the session sends.

use sim_core::scenario::ScenarioError;

/// Why a live session refused a client's message, or the server refused a session.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// Text that is not a JSON object (no field to blame).
    #[error("{message}")]
    Malformed {
        /// What is wrong with it.
        message: String,
    },
    /// A field of a message that is unknown, missing or out of range.
    #[error("{field}: {reason}")]
    InvalidField {
        /// The field, e.g. `rate_hz` or `gamma_s_deg`.
        field: String,
        /// What it must be.
        reason: String,
    },
    /// A scenario that sim-core refused (its field path under `scenario.` for a `start`).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A message larger than the limit.
    #[error("a message is at most {limit_bytes} bytes")]
    TooLarge {
        /// The limit (bytes).
        limit_bytes: usize,
    },
    /// A command that needs a run before any `start`.
    #[error("no run to {command}: send start first")]
    NoRun {
        /// The command, e.g. `pause`.
        command: &'static str,
    },
    /// A command that needs a run that has not ended.
    #[error("the run has ended: reset or start")]
    Ended,
    /// `step` while the run is not paused.
    #[error("step works while paused: pause first")]
    NotPaused,
    /// The stepping task panicked; the run is dropped.
    #[error("stepping failed: {0}")]
    Stepping(#[source] tokio::task::JoinError),
    /// A session asked for while the server shuts down.
    #[error("the server is shutting down")]
    ShuttingDown {
        /// Seconds the client should wait.
        retry_after_secs: u32,
    },
    /// Every session slot is taken.
    #[error("the live-session pool ({max_sessions} sessions) is full")]
    PoolFull {
        /// The limit.
        max_sessions: usize,
        /// Seconds the client should wait.
        retry_after_secs: u32,
    },
}
