//! One WebSocket session: the loop that reads the client's messages, executes them against
//! its run, paces and sends the frames, pings, and closes with the right code.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use axum::extract::ws::{Message, WebSocket};
use futures_util::StreamExt;
use sim_core::live::LiveSimulation;
use tokio::task::JoinHandle;
use tokio::time::Instant;

use super::error::LiveError;
use super::limits::LiveLimits;
use super::messages::{
    Frame, ServerMessage, StartedMessage, SubscriptionMessage, ack, error_message,
};
use super::outbox::{Out, Outbox, write_loop};
use super::protocol::{Command, Speed, StartRequest, Subscription, invalid, parse_message};
use super::run::{Chunk, Run, spawn_chunk};
use super::{Live, Slot};
use crate::outputs::summary::Adjustment;
use crate::service::error::ApiError;

/// Why a session ends: the close frame to send, if any.
pub(super) type Close = Option<(u16, String)>;

pub(super) struct Session {
    pub(super) live: Live,
    pub(super) outbox: Arc<Outbox>,
    pub(super) run: Option<Run>,
    pub(super) last_activity: Instant,
    pub(super) last_heard: Instant,
    /// The outbox refused a message: the client is not reading.
    pub(super) overflow: bool,
}

impl Session {
    pub(super) fn limits(&self) -> &LiveLimits {
        &self.live.inner.limits
    }

    pub(super) fn send(&mut self, text: String) {
        if !self.outbox.push(Out::Text(text)) {
            self.overflow = true;
        }
    }

    /// Sends `e` as an `error` message (the body of its [`ApiError`]).
    pub(super) fn send_error(&mut self, e: LiveError) {
        self.send(error_message(&ApiError::from(e)));
    }

    pub(super) fn is_running(&self) -> bool {
        self.run.as_ref().is_some_and(|r| !r.paused && !r.ended)
    }

    /// Whether a stepping task should start now.
    pub(super) fn wants_chunk(&self, in_flight: bool) -> bool {
        !in_flight
            && self.run.as_ref().is_some_and(|r| {
                !r.paused
                    && !r.ended
                    && r.held.is_none()
                    && r.streaming()
                    && (r.speed != Speed::Max || !self.outbox.has_frame())
            })
    }

    /// Waiting for the writer to take a frame before computing the next (speed `max`).
    pub(super) fn waits_for_drain(&self, in_flight: bool) -> bool {
        !in_flight
            && self
                .run
                .as_ref()
                .is_some_and(|r| r.speed == Speed::Max && !r.paused && !r.ended && r.streaming())
            && self.outbox.has_frame()
    }

    pub(super) fn start_chunk(&mut self, in_flight: &mut Option<JoinHandle<Chunk>>) {
        let Some(run) = self.run.as_mut() else { return };
        let Some(sim) = run.sim.take() else { return };
        let target = run.next_seq as f64 * run.frame_sim_secs;
        run.interrupt.store(false, Ordering::Relaxed);
        *in_flight = Some(spawn_chunk(sim, target, Arc::clone(&run.interrupt)));
    }

    /// Takes back the simulation from a finished stepping task; a completed chunk gives a frame
    /// (sent now when `immediate` or at speed `max`, else held for its time).
    pub(super) fn on_chunk(
        &mut self,
        result: Result<Chunk, tokio::task::JoinError>,
        immediate: bool,
    ) {
        let Some(run) = self.run.as_mut() else { return };
        let (sim, completed) = match result {
            Ok(chunk) => chunk,
            Err(e) => {
                self.run = None;
                self.send_error(LiveError::Stepping(e));
                return;
            }
        };
        run.sim = Some(sim);
        run.leave_start();
        if !completed {
            return;
        }
        let Some(frame) = run.frame() else { return };
        let last = !run.streaming();
        if immediate || run.speed == Speed::Max {
            self.deliver(frame);
            if last {
                self.finish(None);
            }
        } else {
            let due = run.due(frame.t);
            run.held = Some((frame, due));
            run.ending = last;
        }
    }

    /// Sends the held frame (and `ended` after the last one).
    pub(super) fn emit_held(&mut self) {
        let Some(run) = self.run.as_mut() else { return };
        let Some((frame, _)) = run.held.take() else {
            return;
        };
        let ending = run.ending;
        self.deliver(frame);
        if ending {
            self.finish(None);
        }
    }

    /// Sends the pending `event` messages, then queues `frame`.
    pub(super) fn deliver(&mut self, frame: Frame) {
        self.send_pending_events();
        self.outbox.push_frame(frame);
    }

    pub(super) fn send_pending_events(&mut self) {
        let Some(run) = self.run.as_mut() else { return };
        for message in std::mem::take(&mut run.pending_events) {
            self.send(message);
        }
    }

    /// Sends `ended` (status `stopped` when given, else the simulation's), after any pending
    /// `event` messages.
    pub(super) fn finish(&mut self, status: Option<&str>) {
        self.send_pending_events();
        let Some(run) = self.run.as_mut() else { return };
        if run.ended {
            return;
        }
        run.ended = true;
        run.ending = false;
        run.starting = None;
        let key = status.map_or_else(
            || {
                run.sim
                    .as_ref()
                    .map_or("stopped", |s| s.status().key())
                    .to_owned()
            },
            str::to_owned,
        );
        let message = run.ended_message(&key, self.outbox.missed());
        self.send(message);
    }

    /// Interrupts and awaits the stepping task, so that the simulation is at hand.
    pub(super) async fn quiesce(&mut self, in_flight: &mut Option<JoinHandle<Chunk>>) {
        if let Some(handle) = in_flight.take() {
            if let Some(run) = &self.run {
                run.interrupt.store(true, Ordering::Relaxed);
            }
            let result = handle.await;
            self.on_chunk(result, false);
        }
    }

    pub(super) async fn on_text(&mut self, text: &str, in_flight: &mut Option<JoinHandle<Chunk>>) {
        if text.len() > self.limits().max_message_bytes {
            let e = LiveError::TooLarge {
                limit_bytes: self.limits().max_message_bytes,
            };
            self.send_error(e);
            return;
        }
        let command = match parse_message(text, self.limits()) {
            Ok(c) => c,
            Err(e) => {
                self.send_error(e);
                return;
            }
        };
        self.quiesce(in_flight).await;
        if let Err(e) = self.execute(command).await {
            self.send_error(e);
        }
    }

    pub(super) async fn execute(&mut self, command: Command) -> Result<(), LiveError> {
        let name = command.name();
        if let Command::Start(request) = command {
            return self.start(&request).await;
        }
        let no_run = || LiveError::NoRun { command: name };
        let run = self.run.as_mut().ok_or_else(no_run)?;
        match command {
            Command::Start(_) => {}
            Command::Subscribe(message) => {
                let sim = run.sim.as_ref().ok_or_else(no_run)?;
                let subscription = Subscription::resolve(&message, &sim.column_names())?;
                // The frame computed ahead has the old columns: it goes out first.
                if run.held.is_some() {
                    self.emit_held();
                }
                let Some(run) = self.run.as_mut() else {
                    return Err(no_run());
                };
                run.subscription = subscription;
                let text = ServerMessage::Subscribed(SubscriptionMessage {
                    format: run.subscription.format,
                    columns: &run.subscription.names,
                    from_sample: run.next_sample,
                })
                .to_text();
                self.send(text);
            }
            Command::Set(change) => {
                if run.ended {
                    return Err(LiveError::Ended);
                }
                let sim = run.sim.as_mut().ok_or_else(no_run)?;
                let parameters = sim.apply(&change).map_err(|e| invalid(e.field, e.reason))?;
                let t = run.t();
                self.send(ack("set", t, Some(parameters)));
            }
            Command::Pause => {
                if run.held.is_some() {
                    self.emit_held();
                }
                if let Some(run) = self.run.as_mut() {
                    run.paused = true;
                    // A paused run costs nothing: its place among the starting runs is free.
                    run.starting = None;
                    let t = run.t();
                    self.send(ack("pause", t, None));
                }
            }
            Command::Resume => {
                if run.ended {
                    return Err(LiveError::Ended);
                }
                run.paused = false;
                run.anchor = (Instant::now(), run.t());
                let t = run.t();
                self.send(ack("resume", t, None));
            }
            Command::Step => {
                if !run.paused {
                    return Err(LiveError::NotPaused);
                }
                if run.ended {
                    return Err(LiveError::Ended);
                }
                if run.held.is_some() {
                    self.emit_held();
                } else if let Some(sim) = run.sim.take() {
                    let target = run.next_seq as f64 * run.frame_sim_secs;
                    run.interrupt.store(false, Ordering::Relaxed);
                    let result = spawn_chunk(sim, target, Arc::clone(&run.interrupt)).await;
                    self.on_chunk(result, true);
                }
                if let Some(run) = self.run.as_ref() {
                    let t = run.t();
                    self.send(ack("step", t, None));
                }
            }
            Command::Reset => {
                let sim = run.sim.as_mut().ok_or_else(no_run)?;
                sim.reset().map_err(LiveError::Scenario)?;
                // Sample 0, the initial state, for frame 0.
                sim.advance(sim.state().t_secs);
                run.restart_stream();
                self.outbox.restart_count();
                self.send(ack("reset", 0.0, None));
                self.emit_first_frame();
            }
            Command::Stop => {
                run.held = None;
                let t = run.t();
                self.send(ack("stop", t, None));
                self.finish(Some("stopped"));
            }
        }
        Ok(())
    }

    pub(super) fn emit_first_frame(&mut self) {
        if let Some(run) = self.run.as_mut()
            && let Some(frame) = run.frame()
        {
            self.deliver(frame);
        }
    }

    /// Starts a run: built and checked at once, then, when a place among the starting runs
    /// is free ([`LiveLimits::max_starting_sessions`]), `started` and frame 0.
    pub(super) async fn start(&mut self, request: &StartRequest) -> Result<(), LiveError> {
        self.run = None;
        let scenario = &request.scenario;
        let built = scenario
            .build()
            .map_err(|e| LiveError::Scenario(e.under("scenario")))?;
        let mut sim = LiveSimulation::with_history(built, self.limits().max_buffered_samples)
            .map_err(|e| LiveError::Scenario(e.under("scenario")))?;
        let columns = sim.column_names();
        let subscription = Subscription::resolve(&request.subscribe, &columns)?;
        let starting = self.live.starting_place().await;
        // Sample 0, the initial state, for frame 0.
        sim.advance(sim.state().t_secs);
        let model = sim.simulation().model();
        let options = sim.simulation().options();
        let frame_sim_secs = match request.speed {
            Speed::Factor(f) => f / request.rate_hz,
            Speed::Max => 1.0 / request.rate_hz,
        };
        let started = ServerMessage::Started(StartedMessage {
            scenario: &scenario.name,
            law: sim.parameters(),
            n_joints: sim.n_joints(),
            duration_secs: options.duration_secs,
            sample_interval_secs: options.sample_interval_secs,
            rate_hz: request.rate_hz,
            speed: request.speed,
            frame_period_secs: match request.speed {
                Speed::Factor(_) => Some(1.0 / request.rate_hz),
                Speed::Max => None,
            },
            frame_sim_secs,
            tip_radius_m: model.tip_radius_m(),
            initial_adjustment: Adjustment::of(sim.simulation().initial_adjustment()),
            columns: &columns,
            subscription: SubscriptionMessage {
                format: subscription.format,
                columns: &subscription.names,
                from_sample: 0,
            },
        })
        .to_text();
        self.run = Some(Run {
            name: scenario.name.clone(),
            sim: Some(Box::new(sim)),
            speed: request.speed,
            frame_sim_secs,
            next_seq: 0,
            paused: false,
            ended: false,
            held: None,
            ending: false,
            stream_secs: 0.0,
            anchor: (Instant::now(), 0.0),
            interrupt: Arc::new(AtomicBool::new(false)),
            subscription,
            next_sample: 0,
            events_seen: 0,
            pending_events: Vec::new(),
            starting,
        });
        self.outbox.restart_count();
        self.send(started);
        self.emit_first_frame();
        Ok(())
    }
}

/// The close code of a read error: 1009 for a message over the hard limit, else 1002.
pub(super) fn read_error_close(e: &axum::Error) -> (u16, String) {
    let text = e.to_string();
    if text.contains("too long") || text.contains("Space limit") {
        (1009, "message too big".to_owned())
    } else {
        (1002, format!("protocol error: {text}"))
    }
}

pub(super) async fn session(socket: WebSocket, slot: Slot) {
    let live = slot.0.clone();
    let limits = live.inner.limits.clone();
    let (sink, mut stream) = socket.split();
    let outbox = Arc::new(Outbox::new(live.clone()));
    let send_timeout = (limits.ping_interval * 2).max(Duration::from_secs(1));
    let mut writer = tokio::spawn(write_loop(sink, Arc::clone(&outbox), send_timeout));
    let mut shutdown = live.inner.shutdown.clone();
    let now = Instant::now();
    let mut s = Session {
        live,
        outbox: Arc::clone(&outbox),
        run: None,
        last_activity: now,
        last_heard: now,
        overflow: false,
    };
    let mut ping = tokio::time::interval_at(now + limits.ping_interval, limits.ping_interval);
    let mut in_flight: Option<JoinHandle<Chunk>> = None;
    let close: Close = loop {
        if s.overflow {
            break Some((
                1008,
                "client not reading: too many queued messages".to_owned(),
            ));
        }
        if *shutdown.borrow() {
            break Some((1001, "server shutting down".to_owned()));
        }
        if s.is_running() {
            s.last_activity = Instant::now();
        }
        if s.wants_chunk(in_flight.is_some()) {
            s.start_chunk(&mut in_flight);
            continue;
        }
        let held_due = s.run.as_ref().and_then(|r| r.held.as_ref().map(|h| h.1));
        let drain = s.waits_for_drain(in_flight.is_some());
        let idle_at = s.last_activity + limits.idle_timeout;
        let running = s.is_running();
        tokio::select! {
            biased;
            changed = shutdown.changed() => {
                if changed.is_err() || *shutdown.borrow() {
                    break Some((1001, "server shutting down".to_owned()));
                }
            }
            _ = &mut writer => break None,
            message = stream.next() => {
                s.last_heard = Instant::now();
                s.last_activity = s.last_heard;
                match message {
                    None => break None,
                    Some(Err(e)) => break Some(read_error_close(&e)),
                    Some(Ok(Message::Text(text))) => s.on_text(text.as_str(), &mut in_flight).await,
                    Some(Ok(Message::Binary(_))) => s.send_error(LiveError::Malformed {
                        message: "binary messages are not supported: send JSON text".to_owned(),
                    }),
                    Some(Ok(Message::Close(_))) => break Some((1000, "bye".to_owned())),
                    Some(Ok(Message::Ping(_) | Message::Pong(_))) => {}
                }
            }
            result = async {
                match in_flight.as_mut() {
                    Some(h) => h.await,
                    None => std::future::pending().await,
                }
            }, if in_flight.is_some() => {
                in_flight = None;
                s.on_chunk(result, false);
            }
            () = async {
                match held_due {
                    Some(due) => tokio::time::sleep_until(due).await,
                    None => std::future::pending().await,
                }
            }, if held_due.is_some() => s.emit_held(),
            () = outbox.drained.notified(), if drain => {}
            _ = ping.tick() => {
                if s.last_heard.elapsed() > limits.ping_interval * 3 {
                    break Some((1008, "no pong: the client does not read".to_owned()));
                }
                if !outbox.push(Out::Ping) {
                    s.overflow = true;
                }
            }
            () = tokio::time::sleep_until(idle_at), if !running => {
                break Some((1000, format!("idle for {} s", limits.idle_timeout.as_secs_f64())));
            }
        }
    };
    if let (Some(handle), Some(run)) = (in_flight.take(), s.run.as_ref()) {
        run.interrupt.store(true, Ordering::Relaxed);
        drop(handle);
    }
    if let Some((code, reason)) = close {
        outbox.close(code, reason);
        // The writer sends the close frame; a writer stuck on a slow client is bounded by its
        // own timeouts.
        if tokio::time::timeout(send_timeout + Duration::from_secs(2), &mut writer)
            .await
            .is_err()
        {
            writer.abort();
        }
    } else {
        writer.abort();
    }
    drop(slot);
}
