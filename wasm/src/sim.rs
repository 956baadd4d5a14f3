//! The [`Sim`] class: one run of a scenario in the page, its kept samples and the laws that
//! were in charge.

use sim_core::columns::ColumnTable;
use sim_core::control::{ControlLaw, Controller as _};
use sim_core::equilibrium::{EquilibriumOptions, EquilibriumPrediction, predict_for_law};
use sim_core::hash::TrajectoryHash;
use sim_core::live::{LiveSimulation, ParameterChange};
use sim_core::observe::{EquilibriumReport, Observables, SettleBands};
use sim_core::pipeline::State;
use sim_core::scenario::{BuiltScenario, Scenario, presets};
use sim_core::simulation::{SampleView, Status};
use wasm_bindgen::prelude::*;

use crate::scene::{derived, flat_scene, scene_of};
use crate::{Error, error, json, unknown_preset};

/// Samples kept by default for [`Sim::samples_since`] (about 25 MB for the paper's hand).
pub const DEFAULT_HISTORY_LIMIT: usize = 50_000;

/// One run of a scenario, advanced on demand, with the samples it produced.
#[wasm_bindgen]
pub struct Sim {
    /// The scenario's name.
    name: String,
    /// The validated scenario, kept to start again on [`Sim::reset`].
    built: BuiltScenario,
    run: LiveSimulation,
    /// Joints per finger.
    n_joints: [usize; 2],
    /// The columns of a sample row.
    table: ColumnTable,
    /// Kept sample rows, flat; the first is sample number `first_kept`.
    rows: Vec<f64>,
    first_kept: usize,
    /// The state of each kept row (for [`Sim::scene_at`]).
    states: Vec<State>,
    /// The laws in charge, each with the number of the first sample it produced and the time
    /// it took over (s).
    laws: Vec<(usize, f64, ControlLaw)>,
    /// Samples produced so far.
    n_samples: usize,
    history_limit: usize,
    hash: TrajectoryHash,
}

impl core::fmt::Debug for Sim {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Sim")
            .field("run", &self.run)
            .field("n_samples", &self.n_samples)
            .finish_non_exhaustive()
    }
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
        let run = LiveSimulation::start(built.clone()).map_err(error)?;
        let laws = vec![(0, f64::NEG_INFINITY, *run.law())];
        let fingers = built.model.fingers();
        let n_joints = [fingers[0].n_joints(), fingers[1].n_joints()];
        Ok(Self {
            name: scenario.name.clone(),
            built,
            run,
            n_joints,
            table: ColumnTable::new(n_joints),
            rows: Vec::new(),
            states: Vec::new(),
            laws,
            first_kept: 0,
            n_samples: 0,
            history_limit: DEFAULT_HISTORY_LIMIT,
            hash: TrajectoryHash::new(),
        })
    }

    /// Starts the same scenario again from its initial state, forgetting every sample.
    ///
    /// # Errors
    /// Not in practice: the scenario started once already.
    pub fn reset(&mut self) -> Result<(), Error> {
        self.run = LiveSimulation::start(self.built.clone()).map_err(error)?;
        self.laws = vec![(0, f64::NEG_INFINITY, *self.run.law())];
        self.rows.clear();
        self.states.clear();
        self.first_kept = 0;
        self.n_samples = 0;
        self.hash = TrajectoryHash::new();
        Ok(())
    }

    /// Advances the run by `span_secs` of simulated time (or to its end, or to the event that
    /// stops it), keeping the new samples; returns how many there were. A span that is not
    /// finite and positive advances nothing. The run takes whole integrator steps, so it may
    /// end up to one step past the span, and the spans never change the trajectory's bits.
    pub fn advance(&mut self, span_secs: f64) -> usize {
        if !(span_secs.is_finite() && span_secs > 0.0) {
            return 0;
        }
        self.advance_to(self.run.state().t_secs + span_secs)
    }

    /// Advances the run to the simulated time `t_secs` (see [`Sim::advance`]); a time not
    /// later than now advances nothing. Returns the number of new samples.
    #[wasm_bindgen(js_name = advanceTo)]
    pub fn advance_to(&mut self, t_secs: f64) -> usize {
        if t_secs.is_nan() || t_secs <= self.run.state().t_secs {
            return 0;
        }
        let before = self.n_samples;
        let (rows, states, hash, count) = (
            &mut self.rows,
            &mut self.states,
            &mut self.hash,
            &mut self.n_samples,
        );
        let table = &self.table;
        self.run.advance(t_secs, &mut |view| {
            hash.add_sample(view);
            table.sample_values(&Observables::from_view(view), rows);
            states.push(*view.state);
            *count += 1;
        });
        self.trim_history();
        self.n_samples - before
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
        self.laws
            .push((self.n_samples, self.run.state().t_secs, *self.run.law()));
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

    /// Drops the oldest rows beyond the history limit (half of the limit at a time, so that
    /// the copy is rare).
    fn trim_history(&mut self) {
        let kept = self.n_samples - self.first_kept;
        if kept > self.history_limit {
            let drop = kept - self.history_limit / 2;
            self.rows.drain(..drop * self.table.samples().len());
            self.states.drain(..drop);
            self.first_kept += drop;
        }
    }

    /// How many samples are kept for [`Sim::samples_since`] (default
    /// [`DEFAULT_HISTORY_LIMIT`], at least 1); older ones are dropped, the hash still sees all.
    #[wasm_bindgen(js_name = setHistoryLimit)]
    pub fn set_history_limit(&mut self, samples: usize) {
        self.history_limit = samples.max(1);
        self.trim_history();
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
        self.n_joints.to_vec()
    }

    /// The columns of [`Sim::observables`] and of the rows of [`Sim::samples_since`].
    #[wasm_bindgen(js_name = columnNames)]
    pub fn column_names(&self) -> Vec<String> {
        self.table.samples().iter().map(|c| c.key.clone()).collect()
    }

    /// The column table of this run's hand as JSON: every column's key, unit, label,
    /// description and panel, the run-wide quantities, the plot panels and the paper's figures
    /// (sim-core's `TableDocument`, as `GET /api/v1/schema/columns.json` serves it).
    #[wasm_bindgen(js_name = columnTable)]
    pub fn column_table(&self) -> String {
        crate::json::to_text(&self.table.document())
    }

    /// Values per observables row.
    #[wasm_bindgen(js_name = columnCount)]
    pub fn column_count(&self) -> usize {
        self.table.samples().len()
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
        let mut out = Vec::with_capacity(self.table.samples().len());
        self.table.sample_values(
            &Observables::from_view(&self.run.simulation().view()),
            &mut out,
        );
        out
    }

    /// Samples produced so far (the hash covers all of them).
    #[wasm_bindgen(js_name = sampleCount)]
    pub fn sample_count(&self) -> usize {
        self.n_samples
    }

    /// The number of the oldest sample still kept.
    #[wasm_bindgen(js_name = firstKeptSample)]
    pub fn first_kept_sample(&self) -> usize {
        self.first_kept
    }

    /// The kept samples numbered `k` and later, row after row ([`Sim::column_count`] values
    /// each, in the order of [`Sim::column_names`]). Samples older than
    /// [`Sim::first_kept_sample`] are gone; pass `sampleCount()` of the last call to get only
    /// the new ones.
    #[wasm_bindgen(js_name = samplesSince)]
    pub fn samples_since(&self, k: usize) -> Vec<f64> {
        let from = k.max(self.first_kept) - self.first_kept;
        let start = from
            .saturating_mul(self.table.samples().len())
            .min(self.rows.len());
        self.rows[start..].to_vec()
    }

    /// What to draw at the current state, flat (m, N):
    /// `[t, r, n1, n2, m, joints1 (n1 + 1 points), joints2 (n2 + 1 points), contour (m points),
    /// p_o, contact points (2), contact forces on the object (2), inward normals n_ci (2),
    /// tangents t_ci (2), normal parts f_i n_ci (2), tangential parts λ_i t_ci (2)]`,
    /// every point or vector as `x, y`, in the world frame. A finger's points run from its base
    /// to its fingertip centre; the contour (counter-clockwise, closed) has `contour_points`
    /// points (at least 3).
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
    /// timeline. The derived data are computed again from the kept state with the law that was
    /// in charge then.
    ///
    /// # Errors
    /// When sample `k` is not kept, or its state cannot be evaluated again.
    #[wasm_bindgen(js_name = sceneAt)]
    pub fn scene_at(&self, k: usize, contour_points: usize) -> Result<Vec<f64>, Error> {
        let state = k
            .checked_sub(self.first_kept)
            .and_then(|i| self.states.get(i))
            .ok_or_else(|| {
                Error(format!(
                    "sample: {k} is not kept (kept: {} to {})",
                    self.first_kept,
                    self.n_samples.saturating_sub(1)
                ))
            })?;
        let law = self
            .laws
            .iter()
            .rev()
            .find(|(first, _, _)| *first <= k)
            .map_or(&self.laws[0].2, |(_, _, law)| law);
        let model = self.run.simulation().model();
        let data = derived(model, law, state).map_err(|e| Error(format!("sample: {e}")))?;
        let view = SampleView {
            model,
            controller: law,
            state,
            data: &data,
        };
        Ok(flat_scene(&view, contour_points))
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
        let o = self.table.sample_of(row).ok_or_else(|| {
            Error(format!(
                "row: {} values, expected {} (the columns of columnNames())",
                row.len(),
                self.table.samples().len()
            ))
        })?;
        let law = self
            .laws
            .iter()
            .rev()
            .find(|(_, from, _)| *from < o.t_secs)
            .map_or(&self.laws[0].2, |(_, _, law)| law);
        let Some(theory) = law.equilibrium_theory() else {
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
        format!("{:016x}", self.hash.finish())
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
        let mut out = Vec::with_capacity(self.table.samples().len());
        self.table.sample_values(&o, &mut out);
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
