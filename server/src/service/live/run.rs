//! A started run of a session: the simulation (stepped on the blocking pool in interruptible
//! chunks), the pacing of its frames on the wall clock, the checks folded over its frames and
//! its `ended` message.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use sim_core::initial::InitialAdjustment;
use sim_core::live::LiveSimulation;
use sim_core::observe::{ChecksTracker, EquilibriumReport, Observables, SettleBands};
use sim_core::scenario::BuiltScenario;
use sim_core::simulation::Status;
use tokio::task::JoinHandle;
use tokio::time::Instant;

use super::messages::{EndedMessage, EventMessage, Frame, ServerMessage};
use super::protocol::Speed;
use crate::outputs::record::RunRecord;
use crate::outputs::summary::{EventEntry, Summary};

/// Simulated time advanced between two checks of the interrupt flag (s).
pub(super) const SUBSTEP_SIM_SECS: f64 = 0.02;

/// What a stepping task gives back: the simulation, and whether it reached its target.
pub(super) type Chunk = (LiveSimulation, bool);

/// Advances `sim` to `target` on the blocking pool, in sub-steps that check `interrupt`.
pub(super) fn spawn_chunk(
    mut sim: LiveSimulation,
    target: f64,
    interrupt: Arc<AtomicBool>,
) -> JoinHandle<Chunk> {
    tokio::task::spawn_blocking(move || {
        while sim.status() == Status::Running && sim.state().t_secs < target {
            if interrupt.load(Ordering::Relaxed) {
                return (sim, false);
            }
            let before = sim.state().t_secs;
            sim.advance((before + SUBSTEP_SIM_SECS).min(target), &mut |_| ());
            if sim.state().t_secs <= before && sim.status() == Status::Running {
                break;
            }
        }
        (sim, true)
    })
}

/// Folds the run checks over the frames, and keeps the last frame's observables.
#[derive(Clone, Debug, Default)]
pub(super) struct Tracker {
    pub(super) last: Option<Observables>,
    pub(super) checks: ChecksTracker,
    pub(super) frames: usize,
}

impl Tracker {
    pub(super) fn push(&mut self, o: &Observables) {
        self.checks.add(o);
        self.last = Some(*o);
        self.frames += 1;
    }
}

/// A started scenario.
pub(super) struct Run {
    /// The scenario as built, for `reset`.
    pub(super) built: BuiltScenario,
    pub(super) name: String,
    pub(super) n_joints: [usize; 2],
    pub(super) tip_radius_m: f64,
    /// `None` while a stepping task holds it.
    pub(super) sim: Option<LiveSimulation>,
    pub(super) speed: Speed,
    pub(super) frame_sim_secs: f64,
    pub(super) next_seq: u64,
    pub(super) paused: bool,
    /// The `ended` message is sent (or queued).
    pub(super) ended: bool,
    /// A frame computed ahead, waiting for its wall-clock time.
    pub(super) held: Option<(Frame, Instant)>,
    /// The held frame is the last one.
    pub(super) ending: bool,
    /// Wall-clock instant and simulated time that pace the stream.
    pub(super) anchor: (Instant, f64),
    pub(super) tracker: Tracker,
    pub(super) interrupt: Arc<AtomicBool>,
    pub(super) adjustment: InitialAdjustment,
    /// Entries of the simulation's event log already turned into `event` messages.
    pub(super) events_seen: usize,
    /// `event` messages to send before the next frame (or `ended`).
    pub(super) pending_events: Vec<String>,
}

impl Run {
    pub(super) fn t(&self) -> f64 {
        self.sim.as_ref().map_or(f64::NAN, |s| s.state().t_secs)
    }

    pub(super) fn due(&self, t: f64) -> Instant {
        match self.speed {
            Speed::Factor(f) => {
                let ahead = ((t - self.anchor.1) / f).max(0.0);
                self.anchor.0 + Duration::from_secs_f64(ahead.min(1e6))
            }
            Speed::Max => Instant::now(),
        }
    }

    /// The frame of the current state; the events new since the last frame wait in
    /// `pending_events` to go out before it.
    pub(super) fn frame(&mut self) -> Option<Frame> {
        let sim = self.sim.as_ref()?;
        let obs = sim.observables();
        let log = sim.simulation().events().events();
        for e in &log[self.events_seen.min(log.len())..] {
            self.pending_events.push(
                ServerMessage::Event(EventMessage {
                    t: obs.t_secs,
                    event: EventEntry::of(e),
                })
                .to_text(),
            );
        }
        self.events_seen = log.len();
        self.tracker.push(&obs);
        let seq = self.next_seq;
        self.next_seq += 1;
        Some(Frame {
            seq,
            dropped: 0,
            n_joints: self.n_joints,
            obs,
        })
    }

    pub(super) fn ended_message(&self, status: &str) -> String {
        let sim_status = self
            .sim
            .as_ref()
            .map_or(Status::Running, LiveSimulation::status);
        let last = self.tracker.last;
        let report = match (&self.sim, last) {
            (Some(sim), Some(o)) => sim.equilibrium_theory().map(|theory| {
                EquilibriumReport::new(theory, self.tip_radius_m, &[o], SettleBands::default())
            }),
            _ => None,
        };
        let record = RunRecord {
            name: self.name.clone(),
            status: sim_status,
            events: self
                .sim
                .as_ref()
                .map(|s| s.simulation().events().clone())
                .unwrap_or_default(),
            adjustment: self.adjustment,
            n_joints: self.n_joints,
            samples: last.into_iter().collect(),
            report,
            checks: self.tracker.checks.checks(),
            scenes: None,
            trajectory_hash: None,
        };
        let mut summary = Summary::of(&record);
        summary.samples = self.tracker.frames;
        ServerMessage::Ended(EndedMessage {
            status,
            t: self.t(),
            summary,
        })
        .to_text()
    }
}
