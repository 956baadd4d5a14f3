//! Rerun recordings of a run (an `.rrd` file, bytes for the service, or a live gRPC stream to a viewer): the scene on a `sim_time` timeline, every observable as scalars in the panels of sim-core's figure-panel table, a blueprint, and the scenario and equilibrium report as markdown.
//!
//! Entity paths (all data on the one timeline [`TIMELINE`], a duration in seconds; nothing is
//! logged on Rerun's `log_time` or `log_tick`):
//!
//! - `scene/world/…`: the 2-D scene in the world frame (metres; `scene/world` carries a static
//!   transform that mirrors y so that the hand points up in the viewer's y-down 2-D view), every
//!   [`SCENE_INTERVAL_SECS`] of simulated time and at the end: `object/contour`,
//!   `object/centre`, `finger{1,2}/links`, `finger{1,2}/joints`, `finger{1,2}/tip` (radius =
//!   the tip radius), `contacts`, `forces` (the contact forces on the object, arrows arriving at
//!   the contacts, [`FORCE_SCALE_M_PER_N`] metres per newton), `lines/t1t2`, `lines/c1c2`;
//! - `plots/<panel>/<key>`: one scalar series per column of the samples CSV, under its key and
//!   panel in sim-core's column table (`sim_core::columns`), in SI units (angles in radians, as
//!   every data output), at every sample; non-finite values (quantities a law does not define)
//!   are left out. `plots/grasping_force/f_d_n` is the desired force, the reference line of
//!   Fig. 11; the blueprint arranges the panels in [`TABS`];
//! - `info/scenario` and `info/equilibrium`: the scenario (JSON) and the run's summary with the
//!   equilibrium report (section III-A), as static markdown documents;
//! - `events` ([`EVENTS`]): the run's health events as text events ([`event_text`]), each at its
//!   own located time: `WARN` for a recorded one, `ERROR` for the one that stopped the run
//!   ([`event_level`]); logged at the end of the run, when the log is known.

mod blueprint;
mod documents;
mod events;
mod log;
mod read;
mod scene;
mod stream;
#[cfg(test)]
mod tests;

use std::path::PathBuf;
use std::time::Duration;

use sim_core::scenario::{Scenario, ScenarioError};

pub use crate::outputs::plots::FORCE_SCALE_M_PER_N;
use crate::outputs::record::RunRecord;
pub use crate::outputs::rerun_target::Target;
pub use blueprint::{TABS, blueprint};
pub use documents::{report_markdown, scenario_markdown};
pub use events::{event_level, event_text, suppressed_text};
pub use log::{log_run, series_path};
pub use read::{Contents, EntityContents, TextRow, read_contents};
use stream::builder;
pub use stream::{deliver, open};

/// The application id of grasplab's recordings (the viewer groups recordings by it).
pub const APPLICATION_ID: &str = "grasplab";

/// The timeline everything is logged on: simulated time, a duration (s).
pub const TIMELINE: &str = "sim_time";

/// Scenes are logged at the first sample at or after each multiple of this simulated time (s),
/// and at the end; scalars at every sample.
pub const SCENE_INTERVAL_SECS: f64 = 0.01;

/// An example of a viewer's gRPC address (`rerun --serve-grpc` listens there by default).
pub const EXAMPLE_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// The scenario document.
pub const SCENARIO_DOC: &str = "info/scenario";

/// The summary and equilibrium report document.
pub const REPORT_DOC: &str = "info/equilibrium";

/// The health events of the run, as text events on [`TIMELINE`] at their own times.
pub const EVENTS: &str = "events";

/// The title of the blueprint's text-log view of [`EVENTS`].
const EVENTS_VIEW: &str = "health events";

/// The entity under which the scene is logged in world coordinates.
const WORLD: &str = "scene/world";

/// Points on the object's contour per scene.
const CONTOUR_POINTS: usize = 180;

/// Samples buffered before they are sent (a live viewer sees the run grow in steps this big).
const FLUSH_EVERY_SAMPLES: usize = 500;

/// How long to wait for a viewer (or the file) to take the last messages.
const DELIVER_TIMEOUT: Duration = Duration::from_secs(10);

/// Slack when comparing a sample time with the scene grid (s).
const TIME_EPS_SECS: f64 = 1e-9;

/// Why a recording failed.
#[derive(Debug, thiserror::Error)]
pub enum RerunError {
    /// The `.rrd` file cannot be created.
    #[error("cannot create the recording {}: {reason}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// Why (the operating system's reason).
        reason: String,
    },
    /// Not a Rerun gRPC proxy URL.
    #[error("{url} is not a Rerun gRPC proxy URL (expected e.g. {EXAMPLE_URL}): {reason}")]
    Url {
        /// The URL given.
        url: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Nothing accepts connections at the URL.
    #[error(
        "no Rerun viewer listens at {url} ({reason}); start one with \
         `rerun --serve-grpc --bind 127.0.0.1` (pip install rerun-sdk==0.33.0)"
    )]
    NoViewer {
        /// The URL given.
        url: String,
        /// The connection error.
        reason: String,
    },
    /// The last messages did not reach the file or the viewer in time.
    #[error(
        "the recording did not reach {target} within {} s: {reason}",
        DELIVER_TIMEOUT.as_secs()
    )]
    Deliver {
        /// The file or URL.
        target: String,
        /// What the SDK said (for a URL: is a viewer listening there?).
        reason: String,
    },
    /// The scenario cannot be built or started.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The SDK refused data (a bug: every archetype logged here is well-formed).
    #[error("cannot log to the recording: {0}")]
    Log(String),
    /// Bytes that are not a readable recording.
    #[error("not a readable Rerun recording: {0}")]
    Decode(String),
}

impl RerunError {
    fn log(e: impl std::fmt::Display) -> Self {
        Self::Log(e.to_string())
    }
}

/// What was logged: the counts a reader of the recording should find.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Written {
    /// Samples (times of the scalar series).
    pub samples: usize,
    /// Scenes (times of the `scene/world/…` entities).
    pub scenes: usize,
    /// Text events on [`EVENTS`]: one per health event of the run's log, and one per kind
    /// with recorded events beyond the kept ones.
    pub events: usize,
}

/// How densely a run is logged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decimation {
    /// Every `sample_stride`-th sample is logged as scalars (and always the last).
    pub sample_stride: usize,
    /// Scenes at the first sample at or after each multiple of this (s), and at the end.
    pub scene_interval_secs: f64,
}

impl Decimation {
    /// Every sample, a scene every [`SCENE_INTERVAL_SECS`] (what `grasplab run --rrd` logs).
    pub const FULL: Self = Self {
        sample_stride: 1,
        scene_interval_secs: SCENE_INTERVAL_SECS,
    };

    /// [`Self::FULL`], thinned so that `scenario`'s run logs about `max_samples` samples and
    /// `max_scenes` scenes at most (the service's recordings stay a few tens of MB for any
    /// run it accepts).
    pub fn at_most(scenario: &Scenario, max_samples: usize, max_scenes: usize) -> Self {
        let duration = scenario.duration_secs.max(0.0);
        let expected = duration / scenario.sample_interval_secs.max(f64::MIN_POSITIVE) + 1.0;
        let stride = libm::ceil(expected / max_samples.max(1) as f64);
        Self {
            // At least 1; an overflowing one logs the first and the last sample only.
            sample_stride: if stride >= 1.0 { usize_of(stride) } else { 1 },
            scene_interval_secs: SCENE_INTERVAL_SECS.max(duration / max_scenes.max(1) as f64),
        }
    }
}

#[expect(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    reason = "a positive whole number, clamped to usize"
)]
fn usize_of(v: f64) -> usize {
    v.min(usize::MAX as f64) as usize
}
/// Runs `scenario` to its end and records it to `target` (opened before the run, so that a bad
/// path or URL fails at once). Returns the run (for the summary and CSV) and what was logged.
///
/// # Errors
/// See [`open`], [`log_run`] and [`deliver`].
pub fn record_to(scenario: &Scenario, target: &Target) -> Result<(RunRecord, Written), RerunError> {
    let rec = open(target, None)?;
    let out = log_run(&rec, scenario, Decimation::FULL)?;
    deliver(rec, target)?;
    Ok(out)
}

/// The recording of `scenario` as the bytes of an `.rrd` file, named `recording_id`.
///
/// # Errors
/// See [`log_run`].
pub fn recording_bytes(
    scenario: &Scenario,
    recording_id: &str,
    decimation: Decimation,
) -> Result<(Vec<u8>, Written), RerunError> {
    let (rec, storage) = builder(Some(recording_id))
        .memory()
        .map_err(RerunError::log)?;
    let (_, written) = log_run(&rec, scenario, decimation)?;
    let bytes = storage.drain_as_bytes().map_err(RerunError::log)?;
    Ok((bytes, written))
}
/// Nanoseconds of the timeline for a time in seconds.
#[expect(
    clippy::cast_possible_truncation,
    reason = "simulated times are at most hours: far inside i64 nanoseconds"
)]
pub(super) fn nanos(t_secs: f64) -> i64 {
    (t_secs * 1e9).round() as i64
}
