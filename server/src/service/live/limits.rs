//! The limits of the live sessions: how many, how large a message, how long a run, how fast
//! the frames, how many samples wait for a client, how many runs start at once, when an idle
//! or unresponsive client is closed.

use std::time::Duration;

/// The start of a run, in simulated time, that [`LiveLimits::max_starting_sessions`] counts
/// (s).
pub const START_TRANSIENT_SECS: f64 = 0.3;

/// The longest a `start` waits for a place among the starting runs; then it starts anyway.
pub const MAX_START_WAIT: Duration = Duration::from_secs(10);

/// Limits of the live sessions.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveLimits {
    /// Most sessions at once; one more is refused with 503 and `Retry-After`. Default 64.
    pub max_sessions: usize,
    /// Largest client message (bytes); a larger one gets a `too_large` error, one over four
    /// times this closes the session with 1009. Default 1 MiB.
    pub max_message_bytes: usize,
    /// Longest simulated duration of a live run (s). Default 600.
    pub max_duration_secs: f64,
    /// Highest `rate_hz` (frames per wall-clock second). Default 60.
    pub max_frame_rate_hz: f64,
    /// Most sample rows a session keeps for its client: the session's history of its run, and
    /// the rows waiting in its outbox. A client that falls further behind is told how many it
    /// missed. Default 4096 (about 4 s of the presets' 1 kHz samples; 1.8 MB of the paper's
    /// hand's 55 columns).
    pub max_buffered_samples: usize,
    /// Most runs in their first [`START_TRANSIENT_SECS`] of simulated time at once: a run's
    /// start is its costliest part (the integrator's steps are smallest in the grasp's initial
    /// transient: 2.5 times the work of a settled simulated second in the presets), and
    /// hundreds of runs starting together would make every running session's frames late. A
    /// `start` beyond waits (its `started` comes later), at most [`MAX_START_WAIT`]. Default 32.
    pub max_starting_sessions: usize,
    /// A session with no client message and no running simulation for this long is closed
    /// (1000). Default 60 s.
    pub idle_timeout: Duration,
    /// Interval of the server's pings. A client that takes no message for twice this, or
    /// answers no ping for three times this, is closed (1008). Default 15 s.
    pub ping_interval: Duration,
}

impl Default for LiveLimits {
    fn default() -> Self {
        Self {
            max_sessions: 64,
            max_message_bytes: 1 << 20,
            max_duration_secs: 600.0,
            max_frame_rate_hz: 60.0,
            max_buffered_samples: 4096,
            max_starting_sessions: 32,
            idle_timeout: Duration::from_mins(1),
            ping_interval: Duration::from_secs(15),
        }
    }
}
