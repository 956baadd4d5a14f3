//! The server's messages (`started`, `subscribed`, `frame`, `ack`, `event`, `ended`,
//! `error`): one tagged enum, [`ServerMessage`], serialized to JSON text in one place
//! ([`ServerMessage::to_text`]); a [`Frame`] goes out as JSON text or as a binary message
//! ([`Frame::to_binary`], the layout of `docs/live-protocol.md`).

use serde::ser::{Serialize, SerializeSeq, Serializer};
use sim_core::live::LawParameters;

use super::protocol::{Format, Speed};
use crate::outputs::summary::{Adjustment, EventEntry, Summary};
use crate::service::error::{ApiError, ErrorBody};

/// A message of the server, tagged by `"type"`.
#[derive(serde::Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub(super) enum ServerMessage<'a> {
    /// A run started: its scenario, law, pacing and columns.
    Started(StartedMessage<'a>),
    /// A `subscribe` was carried out: the frames' columns and format from now on.
    Subscribed(SubscriptionMessage<'a>),
    /// One frame: the sample rows since the previous frame (JSON format).
    Frame(FrameMessage),
    /// A control message was carried out.
    Ack(AckMessage),
    /// A health event of the run.
    Event(EventMessage),
    /// The run ended.
    Ended(EndedMessage<'a>),
    /// A message was refused (the body of [`ApiError`]).
    Error(ErrorBody),
}

impl ServerMessage<'_> {
    /// The JSON text of the message.
    pub(super) fn to_text(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// `started`: sent once per `start`, before frame 0.
#[derive(serde::Serialize)]
pub(super) struct StartedMessage<'a> {
    pub(super) scenario: &'a str,
    pub(super) law: LawParameters,
    pub(super) n_joints: [usize; 2],
    pub(super) duration_secs: f64,
    pub(super) sample_interval_secs: f64,
    pub(super) rate_hz: f64,
    pub(super) speed: Speed,
    /// `null` at speed `max`.
    pub(super) frame_period_secs: Option<f64>,
    pub(super) frame_sim_secs: f64,
    pub(super) tip_radius_m: f64,
    pub(super) initial_adjustment: Adjustment,
    /// Every column of the run's table, in its order.
    pub(super) columns: &'a [String],
    /// The columns and format of the frames.
    pub(super) subscription: SubscriptionMessage<'a>,
}

/// The frames' format and columns (in `started`, and as the `subscribed` message); frames
/// from sample `from_sample` on have them.
#[derive(serde::Serialize)]
pub(super) struct SubscriptionMessage<'a> {
    pub(super) format: Format,
    pub(super) columns: &'a [String],
    pub(super) from_sample: u64,
}

/// `ack`: `of` the command, at simulated time `t`; `set` adds the law's parameters.
#[derive(serde::Serialize)]
pub(super) struct AckMessage {
    pub(super) of: &'static str,
    pub(super) t: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) parameters: Option<LawParameters>,
}

/// `ended`: the status, the time, the samples this client missed and the run's summary.
#[derive(serde::Serialize)]
pub(super) struct EndedMessage<'a> {
    pub(super) status: &'a str,
    pub(super) t: f64,
    pub(super) missed: u64,
    pub(super) summary: Summary,
}

/// The first bytes of a binary frame: `GLF` and the layout's version.
pub const FRAME_MAGIC: [u8; 4] = *b"GLF\x01";

/// The length of a binary frame's header (a multiple of 8, so that the rows can be read in
/// place as `f64`s).
pub const FRAME_HEADER_BYTES: usize = 48;

/// The header of a binary frame, read back (for clients in Rust: the tests, the load
/// generator).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameHeader {
    /// Values per row.
    pub columns: usize,
    /// The frame's number.
    pub seq: u64,
    /// The number of the first row's sample.
    pub first: u64,
    /// Rows.
    pub count: usize,
    /// Samples lost before `first` since the previous frame.
    pub missed: u64,
    /// The simulated time reached (s).
    pub t: f64,
}

impl FrameHeader {
    /// The header of `bytes`, if they are a binary frame: the magic and version, and as many
    /// bytes as the counts say.
    pub fn read(bytes: &[u8]) -> Option<Self> {
        let u32_at = |i: usize| {
            let b: [u8; 4] = bytes.get(i..i + 4)?.try_into().ok()?;
            usize::try_from(u32::from_le_bytes(b)).ok()
        };
        let u64_at = |i: usize| Some(u64::from_le_bytes(bytes.get(i..i + 8)?.try_into().ok()?));
        if bytes.get(..4)? != FRAME_MAGIC {
            return None;
        }
        let header = Self {
            columns: u32_at(4)?,
            seq: u64_at(8)?,
            first: u64_at(16)?,
            count: u32_at(24)?,
            missed: u64_at(32)?,
            t: f64::from_bits(u64_at(40)?),
        };
        let rows_bytes = header.columns.checked_mul(header.count)?.checked_mul(8)?;
        (bytes.len() == FRAME_HEADER_BYTES.checked_add(rows_bytes)?).then_some(header)
    }

    /// The values of the binary frame `bytes`, row after row.
    pub fn values(bytes: &[u8]) -> impl Iterator<Item = f64> + '_ {
        bytes
            .get(FRAME_HEADER_BYTES..)
            .unwrap_or_default()
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
    }
}

/// One frame: the sample rows made since the previous frame (in the subscription's columns),
/// and where they stand in the run. The rows are kept as they go out in a binary message
/// (after room for its header), so that sending one is filling in the header.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Frame {
    /// The frame's number; frames merged into a later one leave gaps.
    pub(super) seq: u64,
    /// The simulated time reached (s): the last row's time or a little later.
    pub(super) t: f64,
    /// The number of the first row (the run's samples count from 0).
    pub(super) first: u64,
    /// Samples lost before `first` since the previous frame (the client fell behind its
    /// bounded buffer).
    pub(super) missed: u64,
    /// Values per row.
    pub(super) width: usize,
    pub(super) format: Format,
    /// [`FRAME_HEADER_BYTES`] for the header, then the rows as little-endian `f64`s.
    bytes: Vec<u8>,
}

/// Appending numbers to a frame appends rows' values.
impl Extend<f64> for Frame {
    fn extend<I: IntoIterator<Item = f64>>(&mut self, values: I) {
        let values = values.into_iter();
        self.bytes.reserve(8 * values.size_hint().0);
        for v in values {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
}

impl Frame {
    /// A frame without rows yet (see its [`Extend`]).
    pub(super) fn new(seq: u64, t: f64, width: usize, format: Format) -> Self {
        Self {
            seq,
            t,
            first: 0,
            missed: 0,
            width,
            format,
            bytes: vec![0; FRAME_HEADER_BYTES],
        }
    }

    /// The values, row after row.
    pub(super) fn values(&self) -> impl Iterator<Item = f64> + '_ {
        FrameHeader::values(&self.bytes)
    }

    /// Rows carried.
    pub(super) fn count(&self) -> usize {
        ((self.bytes.len() - FRAME_HEADER_BYTES) / 8)
            .checked_div(self.width)
            .unwrap_or(0)
    }

    /// Takes in `later` (the next frame, not yet sent in place of this one): its rows after
    /// these when they follow on (else these are lost), then at most `max_rows` of the newest.
    pub(super) fn merge(&mut self, later: Self, max_rows: usize) {
        let follows = later.first == self.first + self.count() as u64
            && later.width == self.width
            && later.format == self.format;
        if follows {
            self.bytes
                .extend_from_slice(&later.bytes[FRAME_HEADER_BYTES..]);
        } else {
            self.missed += self.count() as u64;
            self.first = later.first;
            self.bytes = later.bytes;
            self.width = later.width;
            self.format = later.format;
        }
        self.missed += later.missed;
        self.seq = later.seq;
        self.t = later.t;
        let excess = self.count().saturating_sub(max_rows.max(1));
        if excess > 0 {
            self.bytes
                .drain(FRAME_HEADER_BYTES..FRAME_HEADER_BYTES + 8 * excess * self.width);
            self.first += excess as u64;
            self.missed += excess as u64;
        }
    }

    /// The binary message: the header (little-endian: [`FRAME_MAGIC`], `u32` columns, `u64`
    /// seq, `u64` first row, `u32` rows, `u32` 0, `u64` missed, `f64` t), then the rows as
    /// little-endian `f64`s (already in place: nothing is copied).
    pub(super) fn into_binary(mut self) -> Vec<u8> {
        let columns = u32::try_from(self.width).unwrap_or(u32::MAX);
        let count = u32::try_from(self.count()).unwrap_or(u32::MAX);
        let header = &mut self.bytes[..FRAME_HEADER_BYTES];
        header[..4].copy_from_slice(&FRAME_MAGIC);
        header[4..8].copy_from_slice(&columns.to_le_bytes());
        header[8..16].copy_from_slice(&self.seq.to_le_bytes());
        header[16..24].copy_from_slice(&self.first.to_le_bytes());
        header[24..28].copy_from_slice(&count.to_le_bytes());
        header[28..32].copy_from_slice(&0_u32.to_le_bytes());
        header[32..40].copy_from_slice(&self.missed.to_le_bytes());
        header[40..48].copy_from_slice(&self.t.to_le_bytes());
        self.bytes
    }

    /// The `frame` text message.
    pub(super) fn to_json(&self) -> String {
        ServerMessage::Frame(FrameMessage {
            seq: self.seq,
            t: self.t,
            first: self.first,
            count: self.count(),
            missed: self.missed,
            rows: Rows {
                values: self.values().collect(),
                width: self.width,
            },
        })
        .to_text()
    }
}

/// `frame`: rows `first` to `first + count − 1` of the run (NaN, a quantity the law does not
/// define, is `null`), `missed` samples lost before them, at simulated time `t`.
#[derive(serde::Serialize)]
pub(super) struct FrameMessage {
    pub(super) seq: u64,
    pub(super) t: f64,
    pub(super) first: u64,
    pub(super) count: usize,
    pub(super) missed: u64,
    pub(super) rows: Rows,
}

/// Flat rows written as an array of arrays.
pub(super) struct Rows {
    values: Vec<f64>,
    width: usize,
}

impl Serialize for Rows {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let rows = self.values.chunks(self.width.max(1));
        let mut seq = s.serialize_seq(Some(rows.len()))?;
        for row in rows {
            seq.serialize_element(row)?;
        }
        seq.end()
    }
}

/// The `error` message of `e`.
pub(super) fn error_message(e: &ApiError) -> String {
    tracing::debug!(code = e.code(), message = %e, "live message refused");
    ServerMessage::Error(e.body()).to_text()
}

/// The `ack` message of the command `of` at `t`.
pub(super) fn ack(of: &'static str, t: f64, parameters: Option<LawParameters>) -> String {
    ServerMessage::Ack(AckMessage { of, t, parameters }).to_text()
}

/// `{"type":"event","t","event":{"kind","finger","corner","time_secs","action"}}`: a health
/// event of the run, sent before the first frame at or after its time.
#[derive(serde::Serialize)]
pub(super) struct EventMessage {
    /// The simulated time of the frame it precedes (s).
    pub(super) t: f64,
    pub(super) event: EventEntry,
}

#[cfg(test)]
mod tests {
    use serde_json::Value;

    use super::*;

    fn frame(first: u64, rows: usize) -> Frame {
        let mut f = Frame::new(first, first as f64, 2, Format::Binary);
        f.first = first;
        f.extend((0..2 * rows).map(|v| first as f64 + v as f64 / 2.0));
        f
    }

    #[test]
    fn a_frame_is_rows_in_json_or_little_endian_f64_after_a_48_byte_header() {
        let mut f = Frame::new(7, 7.0, 2, Format::Binary);
        f.first = 7;
        f.extend([7.0, f64::NAN, 8.0, 8.5]);
        f.missed = 3;
        let v: Value = serde_json::from_str(&f.to_json()).expect("json");
        assert_eq!(v["type"], "frame");
        assert_eq!(
            (v["seq"].clone(), v["first"].clone(), v["count"].clone()),
            (7.into(), 7.into(), 2.into())
        );
        assert_eq!(v["missed"], 3);
        assert_eq!(v["rows"], serde_json::json!([[7.0, null], [8.0, 8.5]]));
        let b = f.clone().into_binary();
        assert_eq!(b.len(), FRAME_HEADER_BYTES + 4 * 8);
        assert_eq!(&b[..4], b"GLF\x01");
        let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().expect("4 bytes"));
        let u64_at = |i: usize| u64::from_le_bytes(b[i..i + 8].try_into().expect("8 bytes"));
        assert_eq!(
            (u32_at(4), u64_at(8), u64_at(16), u32_at(24), u32_at(28)),
            (2, 7, 7, 2, 0)
        );
        assert_eq!((u64_at(32), f64::from_bits(u64_at(40))), (3, 7.0));
        let values: Vec<f64> = b[FRAME_HEADER_BYTES..]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        assert_eq!(values[0], 7.0);
        assert!(values[1].is_nan());
        assert_eq!(values[2..], [8.0, 8.5]);
    }

    #[test]
    fn merged_frames_keep_the_rows_that_follow_on_and_at_most_the_bound() {
        let mut f = frame(0, 3);
        f.merge(frame(3, 2), 10);
        assert_eq!((f.first, f.count(), f.missed, f.seq), (0, 5, 0, 3));
        // Beyond the bound the oldest rows go, counted as missed.
        f.merge(frame(5, 4), 6);
        assert_eq!((f.first, f.count(), f.missed), (3, 6, 3));
        assert_eq!(f.values().next(), Some(3.0));
        // A later frame that does not follow on (its own rows missed some) replaces them.
        let mut gap = frame(20, 1);
        gap.missed = 11;
        f.merge(gap, 6);
        assert_eq!((f.first, f.count(), f.missed), (20, 1, 3 + 6 + 11));
    }
}
