//! Interim interface of the live WebSocket sessions (replaced by the full module).

use std::time::Duration;

/// Limits of live sessions.
#[derive(Clone, Debug)]
pub struct LiveLimits {
    /// Sessions at once.
    pub max_sessions: usize,
    /// Largest client message (bytes).
    pub max_message_bytes: usize,
    /// Longest simulated duration (s).
    pub max_duration_secs: f64,
    /// Highest frame rate (Hz).
    pub max_frame_rate_hz: f64,
    /// Idle timeout.
    pub idle_timeout: Duration,
    /// Ping interval.
    pub ping_interval: Duration,
}

impl Default for LiveLimits {
    fn default() -> Self {
        Self {
            max_sessions: 256,
            max_message_bytes: 256 << 10,
            max_duration_secs: 600.0,
            max_frame_rate_hz: 120.0,
            idle_timeout: Duration::from_secs(300),
            ping_interval: Duration::from_secs(20),
        }
    }
}

/// Live sessions.
#[derive(Clone)]
pub struct Live;

impl Live {
    /// New.
    pub fn new(_limits: LiveLimits, _shutdown: tokio::sync::watch::Receiver<bool>) -> Self {
        Self
    }
    /// Open sessions.
    pub fn active_sessions(&self) -> usize {
        0
    }
    /// Frames sent.
    pub fn frames_sent(&self) -> u64 {
        0
    }
    /// Frames dropped.
    pub fn frames_dropped(&self) -> u64 {
        0
    }
}

/// Routes.
pub fn routes<S: Clone + Send + Sync + 'static>(_live: Live) -> axum::Router<S> {
    axum::Router::new()
}
