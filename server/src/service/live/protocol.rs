//! The client's messages (`start`, `subscribe`, `set`, `pause`, `resume`, `step`, `reset`,
//! `stop`): one tagged enum, [`ClientMessage`], read through sim-core's field-path parser
//! ([`sim_core::json`]) so that a refused message names its field, then checked against the
//! limits into a [`Command`]. The subscription's column keys are checked against the run's
//! table when the session knows it ([`Subscription::resolve`]).

use serde::de::{self, Deserialize, Deserializer};
use serde::{Serialize, Serializer};
use serde_json::Value;
use sim_core::json::{PathError, error_at, inner, parse_with_path};
use sim_core::live::ParameterChange;
use sim_core::scenario::{Scenario, ScenarioError, presets};

use super::error::LiveError;
use super::limits::LiveLimits;

/// How fast simulated time runs. JSON: a number in (0, [`MAX_SPEED`]] or `"max"`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Speed {
    /// Simulated seconds per wall-clock second.
    Factor(f64),
    /// As fast as the client reads: the next frame is computed when the previous one is sent.
    Max,
}

impl Serialize for Speed {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Factor(v) => s.serialize_f64(*v),
            Self::Max => s.serialize_str("max"),
        }
    }
}

impl<'de> Deserialize<'de> for Speed {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Value::deserialize(d)?;
        match &v {
            Value::String(s) if s == "max" => return Ok(Self::Max),
            Value::Number(n) => {
                if let Some(x) = n.as_f64()
                    && x > 0.0
                    && x <= MAX_SPEED
                {
                    return Ok(Self::Factor(x));
                }
            }
            _ => {}
        }
        Err(de::Error::custom(format!(
            "must be a number > 0 and <= {MAX_SPEED}, or \"max\", got {v}"
        )))
    }
}

/// How frames are sent: JSON text, or binary messages of little-endian `f64` rows (the layout
/// is in `docs/live-protocol.md`; [`super::FRAME_MAGIC`] starts it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Format {
    /// `{"type":"frame", …, "rows":[[…], …]}` text messages.
    #[default]
    Json,
    /// Binary messages: a 48-byte header, then the rows.
    Binary,
}

/// The columns and the format a client asks its frames in: `columns` omitted (or `null`) is
/// every column of the run's table, in its order; `format` omitted is JSON.
#[derive(Clone, Debug, Default, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubscribeMessage {
    /// Column keys of the run's table (as the `started` message lists them), in the order
    /// wanted; each at most once.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<Vec<String>>,
    /// `json` or `binary`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub format: Option<Format>,
}

/// A subscription checked against a run's table: the format, and the columns sent, as
/// indices into the table's row and as keys.
#[derive(Clone, Debug, PartialEq)]
pub struct Subscription {
    /// How frames are sent.
    pub format: Format,
    /// The table's indices of the columns sent, in their order; `None`: every column.
    pub indices: Option<Vec<usize>>,
    /// The keys of the columns sent, in their order.
    pub names: Vec<String>,
}

impl Subscription {
    /// Checks `message` against the column keys of the run's table (`table`, in its order);
    /// a refused key is named with its place, e.g. `columns[2]`.
    ///
    /// # Errors
    /// [`LiveError::InvalidField`] for an unknown key, a key given twice or an empty list.
    pub fn resolve(message: &SubscribeMessage, table: &[String]) -> Result<Self, LiveError> {
        let format = message.format.unwrap_or_default();
        let Some(columns) = &message.columns else {
            return Ok(Self {
                format,
                indices: None,
                names: table.to_vec(),
            });
        };
        if columns.is_empty() {
            return Err(invalid(
                "columns",
                "at least one column (omit `columns` for every column)",
            ));
        }
        let mut indices = Vec::with_capacity(columns.len());
        for (i, key) in columns.iter().enumerate() {
            let Some(k) = table.iter().position(|c| c == key) else {
                return Err(invalid(
                    format!("columns[{i}]"),
                    format!(
                        "no column `{key}` in this run's table (the `started` message lists its {} columns)",
                        table.len()
                    ),
                ));
            };
            if indices.contains(&k) {
                return Err(invalid(
                    format!("columns[{i}]"),
                    format!("`{key}` is asked for twice"),
                ));
            }
            indices.push(k);
        }
        Ok(Self {
            format,
            indices: Some(indices),
            names: columns.clone(),
        })
    }
}

/// The largest numeric `speed`.
pub const MAX_SPEED: f64 = 1e4;

/// Default `rate_hz` (capped at the limit).
pub const DEFAULT_RATE_HZ: f64 = 30.0;

/// The `start` message as sent: a scenario or a preset, and the pacing options.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartMessage {
    /// A scenario (the content of a scenario file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<Box<Scenario>>,
    /// Or the name of a preset.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "some_string"
    )]
    pub preset: Option<String>,
    /// Frames per wall-clock second (checked against the limits by [`parse_message`]).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "some_number"
    )]
    pub rate_hz: Option<f64>,
    /// Simulated seconds per wall-clock second.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<Speed>,
    /// The columns of the frames (see [`SubscribeMessage`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<Vec<String>>,
    /// The format of the frames (see [`SubscribeMessage`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub format: Option<Format>,
}

fn some_string<'de, D: Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    match Value::deserialize(d)? {
        Value::String(s) => Ok(Some(s)),
        other => Err(de::Error::custom(format!("must be a string, got {other}"))),
    }
}

fn some_number<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    let v = Value::deserialize(d)?;
    v.as_f64()
        .map(Some)
        .ok_or_else(|| de::Error::custom(format!("must be a number > 0, got {v}")))
}

/// A client message as sent, tagged by `"type"`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ClientMessage {
    /// Start (or replace) the run.
    Start(StartMessage),
    /// Choose the frames' columns and format.
    Subscribe(SubscribeMessage),
    /// Change parameters.
    Set(ParameterChange),
    /// Pause the stream.
    Pause,
    /// Resume it.
    Resume,
    /// One frame while paused.
    Step,
    /// Back to the initial state.
    Reset,
    /// End the run.
    Stop,
}

/// The message types, for errors.
const TYPES: &str = "start, subscribe, set, pause, resume, step, reset, stop";

/// The refusal of a `start` with both a scenario and a preset.
const BOTH_SOURCES: &str = "give scenario or preset, not both";

/// The fields of a `start` message.
const START_FIELDS: [&str; 6] = [
    "scenario", "preset", "rate_hz", "speed", "columns", "format",
];

impl<'de> Deserialize<'de> for ClientMessage {
    /// Reads the fields as a map (serde's derived tagged enums lose the path inside the
    /// content), takes `type` out, refuses unknown fields, and deserializes the rest with its
    /// own path tracker.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let Value::Object(mut map) = Value::deserialize(d)? else {
            return Err(error_at(".", "a message is a JSON object with a \"type\""));
        };
        let kind = match map.remove("type") {
            Some(Value::String(s)) => s,
            Some(other) => {
                return Err(error_at("type", &format!("must be a string, got {other}")));
            }
            None => return Err(error_at("type", &format!("missing (one of {TYPES})"))),
        };
        let unknown = map.keys().find(|k| !START_FIELDS.contains(&k.as_str()));
        let bare = |command: Self| match map.keys().next() {
            Some(k) => Err(error_at(k, &format!("unknown field of a `{kind}` message"))),
            None => Ok(command),
        };
        match kind.as_str() {
            "start" => {
                if let Some(k) = unknown {
                    return Err(error_at(
                        k,
                        "unknown field of a `start` message (scenario, preset, rate_hz, speed, columns, format)",
                    ));
                }
                if map.contains_key("scenario") && map.contains_key("preset") {
                    return Err(error_at("preset", BOTH_SOURCES));
                }
                inner(Value::Object(map)).map(Self::Start)
            }
            "subscribe" => inner(Value::Object(map)).map(Self::Subscribe),
            "set" => inner(Value::Object(map)).map(Self::Set),
            "pause" => bare(Self::Pause),
            "resume" => bare(Self::Resume),
            "step" => bare(Self::Step),
            "reset" => bare(Self::Reset),
            "stop" => bare(Self::Stop),
            other => Err(error_at(
                "type",
                &format!("unknown message type `{other}` (one of {TYPES})"),
            )),
        }
    }
}

/// A parsed `start` message.
#[derive(Clone, Debug, PartialEq)]
pub struct StartRequest {
    /// The scenario (a preset's, or the one given).
    pub scenario: Box<Scenario>,
    /// Frames per wall-clock second.
    pub rate_hz: f64,
    /// Simulated seconds per wall-clock second.
    pub speed: Speed,
    /// The frames' columns and format, checked when the run's table is known.
    pub subscribe: SubscribeMessage,
}

/// A client message.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Start (or replace) the run.
    Start(StartRequest),
    /// Choose the frames' columns and format (checked against the run's table).
    Subscribe(SubscribeMessage),
    /// Change parameters.
    Set(ParameterChange),
    /// Pause the stream.
    Pause,
    /// Resume it.
    Resume,
    /// One frame while paused.
    Step,
    /// Back to the initial state.
    Reset,
    /// End the run.
    Stop,
}

impl Command {
    pub(super) fn name(&self) -> &'static str {
        match self {
            Self::Start(_) => "start",
            Self::Subscribe(_) => "subscribe",
            Self::Set(_) => "set",
            Self::Pause => "pause",
            Self::Resume => "resume",
            Self::Step => "step",
            Self::Reset => "reset",
            Self::Stop => "stop",
        }
    }
}

pub(super) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> LiveError {
    LiveError::InvalidField {
        field: field.into(),
        reason: reason.into(),
    }
}

/// The [`LiveError`] of a message that did not parse: a scenario's error under `scenario`,
/// text that is not a JSON object as malformed, else the field.
fn refused(e: PathError) -> LiveError {
    if e.syntax {
        let message = format!("not valid JSON: {}", e.message);
        return if e.path == "." {
            LiveError::Malformed { message }
        } else {
            invalid(e.path, message)
        };
    }
    let root = e.path.split(['.', '[']).next().unwrap_or_default();
    if root == "scenario" {
        return LiveError::Scenario(ScenarioError::from(e));
    }
    if let Some(field) = e.unknown_field() {
        return invalid(field, e.message);
    }
    if e.path == "." {
        LiveError::Malformed { message: e.message }
    } else {
        invalid(e.path, e.message)
    }
}

/// Parses a client message; `limits` bound `rate_hz` and the scenario's duration.
///
/// # Errors
/// [`LiveError::Malformed`] for text that is not a JSON object, [`LiveError::InvalidField`]
/// naming the field (`type`, `rate_hz`, `gamma_s_deg`, …) and [`LiveError::Scenario`] for a
/// scenario refused by sim-core (its path under `scenario.`).
pub fn parse_message(text: &str, limits: &LiveLimits) -> Result<Command, LiveError> {
    match parse_with_path::<ClientMessage>(text).map_err(refused)? {
        ClientMessage::Start(start) => check_start(start, limits).map(Command::Start),
        ClientMessage::Subscribe(subscribe) => Ok(Command::Subscribe(subscribe)),
        ClientMessage::Set(change) => Ok(Command::Set(change)),
        ClientMessage::Pause => Ok(Command::Pause),
        ClientMessage::Resume => Ok(Command::Resume),
        ClientMessage::Step => Ok(Command::Step),
        ClientMessage::Reset => Ok(Command::Reset),
        ClientMessage::Stop => Ok(Command::Stop),
    }
}

/// A `start` message checked against `limits`, with its defaults.
fn check_start(start: StartMessage, limits: &LiveLimits) -> Result<StartRequest, LiveError> {
    let scenario = match (start.scenario, start.preset) {
        (Some(_), Some(_)) => {
            return Err(invalid("preset", BOTH_SOURCES));
        }
        (None, None) => return Err(invalid("scenario", "give scenario or preset")),
        (None, Some(name)) => Box::new(presets::get(&name).ok_or_else(|| {
            invalid(
                "preset",
                format!(
                    "no preset `{name}` (presets: {})",
                    presets::names().join(", ")
                ),
            )
        })?),
        (Some(scenario), None) => scenario,
    };
    if scenario.duration_secs > limits.max_duration_secs {
        return Err(invalid(
            "scenario.duration_secs",
            format!(
                "a live run is at most {} s, got {}",
                limits.max_duration_secs, scenario.duration_secs
            ),
        ));
    }
    let max_rate = limits.max_frame_rate_hz;
    let rate_hz = match start.rate_hz {
        None => DEFAULT_RATE_HZ.min(max_rate),
        Some(r) if r > 0.0 && r <= max_rate => r,
        Some(r) => {
            return Err(invalid(
                "rate_hz",
                format!("must be a number > 0 and <= {max_rate}, got {r}"),
            ));
        }
    };
    Ok(StartRequest {
        scenario,
        rate_hz,
        speed: start.speed.unwrap_or(Speed::Factor(1.0)),
        subscribe: SubscribeMessage {
            columns: start.columns,
            format: start.format,
        },
    })
}

#[cfg(test)]
mod tests {
    use crate::service::error::ApiError;

    use super::*;

    fn parse(text: &str) -> Result<Command, LiveError> {
        parse_message(text, &LiveLimits::default())
    }

    fn field_of(text: &str) -> (String, Option<String>) {
        let e = ApiError::from(parse(text).expect_err("refused"));
        (e.code().to_owned(), e.field().map(str::to_owned))
    }

    #[test]
    fn start_messages_parse_with_their_options_and_defaults() {
        let Command::Start(s) =
            parse(r#"{"type":"start","preset":"fig7_shaping_90"}"#).expect("ok")
        else {
            panic!("not a start")
        };
        assert_eq!(s.scenario.name, "fig7_shaping_90");
        assert_eq!((s.rate_hz, s.speed), (30.0, Speed::Factor(1.0)));
        let Command::Start(s) =
            parse(r#"{"type":"start","preset":"fig4_tactile","rate_hz":10,"speed":"max"}"#)
                .expect("ok")
        else {
            panic!("not a start")
        };
        assert_eq!((s.rate_hz, s.speed), (10.0, Speed::Max));
        let scenario = presets::get("fig3_shaping_140")
            .expect("preset")
            .to_json_pretty();
        let text = format!(r#"{{"type":"start","scenario":{scenario},"speed":4}}"#);
        let Command::Start(s) = parse(&text).expect("ok") else {
            panic!("not a start")
        };
        assert_eq!(s.scenario.name, "fig3_shaping_140");
        assert_eq!(s.speed, Speed::Factor(4.0));
    }

    #[test]
    fn control_and_set_messages_parse() {
        assert_eq!(parse(r#"{"type":"pause"}"#).expect("ok"), Command::Pause);
        assert_eq!(parse(r#"{"type":"resume"}"#).expect("ok"), Command::Resume);
        assert_eq!(parse(r#"{"type":"step"}"#).expect("ok"), Command::Step);
        assert_eq!(parse(r#"{"type":"reset"}"#).expect("ok"), Command::Reset);
        assert_eq!(parse(r#"{"type":"stop"}"#).expect("ok"), Command::Stop);
        let Command::Set(c) =
            parse(r#"{"type":"set","gamma_s_deg":45,"gamma_s_ramp_secs":0}"#).expect("ok")
        else {
            panic!("not a set")
        };
        assert_eq!(c.gamma_s_deg, Some(45.0));
        assert_eq!(c.gamma_s_ramp_secs, Some(0.0));
    }

    #[test]
    fn bad_messages_are_refused_with_the_field_named() {
        assert_eq!(field_of("not json"), ("malformed".into(), None));
        assert_eq!(field_of("[1, 2]"), ("malformed".into(), None));
        assert_eq!(
            field_of(r#"{"type":"jump"}"#),
            ("invalid_field".into(), Some("type".into()))
        );
        assert_eq!(
            field_of(r#"{"kind":"start"}"#),
            ("invalid_field".into(), Some("type".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"set","gamma_s_deg":NaN}"#),
            ("invalid_field".into(), Some("gamma_s_deg".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"set","gamma_s_deg":"45"}"#),
            ("invalid_field".into(), Some("gamma_s_deg".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"set","gama":1}"#),
            ("invalid_field".into(), Some("gama".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"pause","now":true}"#),
            ("invalid_field".into(), Some("now".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"start","preset":"nope"}"#),
            ("invalid_field".into(), Some("preset".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"start"}"#),
            ("invalid_field".into(), Some("scenario".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"start","preset":"fig7_shaping_90","rate_hz":1000}"#),
            ("invalid_field".into(), Some("rate_hz".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"start","preset":"fig7_shaping_90","speed":"fast"}"#),
            ("invalid_field".into(), Some("speed".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"start","scenario":{"name":"x"}}"#),
            ("invalid_scenario".into(), Some("scenario.hand".into()))
        );
        let mut sc = presets::get("fig7_shaping_90").expect("preset");
        sc.object.mass_kg = Some(-1.0);
        let text = format!(r#"{{"type":"start","scenario":{}}}"#, sc.to_json_pretty());
        // Range checks happen when the session builds the scenario.
        let Command::Start(s) = parse(&text).expect("parses") else {
            panic!("not a start")
        };
        let e = s.scenario.build().expect_err("refused");
        assert_eq!(e.under("scenario").field(), "scenario.object.mass_kg");
        sc.object.mass_kg = Some(0.08);
        sc.duration_secs = 1e5;
        let text = format!(r#"{{"type":"start","scenario":{}}}"#, sc.to_json_pretty());
        assert_eq!(
            field_of(&text),
            (
                "invalid_field".into(),
                Some("scenario.duration_secs".into())
            )
        );
    }
}
