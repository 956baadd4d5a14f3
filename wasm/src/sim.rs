//! The [`Sim`] class: one run of a scenario in the page, its kept samples and the laws that
//! were in charge.

use sim_core::control::Controller as _;
use sim_core::equilibrium::{EquilibriumOptions, EquilibriumPrediction, predict_for_law};
use sim_core::live::{DEFAULT_HISTORY_SAMPLES, LiveSimulation, ParameterChange};
use sim_core::observe::{EquilibriumReport, SettleBands};
use sim_core::scenario::{Scenario, presets};
use sim_core::simulation::{SampleView, Status};
use wasm_bindgen::prelude::*;

use crate::scene::{flat_scene, scene_of};
use crate::{Error, error, json, unknown_preset};

/// Samples kept by default for [`Sim::samples_since`] (about 22 MB for the paper's hand).
pub const DEFAULT_HISTORY_LIMIT: usize = DEFAULT_HISTORY_SAMPLES;

/// One run of a scenario, advanced on demand: sim-core's [`LiveSimulation`], which keeps the
/// newest sample rows, the trajectory hash, the checks and the laws that were in charge.
#[wasm_bindgen]
pub struct Sim {
    /// The scenario's name.
    name: String,
    run: LiveSimulation,
    /// Values per sample row (the column table's width).
    n_columns: usize,
}

impl core::fmt::Debug for Sim {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Sim")
            .field("run", &self.run)
            .finish_non_exhaustive()
    }
}

/// A count as JS sees it (a sample number; far below 2⁵³ in any run).
fn count(n: u64) -> usize {
    usize::try_from(n).unwrap_or(usize::MAX)
}

#[wasm_bindgen]
impl Sim {
    /// Parses, validates and starts a scenario given as JSON text.
    ///
    /// # Errors
    /// The scenario's error, its message starting with the field path.
    #[wasm_bindgen(constructor)]
    pub fn new(scenario_json: &str) -> Result<Sim, Error> {
        Self::from_scenario(&Scenario::from_json(scenario_json).map_err(error)?)
    }

    /// Starts the built-in scenario `name` (see [`presets()`](crate::presets())).
    ///
    /// # Errors
    /// When there is no such preset.
    #[wasm_bindgen(js_name = fromPreset)]
    pub fn from_preset(name: &str) -> Result<Sim, Error> {
        Self::from_scenario(&presets::get(name).ok_or_else(|| unknown_preset(name))?)
    }

    fn from_scenario(scenario: &Scenario) -> Result<Sim, Error> {
        let built = scenario.build().map_err(error)?;
        let run = LiveSimulation::start(built).map_err(error)?;
        Ok(Self {
            name: scenario.name.clone(),
            n_columns: run.history().width(),
            run,
        })
    }

    /// Starts the same scenario again from its initial state, forgetting every sample.
    ///
    /// # Errors
    /// Not in practice: the scenario started once already.
    pub fn reset(&mut self) -> Result<(), Error> {
        self.run.reset().map_err(error)
    }

    /// Advances the run by `span_secs` of simulated time (or to its end, or to the event that
    /// stops it), keeping the new samples; returns how many there were. A span that is not
    /// finite and positive advances nothing. The run takes whole integrator steps, so it may
    /// end up to one step past the span, and the spans never change the trajectory's bits.
    pub fn advance(&mut self, span_secs: f64) -> usize {
        let before = self.run.sample_count();
        self.run.advance_by(span_secs);
        count(self.run.sample_count() - before)
    }

    /// Advances the run to the simulated time `t_secs` (see [`Sim::advance`]); a time not
    /// later than now advances nothing. Returns the number of new samples.
    #[wasm_bindgen(js_name = advanceTo)]
    pub fn advance_to(&mut self, t_secs: f64) -> usize {
        if t_secs.is_nan() || t_secs <= self.run.state().t_secs {
            return 0;
        }
        let before = self.run.sample_count();
        self.run.advance(t_secs);
        count(self.run.sample_count() - before)
    }

    /// Runs to the end (the duration or the stopping event); returns the number of new samples.
    #[wasm_bindgen(js_name = runToEnd)]
    pub fn run_to_end(&mut self) -> usize {
        self.advance_to(f64::INFINITY)
    }

    /// Changes the law's parameters now, as the live WebSocket's `set` does: JSON with any of
    /// `gamma_s_deg` / `gamma_s_rad`, `gamma_s_ramp_secs`, `gamma_s_profile`, `f_d_n`, `kv`,
    /// `sensor_error_deg` (see `docs/live-protocol.md`). A γs change ramps from the current γs
    /// (Remark 1). Returns the law's parameters after the change, as JSON (see
    /// [`Sim::parameters`]).
    ///
    /// # Errors
    /// `field: reason` for a refused change (nothing is changed), or `.: the run has ended`.
    pub fn set(&mut self, change_json: &str) -> Result<String, Error> {
        let change = ParameterChange::from_json(change_json).map_err(error)?;
        let parameters = self.run.apply(&change).map_err(error)?;
        serde_json::to_string(&parameters).map_err(error)
    }

    /// The law's parameters now, as JSON: `{"law", "f_d_n", "kv": [k1, k2]}` and, by law,
    /// `gamma_s_deg`, `gamma_s_target_deg`, `gamma_s_settles_at_secs` (while γs moves),
    /// `sensor_error_deg`.
    ///
    /// # Errors
    /// Not in practice (the parameters are plain numbers).
    pub fn parameters(&self) -> Result<String, Error> {
        serde_json::to_string(&self.run.parameters()).map_err(error)
    }

    /// How many samples are kept for [`Sim::samples_since`] (default
    /// [`DEFAULT_HISTORY_LIMIT`], at least 1); older ones are dropped, the hash still sees all.
    #[wasm_bindgen(js_name = setHistoryLimit)]
    pub fn set_history_limit(&mut self, samples: usize) {
        self.run.set_history_capacity(samples);
    }

    /// `running`, `finished`, or why the run stopped (`contact_lost`, `slipping`,
    /// `left_smooth_region`, `contact_off_fingertip`, `fingertips_collide`, `finger_singular`
    /// (only when the scenario's `health` makes it stop; by default it is recorded, see
    /// [`Sim::events`]), `singular`, `diverged`).
    pub fn status(&self) -> String {
        self.run.status().key().to_owned()
    }

    /// The run's health events so far, in time order, as JSON: `[{"kind", "finger", "corner",
    /// "time_secs", "action"}]`, the keys of the server's run summary and of the live `event`
    /// message. Every recorded event (action `record`: the run went on, as after a finger's
    /// `finger_singular`; at most `sim_core::health::MAX_RECORDED_PER_KIND` of a kind, the rest
    /// counted in [`Sim::events_suppressed`]) and the stop, if the run stopped (the last
    /// entry, action `stop`). `finger` (1 or 2) and `corner` are `null` where they do not
    /// apply. [`Sim::reset`] starts a fresh log.
    pub fn events(&self) -> String {
        json::events(self.run.simulation().events())
    }

    /// The number of entries of [`Sim::events`] (cheap: read the events only when it grows).
    #[wasm_bindgen(js_name = eventCount)]
    pub fn event_count(&self) -> usize {
        self.run.simulation().events().events().len()
    }

    /// Recorded events of a kind beyond those [`Sim::events`] keeps, as JSON `{kind: count}`
    /// (only kinds with a count: `{}` unless a kind happened more than
    /// `sim_core::health::MAX_RECORDED_PER_KIND` times).
    #[wasm_bindgen(js_name = eventsSuppressed)]
    pub fn events_suppressed(&self) -> String {
        json::events_suppressed(self.run.simulation().events())
    }

    /// When the run stopped early (s); `undefined` while running or when finished.
    #[wasm_bindgen(js_name = stopTime)]
    pub fn stop_time(&self) -> Option<f64> {
        match self.run.status() {
            Status::Stopped { time_secs, .. } => Some(time_secs),
            Status::Running | Status::Finished => None,
        }
    }

    /// The current simulated time (s).
    pub fn time(&self) -> f64 {
        self.run.state().t_secs
    }

    /// The spacing of the samples (s): the scenario's `sample_interval_secs`.
    #[wasm_bindgen(js_name = sampleInterval)]
    pub fn sample_interval(&self) -> f64 {
        self.run.simulation().options().sample_interval_secs
    }

    /// The run's duration (s).
    pub fn duration(&self) -> f64 {
        self.run.simulation().options().duration_secs
    }

    /// The scenario's name.
    pub fn name(&self) -> String {
        self.name.clone()
    }

    /// Joints per finger, `[n1, n2]`.
    #[wasm_bindgen(js_name = jointCounts)]
    pub fn joint_counts(&self) -> Vec<usize> {
        self.run.n_joints().to_vec()
    }

    /// The columns of [`Sim::observables`] and of the rows of [`Sim::samples_since`].
    #[wasm_bindgen(js_name = columnNames)]
    pub fn column_names(&self) -> Vec<String> {
        self.run.column_names()
    }

    /// The column table of this run's hand as JSON: every column's key, unit, label,
    /// description and panel, the run-wide quantities, the plot panels and the paper's figures
    /// (sim-core's `TableDocument`, as `GET /api/v1/schema/columns.json` serves it).
    #[wasm_bindgen(js_name = columnTable)]
    pub fn column_table(&self) -> String {
        crate::json::to_text(&self.run.table().document())
    }

    /// Values per observables row.
    #[wasm_bindgen(js_name = columnCount)]
    pub fn column_count(&self) -> usize {
        self.n_columns
    }

    /// The current state: `[t, x…, ẋ…]` with `x = [q1…, q2…, x_o, y_o, θ_o]` (rad, m) and
    /// `ẋ` alike (rad/s, m/s), `1 + 2 (n1 + n2 + 3)` values.
    pub fn state(&self) -> Vec<f64> {
        let s = self.run.state();
        let n = self.run.simulation().model().n_dof();
        let mut out = Vec::with_capacity(1 + 2 * n);
        out.push(s.t_secs);
        out.extend_from_slice(&s.x[..n]);
        out.extend_from_slice(&s.xdot[..n]);
        out
    }

    /// The observables at the current state, in the order of [`Sim::column_names`].
    pub fn observables(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.n_columns);
        self.run
            .table()
            .sample_values(&self.run.observables(), &mut out);
        out
    }

    /// Samples produced so far (the hash covers all of them).
    #[wasm_bindgen(js_name = sampleCount)]
    pub fn sample_count(&self) -> usize {
        count(self.run.sample_count())
    }

    /// The number of the oldest sample still kept.
    #[wasm_bindgen(js_name = firstKeptSample)]
    pub fn first_kept_sample(&self) -> usize {
        count(self.run.history().first())
    }

    /// The kept samples numbered `k` and later, row after row ([`Sim::column_count`] values
    /// each, in the order of [`Sim::column_names`]). Samples older than
    /// [`Sim::first_kept_sample`] are gone; pass `sampleCount()` of the last call to get only
    /// the new ones.
    #[wasm_bindgen(js_name = samplesSince)]
    pub fn samples_since(&self, k: usize) -> Vec<f64> {
        let mut out = Vec::new();
        let k = u64::try_from(k).unwrap_or(u64::MAX);
        self.run.history().copy_since(k, None, &mut out);
        out
    }

    /// What to draw at the current state, flat (m, N):
    /// `[t, r, n1, n2, m, joints1 (n1 + 1 points), joints2 (n2 + 1 points), contour (m points),
    /// p_o, contact points (2), contact forces on the object (2), inward normals n_ci (2),
    /// tangents t_ci (2), normal parts f_i n_ci (2), tangential parts λ_i t_ci (2)]`,
    /// every point or vector as `x, y`, in the world frame. A finger's points run from its base
    /// to its fingertip centre; the contour (counter-clockwise, closed) has `contour_points`
    /// points (at least 3, at most sim-core's `MAX_CONTOUR_POINTS`, 65,536).
    pub fn scene(&self, contour_points: usize) -> Vec<f64> {
        flat_scene(&self.run.simulation().view(), contour_points)
    }

    /// What to draw at any state `x = [q1…, q2…, x_o, y_o, θ_o]` (rad, m; optionally followed
    /// by `ẋ`) at time `t_secs` with the contact forces `[f1, f2, λ1, λ2]` (N; zero when not
    /// given), laid out as [`Sim::scene`]: sim-core's kinematics and contact stages at `x` (as
    /// [`Geometry::scene_of`](crate::Geometry::scene_of)). For a kept sample's `x` and forces
    /// it is [`Sim::scene_at`] of that sample.
    ///
    /// # Errors
    /// `state: …` when `x` does not have `n1 + n2 + 3` (or twice as many) finite values;
    /// `forces: …` when the forces are not 4 values.
    #[wasm_bindgen(js_name = sceneOf)]
    #[expect(
        clippy::needless_pass_by_value,
        reason = "wasm-bindgen takes an optional array only by value"
    )]
    pub fn scene_of(
        &self,
        t_secs: f64,
        x: &[f64],
        forces: Option<Vec<f64>>,
        contour_points: usize,
    ) -> Result<Vec<f64>, Error> {
        scene_of(
            self.run.simulation().model(),
            self.run.law(),
            t_secs,
            x,
            forces.as_deref(),
            contour_points,
        )
    }

    /// What was drawn at sample `k` (a number between [`Sim::first_kept_sample`] and
    /// [`Sim::sample_count`]), laid out as [`Sim::scene`]: for scrubbing back along the
    /// timeline. The scene of the kept row's state and contact forces ([`Sim::scene_of`] of
    /// them), as the playground draws every row.
    ///
    /// # Errors
    /// When sample `k` is not kept.
    #[wasm_bindgen(js_name = sceneAt)]
    pub fn scene_at(&self, k: usize, contour_points: usize) -> Result<Vec<f64>, Error> {
        let history = self.run.history();
        let row: Vec<f64> = u64::try_from(k)
            .ok()
            .and_then(|k| history.row(k))
            .map(Iterator::collect)
            .ok_or_else(|| {
                Error(format!(
                    "sample: {k} is not kept (kept: {} to {})",
                    history.first(),
                    history.end().saturating_sub(1)
                ))
            })?;
        let n_joints = self.run.n_joints();
        let o = self
            .run
            .table()
            .sample_of(&row)
            .ok_or_else(|| Error("sample: a row of another layout".to_owned()))?;
        let [n1, n2] = n_joints;
        let x: Vec<f64> = o.q_rad[0][..n1]
            .iter()
            .chain(&o.q_rad[1][..n2])
            .chain(&o.object_pose)
            .copied()
            .collect();
        let [f1, f2] = o.normal_force_n;
        let [l1, l2] = o.tangential_force_n;
        scene_of(
            self.run.simulation().model(),
            self.run.law_at(o.t_secs),
            o.t_secs,
            &x,
            Some(&[f1, f2, l1, l2]),
            contour_points,
        )
    }

    /// The statements of section III-A that the law in charge at the row's time makes about
    /// the resting state, checked at one row of observables (in the order of
    /// [`Sim::column_names`]: a kept sample, the current state, or a live frame's row of the
    /// same scenario), as JSON: `[{"statement", "unit", "measured", "predicted",
    /// "difference", "tolerance", "holds"}]` in sim-core's units (`N`, `rad`, `m`); `[]` for a
    /// law without an equilibrium theory (the tactile law with a sensor error).
    ///
    /// # Errors
    /// When the row does not have [`Sim::column_count`] values.
    #[wasm_bindgen(js_name = equilibriumChecks)]
    pub fn equilibrium_checks(&self, row: &[f64]) -> Result<String, Error> {
        let o = self.run.table().sample_of(row).ok_or_else(|| {
            Error(format!(
                "row: {} values, expected {} (the columns of columnNames())",
                row.len(),
                self.n_columns
            ))
        })?;
        let Some(theory) = self.run.law_at(o.t_secs).equilibrium_theory() else {
            return Ok("[]".to_owned());
        };
        let tip_radius_m = self.run.simulation().model().tip_radius_m();
        let report = EquilibriumReport::new(theory, tip_radius_m, &[o], SettleBands::default());
        Ok(json::checks(&report))
    }

    /// The FNV-1a hash of the samples so far (time, `x`, `ẋ`, `[f1 f2 λ1 λ2]` of each, as
    /// sim-core's golden-hash test computes it), 16 hex digits: equal on every target.
    #[wasm_bindgen(js_name = trajectoryHash)]
    pub fn trajectory_hash(&self) -> String {
        format!("{:016x}", self.run.trajectory_hash())
    }

    /// The shaping controller's predicted resting state from the current state with the law
    /// in charge now (after a γs change: where the new γs leads), as observables in the order
    /// of [`Sim::column_names`]; found without integrating.
    ///
    /// # Errors
    /// When the law is not the shaping controller, or the predictor fails (the message says why).
    #[wasm_bindgen(js_name = predictEquilibrium)]
    pub fn predict_equilibrium(&self) -> Result<Vec<f64>, Error> {
        let prediction = self.prediction()?;
        let o = prediction
            .observables(self.run.simulation().model())
            .map_err(|e| Error(format!("equilibrium: {e}")))?;
        let mut out = Vec::with_capacity(self.n_columns);
        self.run.table().sample_values(&o, &mut out);
        Ok(out)
    }

    /// The predicted resting state of [`Sim::predict_equilibrium`] laid out as [`Sim::scene`]
    /// (contact forces at rest): the ghost a viewer draws.
    ///
    /// # Errors
    /// As [`Sim::predict_equilibrium`].
    #[wasm_bindgen(js_name = equilibriumScene)]
    pub fn equilibrium_scene(&self, contour_points: usize) -> Result<Vec<f64>, Error> {
        let prediction = self.prediction()?;
        let model = self.run.simulation().model();
        let data = prediction
            .data(model)
            .map_err(|e| Error(format!("equilibrium: {e}")))?;
        let view = SampleView {
            model,
            controller: &prediction.controller,
            state: &prediction.state,
            data: &data,
        };
        Ok(flat_scene(&view, contour_points))
    }
}

impl Sim {
    fn prediction(&self) -> Result<EquilibriumPrediction, Error> {
        predict_for_law(
            self.run.simulation().model(),
            self.run.law(),
            self.run.state(),
            &EquilibriumOptions::default(),
        )
        .map_err(|e| Error(format!("equilibrium: {e}")))
    }
}
