//! The fuzz targets: every parser of outside input, fed any bytes, with what each answer must
//! be. Nothing panics; a refusal of a JSON object names a field path that is in the document
//! (or is a missing field's place in it); what is accepted reads back equal from its own JSON.
//! A broken property is a [`Violation`]. The cargo-fuzz targets of `fuzz/` call these
//! functions, and so do the stable tests (`tests/fuzz_corpus.rs` replays the committed corpus,
//! `tests/parsers.rs` runs proptest over them); `docs/fuzzing.md` says how to run them.

use serde_json::Value;
use sim_core::scenario::{BuiltScenario, Scenario, ScenarioError, Sweep};

use crate::service::api::parse_job_input;
use crate::service::error::ApiError;
use crate::service::jobs::JobInput;
use crate::service::live::{LiveError, LiveLimits, parse_message};

/// A property a parser broke on some input.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{target}: {property}")]
pub struct Violation {
    /// The target, e.g. `scenario`.
    pub target: &'static str,
    /// What went wrong, with the input's answer.
    pub property: String,
}

/// What a parser answered.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The input was accepted (and, for scenarios and sweeps, built).
    Accepted,
    /// The input was refused, naming this field (`None`: text that is not a JSON object).
    Refused(Option<String>),
}

/// A fuzz target: any bytes in, the parser's answer or the property it broke out.
pub type Target = fn(&[u8]) -> Result<Outcome, Violation>;

/// The targets by name (the names of `fuzz/fuzz_targets/*.rs` and `fuzz/corpus/*/`).
pub const TARGETS: [(&str, Target); 4] = [
    ("scenario", scenario_file),
    ("sweep", sweep_file),
    ("job_body", job_body),
    ("live_message", live_message),
];

/// A scenario file: [`Scenario::from_json`], then [`Scenario::build`] and
/// [`BuiltScenario::start`] (what admitting a job does, without running it).
///
/// # Errors
/// The [`Violation`] of a refusal whose field is not in the document, or of an accepted
/// scenario that does not read back equal from its JSON.
pub fn scenario_file(data: &[u8]) -> Result<Outcome, Violation> {
    const TARGET: &str = "scenario";
    let text = String::from_utf8_lossy(data);
    let doc = serde_json::from_str::<Value>(&text).ok();
    let scenario = match Scenario::from_json(&text) {
        Ok(s) => s,
        Err(e) => return refused(TARGET, doc.as_ref(), &e),
    };
    round_trip(
        TARGET,
        &scenario,
        Scenario::to_json_pretty,
        Scenario::from_json,
    )?;
    match scenario.build().and_then(BuiltScenario::start) {
        Ok(_) => Ok(Outcome::Accepted),
        Err(e) => refused(TARGET, doc.as_ref(), &e),
    }
}

/// A sweep file: [`Sweep::from_json`], its plan, and its first and last runs built.
///
/// # Errors
/// As [`scenario_file`]; a run's refusal is checked against that run's scenario.
pub fn sweep_file(data: &[u8]) -> Result<Outcome, Violation> {
    const TARGET: &str = "sweep";
    let text = String::from_utf8_lossy(data);
    let doc = serde_json::from_str::<Value>(&text).ok();
    let sweep = match Sweep::from_json(&text) {
        Ok(s) => s,
        Err(e) => return refused(TARGET, doc.as_ref(), &e),
    };
    round_trip(TARGET, &sweep, Sweep::to_json_pretty, Sweep::from_json)?;
    let plan = match sweep.plan() {
        Ok(p) => p,
        Err(e) => return refused(TARGET, doc.as_ref(), &e),
    };
    for index in [0, plan.len().saturating_sub(1)] {
        let run = match plan.run(index) {
            Ok(run) => run,
            // The path is the scenario's, made of the base and the swept values.
            Err(e) => return refused(TARGET, None, &e),
        };
        if let Err(e) = run.scenario.build() {
            let scenario = serde_json::from_str::<Value>(&run.scenario.to_json_pretty()).ok();
            return refused(TARGET, scenario.as_ref(), &e);
        }
    }
    Ok(Outcome::Accepted)
}

/// The body of `POST /api/v1/jobs` ([`parse_job_input`]).
///
/// # Errors
/// The [`Violation`] of a refusal of `{"scenario": …}` or `{"sweep": …}` without a field in
/// the document, or of an accepted body that does not read back equal; an accepted scenario
/// is built and started, an accepted sweep planned, as admission does.
pub fn job_body(data: &[u8]) -> Result<Outcome, Violation> {
    const TARGET: &str = "job_body";
    let doc = serde_json::from_slice::<Value>(data).ok();
    match parse_job_input(data) {
        Ok(input) => {
            // Then what admission checks (without the server's limits): the scenario builds
            // and starts, the sweep plans; a refusal is at its field under the body's key.
            let admitted = match input {
                JobInput::Scenario(s) => {
                    round_trip(TARGET, &*s, Scenario::to_json_pretty, Scenario::from_json)?;
                    s.build()
                        .and_then(BuiltScenario::start)
                        .map(drop)
                        .map_err(|e| e.under("scenario"))
                }
                JobInput::Sweep(s) => {
                    round_trip(TARGET, &*s, Sweep::to_json_pretty, Sweep::from_json)?;
                    s.plan().map(drop).map_err(|e| e.under("sweep"))
                }
            };
            match admitted {
                Ok(()) => Ok(Outcome::Accepted),
                Err(e) => check_field(TARGET, doc.as_ref(), Some(e.field()), &e),
            }
        }
        // An unknown preset is a 404 naming it.
        Err(ApiError::NotFound { .. }) => Ok(Outcome::Refused(Some("preset".into()))),
        Err(e) => {
            let one_input = doc.as_ref().and_then(Value::as_object).is_some_and(|m| {
                m.len() == 1
                    && ["scenario", "preset", "sweep"]
                        .iter()
                        .any(|k| m.contains_key(*k))
            });
            check_field(TARGET, doc.as_ref().filter(|_| one_input), e.field(), &e)
        }
    }
}

/// A client message of a live session ([`parse_message`] with the default limits).
///
/// # Errors
/// The [`Violation`] of a refusal of a JSON object without a field in the document.
pub fn live_message(data: &[u8]) -> Result<Outcome, Violation> {
    const TARGET: &str = "live_message";
    let text = String::from_utf8_lossy(data);
    let doc = serde_json::from_str::<Value>(&text).ok();
    match parse_message(&text, &LiveLimits::default()) {
        Ok(_) => Ok(Outcome::Accepted),
        Err(e) => {
            let field = match &e {
                LiveError::InvalidField { field, .. } => Some(field.as_str()),
                LiveError::Scenario(e) => Some(e.field()),
                _ => None,
            };
            check_field(TARGET, doc.as_ref(), field, &e)
        }
    }
}

/// A scenario or sweep refusal, checked against the document it refused.
fn refused(
    target: &'static str,
    doc: Option<&Value>,
    e: &ScenarioError,
) -> Result<Outcome, Violation> {
    if e.field().is_empty() {
        return Err(violation(
            target,
            format!("a refusal without a field path: {e}"),
        ));
    }
    check_field(target, doc, Some(e.field()), e)
}

/// A refusal of `doc` (when it is a JSON object) must name a field that is in it, or whose
/// parent is (a missing field); other documents may be refused without one.
fn check_field(
    target: &'static str,
    doc: Option<&Value>,
    field: Option<&str>,
    e: &impl core::fmt::Display,
) -> Result<Outcome, Violation> {
    let Some(doc) = doc.filter(|d| d.is_object()) else {
        return Ok(Outcome::Refused(field.map(str::to_owned)));
    };
    match field {
        Some(path) if path != "." && resolves(doc, path) => Ok(Outcome::Refused(Some(path.into()))),
        Some(path) => Err(violation(
            target,
            format!("the refusal's field `{path}` is not in the document: {e}"),
        )),
        None => Err(violation(
            target,
            format!("a JSON object refused without a field: {e}"),
        )),
    }
}

/// Whether `path` (`a.b[2].c`, keys as written, `.` the root) is in `doc`, or is a missing
/// field of an object in it.
pub fn resolves(doc: &Value, path: &str) -> bool {
    if path.is_empty() || path == "." {
        return true;
    }
    match doc {
        Value::Object(map) if path.starts_with('"') => {
            // A quoted key (one that is not a plain name): its JSON string, then the rest.
            let mut keys = serde_json::Deserializer::from_str(path).into_iter::<String>();
            let Some(Ok(key)) = keys.next() else {
                return false;
            };
            let rest = &path[keys.byte_offset()..];
            match (map.get(&key), rest) {
                (_, "") => true,
                (Some(value), rest) if rest.starts_with('[') => resolves(value, rest),
                (Some(value), rest) => rest.strip_prefix('.').is_some_and(|r| resolves(value, r)),
                (None, _) => false,
            }
        }
        Value::Object(map) => {
            let in_map = map
                .iter()
                .any(|(key, value)| match path.strip_prefix(key.as_str()) {
                    Some("") => true,
                    Some(rest) if rest.starts_with('[') => resolves(value, rest),
                    Some(rest) => rest.strip_prefix('.').is_some_and(|r| resolves(value, r)),
                    None => false,
                });
            // A missing field: a last segment.
            in_map || !path.contains(['.', '['])
        }
        Value::Array(items) => {
            let Some((index, rest)) = path.strip_prefix('[').and_then(|p| p.split_once(']')) else {
                return false;
            };
            let Some(item) = index.parse::<usize>().ok().and_then(|i| items.get(i)) else {
                return false;
            };
            let rest = rest.strip_prefix('.').unwrap_or(rest);
            resolves(item, rest)
        }
        _ => false,
    }
}

/// `value` written by `write` and read back by `read` is `value` again, or writes the same
/// text (the writer's one normalisation: `-0` is written `0`, which a listed JSON value
/// keeps as the integer 0).
fn round_trip<T: PartialEq + core::fmt::Debug>(
    target: &'static str,
    value: &T,
    write: impl Fn(&T) -> String,
    read: impl Fn(&str) -> Result<T, ScenarioError>,
) -> Result<(), Violation> {
    let text = write(value);
    match read(&text) {
        Ok(back) if back == *value || write(&back) == text => Ok(()),
        Ok(back) => Err(violation(
            target,
            format!("read back differently: {value:?} became {back:?}"),
        )),
        Err(e) => Err(violation(
            target,
            format!("its own JSON is refused ({e}): {text}"),
        )),
    }
}

fn violation(target: &'static str, property: String) -> Violation {
    Violation { target, property }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_resolve_in_the_document_or_as_its_missing_fields() {
        let doc: Value = serde_json::from_str(
            r#"{"hand": {"fingers": [{"links": [1, 2]}]}, "a.b": {"c": 1}, "$schema": "x"}"#,
        )
        .unwrap_or_default();
        for path in [
            ".",
            "hand",
            "hand.fingers[0].links[1]",
            "hand.fingers[0].base_m",
            "object",
            "a.b.c",
            r#""a.b".c"#,
            r#""""#,
            "$schema",
        ] {
            assert!(resolves(&doc, path), "{path}");
        }
        for path in [
            "hand.fingers[1]",
            "hand.fingers[0].links[2]",
            "object.mass_kg",
            "hand.fingers.x",
            "hand.fingers[x]",
            r#""a.b".d.e"#,
            r#""x"[0]"#,
        ] {
            assert!(!resolves(&doc, path), "{path}");
        }
    }

    #[test]
    fn the_targets_accept_the_presets_and_name_the_fields_they_refuse() {
        let preset = sim_core::scenario::presets::get("fig7_shaping_90")
            .map(|s| s.to_json_pretty())
            .unwrap_or_default();
        assert_eq!(scenario_file(preset.as_bytes()), Ok(Outcome::Accepted));
        let bad = preset.replace("\"kv\": 0.006", "\"kv\": -1");
        assert_eq!(
            scenario_file(bad.as_bytes()),
            Ok(Outcome::Refused(Some("controller.kv".into())))
        );
        let body = format!("{{\"scenario\": {bad}}}");
        assert_eq!(
            job_body(body.as_bytes()),
            Ok(Outcome::Refused(Some("scenario.controller.kv".into())))
        );
        assert_eq!(job_body(b"[1]"), Ok(Outcome::Refused(None)));
        assert_eq!(
            live_message(br#"{"type": "set", "gamma_s_deg": "x"}"#),
            Ok(Outcome::Refused(Some("gamma_s_deg".into())))
        );
        let sweep = br#"{"preset": "fig7_shaping_90", "parameters": [{"path": "controller.kv", "values": [0.006, -1]}]}"#;
        assert!(matches!(sweep_file(sweep), Ok(Outcome::Refused(Some(_)))));
    }
}
