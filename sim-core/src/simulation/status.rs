//! How a run ends ([`Status`]) and why it cannot start ([`SimError`]).

use crate::health::Event;
use crate::initial::InitialStateError;
use crate::integrate::OptionsError;

/// Why a simulation could not start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A run option is out of range.
    #[error("{field}: {reason}, got {value}")]
    Option {
        /// The option's name.
        field: &'static str,
        /// What it must satisfy.
        reason: &'static str,
        /// The value given.
        value: f64,
    },
    /// An integrator option is out of range.
    #[error("integrator.{0}")]
    Integrator(#[from] OptionsError),
    /// The initial state could not be made consistent.
    #[error(transparent)]
    InitialState(#[from] InitialStateError),
}

/// Where a run stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// Still going: `advance` can continue.
    Running,
    /// Reached its duration.
    Finished,
    /// Stopped early, by an event whose action is [`Action::Stop`](crate::health::Action::Stop).
    Stopped {
        /// Why.
        reason: Event,
        /// When, located to within the event tolerance (s).
        time_secs: f64,
    },
}

impl Status {
    /// The stable machine-readable key: `running`, `finished`, or the [`Event::key`].
    pub fn key(&self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Finished => "finished",
            Self::Stopped { reason, .. } => reason.key(),
        }
    }
}
