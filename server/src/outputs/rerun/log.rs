//! Logging a run: the scalar groups (one time-series panel each), the series of each column, and
//! the logger that sends samples and scenes as the run makes them.

use std::convert::Infallible;
use std::ops::ControlFlow;

use rerun::log::TimeColumn;
use rerun::{RecordingStream, Scalars, TextDocument};
use sim_core::control::Controller as _;
use sim_core::math::rad_to_deg;
use sim_core::observe::{Observables, Scene, column_names};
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
