//! Rerun recordings of a run (an `.rrd` file, bytes for the service, or a live gRPC stream to a viewer): the scene on a `sim_time` timeline, every observable as scalars grouped like the paper's figures, a blueprint, and the scenario and equilibrium report as markdown.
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
//! - `plots/<group>/<column>`: one scalar series per column of the samples CSV (angles in
//!   degrees, `…_rad` becoming `…_deg`), at every sample; non-finite values (quantities a law
//!   does not define) are left out. The groups follow the paper's figures ([`GROUPS`]);
//!   `plots/grasping_force/f_d_n` is the desired force, the reference line of Fig. 11;
//! - `info/scenario` and `info/equilibrium`: the scenario (JSON) and the run's summary with the
//!   equilibrium report (section III-A), as static markdown documents;
//! - `events` ([`EVENTS`]): the run's health events as text events ([`event_text`]), each at its
//!   own located time: `WARN` for a recorded one, `ERROR` for the one that stopped the run
//!   ([`event_level`]); logged at the end of the run, when the log is known.

use std::collections::{BTreeMap, BTreeSet};
use std::convert::Infallible;
use std::io::BufRead;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::Duration;

use re_log_encoding::DecoderApp;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Grid, Horizontal,
    SelectionPanel, Spatial2DView, Tabs, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::re_log_types::TimelineName;
use rerun::external::re_sdk_types::View as _;
use rerun::external::re_sdk_types::blueprint::archetypes::ViewBlueprint;
use rerun::external::re_sdk_types::blueprint::views::TextLogView;
use rerun::log::{Chunk, LogMsg, RowId, TimeColumn};
use rerun::{
    Arrows2D, AsComponents, Color, ComponentIdentifier, EntityPath, LineStrips2D, Points2D,
    RecordingStream, RecordingStreamBuilder, Scalars, SerializedComponentBatch, StoreKind,
    TextDocument, TextLog, TextLogLevel, TimeCell, TimePoint, Transform3D,
};
use sim_core::control::Controller as _;
use sim_core::health::MAX_RECORDED_PER_KIND;
use sim_core::math::{Vec2, rad_to_deg};
use sim_core::observe::{Observables, Scene, column_names};
use sim_core::scenario::{Scenario, ScenarioError};
use sim_core::simulation::SampleView;

pub use crate::outputs::plots::FORCE_SCALE_M_PER_N;
use crate::outputs::record::{RunRecord, record_observed};
pub use crate::outputs::rerun_target::Target;
use crate::outputs::summary::{EventEntry, Summary};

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

/// A group of scalar series: one time-series panel of the blueprint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Group {
    /// The entity path under `plots/`, e.g. `grasping_force`.
    pub path: &'static str,
    /// The panel's title, with the paper's figure where it has one.
    pub title: &'static str,
    /// The columns of the samples CSV it holds (before `_rad` → `_deg`); `q` and `qdot` stand
    /// for every joint's `q{i}_{k}_rad` and `qdot{i}_{k}_rad_per_s`.
    pub columns: &'static [&'static str],
}

/// The scalar groups, in the order of the blueprint: the paper's Figs. 10–13 first, then the
/// motion of Figs. 8, 9 and 15, the energies of eqs. 30–31, and the geometry and checks.
pub const GROUPS: &[Group] = &[
    Group {
        path: "grasping_force",
        title: "Fig. 11: grasping force f_c (N), f_d",
        columns: &["f_c_1_n", "f_c_2_n"],
    },
    Group {
        path: "force_angles",
        title: "Fig. 12: force angles (deg), eq. 21 and eq. 1",
        columns: &[
            "phi_f_1_rad",
            "phi_f_2_rad",
            "phi_f_geometric_1_rad",
            "phi_f_geometric_2_rad",
        ],
    },
    Group {
        path: "angles",
        title: "Fig. 13: α, φ0, φ (deg)",
        columns: &["alpha_rad", "phi0_rad", "phi_rad"],
    },
    Group {
        path: "force_errors",
        title: "Fig. 10: force errors Δf, Δλ, ΔN (N)",
        columns: &[
            "delta_f_1_n",
            "delta_f_2_n",
            "delta_lambda_1_n",
            "delta_lambda_2_n",
            "delta_n_1_n",
            "delta_n_2_n",
        ],
    },
    Group {
        path: "joint_velocities",
        title: "Fig. 8: joint velocities (rad/s)",
        columns: &["qdot"],
    },
    Group {
        path: "object_velocity",
        title: "Fig. 9: object velocity (m/s)",
        columns: &["xdot_o_m_per_s", "ydot_o_m_per_s"],
    },
    Group {
        path: "object_angular_velocity",
        title: "Fig. 9: object angular velocity (rad/s)",
        columns: &["thetadot_o_rad_per_s"],
    },
    Group {
        path: "object_position",
        title: "Fig. 15: object position (m)",
        columns: &["x_o_m", "y_o_m"],
    },
    Group {
        path: "object_orientation",
        title: "Fig. 15: object orientation θ_o (deg)",
        columns: &["theta_o_rad"],
    },
    Group {
        path: "joint_angles",
        title: "joint angles (deg)",
        columns: &["q"],
    },
    Group {
        path: "energy",
        title: "V (eq. 30), ∫W, kinetic energy, actuator work (J)",
        columns: &["v_j", "dissipated_j", "kinetic_energy_j", "actuator_work_j"],
    },
    Group {
        path: "dissipation",
        title: "W (eq. 31, W)",
        columns: &["w_w"],
    },
    Group {
        path: "contact_forces",
        title: "normal f_i and tangential λ_i forces (N)",
        columns: &["f_1_n", "f_2_n", "lambda_1_n", "lambda_2_n"],
    },
    Group {
        path: "s_n",
        title: "S_N (eq. 17, N·m)",
        columns: &["s_n_nm"],
    },
    Group {
        path: "shaping",
        title: "finger shaping φ2 − φ1 and γs (deg)",
        columns: &["phi2_minus_phi1_rad", "gamma_s_rad"],
    },
    Group {
        path: "contact_angles",
        title: "contact angles φ_t and the angle of t1t2 to c1c2 (deg)",
        columns: &["phi_t_1_rad", "phi_t_2_rad", "line_angle_rad"],
    },
    Group {
        path: "lengths",
        title: "interaction length l and tip distance (m)",
        columns: &["interaction_length_m", "tip_distance_m"],
    },
    Group {
        path: "friction",
        title: "friction needed |λ_i| / f_i",
        columns: &["friction_needed_1_1", "friction_needed_2_1"],
    },
    Group {
        path: "position_residual",
        title: "largest constraint position residual (m)",
        columns: &["max_position_residual_m"],
    },
    Group {
        path: "velocity_residual",
        title: "largest constraint velocity residual (m/s)",
        columns: &["max_velocity_residual_m_per_s"],
    },
];

/// The desired force's series (the reference line of Fig. 11).
pub const DESIRED_FORCE: &str = "plots/grasping_force/f_d_n";

/// The group of a samples-CSV column, if it has one.
pub fn group_of(column: &str) -> Option<&'static Group> {
    let per_joint = |stem: &str, unit: &str| {
        column
            .strip_prefix(stem)
            .and_then(|rest| rest.strip_suffix(unit))
            .is_some_and(|mid| {
                let mut parts = mid.split('_');
                let finger = parts.next().and_then(|f| f.parse::<usize>().ok());
                let joint = parts.next().and_then(|k| k.parse::<usize>().ok());
                matches!(finger, Some(1 | 2)) && joint.is_some() && parts.next().is_none()
            })
    };
    let key = if per_joint("qdot", "_rad_per_s") {
        "qdot"
    } else if per_joint("q", "_rad") {
        "q"
    } else {
        column
    };
    GROUPS.iter().find(|g| g.columns.contains(&key))
}

/// The series name of a column (angles in degrees: `_rad` → `_deg`) and the factor that
/// converts its values.
pub fn series_name(column: &str) -> (String, f64) {
    match column.strip_suffix("_rad") {
        Some(stem) => (format!("{stem}_deg"), rad_to_deg(1.0)),
        None => (column.to_owned(), 1.0),
    }
}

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

/// Opens a recording stream to `target`; `recording_id` names the recording (a random one
/// when `None`).
///
/// # Errors
/// The file cannot be created; the URL is not a gRPC proxy URL, or nothing listens there.
pub fn open(target: &Target, recording_id: Option<&str>) -> Result<RecordingStream, RerunError> {
    let builder = builder(recording_id);
    match target {
        Target::File(path) => builder.save(path).map_err(|e| RerunError::File {
            path: path.clone(),
            reason: root_cause(&e),
        }),
        Target::Connect(url) => {
            check_listening(url)?;
            builder
                .connect_grpc_opts(url.clone())
                .map_err(|e| RerunError::Url {
                    url: url.clone(),
                    reason: root_cause(&e),
                })
        }
    }
}

/// The innermost error of a chain (the SDK nests its own, each repeating the next).
fn root_cause(e: &(dyn std::error::Error + 'static)) -> String {
    let mut e = e;
    while let Some(inner) = e.source() {
        e = inner;
    }
    e.to_string()
}

/// How long to try to reach a viewer before the run.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(3);

/// Refuses a URL that is not a gRPC proxy URL, or where nothing accepts a TCP connection:
/// the SDK would retry such a connection for ever, and block once its queue is full.
fn check_listening(url: &str) -> Result<(), RerunError> {
    use rerun::external::re_uri::RedapUri;
    use std::net::{TcpStream, ToSocketAddrs as _};
    let bad = |reason: String| RerunError::Url {
        url: url.to_owned(),
        reason,
    };
    let origin = match url.parse::<RedapUri>() {
        Ok(RedapUri::Proxy(uri)) => uri.origin,
        Ok(_) => return Err(bad("the path must be /proxy".into())),
        Err(e) => return Err(bad(root_cause(&e))),
    };
    let host = origin.format_host();
    let host = host.trim_start_matches('[').trim_end_matches(']');
    let no_viewer = |reason: String| RerunError::NoViewer {
        url: url.to_owned(),
        reason,
    };
    let addrs: Vec<_> = (host, origin.port)
        .to_socket_addrs()
        .map_err(|e| no_viewer(e.to_string()))?
        .collect();
    let mut last = format!("{host} has no address");
    for addr in addrs {
        match TcpStream::connect_timeout(&addr, CONNECT_TIMEOUT) {
            Ok(_) => return Ok(()),
            Err(e) => last = format!("{addr}: {e}"),
        }
    }
    Err(no_viewer(last))
}

fn builder(recording_id: Option<&str>) -> RecordingStreamBuilder {
    let builder = RecordingStreamBuilder::new(APPLICATION_ID);
    match recording_id {
        Some(id) => builder.recording_id(id.to_owned()),
        None => builder,
    }
}

/// Waits until `rec`'s messages have reached `target`, then closes the stream.
///
/// # Errors
/// They did not within 10 s (for a URL: no viewer listens there), or writing the file failed.
pub fn deliver(rec: RecordingStream, target: &Target) -> Result<(), RerunError> {
    let flushed = rec.flush_with_timeout(DELIVER_TIMEOUT);
    // Dropping the last handle closes the sink (a file gets its footer).
    drop(rec);
    flushed.map_err(|e| RerunError::Deliver {
        target: target.to_string(),
        reason: e.to_string(),
    })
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

/// Runs `scenario` to its end and logs it to `rec`: the blueprint and the scenario first, the
/// samples and scenes as the run makes them (sent every 500 samples), the health events (each at
/// its own time) and the summary at the end.
///
/// # Errors
/// The scenario cannot be built or started; the SDK refused data.
pub fn log_run(
    rec: &RecordingStream,
    scenario: &Scenario,
    decimation: Decimation,
) -> Result<(RunRecord, Written), RerunError> {
    let built = scenario.build()?;
    let f_d_n = built.law.desired_force_n();
    let sim = built.start()?;
    let fingers = sim.model().fingers();
    let n_joints = [fingers[0].n_joints(), fingers[1].n_joints()];
    send_blueprint(rec)?;
    rec.send_recording_name(scenario.name.as_str())
        .map_err(RerunError::log)?;
    log_static(rec, scenario)?;
    // Out of the batcher before the run's chunks: a viewer reading the stream in order has the
    // layout, the styles and the mirror before the first scene.
    rec.flush_async().map_err(RerunError::log)?;
    let mut logger = Logger::new(rec, n_joints, f_d_n, decimation);
    let flow = record_observed::<Infallible>(
        &scenario.name,
        sim,
        &mut |view, o| logger.sample(view, o),
        &mut |_| ControlFlow::Continue(()),
    );
    let run = match flow {
        ControlFlow::Continue(run) => run,
        ControlFlow::Break(never) => match never {},
    };
    let mut written = logger.finish(&run)?;
    let summary = Summary::of(&run);
    written.events = log_events(rec, &summary)?;
    rec.log_static(
        REPORT_DOC,
        &TextDocument::from_markdown(report_markdown(&summary)),
    )
    .map_err(RerunError::log)?;
    Ok((run, written))
}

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
fn log_events(rec: &RecordingStream, summary: &Summary) -> Result<usize, RerunError> {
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

/// Sends [`blueprint`] to `rec`, with its view of [`EVENTS`] made a text-log view. The SDK's
/// blueprint builder has no text-log view: the blueprint has a text-document view there, and
/// its `ViewBlueprint` gets a second row (same blueprint time, a newer row id, so the viewer
/// reads it) with the class `TextLog`.
fn send_blueprint(rec: &RecordingStream) -> Result<(), RerunError> {
    let (capture, storage) = RecordingStreamBuilder::new(APPLICATION_ID)
        .memory()
        .map_err(RerunError::log)?;
    blueprint()
        .send(&capture, BlueprintActivation::default())
        .map_err(RerunError::log)?;
    let mut msgs = Vec::new();
    let mut activation = None;
    for msg in storage.take() {
        match msg {
            LogMsg::BlueprintActivationCommand(cmd) => activation = Some(cmd),
            msg if msg.store_id().kind() == StoreKind::Blueprint => msgs.push(msg),
            LogMsg::SetStoreInfo(_) | LogMsg::ArrowMsg(..) => {}
        }
    }
    drop(capture);
    let activation =
        activation.ok_or_else(|| RerunError::Log("the blueprint was not activated".into()))?;
    let origin = EntityPath::from(EVENTS).to_string();
    let mut placeholder = None;
    for msg in &msgs {
        if let LogMsg::ArrowMsg(_, arrow) = msg {
            let chunk = Chunk::from_arrow_msg(arrow).map_err(RerunError::log)?;
            let is_it = view_rows(&chunk)
                .iter()
                .any(|row| row.origin.as_deref() == Some(origin.as_str()));
            if is_it {
                let time = chunk.iter_timepoints().next().unwrap_or_default();
                placeholder = Some((chunk.entity_path().clone(), time));
            }
        }
    }
    let (path, time) = placeholder
        .ok_or_else(|| RerunError::Log(format!("the blueprint has no view of {EVENTS}")))?;
    let class =
        ViewBlueprint::update_fields().with_class_identifier(TextLogView::identifier().as_str());
    let chunk = Chunk::builder(path)
        .with_archetype(RowId::new(), time, &class)
        .build()
        .map_err(RerunError::log)?;
    let arrow = chunk.to_arrow_msg().map_err(RerunError::log)?;
    msgs.push(LogMsg::ArrowMsg(activation.blueprint_id.clone(), arrow));
    rec.send_blueprint(msgs, activation);
    Ok(())
}

/// The rows of `chunk` that have the string `component`: the row id, the time on [`TIMELINE`]
/// (`None` for static data or another timeline) and the strings.
fn string_rows(
    chunk: &Chunk,
    component: ComponentIdentifier,
) -> Vec<(RowId, Option<i64>, Vec<String>)> {
    let sim_time = TimelineName::new(TIMELINE);
    let on_sim_time = !chunk.is_static() && chunk.timelines().contains_key(&sim_time);
    // Any timeline of the chunk gives every row (the time is ignored unless it is sim_time).
    let timeline = if on_sim_time || chunk.is_static() {
        sim_time
    } else {
        chunk.timelines().keys().next().copied().unwrap_or(sim_time)
    };
    chunk
        .iter_component_indices(timeline, component)
        .zip(chunk.iter_slices::<String>(component))
        .map(|((time, row), values)| {
            let values = values.iter().map(|v| v.as_str().to_owned()).collect();
            (row, on_sim_time.then(|| time.as_i64()), values)
        })
        .collect()
}

/// A row of a blueprint's `ViewBlueprint` (`view/<id>` entities): its class and origin.
#[derive(Clone, Debug, PartialEq, Eq)]
struct ViewRow {
    row: RowId,
    class: Option<String>,
    origin: Option<String>,
}

/// The `ViewBlueprint` rows of a blueprint chunk (none for other entities).
fn view_rows(chunk: &Chunk) -> Vec<ViewRow> {
    let by_row = |component: ComponentIdentifier| -> BTreeMap<RowId, String> {
        string_rows(chunk, component)
            .into_iter()
            .filter_map(|(row, _, values)| Some((row, values.into_iter().next()?)))
            .collect()
    };
    let classes = by_row(ViewBlueprint::descriptor_class_identifier().component);
    let mut origins = by_row(ViewBlueprint::descriptor_space_origin().component);
    let mut rows: Vec<ViewRow> = classes
        .into_iter()
        .map(|(row, class)| ViewRow {
            row,
            class: Some(class),
            origin: origins.remove(&row),
        })
        .collect();
    rows.extend(origins.into_iter().map(|(row, origin)| ViewRow {
        row,
        class: None,
        origin: Some(origin),
    }));
    rows
}

/// The layout: the 2-D scene (with the report, the health events and the scenario in tabs under
/// it) beside tabs of time-series panels, the paper's Figs. 10–13 first; the time panel on
/// [`TIMELINE`]. The view of [`EVENTS`] is a text-document view here, made a text-log view by
/// [`log_run`] when it sends the blueprint.
pub fn blueprint() -> Blueprint {
    let panel = |g: &Group| -> ContainerLike {
        TimeSeriesView::new(g.title)
            .with_origin(format!("plots/{}", g.path))
            .into()
    };
    let grid = |name: &str, groups: &[Group]| -> ContainerLike {
        Grid::new(groups.iter().map(panel)).with_name(name).into()
    };
    let left = Vertical::new([
        Spatial2DView::new("scene").with_origin("scene").into(),
        Tabs::new([
            TextDocumentView::new("equilibrium report")
                .with_origin(REPORT_DOC)
                .into(),
            // Made a text-log view when sent (`send_blueprint`): the builder has none.
            TextDocumentView::new(EVENTS_VIEW)
                .with_origin(EVENTS)
                .into(),
            TextDocumentView::new("scenario")
                .with_origin(SCENARIO_DOC)
                .into(),
        ])
        .into(),
    ])
    .with_row_shares([0.7, 0.3]);
    let right = Tabs::new([
        grid("Figs. 10–13", &GROUPS[..4]),
        grid("motion (Figs. 8, 9, 15)", &GROUPS[4..10]),
        grid("energy and forces", &GROUPS[10..15]),
        grid("geometry and checks", &GROUPS[15..]),
    ]);
    Blueprint::new(Horizontal::new([left.into(), right.into()]).with_column_shares([0.45, 0.55]))
        .with_blueprint_panel(
            BlueprintPanel::new().with_state(rerun::blueprint::components::PanelState::Collapsed),
        )
        .with_selection_panel(
            SelectionPanel::new().with_state(rerun::blueprint::components::PanelState::Collapsed),
        )
        .with_time_panel(TimePanel::new().with_timeline(TIMELINE))
}

/// Colours of the scene (RGBA).
mod colour {
    use rerun::{Color, Rgba32};

    const fn rgba(r: u8, g: u8, b: u8, a: u8) -> Color {
        Color(Rgba32::from_unmultiplied_rgba(r, g, b, a))
    }

    pub const OBJECT: Color = rgba(90, 90, 90, 255);
    pub const FINGERS: [Color; 2] = [rgba(31, 119, 180, 255), rgba(255, 127, 14, 255)];
    pub const TIPS: [Color; 2] = [rgba(31, 119, 180, 150), rgba(255, 127, 14, 150)];
    pub const CONTACTS: Color = rgba(214, 39, 40, 255);
    pub const FORCES: Color = rgba(44, 160, 44, 255);
    pub const TIP_LINE: Color = rgba(148, 103, 189, 255);
    pub const CONTACT_LINE: Color = rgba(23, 190, 207, 255);
}

/// The static part: the mirror of the world frame, each scene entity's style (radii in metres,
/// colours, draw order), and the scenario document.
fn log_static(rec: &RecordingStream, scenario: &Scenario) -> Result<(), RerunError> {
    let put =
        |path: &str, what: &dyn AsComponents| rec.log_static(path, what).map_err(RerunError::log);
    put(WORLD, &Transform3D::from_scale([1.0, -1.0, 1.0]))?;
    let line = |radius: f32, colour: Color, order: f32| {
        LineStrips2D::update_fields()
            .with_radii([radius])
            .with_colors([colour])
            .with_draw_order(order)
    };
    let points = |radius: f32, colour: Color, order: f32| {
        Points2D::update_fields()
            .with_radii([radius])
            .with_colors([colour])
            .with_draw_order(order)
    };
    put(
        &format!("{WORLD}/object/contour"),
        &line(3e-4, colour::OBJECT, 20.0),
    )?;
    put(
        &format!("{WORLD}/object/centre"),
        &points(6e-4, colour::OBJECT, 21.0),
    )?;
    for i in 0..2 {
        let finger = format!("{WORLD}/finger{}", i + 1);
        put(
            &format!("{finger}/links"),
            &line(6e-4, colour::FINGERS[i], 30.0),
        )?;
        put(
            &format!("{finger}/joints"),
            &points(1.2e-3, colour::FINGERS[i], 31.0),
        )?;
        // The tip's radius is logged with each scene (it is the model's).
        put(
            &format!("{finger}/tip"),
            &Points2D::update_fields()
                .with_colors([colour::TIPS[i]])
                .with_draw_order(10.0),
        )?;
    }
    put(
        &format!("{WORLD}/contacts"),
        &points(7e-4, colour::CONTACTS, 50.0),
    )?;
    put(
        &format!("{WORLD}/forces"),
        &Arrows2D::update_fields()
            .with_radii([2.5e-4])
            .with_colors([colour::FORCES])
            .with_draw_order(45.0),
    )?;
    put(
        &format!("{WORLD}/lines/t1t2"),
        &line(2e-4, colour::TIP_LINE, 40.0),
    )?;
    put(
        &format!("{WORLD}/lines/c1c2"),
        &line(2e-4, colour::CONTACT_LINE, 41.0),
    )?;
    put(
        SCENARIO_DOC,
        &TextDocument::from_markdown(scenario_markdown(scenario)),
    )
}

/// The scenario as a markdown document: its name, description and JSON.
pub fn scenario_markdown(scenario: &Scenario) -> String {
    let mut md = format!("# Scenario `{}`\n\n", scenario.name);
    if let Some(d) = &scenario.description {
        md.push_str(d);
        md.push_str("\n\n");
    }
    md.push_str("```json\n");
    md.push_str(&scenario.to_json_pretty());
    md.push_str("\n```\n");
    md
}

/// A run's summary as a markdown document: the status, the final state, the equilibrium report
/// (section III-A, one row per statement) and the numerical checks.
pub fn report_markdown(s: &Summary) -> String {
    use std::fmt::Write as _;
    let f = &s.final_state;
    let mut md = format!(
        "# {}: {} at t = {:.4} s\n\n",
        s.scenario, s.status, s.end_time_secs
    );
    if let Some(stop) = &s.stop {
        let finger = stop
            .finger
            .map_or(String::new(), |k| format!(" (finger {k})"));
        let _ = writeln!(
            md,
            "Stopped: `{}`{finger} at t = {:.9} s.\n",
            stop.reason, stop.time_secs
        );
    }
    md.push_str("| at the end | value |\n| --- | --- |\n");
    let _ = writeln!(
        md,
        "| f_c1, f_c2 | {:.6} N, {:.6} N |",
        f.contact_force_n[0], f.contact_force_n[1]
    );
    let _ = writeln!(md, "| α | {:.4}° |", f.alpha_deg);
    let _ = writeln!(md, "| φ0 | {:.4}° |", f.phi0_deg);
    let _ = writeln!(md, "| φ2 − φ1 | {:.4}° |", f.finger_angle_diff_deg);
    let _ = writeln!(
        md,
        "| object (x_o, y_o, θ_o) | {:.6} m, {:.6} m, {:.4}° |",
        f.object_pose.x_m, f.object_pose.y_m, f.object_pose.theta_deg
    );
    let _ = writeln!(md, "| tip distance | {:.6} m |", f.tip_distance_m);
    let _ = writeln!(
        md,
        "| interaction length l | {:.6} m |",
        f.interaction_length_m
    );
    if s.equilibrium.is_empty() {
        md.push_str("\nThe equilibrium theory does not cover this controller.\n");
    } else {
        md.push_str(
            "\n## Equilibrium (section III-A)\n\n\
             | statement | measured | predicted | difference | unit | holds | settled at |\n\
             | --- | --- | --- | --- | --- | --- | --- |\n",
        );
        for c in &s.equilibrium {
            let settled = c
                .settled_at_secs
                .map_or("not settled".to_owned(), |t| format!("{t:.3} s"));
            let _ = writeln!(
                md,
                "| {} | {:.8} | {:.8} | {:.2e} | {} | {} | {settled} |",
                c.statement,
                c.measured,
                c.predicted,
                c.difference,
                c.unit,
                if c.holds { "yes" } else { "no" }
            );
        }
    }
    let _ = write!(
        md,
        "\n## Checks\n\n| check | value |\n| --- | --- |\n\
         | energy balance (relative error) | {:.3e} |\n\
         | largest constraint residual | {:.3e} m |\n\
         | samples | {} |\n",
        s.checks.energy_balance_rel_err, s.checks.max_constraint_residual_m, s.samples
    );
    md
}

/// Nanoseconds of the timeline for a time in seconds.
#[expect(
    clippy::cast_possible_truncation,
    reason = "simulated times are at most hours: far inside i64 nanoseconds"
)]
fn nanos(t_secs: f64) -> i64 {
    (t_secs * 1e9).round() as i64
}

/// `Vec2` as the SDK's `[f32; 2]` (positions are drawn, not computed with).
#[expect(
    clippy::cast_possible_truncation,
    reason = "drawing precision: f32 holds metres to well under a micrometre here"
)]
fn xy(v: Vec2) -> [f32; 2] {
    [v.x as f32, v.y as f32]
}

/// Where a scalar series takes its values from.
enum Source {
    /// Column `k` of [`Observables::columns`], times a factor.
    Column(usize, f64),
    /// A constant (the desired force).
    Constant(f64),
}

/// One scalar series with its unsent values.
struct Series {
    path: String,
    source: Source,
    times: Vec<i64>,
    values: Vec<f64>,
}

/// Logs samples and scenes as a run makes them; keeps the first error (the run goes on).
struct Logger<'a> {
    rec: &'a RecordingStream,
    n_joints: [usize; 2],
    decimation: Decimation,
    /// Samples seen so far (logged or not).
    seen: usize,
    series: Vec<Series>,
    columns: Vec<f64>,
    scenes: Vec<Scene>,
    next_scene_secs: f64,
    last_scene_nanos: Option<i64>,
    unsent: usize,
    written: Written,
    error: Option<RerunError>,
}

impl<'a> Logger<'a> {
    fn new(
        rec: &'a RecordingStream,
        n_joints: [usize; 2],
        f_d_n: f64,
        decimation: Decimation,
    ) -> Self {
        let mut series: Vec<Series> = column_names(n_joints)
            .iter()
            .enumerate()
            .filter_map(|(k, column)| {
                let group = group_of(column)?;
                let (name, factor) = series_name(column);
                Some(Series {
                    path: format!("plots/{}/{name}", group.path),
                    source: Source::Column(k, factor),
                    times: Vec::new(),
                    values: Vec::new(),
                })
            })
            .collect();
        series.push(Series {
            path: DESIRED_FORCE.to_owned(),
            source: Source::Constant(f_d_n),
            times: Vec::new(),
            values: Vec::new(),
        });
        Self {
            rec,
            n_joints,
            decimation: Decimation {
                sample_stride: decimation.sample_stride.max(1),
                ..decimation
            },
            seen: 0,
            series,
            columns: Vec::new(),
            scenes: Vec::new(),
            next_scene_secs: 0.0,
            last_scene_nanos: None,
            unsent: 0,
            written: Written {
                samples: 0,
                scenes: 0,
                events: 0,
            },
            error: None,
        }
    }

    fn sample(&mut self, view: &SampleView<'_>, o: &Observables) {
        if self.error.is_some() {
            return;
        }
        if self.seen % self.decimation.sample_stride == 0 {
            self.push_scalars(o);
        }
        self.seen += 1;
        if o.t_secs >= self.next_scene_secs - TIME_EPS_SECS {
            self.push_scene(Scene::from_view(view, CONTOUR_POINTS));
            let interval = self.decimation.scene_interval_secs;
            let k = libm::floor(o.t_secs / interval + TIME_EPS_SECS) + 1.0;
            self.next_scene_secs = k * interval;
        }
        if self.unsent >= FLUSH_EVERY_SAMPLES
            && let Err(e) = self.send()
        {
            self.error = Some(e);
        }
    }

    /// Buffers one sample's scalars (non-finite values left out).
    fn push_scalars(&mut self, o: &Observables) {
        let t = nanos(o.t_secs);
        self.columns.clear();
        o.columns(self.n_joints, &mut self.columns);
        for s in &mut self.series {
            let v = match s.source {
                Source::Column(k, factor) => self.columns[k] * factor,
                Source::Constant(c) => c,
            };
            if v.is_finite() {
                s.times.push(t);
                s.values.push(v);
            }
        }
        self.written.samples += 1;
        self.unsent += 1;
    }

    fn push_scene(&mut self, scene: Scene) {
        self.last_scene_nanos = Some(nanos(scene.t_secs));
        self.scenes.push(scene);
        self.written.scenes += 1;
    }

    /// The last sample and scene (when they fell between the logged ones), the unsent data;
    /// or the first error.
    fn finish(mut self, run: &RunRecord) -> Result<Written, RerunError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        if let Some(last) = run.last()
            && self.seen.saturating_sub(1) % self.decimation.sample_stride != 0
        {
            self.push_scalars(last);
        }
        if let Some((_, last)) = &run.scenes
            && self
                .last_scene_nanos
                .is_some_and(|t| nanos(last.t_secs) > t)
        {
            self.push_scene(last.clone());
        }
        self.send()?;
        Ok(self.written)
    }

    /// Sends the buffered samples (one chunk per series) and scenes (one per entity).
    fn send(&mut self) -> Result<(), RerunError> {
        self.unsent = 0;
        for s in &mut self.series {
            if s.times.is_empty() {
                continue;
            }
            let times = TimeColumn::new_duration_nanos(TIMELINE, std::mem::take(&mut s.times));
            let values = Scalars::new(std::mem::take(&mut s.values))
                .columns_of_unit_batches()
                .map_err(RerunError::log)?;
            self.rec
                .send_columns(s.path.as_str(), [times], values)
                .map_err(RerunError::log)?;
        }
        let mut chunks = SceneChunks::default();
        for scene in self.scenes.drain(..) {
            chunks.add(&scene);
        }
        for chunk in chunks.build()? {
            self.rec.send_chunk(chunk);
        }
        Ok(())
    }
}

/// The scene entities' rows, one per scene, to be sent as one chunk per entity.
#[derive(Default)]
struct SceneChunks {
    rows: BTreeMap<String, Vec<(TimePoint, Vec<SerializedComponentBatch>)>>,
}

impl SceneChunks {
    fn put(&mut self, path: String, time: &TimePoint, what: &dyn AsComponents) {
        self.rows
            .entry(path)
            .or_default()
            .push((time.clone(), what.as_serialized_batches()));
    }

    fn add(&mut self, scene: &Scene) {
        let time =
            TimePoint::from([(TIMELINE, TimeCell::from_duration_nanos(nanos(scene.t_secs)))]);
        let mut contour: Vec<[f32; 2]> = scene.contour_m.iter().copied().map(xy).collect();
        if let Some(&first) = contour.first() {
            contour.push(first);
        }
        self.put(
            format!("{WORLD}/object/contour"),
            &time,
            &LineStrips2D::new([contour]),
        );
        self.put(
            format!("{WORLD}/object/centre"),
            &time,
            &Points2D::new([xy(scene.object_position_m)]),
        );
        #[expect(
            clippy::cast_possible_truncation,
            reason = "drawing precision, as for positions"
        )]
        let tip_radius = scene.tip_radius_m as f32;
        for (i, joints) in scene.finger_joints_m.iter().enumerate() {
            let finger = format!("{WORLD}/finger{}", i + 1);
            let points: Vec<[f32; 2]> = joints.iter().copied().map(xy).collect();
            let (tip, others) = points
                .split_last()
                .map_or((None, &[][..]), |(t, o)| (Some(*t), o));
            self.put(
                format!("{finger}/links"),
                &time,
                &LineStrips2D::new([points.clone()]),
            );
            self.put(
                format!("{finger}/joints"),
                &time,
                &Points2D::new(others.iter().copied()),
            );
            self.put(
                format!("{finger}/tip"),
                &time,
                &Points2D::new(tip).with_radii([tip_radius]),
            );
        }
        let [c1, c2] = scene.contact_points_m;
        self.put(
            format!("{WORLD}/contacts"),
            &time,
            &Points2D::new([xy(c1), xy(c2)]),
        );
        // The force on the object points into it: the arrow arrives at the contact.
        let arrows = scene.contact_forces_n.map(|f| f * FORCE_SCALE_M_PER_N);
        self.put(
            format!("{WORLD}/forces"),
            &time,
            &Arrows2D::from_vectors(arrows.map(xy))
                .with_origins([xy(c1 - arrows[0]), xy(c2 - arrows[1])]),
        );
        let tips = [0, 1].map(|i| {
            scene.finger_joints_m[i]
                .last()
                .copied()
                .unwrap_or(scene.object_position_m)
        });
        self.put(
            format!("{WORLD}/lines/t1t2"),
            &time,
            &LineStrips2D::new([[xy(tips[0]), xy(tips[1])]]),
        );
        self.put(
            format!("{WORLD}/lines/c1c2"),
            &time,
            &LineStrips2D::new([[xy(c1), xy(c2)]]),
        );
    }

    fn build(self) -> Result<Vec<Chunk>, RerunError> {
        self.rows
            .into_iter()
            .map(|(path, rows)| {
                rows.into_iter()
                    .fold(Chunk::builder(path.as_str()), |b, (time, batches)| {
                        b.with_serialized_batches(RowId::new(), time, batches)
                    })
                    .build()
                    .map_err(RerunError::log)
            })
            .collect()
    }
}

/// One entity of a recording, as read back.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct EntityContents {
    /// The distinct times on [`TIMELINE`] (ns) at which it has data.
    pub times: BTreeSet<i64>,
    /// Whether it has static data.
    pub has_static: bool,
    /// The components it has (e.g. `Scalars:scalars`).
    pub components: BTreeSet<String>,
    /// Timelines other than [`TIMELINE`] its data is on.
    pub other_timelines: BTreeSet<String>,
    /// Its `TextLog` rows (the [`EVENTS`]), in the order of the recording.
    pub texts: Vec<TextRow>,
}

/// One `TextLog` row, as read back.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TextRow {
    /// Its time on [`TIMELINE`] (ns); `None` for static data.
    pub time: Option<i64>,
    /// The text.
    pub text: String,
    /// The level (`WARN`, `ERROR`, …), if it has one.
    pub level: Option<String>,
}

/// What a recording holds, read back from `.rrd` bytes: for checks, and for the tests.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Contents {
    /// The application id of the recording.
    pub application_id: Option<String>,
    /// Its recording id (a job's id, for the service's recordings).
    pub recording_id: Option<String>,
    /// Each entity of the recording (not of the blueprint), by path (`/scene/world/contacts`).
    pub entities: BTreeMap<String, EntityContents>,
    /// Whether a blueprint came with it.
    pub has_blueprint: bool,
    /// The blueprint's views: the class (`TextLog`, `TimeSeries`, …) of the view at each origin
    /// (`/events`), as the viewer reads it (the newest row of each view).
    pub blueprint_views: BTreeMap<String, String>,
}

/// Reads a recording (the bytes of an `.rrd` file).
///
/// # Errors
/// Not an `.rrd` stream, or a chunk that cannot be decoded.
pub fn read_contents(reader: impl BufRead) -> Result<Contents, RerunError> {
    let mut out = Contents::default();
    let mut views: BTreeMap<String, Vec<ViewRow>> = BTreeMap::new();
    for msg in DecoderApp::decode_lazy(reader) {
        let msg = msg.map_err(|e| RerunError::Decode(e.to_string()))?;
        match msg {
            LogMsg::SetStoreInfo(info) => {
                let id = &info.info.store_id;
                match id.kind() {
                    StoreKind::Blueprint => out.has_blueprint = true,
                    StoreKind::Recording => {
                        out.application_id = Some(id.application_id().to_string());
                        out.recording_id = Some(id.recording_id().to_string());
                    }
                }
            }
            LogMsg::ArrowMsg(store, arrow) => {
                let chunk =
                    Chunk::from_arrow_msg(&arrow).map_err(|e| RerunError::Decode(e.to_string()))?;
                if store.kind() != StoreKind::Recording {
                    for row in view_rows(&chunk) {
                        let view = views.entry(chunk.entity_path().to_string()).or_default();
                        view.push(row);
                    }
                    continue;
                }
                let entity = out
                    .entities
                    .entry(chunk.entity_path().to_string())
                    .or_default();
                entity.has_static |= chunk.is_static();
                for d in chunk.component_descriptors() {
                    entity.components.insert(d.component.to_string());
                }
                for (name, column) in chunk.timelines() {
                    if name.as_str() == TIMELINE {
                        entity.times.extend(column.times_raw().iter().copied());
                    } else {
                        entity.other_timelines.insert(name.to_string());
                    }
                }
                let levels: BTreeMap<RowId, String> =
                    string_rows(&chunk, TextLog::descriptor_level().component)
                        .into_iter()
                        .filter_map(|(row, _, v)| Some((row, v.into_iter().next()?)))
                        .collect();
                for (row, time, texts) in string_rows(&chunk, TextLog::descriptor_text().component)
                {
                    entity.texts.extend(texts.into_iter().map(|text| TextRow {
                        time,
                        text,
                        level: levels.get(&row).cloned(),
                    }));
                }
            }
            LogMsg::BlueprintActivationCommand(_) => {}
        }
    }
    // Each view's class and origin as of its newest rows (a later row overrides).
    for mut rows in views.into_values() {
        rows.sort_by_key(|r| r.row);
        let class = rows.iter().rev().find_map(|r| r.class.clone());
        let origin = rows.iter().rev().find_map(|r| r.origin.clone());
        if let (Some(class), Some(origin)) = (class, origin) {
            out.blueprint_views.insert(origin, class);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use sim_core::scenario::presets;

    use super::*;

    /// The Fig. 7 preset cut to `duration_secs`, sampled every `sample_secs`.
    fn short(duration_secs: f64, sample_secs: f64) -> Scenario {
        let mut s = presets::get("fig7_shaping_90").expect("preset");
        s.duration_secs = duration_secs;
        s.sample_interval_secs = sample_secs;
        s
    }

    #[test]
    fn every_column_of_every_hand_has_a_group_and_every_group_column_exists() {
        for n_joints in [[3, 3], [2, 4], [1, 1]] {
            let columns = column_names(n_joints);
            for c in &columns[1..] {
                assert!(group_of(c).is_some(), "{c} ({n_joints:?}) has no group");
            }
            assert!(group_of("t_s").is_none());
        }
        let columns = column_names([3, 3]);
        for g in GROUPS {
            for c in g.columns {
                let present = match *c {
                    "q" => columns.iter().any(|n| n == "q1_1_rad"),
                    "qdot" => columns.iter().any(|n| n == "qdot2_3_rad_per_s"),
                    c => columns.iter().any(|n| n == c),
                };
                assert!(present, "group {} names {c}, which is not a column", g.path);
            }
        }
        assert_eq!(
            group_of("qdot1_2_rad_per_s").map(|g| g.path),
            Some("joint_velocities")
        );
        assert_eq!(group_of("q2_3_rad").map(|g| g.path), Some("joint_angles"));
        assert_eq!(group_of("q3_1_rad"), None);
        assert_eq!(group_of("phi0_rad").map(|g| g.path), Some("angles"));
    }

    #[test]
    fn angles_become_degrees_and_the_rest_keeps_its_unit() {
        let (name, factor) = series_name("phi0_rad");
        assert_eq!(name, "phi0_deg");
        assert!((factor * std::f64::consts::PI - 180.0).abs() < 1e-12);
        assert_eq!(
            series_name("qdot1_1_rad_per_s"),
            ("qdot1_1_rad_per_s".to_owned(), 1.0)
        );
        assert_eq!(series_name("f_c_1_n"), ("f_c_1_n".to_owned(), 1.0));
    }

    #[test]
    fn a_recording_reads_back_with_every_sample_scene_and_document() {
        // 0.25 s sampled every 5 ms: 51 samples, a scene every other sample (26).
        let (bytes, written) =
            recording_bytes(&short(0.25, 0.005), "unit-test", Decimation::FULL).expect("recording");
        assert_eq!(
            written,
            Written {
                samples: 51,
                scenes: 26,
                events: 0
            }
        );
        let contents = read_contents(bytes.as_slice()).expect("readable");
        assert_eq!(contents.application_id.as_deref(), Some(APPLICATION_ID));
        assert_eq!(contents.recording_id.as_deref(), Some("unit-test"));
        assert!(contents.has_blueprint);
        let times = |path: &str| {
            let e = contents
                .entities
                .get(path)
                .unwrap_or_else(|| panic!("{path} missing: {:?}", contents.entities.keys()));
            assert!(
                e.other_timelines.is_empty(),
                "{path}: {:?}",
                e.other_timelines
            );
            e.times.clone()
        };
        let grid = |n: i64, step_ns: i64| (0..n).map(|k| k * step_ns).collect::<BTreeSet<_>>();
        assert_eq!(times("/plots/grasping_force/f_c_1_n"), grid(51, 5_000_000));
        assert_eq!(times("/plots/angles/phi0_deg"), grid(51, 5_000_000));
        assert_eq!(
            times("/plots/joint_velocities/qdot2_3_rad_per_s"),
            grid(51, 5_000_000)
        );
        assert_eq!(times(&format!("/{DESIRED_FORCE}")), grid(51, 5_000_000));
        for e in [
            "object/contour",
            "object/centre",
            "finger1/links",
            "finger1/joints",
            "finger1/tip",
            "finger2/tip",
            "contacts",
            "forces",
            "lines/t1t2",
            "lines/c1c2",
        ] {
            assert_eq!(times(&format!("/{WORLD}/{e}")), grid(26, 10_000_000), "{e}");
        }
        let scalars = contents
            .entities
            .keys()
            .filter(|p| p.starts_with("/plots/"))
            .count();
        // Every column but t_s (6 joint angles, 6 rates, …), and f_d.
        assert_eq!(scalars, column_names([3, 3]).len() - 1 + 1);
        for doc in [SCENARIO_DOC, REPORT_DOC] {
            let e = &contents.entities[&format!("/{doc}")];
            assert!(e.has_static && e.times.is_empty(), "{doc}");
            assert!(
                e.components.iter().any(|c| c.contains("text")),
                "{doc}: {:?}",
                e.components
            );
        }
    }

    #[test]
    fn an_end_between_grid_times_gets_its_own_last_scene() {
        // 0.123 s with 2 ms samples: scenes at 0, 10, …, 120 ms (13) and at the end.
        let run_end = 0.123;
        let (bytes, written) =
            recording_bytes(&short(run_end, 0.002), "stop", Decimation::FULL).expect("recording");
        let contents = read_contents(bytes.as_slice()).expect("readable");
        let scene_times = &contents.entities[&format!("/{WORLD}/contacts")].times;
        assert_eq!(scene_times.len(), written.scenes);
        assert_eq!(scene_times.last().copied(), Some(nanos(run_end)));
        let samples = &contents.entities["/plots/angles/alpha_deg"].times;
        assert_eq!(samples.len(), written.samples);
        assert_eq!(samples.last().copied(), Some(nanos(run_end)));
        // Grid scenes (0 … 120 ms) and the end.
        assert_eq!(written.scenes, 13 + 1);
    }

    #[test]
    fn a_thinned_recording_keeps_every_kth_sample_the_last_and_sparser_scenes() {
        // 0.5 s every 2 ms: 251 samples; at most 60 → every 5th (0, 10, …, 500 ms: 51), and
        // at most 20 scenes → one every 25 ms (21).
        let scenario = short(0.5, 0.002);
        let decimation = Decimation::at_most(&scenario, 60, 20);
        assert_eq!(decimation.sample_stride, 5);
        assert!((decimation.scene_interval_secs - 0.025).abs() < 1e-15);
        let (bytes, written) = recording_bytes(&scenario, "thin", decimation).expect("recording");
        assert_eq!(
            written,
            Written {
                samples: 51,
                scenes: 21,
                events: 0
            }
        );
        let contents = read_contents(bytes.as_slice()).expect("readable");
        let samples = &contents.entities["/plots/angles/alpha_deg"].times;
        assert_eq!(*samples, (0..51).map(|k| k * 10_000_000).collect());
        let scenes = &contents.entities[&format!("/{WORLD}/forces")].times;
        // The first 2 ms sample at or after each 25 ms: 0, 26, 50, 76, … ms.
        let at_or_after = |k: i64| (25 * k + 1) / 2 * 2 * 1_000_000;
        assert_eq!(*scenes, (0..21).map(at_or_after).collect());
        // 0.5 s every 3 ms: 167 grid samples and the end (168); every 3rd (0, 3, …, 165: 56)
        // misses the end, which is logged too.
        let scenario = short(0.5, 0.003);
        let decimation = Decimation::at_most(&scenario, 60, 20);
        assert_eq!(decimation.sample_stride, 3);
        let (bytes, written) = recording_bytes(&scenario, "end", decimation).expect("recording");
        assert_eq!(written.samples, 57);
        let contents = read_contents(bytes.as_slice()).expect("readable");
        let samples = &contents.entities["/plots/angles/alpha_deg"].times;
        assert_eq!(samples.last().copied(), Some(500_000_000));
        assert_eq!(samples.len(), 57);
        // Runs within the bounds are logged in full.
        assert_eq!(
            Decimation::at_most(&short(5.0, 0.001), 20_000, 2_000),
            Decimation::FULL
        );
    }

    #[test]
    fn undefined_quantities_are_left_out_not_logged_as_nan() {
        // The tactile law [24] has no γs: φ, γs and ΔN are NaN at every sample.
        let mut s = presets::get("fig4_tactile").expect("preset");
        s.duration_secs = 0.05;
        s.sample_interval_secs = 0.01;
        let (bytes, written) = recording_bytes(&s, "tactile", Decimation::FULL).expect("recording");
        let contents = read_contents(bytes.as_slice()).expect("readable");
        assert_eq!(written.samples, 6);
        assert!(!contents.entities.contains_key("/plots/angles/phi_deg"));
        assert!(!contents.entities.contains_key("/plots/shaping/gamma_s_deg"));
        assert_eq!(contents.entities["/plots/angles/phi0_deg"].times.len(), 6);
    }

    #[test]
    fn the_report_document_has_a_row_per_equilibrium_statement() {
        let run = crate::outputs::record::tests::paper_record(90.0, 0.3);
        let summary = Summary::of(&run);
        let md = report_markdown(&summary);
        assert!(md.starts_with("# paper: finished at t = 0.3000 s"), "{md}");
        for c in &summary.equilibrium {
            assert!(
                md.contains(&format!("| {} |", c.statement)),
                "{}",
                c.statement
            );
        }
        assert!(!summary.equilibrium.is_empty());
        let scenario = presets::get("fig7_shaping_90").expect("preset");
        let doc = scenario_markdown(&scenario);
        let json = doc
            .split("```json\n")
            .nth(1)
            .and_then(|rest| rest.split("\n```").next())
            .expect("a json block");
        assert_eq!(
            Scenario::from_json(json).expect("the JSON reads back"),
            scenario
        );
    }

    #[test]
    fn health_events_are_text_events_at_their_own_times() {
        let recorded = EventEntry {
            kind: "finger_singular",
            finger: Some(1),
            corner: None,
            time_secs: 0.121_167_610_4,
            action: "record",
        };
        let stop = EventEntry {
            kind: "left_smooth_region",
            finger: Some(2),
            corner: Some(3),
            time_secs: 0.25,
            action: "stop",
        };
        assert_eq!(
            event_text(&recorded),
            "finger_singular (finger 1) at t = 0.121167610 s: recorded"
        );
        assert_eq!(
            event_text(&stop),
            "left_smooth_region (finger 2, corner 3) at t = 0.250000000 s: stopped the run"
        );
        assert_eq!(
            (event_level(&recorded), event_level(&stop)),
            ("WARN", "ERROR")
        );
        let mut summary = Summary::of(&crate::outputs::record::tests::paper_record(90.0, 0.3));
        summary.events = vec![recorded.clone(), stop.clone()];
        summary.events_suppressed.insert("finger_singular", 7);
        let (rec, storage) = builder(Some("events")).memory().expect("memory");
        assert_eq!(log_events(&rec, &summary).expect("logged"), 3);
        let contents =
            read_contents(storage.drain_as_bytes().expect("bytes").as_slice()).expect("readable");
        let events = &contents.entities[&format!("/{EVENTS}")];
        assert!(events.other_timelines.is_empty(), "{events:?}");
        let row = |time: f64, text: String, level: &str| TextRow {
            time: Some(nanos(time)),
            text,
            level: Some(level.to_owned()),
        };
        assert_eq!(
            events.texts,
            [
                row(0.121_167_610_4, event_text(&recorded), "WARN"),
                row(0.25, event_text(&stop), "ERROR"),
                row(
                    summary.end_time_secs,
                    suppressed_text("finger_singular", 7),
                    "WARN"
                ),
            ]
        );
        // Nothing to log: no chunk.
        summary.events.clear();
        summary.events_suppressed.clear();
        let (rec, _) = builder(None).memory().expect("memory");
        assert_eq!(log_events(&rec, &summary).expect("nothing"), 0);
    }

    #[test]
    fn the_blueprint_has_a_text_log_view_of_the_events() {
        let (bytes, _) =
            recording_bytes(&short(0.02, 0.01), "views", Decimation::FULL).expect("recording");
        let contents = read_contents(bytes.as_slice()).expect("readable");
        let views = &contents.blueprint_views;
        assert_eq!(views.get("/events").map(String::as_str), Some("TextLog"));
        assert_eq!(
            views.get("/info/equilibrium").map(String::as_str),
            Some("TextDocument")
        );
        assert_eq!(
            views.get("/info/scenario").map(String::as_str),
            Some("TextDocument")
        );
        assert_eq!(views.get("/scene").map(String::as_str), Some("2D"));
        let series = views.values().filter(|c| *c == "TimeSeries").count();
        assert_eq!(series, GROUPS.len(), "{views:?}");
        // A run without events logs none.
        assert!(!contents.entities.contains_key(&format!("/{EVENTS}")));
    }

    #[test]
    fn bad_targets_give_errors_naming_them() {
        let dir = std::env::temp_dir().join(format!("grasplab-rerun-unit-{}", std::process::id()));
        let missing = dir.join("no/such/folder/x.rrd");
        let err = open(&Target::File(missing.clone()), None).expect_err("no folder");
        let text = err.to_string();
        assert!(text.contains(&missing.display().to_string()), "{text}");
        assert!(text.contains("No such file or directory"), "{text}");
        let err = open(&Target::Connect("http://localhost:9876".into()), None)
            .expect_err("not rerun+http");
        let text = err.to_string();
        assert!(
            text.contains("http://localhost:9876") && text.contains(EXAMPLE_URL),
            "{text}"
        );
        let err = open(
            &Target::Connect("rerun+http://127.0.0.1:9876/catalog".into()),
            None,
        )
        .expect_err("not /proxy");
        assert!(matches!(err, RerunError::Url { .. }), "{err}");
        // A port nobody listens on: taken, then closed again.
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free port")
            .port();
        let url = format!("rerun+http://127.0.0.1:{port}/proxy");
        let start = std::time::Instant::now();
        let err = open(&Target::Connect(url.clone()), None).expect_err("nothing listens");
        assert!(start.elapsed() < CONNECT_TIMEOUT + Duration::from_secs(1));
        let text = err.to_string();
        assert!(matches!(err, RerunError::NoViewer { .. }), "{text}");
        assert!(
            text.contains(&url) && text.contains("rerun --serve-grpc"),
            "{text}"
        );
    }

    #[test]
    fn a_listening_port_passes_the_check() {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
        let port = listener.local_addr().expect("addr").port();
        check_listening(&format!("rerun+http://127.0.0.1:{port}/proxy")).expect("listening");
        check_listening(&format!("rerun+http://localhost:{port}/proxy")).expect("by name");
    }
}
