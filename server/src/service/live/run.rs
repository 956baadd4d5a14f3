//! A started run of a session: sim-core's [`LiveSimulation`] (stepped on the blocking pool in
//! interruptible chunks; it keeps the newest sample rows, the hash and the checks), the pacing
//! of its frames on the wall clock, the subscription the frames follow, and its `ended`
//! message.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use sim_core::live::LiveSimulation;
use sim_core::observe::{EquilibriumReport, SettleBands};
use sim_core::simulation::Status;
use tokio::sync::OwnedSemaphorePermit;
use tokio::task::JoinHandle;
use tokio::time::Instant;

use super::limits::START_TRANSIENT_SECS;
use super::messages::{EndedMessage, EventMessage, Frame, ServerMessage};
use super::protocol::{Speed, Subscription};
use crate::outputs::record::RunRecord;
use crate::outputs::summary::{EventEntry, Summary};

/// Simulated time advanced between two checks of the interrupt flag (s).
pub(super) const SUBSTEP_SIM_SECS: f64 = 0.02;

/// What a stepping task gives back: the simulation, and whether it reached its target. Boxed:
/// it moves to the blocking pool and back for every frame (3 KB unboxed).
pub(super) type Chunk = (Box<LiveSimulation>, bool);

/// Advances `sim` to `target` on the blocking pool, in sub-steps that check `interrupt`.
pub(super) fn spawn_chunk(
    mut sim: Box<LiveSimulation>,
    target: f64,
    interrupt: Arc<AtomicBool>,
) -> JoinHandle<Chunk> {
    tokio::task::spawn_blocking(move || {
        while sim.status() == Status::Running && sim.state().t_secs < target {
            if interrupt.load(Ordering::Relaxed) {
                return (sim, false);
            }
            let before = sim.state().t_secs;
            sim.advance((before + SUBSTEP_SIM_SECS).min(target));
            if sim.state().t_secs <= before && sim.status() == Status::Running {
                break;
            }
        }
        (sim, true)
    })
}

/// A started scenario.
pub(super) struct Run {
    pub(super) name: String,
    /// `None` while a stepping task holds it.
    pub(super) sim: Option<Box<LiveSimulation>>,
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
    /// The time of the last frame made (s): the stream's time.
    pub(super) stream_secs: f64,
    /// Wall-clock instant and simulated time that pace the stream.
    pub(super) anchor: (Instant, f64),
    pub(super) interrupt: Arc<AtomicBool>,
    /// The frames' columns and format.
    pub(super) subscription: Subscription,
    /// The number of the next sample to put in a frame.
    pub(super) next_sample: u64,
    /// Entries of the simulation's event log already turned into `event` messages.
    pub(super) events_seen: usize,
    /// `event` messages to send before the next frame (or `ended`).
    pub(super) pending_events: Vec<String>,
    /// The run's place among the starting runs, until it passes [`START_TRANSIENT_SECS`].
    pub(super) starting: Option<OwnedSemaphorePermit>,
}

impl Run {
    /// Frames are still to come: the simulation runs, or has samples no frame took yet.
    pub(super) fn streaming(&self) -> bool {
        self.sim
            .as_ref()
            .is_some_and(|s| s.status() == Status::Running || self.next_sample < s.history().end())
    }

    /// The stream's time: that of the last frame made. The simulation may be ahead of it by up
    /// to one integrator step (`LiveSimulation::advance` takes whole steps); a parameter change
    /// applies at the simulation's time.
    pub(super) fn t(&self) -> f64 {
        self.stream_secs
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

    /// Gives back the run's place among the starting runs once its start is behind it (or
    /// the run ended).
    pub(super) fn leave_start(&mut self) {
        let behind = self.sim.as_ref().is_some_and(|s| {
            s.state().t_secs >= START_TRANSIENT_SECS || s.status() != Status::Running
        });
        if behind {
            self.starting = None;
        }
    }

    /// Back to the start of the stream (after the simulation's reset).
    pub(super) fn restart_stream(&mut self) {
        self.held = None;
        self.ended = false;
        self.ending = false;
        self.next_seq = 0;
        self.next_sample = 0;
        self.stream_secs = 0.0;
        self.anchor = (Instant::now(), 0.0);
        self.events_seen = 0;
        self.pending_events.clear();
    }

    /// The frame of the samples made since the previous frame (what the session's history
    /// still holds of them, which it then forgets); the events new since the last frame wait in `pending_events` to
    /// go out before it.
    pub(super) fn frame(&mut self) -> Option<Frame> {
        let sim = self.sim.as_mut()?;
        // A step may end past the frame's time (`dopri5_rodas4` on a settled grasp takes steps
        // of up to 0.1 s): the frame takes the samples up to its time and leaves the rest to the
        // next ones, so the stream keeps its pace whatever the steps, also after the run's end.
        // The frame that reaches the end (or stop) time takes every sample left.
        let target = self.next_seq as f64 * self.frame_sim_secs;
        let t_sim = sim.state().t_secs;
        let t = t_sim.min(target);
        let until = if sim.status() == Status::Running || target < t_sim {
            let interval = sim.simulation().options().sample_interval_secs;
            #[expect(
                clippy::cast_possible_truncation,
                clippy::cast_sign_loss,
                reason = "a sample number: t and the interval are finite and positive"
            )]
            let last = libm::floor(t / interval + 1e-9) as u64;
            last + 1
        } else {
            u64::MAX
        };
        self.stream_secs = t;
        let log = sim.simulation().events().events();
        for e in &log[self.events_seen.min(log.len())..] {
            self.pending_events.push(
                ServerMessage::Event(EventMessage {
                    t,
                    event: EventEntry::of(e),
                })
                .to_text(),
            );
        }
        self.events_seen = log.len();
        let mut frame = Frame::new(
            self.next_seq,
            t,
            self.subscription.names.len(),
            self.subscription.format,
        );
        let history = sim.history();
        let (first, count) = history.copy_range(
            self.next_sample,
            until,
            self.subscription.indices.as_deref(),
            &mut frame,
        );
        frame.first = first;
        frame.missed = first - self.next_sample;
        self.next_sample = first + count as u64;
        // The session's history holds only the rows no frame took yet.
        sim.forget_samples_before(self.next_sample);
        self.next_seq += 1;
        Some(frame)
    }

    /// The `ended` message: the summary of `grasplab run --json` with the run's checks and
    /// trajectory hash over every sample (the batch run's, for an uninterrupted run) and its
    /// equilibrium report at the last sample.
    /// `missed`: the samples this client will not get (lost from the session's history before
    /// a frame took them, or from its outbox before the writer did).
    pub(super) fn ended_message(&self, status: &str, missed: u64) -> String {
        let Some(sim) = self.sim.as_ref() else {
            return String::new();
        };
        let last = sim.last_sample().copied();
        let model = sim.simulation().model();
        let report = last.and_then(|o| {
            sim.equilibrium_theory().map(|theory| {
                EquilibriumReport::new(theory, model.tip_radius_m(), &[o], SettleBands::default())
            })
        });
        let record = RunRecord {
            name: self.name.clone(),
            status: sim.status(),
            events: sim.simulation().events().clone(),
            adjustment: *sim.simulation().initial_adjustment(),
            n_joints: sim.n_joints(),
            samples: last.into_iter().collect(),
            report,
            checks: sim.checks(),
            scenes: None,
            trajectory_hash: Some(sim.trajectory_hash()),
        };
        let mut summary = Summary::of(&record);
        summary.samples = usize::try_from(sim.sample_count()).unwrap_or(usize::MAX);
        ServerMessage::Ended(EndedMessage {
            status,
            t: self.t(),
            missed,
            summary,
        })
        .to_text()
    }
}
