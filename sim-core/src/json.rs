//! The one field-path JSON parser: scenarios, sweeps, live parameter changes and the server's
//! protocol messages are all read through [`parse_with_path`] or [`from_value_with_path`], whose
//! errors name the offending field (`object.shape.radius_m`, `kv[1]`, `gamma_s_deg`).
//!
//! serde's derived internally tagged enums buffer their content and lose the path inside it;
//! a tagged enum here reads its fields as a JSON map ([`tagged`] takes the tag out), and
//! deserializes the rest with its own path tracker ([`inner`]). An error inside travels out as
//! a message marked with a control character that carries the inner path ([`error_at`]), and
//! the outer tracker joins the two paths.

use serde::de::{self, Deserialize, DeserializeOwned, Deserializer};
use serde_json::{Map, Value};

/// Marks an error message that carries an inner path: `MARK path MARK message`.
const MARK: char = '\u{1}';

/// A JSON text or value that did not deserialize: where, and why.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct PathError {
    /// The field path (`.` for the root, `object.shape.radius_m`, `kv[1]`); the field of a
    /// `missing field` error is part of it.
    pub path: String,
    /// serde's message.
    pub message: String,
    /// The text is not JSON (a syntax error or an early end), rather than JSON of the wrong
    /// shape.
    pub syntax: bool,
}

impl PathError {
    /// The path of the field an `unknown field` error names (the tracker puts some at their
    /// parent, some at themselves).
    pub fn unknown_field(&self) -> Option<String> {
        let (field, _) = self
            .message
            .strip_prefix("unknown field `")?
            .split_once('`')?;
        let field = key_segment(field);
        let at_itself = self.path == field || self.path.ends_with(&format!(".{field}"));
        Some(if at_itself {
            self.path.clone()
        } else {
            join_path(&self.path, &field)
        })
    }
}

/// `a` followed by `b` as a path (`.` is the root; indices attach without a dot).
pub fn join_path(a: &str, b: &str) -> String {
    if a.is_empty() || a == "." {
        b.to_owned()
    } else if b.is_empty() || b == "." {
        a.to_owned()
    } else if b.starts_with('[') {
        format!("{a}{b}")
    } else {
        format!("{a}.{b}")
    }
}

/// The full path and message of an error met at `path`: unwraps a marked inner path, and
/// moves the field of `missing field` messages into the path.
fn normalize(path: &str, message: &str) -> (String, String) {
    if let Some(rest) = message.strip_prefix(MARK)
        && let Some((inner, msg)) = rest.split_once(MARK)
    {
        // The parser appends the position where the error left the tagged object (its end),
        // which would mislead: the path says where it is.
        return (join_path(path, inner), strip_position(msg).to_owned());
    }
    if let Some(rest) = message.strip_prefix("missing field `")
        && let Some((field, _)) = rest.split_once('`')
    {
        return (join_path(path, field), message.to_owned());
    }
    (path.to_owned(), message.to_owned())
}

/// `msg` without `serde_json`'s trailing ` at line L column C`.
fn strip_position(msg: &str) -> &str {
    match msg.rsplit_once(" at line ") {
        Some((head, tail))
            if tail
                .split_once(" column ")
                .is_some_and(|(l, c)| l.parse::<u64>().is_ok() && c.parse::<u64>().is_ok()) =>
        {
            head
        }
        _ => msg,
    }
}

/// An error at `path` (relative to the value being deserialized) with `message`, for
/// `Deserialize` impls that read a [`Map`] by hand: the path trackers join it to theirs.
pub fn error_at<E: de::Error>(path: &str, message: &str) -> E {
    E::custom(format!("{MARK}{path}{MARK}{message}"))
}

/// A tracked path as the errors write it: keys joined by `.`, indices as `[i]`, `.` for the
/// root; a key that is not a plain name (empty, or with a character such as `.`, `[` or a
/// space) is written as its JSON string (`object."a.b"`); a key the tracker did not get to
/// read (`?`, at an early end) is left out.
fn render(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for segment in path {
        let next = match segment {
            Segment::Seq { index } => format!("[{index}]"),
            Segment::Map { key } => key_segment(key),
            Segment::Enum { variant } => variant.clone(),
            Segment::Unknown => continue,
        };
        out = join_path(&out, &next);
    }
    if out.is_empty() { ".".to_owned() } else { out }
}

/// A key as a path segment: itself when it is a plain name, else its JSON string.
fn key_segment(key: &str) -> String {
    let plain = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '$' | '-'));
    if plain {
        key.to_owned()
    } else {
        Value::String(key.to_owned()).to_string()
    }
}

fn path_error<E: core::fmt::Display>(e: &serde_path_to_error::Error<E>, syntax: bool) -> PathError {
    let (path, message) = normalize(&render(e.path()), &e.inner().to_string());
    PathError {
        path,
        message,
        syntax,
    }
}

/// Parses `text` as a `T`, with errors naming the field path.
///
/// # Errors
/// [`PathError`]: a syntax error (at the field being read, `.` for trailing characters), a
/// wrong type, an unknown or missing field.
pub fn parse_with_path<T: DeserializeOwned>(text: &str) -> Result<T, PathError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let syntax = e.inner().is_syntax() || e.inner().is_eof();
        path_error(&e, syntax)
    })?;
    de.end().map_err(|e| PathError {
        path: ".".into(),
        message: e.to_string(),
        syntax: true,
    })?;
    Ok(value)
}

/// Deserializes a `T` from a JSON value, with errors naming the field path.
///
/// # Errors
/// [`PathError`]: a wrong type, an unknown or missing field.
pub fn from_value_with_path<T: DeserializeOwned>(value: Value) -> Result<T, PathError> {
    serde_path_to_error::deserialize(value).map_err(|e| path_error(&e, false))
}

/// A short description of a JSON value's kind, for messages.
pub fn kind(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => format!("boolean `{b}`"),
        Value::Number(n) => format!("number {n}"),
        Value::String(s) => format!("string {s:?}"),
        Value::Array(_) => "an array".into(),
        Value::Object(_) => "an object".into(),
    }
}

fn name_list(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Reads an object tagged by the field `tag`: returns the index of the tag's value in `names`
/// and the remaining fields.
///
/// # Errors
/// A missing tag, a tag that is not a string or not one of `names` (marked at `tag`), or a
/// value that is not an object.
pub fn tagged<'de, D: Deserializer<'de>>(
    d: D,
    tag: &'static str,
    what: &'static str,
    names: &'static [&'static str],
) -> Result<(usize, Value), D::Error> {
    let mut map = Map::<String, Value>::deserialize(d)?;
    let name = match map.remove(tag) {
        None => {
            return Err(error_at(
                tag,
                &format!(
                    "missing field `{tag}` (the {what}, one of {})",
                    name_list(names)
                ),
            ));
        }
        Some(Value::String(s)) => s,
        Some(other) => {
            return Err(error_at(
                tag,
                &format!(
                    "invalid type: {}, expected the {what} as a string, one of {}",
                    kind(&other),
                    name_list(names)
                ),
            ));
        }
    };
    match names.iter().position(|n| *n == name) {
        Some(i) => Ok((i, Value::Object(map))),
        None => Err(error_at(
            tag,
            &format!(
                "unknown {what} `{name}`, expected one of {}",
                name_list(names)
            ),
        )),
    }
}

/// Deserializes the fields of a tagged variant (read by [`tagged`] or by hand); an error
/// carries its inner path out.
///
/// # Errors
/// The error of `T`'s deserialization, marked with its path (see [`error_at`]).
pub fn inner<T: DeserializeOwned, E: de::Error>(value: Value) -> Result<T, E> {
    from_value_with_path(value).map_err(|e| error_at(&e.path, &e.message))
}
