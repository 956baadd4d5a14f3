//! Logging a run: one scalar series per column of sim-core's column table, under its panel
//! (`plots/<panel>/<key>`), and the logger that sends samples and scenes as the run makes them.

use std::convert::Infallible;
use std::ops::ControlFlow;

use rerun::log::TimeColumn;
use rerun::{RecordingStream, Scalars, TextDocument};
use sim_core::columns::{Column, ColumnTable};
use sim_core::observe::{Observables, Scene};
use sim_core::scenario::Scenario;
use sim_core::simulation::SampleView;

use super::blueprint::send_blueprint;
use super::documents::report_markdown;
use super::events::log_events;
use super::scene::{SceneChunks, log_static};
use super::{
    CONTOUR_POINTS, Decimation, FLUSH_EVERY_SAMPLES, REPORT_DOC, RerunError, TIME_EPS_SECS,
    TIMELINE, Written, nanos,
};
use crate::outputs::record::{RunRecord, record_observed};
use crate::outputs::summary::Summary;

/// The entity path of a per-sample column's series: `plots/<panel>/<key>` (sim-core's column
/// table: its panel and key; values in SI units, angles in radians), for the columns that have
/// a panel (all but `t_s`).
pub fn series_path(column: &Column) -> Option<String> {
    column
        .quantity
        .panel
        .map(|panel| format!("plots/{panel}/{}", column.key))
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
    let sim = scenario.build()?.start()?;
    let fingers = sim.model().fingers();
    let n_joints = [fingers[0].n_joints(), fingers[1].n_joints()];
    send_blueprint(rec)?;
    rec.send_recording_name(scenario.name.as_str())
        .map_err(RerunError::log)?;
    log_static(rec, scenario)?;
    // Out of the batcher before the run's chunks: a viewer reading the stream in order has the
    // layout, the styles and the mirror before the first scene.
    rec.flush_async().map_err(RerunError::log)?;
    let mut logger = Logger::new(rec, n_joints, decimation);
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
/// One scalar series (a column of the table) with its unsent values.
struct Series {
    path: String,
    /// Its place in a row of [`ColumnTable::sample_values`].
    column: usize,
    times: Vec<i64>,
    values: Vec<f64>,
}

/// Logs samples and scenes as a run makes them; keeps the first error (the run goes on).
struct Logger<'a> {
    rec: &'a RecordingStream,
    table: ColumnTable,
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
    fn new(rec: &'a RecordingStream, n_joints: [usize; 2], decimation: Decimation) -> Self {
        let table = ColumnTable::new(n_joints);
        let series: Vec<Series> = table
            .samples()
            .iter()
            .enumerate()
            .filter_map(|(column, c)| {
                Some(Series {
                    path: series_path(c)?,
                    column,
                    times: Vec::new(),
                    values: Vec::new(),
                })
            })
            .collect();
        Self {
            rec,
            table,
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
        if self.seen.is_multiple_of(self.decimation.sample_stride) {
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
        self.table.sample_values(o, &mut self.columns);
        for s in &mut self.series {
            let v = self.columns[s.column];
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
            && !self
                .seen
                .saturating_sub(1)
                .is_multiple_of(self.decimation.sample_stride)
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
