//! The outbox: the bounded, coalescing queue between a session and its socket writer, and the
//! writer that sends what it gives (a send blocked too long closes the session).

use std::collections::VecDeque;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::extract::ws::{CloseFrame, Message, Utf8Bytes, WebSocket};
use futures_util::SinkExt;
use futures_util::stream::SplitSink;
use tokio::sync::Notify;

use super::Live;
use super::messages::Frame;

pub(super) enum Out {
    Frame(Box<Frame>),
    Text(String),
    Ping,
}

/// Most control messages (acks, errors, pings) waiting for the writer; beyond it the client
/// is not reading and the session closes.
pub(super) const MAX_QUEUED_CONTROL: usize = 256;

#[derive(Default)]
pub(super) struct OutboxQueue {
    pub(super) items: VecDeque<Out>,
    pub(super) control: usize,
    pub(super) frames: usize,
    pub(super) close: Option<(u16, String)>,
}

/// Messages for the writer, in order. A frame pushed behind a frame still waiting replaces
/// it (the waiting one is dropped and counted), so the queue holds at most one frame between
/// two control messages.
pub(super) struct Outbox {
    pub(super) queue: Mutex<OutboxQueue>,
    /// Wakes the writer.
    pub(super) ready: Notify,
    /// Wakes the session when the writer took a frame.
    pub(super) drained: Notify,
    pub(super) live: Live,
}

impl Outbox {
    pub(super) fn new(live: Live) -> Self {
        Self {
            queue: Mutex::new(OutboxQueue::default()),
            ready: Notify::new(),
            drained: Notify::new(),
            live,
        }
    }

    pub(super) fn lock(&self) -> std::sync::MutexGuard<'_, OutboxQueue> {
        // A poisoned queue still holds valid data (pushes and pops do not panic midway).
        self.queue
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    pub(super) fn push_frame(&self, mut frame: Frame) {
        let mut q = self.lock();
        if let Some(Out::Frame(old)) = q.items.back() {
            frame.dropped += old.dropped + 1;
            self.live.inner.dropped.fetch_add(1, Ordering::Relaxed);
            q.items.pop_back();
            q.frames -= 1;
        }
        q.items.push_back(Out::Frame(Box::new(frame)));
        q.frames += 1;
        drop(q);
        self.ready.notify_one();
    }

    /// Queues a control message; false when too many are waiting.
    pub(super) fn push(&self, item: Out) -> bool {
        let mut q = self.lock();
        if q.control >= MAX_QUEUED_CONTROL {
            return false;
        }
        q.control += 1;
        q.items.push_back(item);
        drop(q);
        self.ready.notify_one();
        true
    }

    pub(super) fn has_frame(&self) -> bool {
        self.lock().frames > 0
    }

    /// Asks the writer to send a close frame now, ahead of what is waiting.
    pub(super) fn close(&self, code: u16, reason: String) {
        let mut q = self.lock();
        q.items.clear();
        q.control = 0;
        q.frames = 0;
        q.close = Some((code, reason));
        drop(q);
        self.ready.notify_one();
    }

    /// The next message to send, or the close.
    pub(super) async fn next(&self) -> Result<Out, (u16, String)> {
        loop {
            {
                let mut q = self.lock();
                if let Some(close) = q.close.take() {
                    return Err(close);
                }
                if let Some(item) = q.items.pop_front() {
                    match item {
                        Out::Frame(_) => q.frames -= 1,
                        _ => q.control -= 1,
                    }
                    return Ok(item);
                }
            }
            self.ready.notified().await;
        }
    }
}

pub(super) fn close_message(code: u16, reason: &str) -> Message {
    Message::Close(Some(CloseFrame {
        code,
        reason: Utf8Bytes::from(reason),
    }))
}

/// Sends what the outbox gives; a send blocked longer than `send_timeout` closes with 1008.
pub(super) async fn write_loop(
    mut sink: SplitSink<WebSocket, Message>,
    outbox: Arc<Outbox>,
    send_timeout: Duration,
) {
    let grace = Duration::from_secs(1);
    loop {
        let (message, is_frame) = match outbox.next().await {
            Ok(Out::Frame(f)) => (Message::Text(f.to_json().into()), true),
            Ok(Out::Text(s)) => (Message::Text(s.into()), false),
            Ok(Out::Ping) => (Message::Ping(axum::body::Bytes::new()), false),
            Err((code, reason)) => {
                let _ = tokio::time::timeout(grace, sink.send(close_message(code, &reason))).await;
                break;
            }
        };
        match tokio::time::timeout(send_timeout, sink.send(message)).await {
            Ok(Ok(())) => {
                if is_frame {
                    outbox.live.inner.sent.fetch_add(1, Ordering::Relaxed);
                    outbox.drained.notify_one();
                }
            }
            Ok(Err(_)) => break,
            Err(_) => {
                let reason = format!(
                    "client too slow: a send blocked for more than {} s",
                    send_timeout.as_secs_f64()
                );
                tracing::info!(%reason, "closing a live session");
                let _ = tokio::time::timeout(grace, sink.send(close_message(1008, &reason))).await;
                break;
            }
        }
    }
    let _ = tokio::time::timeout(grace, sink.close()).await;
}

#[cfg(test)]
mod tests {
    use crate::service::live::LiveLimits;
    use sim_core::live::LiveSimulation;
    use sim_core::scenario::presets;
    use tokio::sync::watch;

    use super::*;

    #[test]
    fn the_outbox_coalesces_frames_behind_frames_and_bounds_control_messages() {
        let (_tx, rx) = watch::channel(false);
        let live = Live::new(LiveLimits::default(), rx);
        let outbox = Outbox::new(live.clone());
        let mut sc = presets::get("fig7_shaping_90").expect("preset");
        sc.duration_secs = 0.01;
        let sim = LiveSimulation::start(sc.build().expect("build")).expect("start");
        let frame = |seq| Frame {
            seq,
            dropped: 0,
            n_joints: [3, 3],
            obs: sim.observables(),
        };
        for k in 0..100 {
            outbox.push_frame(frame(k));
        }
        assert!(outbox.push(Out::Text("ack".into())));
        outbox.push_frame(frame(100));
        assert_eq!(outbox.lock().items.len(), 3);
        assert_eq!(live.frames_dropped(), 99);
        let q = outbox.lock();
        let Some(Out::Frame(f)) = q.items.front() else {
            panic!("a frame first")
        };
        assert_eq!((f.seq, f.dropped), (99, 99));
        drop(q);
        for _ in 1..MAX_QUEUED_CONTROL {
            assert!(outbox.push(Out::Ping));
        }
        assert!(!outbox.push(Out::Ping));
    }
}
