//! The live run, one type for the server's WebSocket sessions and the browser's wasm `Sim`: [`LiveSimulation`] advances a scenario as far as its caller says (no clock here), takes parameter changes while it runs, resets, and keeps a bounded history of its sample rows, the trajectory hash and the run checks of the batch run; invariants: a change is validated in full before anything is installed and never touches the state, and an uninterrupted live run has the batch run's samples, hash and checks, however it is advanced.
//!
//! - `change.rs`: [`ParameterChange`] (γs with a Remark-1 ramp, `f_d`, `k_v`, sensor error),
//!   its validation against the law in charge, and [`LawParameters`];
//! - `history.rs`: [`SampleHistory`], the ring of the newest sample rows;
//! - this file: [`LiveSimulation`].
//!
//! A sample row holds a sample's values in the order of the hand's [`ColumnTable`] (sim-core's
//! column vocabulary); the run checks are folded sample by sample ([`ChecksTracker`]); rows are numbered from the run's first sample (0 at `t = 0`), and the
//! history keeps the newest [`LiveSimulation::history`]`().capacity()` of them, so that a reader
//! that takes the rows since the number it saw last ([`SampleHistory::copy_since`]) knows how
//! many it missed.

mod change;
mod history;

pub use change::{
    DEFAULT_GAMMA_RAMP_SECS, LawParameters, ParameterChange, ParameterError, RampProfile, law_name,
    ramp,
};
pub use history::SampleHistory;

use crate::columns::ColumnTable;
use crate::control::{ControlLaw, Controller, EquilibriumTheory};
use crate::hash::TrajectoryHash;
use crate::observe::{ChecksTracker, Observables, RunChecks};
use crate::pipeline::State;
use crate::scenario::{BuiltScenario, ScenarioError};
use crate::simulation::{Simulation, Status};

/// Sample rows kept by default (about 22 MB for the paper's hand).
pub const DEFAULT_HISTORY_SAMPLES: usize = 50_000;

/// Laws kept for [`LiveSimulation::law_at`]; the oldest are forgotten beyond.
const MAX_LAWS: usize = 1024;

/// A running scenario with the law in charge (so that its parameters can change while it
/// runs), its newest sample rows, and what the batch run reports of every sample: the
/// trajectory hash and the run checks.
#[derive(Debug)]
pub struct LiveSimulation {
    /// The scenario as built, to start again on [`LiveSimulation::reset`].
    built: BuiltScenario,
    sim: Simulation,
    law: ControlLaw,
    /// The laws in charge, each with the time it took over (the first: −∞).
    laws: Vec<(f64, ControlLaw)>,
    n_joints: [usize; 2],
    /// The columns of a sample row.
    table: ColumnTable,
    history: SampleHistory,
    hash: TrajectoryHash,
    checks: ChecksTracker,
    /// The newest sample.
    last: Option<Observables>,
    /// Scratch for one row.
    row: Vec<f64>,
}

impl LiveSimulation {
    /// Starts a built scenario (see [`BuiltScenario::start`]), keeping up to
    /// [`DEFAULT_HISTORY_SAMPLES`] sample rows.
    ///
    /// # Errors
    /// [`ScenarioError::InitialState`] when the initial pose cannot be made consistent.
    pub fn start(built: BuiltScenario) -> Result<Self, ScenarioError> {
        Self::with_history(built, DEFAULT_HISTORY_SAMPLES)
    }

    /// [`LiveSimulation::start`] keeping up to `samples` rows (at least 1).
    ///
    /// # Errors
    /// As [`LiveSimulation::start`].
    pub fn with_history(built: BuiltScenario, samples: usize) -> Result<Self, ScenarioError> {
        let law = built.law;
        let fingers = built.model.fingers();
        let n_joints = [fingers[0].n_joints(), fingers[1].n_joints()];
        let table = ColumnTable::new(n_joints);
        let width = table.samples().len();
        Ok(Self {
            sim: built.clone().start()?,
            built,
            law,
            laws: vec![(f64::NEG_INFINITY, law)],
            n_joints,
            table,
            history: SampleHistory::new(width, samples),
            hash: TrajectoryHash::new(),
            checks: ChecksTracker::default(),
            last: None,
            row: Vec::with_capacity(width),
        })
    }

    /// Starts the scenario again from its initial state with its own law: no samples, a fresh
    /// hash, checks and event log (the history keeps its capacity).
    ///
    /// # Errors
    /// Not in practice: the scenario started once already.
    pub fn reset(&mut self) -> Result<(), ScenarioError> {
        self.sim = self.built.clone().start()?;
        self.law = self.built.law;
        self.laws = vec![(f64::NEG_INFINITY, self.law)];
        self.history.clear();
        self.hash = TrajectoryHash::new();
        self.checks = ChecksTracker::default();
        self.last = None;
        Ok(())
    }

    /// Advances to the simulated time `t_until_secs` (clamped to the duration) or the event
    /// that stops the run, keeping every new sample (see [`Simulation::advance`]: whole
    /// integrator steps, so the spans a run is advanced by never change its bits). The first
    /// call makes sample 0, the initial state, also when `t_until_secs` is now. NaN advances
    /// nothing.
    pub fn advance(&mut self, t_until_secs: f64) -> Status {
        if t_until_secs.is_nan() {
            return self.sim.status();
        }
        let table = &self.table;
        let (history, hash, checks, last, row) = (
            &mut self.history,
            &mut self.hash,
            &mut self.checks,
            &mut self.last,
            &mut self.row,
        );
        self.sim.advance(t_until_secs, &mut |view| {
            let o = Observables::from_view(view);
            hash.add_sample(view);
            checks.add(&o);
            row.clear();
            table.sample_values(&o, row);
            history.push(row);
            *last = Some(o);
        })
    }

    /// Advances by `span_secs` of simulated time from now (see [`LiveSimulation::advance`]); a
    /// span that is not finite and positive advances nothing.
    pub fn advance_by(&mut self, span_secs: f64) -> Status {
        if span_secs.is_finite() && span_secs > 0.0 {
            self.advance(self.sim.state().t_secs + span_secs)
        } else {
            self.sim.status()
        }
    }

    /// Applies `change` at the current time: validates it against the law in charge, then
    /// installs the updated law. The state (and with it the controller memory, e.g. the
    /// estimator's `φ_i(0)`) is kept.
    ///
    /// # Errors
    /// [`ParameterError`] naming the field (nothing is changed), or, under the field `.`, a
    /// run that has already ended.
    pub fn apply(&mut self, change: &ParameterChange) -> Result<LawParameters, ParameterError> {
        if self.sim.status() != Status::Running {
            return Err(ParameterError::new(
                ".",
                format!("the run has ended ({})", self.sim.status().key()),
            ));
        }
        let t = self.sim.state().t_secs;
        let law = change.apply_to(&self.law, t)?;
        self.law = law;
        self.sim.set_controller(Box::new(law));
        if self.laws.len() >= MAX_LAWS {
            self.laws.remove(0);
        }
        self.laws.push((t, law));
        Ok(self.parameters())
    }

    /// The simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// The scenario as built (what [`LiveSimulation::reset`] starts again).
    pub fn built(&self) -> &BuiltScenario {
        &self.built
    }

    /// The law in charge.
    pub fn law(&self) -> &ControlLaw {
        &self.law
    }

    /// The law that made the samples at time `t_secs` (a change at `t` takes over after the
    /// samples at `t`); the oldest of the last 1024 for earlier times.
    pub fn law_at(&self, t_secs: f64) -> &ControlLaw {
        self.laws
            .iter()
            .rev()
            .find(|(from, _)| *from < t_secs)
            .map_or(&self.laws[0].1, |(_, law)| law)
    }

    /// The law's parameters now.
    pub fn parameters(&self) -> LawParameters {
        LawParameters::of(&self.law, self.sim.state().t_secs)
    }

    /// The law's equilibrium theory, if any (see [`Controller::equilibrium_theory`]).
    pub fn equilibrium_theory(&self) -> Option<EquilibriumTheory> {
        self.law.equilibrium_theory()
    }

    /// The current state.
    pub fn state(&self) -> &State {
        self.sim.state()
    }

    /// Where the run stands.
    pub fn status(&self) -> Status {
        self.sim.status()
    }

    /// The observables of the current state (between samples, too).
    pub fn observables(&self) -> Observables {
        Observables::from_view(&self.sim.view())
    }

    /// Joints per finger.
    pub fn n_joints(&self) -> [usize; 2] {
        self.n_joints
    }

    /// The names of a row's values (the keys of the hand's column table).
    pub fn column_names(&self) -> Vec<String> {
        self.table.samples().iter().map(|c| c.key.clone()).collect()
    }

    /// The column table of a row.
    pub fn table(&self) -> &ColumnTable {
        &self.table
    }

    /// The newest sample rows.
    pub fn history(&self) -> &SampleHistory {
        &self.history
    }

    /// Keeps at most `samples` rows from now on (at least 1).
    pub fn set_history_capacity(&mut self, samples: usize) {
        self.history.set_capacity(samples);
    }

    /// Forgets the rows older than sample `k` (a reader that took them needs them no more; the
    /// history then holds only what is still to be read).
    pub fn forget_samples_before(&mut self, k: u64) {
        self.history.forget_before(k);
    }

    /// Samples made so far (kept or not).
    pub fn sample_count(&self) -> u64 {
        self.history.end()
    }

    /// The newest sample, in full.
    pub fn last_sample(&self) -> Option<&Observables> {
        self.last.as_ref()
    }

    /// The trajectory hash of every sample so far (as the batch run's: sim-core's
    /// [`TrajectoryHash::add_sample`] of each).
    pub fn trajectory_hash(&self) -> u64 {
        self.hash.finish()
    }

    /// The run checks over every sample so far (as the batch run's
    /// [`RunChecks::from_samples`]).
    pub fn checks(&self) -> RunChecks {
        self.checks.checks()
    }
}

#[cfg(test)]
mod tests;
