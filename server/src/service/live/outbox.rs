//! The outbox: the bounded, merging queue between a session and its socket writer, and the
//! writer that sends what it gives, frames as JSON text or binary messages (a send blocked too
//! long closes the session).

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
use super::protocol::Format;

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
    /// Samples of the run this client will never get (see [`Outbox::push_frame`]).
    pub(super) missed: u64,
    pub(super) close: Option<(u16, String)>,
}

/// Messages for the writer, in order. A frame pushed behind a frame still waiting is merged
/// into it (its rows after the waiting ones, at most [`LiveLimits::max_buffered_samples`] of
/// the newest, the rest counted as missed), so the queue holds at most one frame between two
/// control messages and what waits for a slow client is bounded.
///
/// [`LiveLimits::max_buffered_samples`]: super::LiveLimits::max_buffered_samples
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

    /// Queues `frame`, or merges it into the frame still waiting at the back.
    pub(super) fn push_frame(&self, frame: Frame) {
        let max_rows = self.live.inner.limits.max_buffered_samples;
        let mut q = self.lock();
        let lost = if let Some(Out::Frame(waiting)) = q.items.back_mut() {
            let before = waiting.missed;
            waiting.merge(frame, max_rows);
            self.live.inner.merged.fetch_add(1, Ordering::Relaxed);
            waiting.missed - before
        } else {
            let lost = frame.missed;
            q.items.push_back(Out::Frame(Box::new(frame)));
            q.frames += 1;
            lost
        };
        q.missed += lost;
        drop(q);
        self.live.inner.missed.fetch_add(lost, Ordering::Relaxed);
        self.ready.notify_one();
    }

    /// Samples of the run this client will never get.
    pub(super) fn missed(&self) -> u64 {
        self.lock().missed
    }

    /// A new run (or the same one reset): nothing missed yet.
    pub(super) fn restart_count(&self) {
        self.lock().missed = 0;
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
            Ok(Out::Frame(f)) => (
                match f.format {
                    Format::Json => Message::Text(f.to_json().into()),
                    Format::Binary => Message::Binary(f.into_binary().into()),
                },
                true,
            ),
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
    use tokio::sync::watch;

    use super::*;

    #[test]
    fn the_outbox_merges_frames_behind_frames_within_its_bound_and_bounds_control_messages() {
        let (_tx, rx) = watch::channel(false);
        let live = Live::new(
            LiveLimits {
                max_buffered_samples: 50,
                ..LiveLimits::default()
            },
            rx,
        );
        let outbox = Outbox::new(live.clone());
        let frame = |seq: u64| {
            let mut f = Frame::new(seq, seq as f64, 3, Format::Binary);
            f.first = 10 * seq;
            f.extend(vec![seq as f64; 30]);
            f
        };
        for k in 0..100 {
            outbox.push_frame(frame(k));
        }
        assert!(outbox.push(Out::Text("ack".into())));
        outbox.push_frame(frame(100));
        assert_eq!(outbox.lock().items.len(), 3);
        assert_eq!(live.frames_merged(), 99);
        // 100 frames of 10 rows: the newest 50 rows wait, 950 are missed.
        assert_eq!((outbox.missed(), live.samples_missed()), (950, 950));
        let q = outbox.lock();
        let Some(Out::Frame(f)) = q.items.front() else {
            panic!("a frame first")
        };
        assert_eq!((f.seq, f.first, f.count(), f.missed), (99, 950, 50, 950));
        assert_eq!(f.values().next(), Some(95.0));
        drop(q);
        outbox.restart_count();
        assert_eq!(outbox.missed(), 0);
        for _ in 1..MAX_QUEUED_CONTROL {
            assert!(outbox.push(Out::Ping));
        }
        assert!(!outbox.push(Out::Ping));
    }
}
