//! The client's messages (`start`, `set`, `pause`, `resume`, `step`, `reset`, `stop`) and
//! their parser, which names the offending field of a refused one.

use serde::Serialize;
use serde_json::{Map, Value};
use sim_core::live::ParameterChange;
use sim_core::scenario::{Scenario, presets};

use super::error::LiveError;
use super::limits::LiveLimits;

/// How fast simulated time runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Speed {
    /// Simulated seconds per wall-clock second.
    Factor(f64),
    /// As fast as the client reads: the next frame is computed when the previous one is sent.
    Max,
}

impl Serialize for Speed {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Factor(v) => s.serialize_f64(*v),
            Self::Max => s.serialize_str("max"),
        }
    }
}

/// The largest numeric `speed`.
pub const MAX_SPEED: f64 = 1e4;

/// Default `rate_hz` (capped at the limit).
pub const DEFAULT_RATE_HZ: f64 = 30.0;

/// A parsed `start` message.
#[derive(Clone, Debug, PartialEq)]
pub struct StartRequest {
    /// The scenario (a preset's, or the one given).
    pub scenario: Box<Scenario>,
    /// Frames per wall-clock second.
    pub rate_hz: f64,
    /// Simulated seconds per wall-clock second.
    pub speed: Speed,
}

/// A client message.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Start (or replace) the run.
    Start(StartRequest),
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
            Self::Set(_) => "set",
            Self::Pause => "pause",
            Self::Resume => "resume",
            Self::Step => "step",
            Self::Reset => "reset",
            Self::Stop => "stop",
        }
    }
}

pub(super) const TYPES: &str = "start, set, pause, resume, step, reset, stop";

pub(super) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> LiveError {
    LiveError::InvalidField {
        field: field.into(),
        reason: reason.into(),
    }
}

/// Parses a client message; `limits` bound `rate_hz` and the scenario's duration.
///
/// # Errors
/// [`LiveError::Malformed`] for text that is not a JSON object, [`LiveError::InvalidField`]
/// naming the field (`type`, `rate_hz`, `gamma_s_deg`, …) and [`LiveError::Scenario`] for a
/// scenario refused by sim-core (its path under `scenario.`).
pub fn parse_message(text: &str, limits: &LiveLimits) -> Result<Command, LiveError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value: Value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let message = format!("not valid JSON: {}", e.inner());
        if path == "." || path.is_empty() || path == "?" {
            LiveError::Malformed { message }
        } else {
            invalid(path, message)
        }
    })?;
    de.end().map_err(|e| LiveError::Malformed {
        message: format!("not valid JSON: {e}"),
    })?;
    let Value::Object(mut map) = value else {
        return Err(LiveError::Malformed {
            message: "a message is a JSON object with a \"type\"".to_owned(),
        });
    };
    let kind = match map.remove("type") {
        Some(Value::String(s)) => s,
        Some(other) => {
            return Err(invalid("type", format!("must be a string, got {other}")));
        }
        None => return Err(invalid("type", format!("missing (one of {TYPES})"))),
    };
    let bare = |map: &Map<String, Value>, command: Command| match map.keys().next() {
        Some(k) => Err(invalid(
            k.clone(),
            format!("unknown field of a `{}` message", command.name()),
        )),
        None => Ok(command),
    };
    match kind.as_str() {
        "start" => parse_start(map, limits).map(Command::Start),
        "set" => ParameterChange::from_json(&Value::Object(map).to_string())
            .map(Command::Set)
            .map_err(|e| invalid(e.field, e.reason)),
        "pause" => bare(&map, Command::Pause),
        "resume" => bare(&map, Command::Resume),
        "step" => bare(&map, Command::Step),
        "reset" => bare(&map, Command::Reset),
        "stop" => bare(&map, Command::Stop),
        other => Err(invalid(
            "type",
            format!("unknown message type `{other}` (one of {TYPES})"),
        )),
    }
}

pub(super) fn parse_start(
    mut map: Map<String, Value>,
    limits: &LiveLimits,
) -> Result<StartRequest, LiveError> {
    let scenario = map.remove("scenario");
    let preset = map.remove("preset");
    let rate = map.remove("rate_hz");
    let speed = map.remove("speed");
    if let Some(k) = map.keys().next() {
        return Err(invalid(
            k.clone(),
            "unknown field of a `start` message (scenario, preset, rate_hz, speed)",
        ));
    }
    let scenario = match (scenario, preset) {
        (Some(_), Some(_)) => {
            return Err(invalid("preset", "give scenario or preset, not both"));
        }
        (None, None) => return Err(invalid("scenario", "give scenario or preset")),
        (None, Some(Value::String(name))) => presets::get(&name).ok_or_else(|| {
            invalid(
                "preset",
                format!(
                    "no preset `{name}` (presets: {})",
                    presets::names().join(", ")
                ),
            )
        })?,
        (None, Some(other)) => {
            return Err(invalid("preset", format!("must be a string, got {other}")));
        }
        (Some(v), None) => Scenario::from_json(&v.to_string())
            .map_err(|e| LiveError::Scenario(e.under("scenario")))?,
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
    let rate_hz = match rate {
        None => DEFAULT_RATE_HZ.min(max_rate),
        Some(v) => match v.as_f64() {
            Some(r) if r > 0.0 && r <= max_rate => r,
            _ => {
                return Err(invalid(
                    "rate_hz",
                    format!("must be a number > 0 and <= {max_rate}, got {v}"),
                ));
            }
        },
    };
    let speed = match speed {
        None => Speed::Factor(1.0),
        Some(Value::String(s)) if s == "max" => Speed::Max,
        Some(v) => match v.as_f64() {
            Some(x) if x > 0.0 && x <= MAX_SPEED => Speed::Factor(x),
            _ => {
                return Err(invalid(
                    "speed",
                    format!("must be a number > 0 and <= {MAX_SPEED}, or \"max\", got {v}"),
                ));
            }
        },
    };
    Ok(StartRequest {
        scenario: Box::new(scenario),
        rate_hz,
        speed,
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
        sc.object.mass_kg = -1.0;
        let text = format!(r#"{{"type":"start","scenario":{}}}"#, sc.to_json_pretty());
        // Range checks happen when the session builds the scenario.
        let Command::Start(s) = parse(&text).expect("parses") else {
            panic!("not a start")
        };
        let e = s.scenario.build().expect_err("refused");
        assert_eq!(e.under("scenario").field(), "scenario.object.mass_kg");
        sc.object.mass_kg = 0.08;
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
