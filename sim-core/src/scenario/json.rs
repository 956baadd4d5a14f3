//! The JSON edge of scenarios: parsing with full field paths (also through tagged enums and "a number or a list" fields), and the pretty printer of scenario files.
//!
//! serde's derived internally tagged enums buffer their content and lose the path inside it;
//! here a tagged enum reads its fields as a JSON map, takes the tag out, and deserializes the
//! rest with its own path tracker. An error inside travels out as a message marked with
//! [`MARK`] that carries the inner path, and the outer tracker joins the two paths.

use core::fmt::Write as _;

use serde::Serialize;
use serde::de::{self, Deserialize, DeserializeOwned, Deserializer, SeqAccess, Visitor};
use serde_json::{Map, Value};

use super::ScenarioError;

/// Marks an error message that carries an inner path: `MARK path MARK message`.
const MARK: char = '\u{1}';

/// `a` followed by `b` as a path (`.` is the root; indices attach without a dot).
pub(crate) fn join_path(a: &str, b: &str) -> String {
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
    // serde_path_to_error writes `?` for a key it did not get to read (e.g. at an EOF).
    let known: Vec<&str> = path.split('.').filter(|p| *p != "?").collect();
    let path = if known.is_empty() {
        ".".to_owned()
    } else {
        known.join(".")
    };
    let path = path.as_str();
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

fn marked<E: de::Error>(path: &str, message: &str) -> E {
    E::custom(format!("{MARK}{path}{MARK}{message}"))
}

fn json_error<E: core::fmt::Display>(e: &serde_path_to_error::Error<E>) -> ScenarioError {
    let (path, message) = normalize(&e.path().to_string(), &e.inner().to_string());
    ScenarioError::Json { path, message }
}

/// Parses `text` as a `T`, with errors naming the field path.
pub(crate) fn parse<T: DeserializeOwned>(text: &str) -> Result<T, ScenarioError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| json_error(&e))?;
    de.end().map_err(|e| ScenarioError::Json {
        path: ".".into(),
        message: e.to_string(),
    })?;
    Ok(value)
}

/// Deserializes a `T` from a JSON value, with errors naming the field path.
pub(crate) fn from_value<T: DeserializeOwned>(value: Value) -> Result<T, ScenarioError> {
    serde_path_to_error::deserialize(value).map_err(|e| json_error(&e))
}

/// The JSON value of `v`.
pub(crate) fn to_value<T: Serialize>(v: &T) -> Value {
    #[expect(
        clippy::expect_used,
        reason = "serde_json::to_value fails only for maps with non-string keys or a failing \
                  custom Serialize; the scenario types have neither (NaN becomes null)"
    )]
    serde_json::to_value(v).expect("scenario types serialize to JSON")
}

/// A short description of a JSON value's kind, for messages.
pub(crate) fn kind(v: &Value) -> String {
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
pub(crate) fn tagged<'de, D: Deserializer<'de>>(
    d: D,
    tag: &'static str,
    what: &'static str,
    names: &'static [&'static str],
) -> Result<(usize, Value), D::Error> {
    let mut map = Map::<String, Value>::deserialize(d)?;
    let name = match map.remove(tag) {
        None => {
            return Err(marked(
                tag,
                &format!(
                    "missing field `{tag}` (the {what}, one of {})",
                    name_list(names)
                ),
            ));
        }
        Some(Value::String(s)) => s,
        Some(other) => {
            return Err(marked(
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
        None => Err(marked(
            tag,
            &format!(
                "unknown {what} `{name}`, expected one of {}",
                name_list(names)
            ),
        )),
    }
}

/// Deserializes the fields of a tagged variant; an error carries its inner path out.
pub(crate) fn inner<T: DeserializeOwned, E: de::Error>(value: Value) -> Result<T, E> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let (path, message) = normalize(&e.path().to_string(), &e.inner().to_string());
        marked(&path, &message)
    })
}

/// What [`NumberOrList`] read.
pub(crate) enum OneOrMany {
    /// One number.
    One(f64),
    /// A list of numbers.
    Many(Vec<f64>),
}

/// Visits a number or a list of numbers; `N > 0` requires exactly `N` entries.
pub(crate) struct NumberOrList<const N: usize> {
    expecting: &'static str,
}

impl<const N: usize> NumberOrList<N> {
    pub(crate) fn new(expecting: &'static str) -> Self {
        Self { expecting }
    }
}

impl<'de, const N: usize> Visitor<'de> for NumberOrList<N> {
    type Value = OneOrMany;

    fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.expecting)
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<OneOrMany, E> {
        Ok(OneOrMany::One(v))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<OneOrMany, E> {
        Ok(OneOrMany::One(v as f64))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<OneOrMany, E> {
        Ok(OneOrMany::One(v as f64))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<OneOrMany, A::Error> {
        let mut out = Vec::new();
        while let Some(x) = seq.next_element::<f64>()? {
            out.push(x);
            if N > 0 && out.len() > N {
                return Err(de::Error::invalid_length(out.len(), &self));
            }
        }
        if N > 0 && out.len() != N {
            return Err(de::Error::invalid_length(out.len(), &self));
        }
        Ok(OneOrMany::Many(out))
    }
}

/// A JSON string literal.
fn quote(s: &str, out: &mut String) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if u32::from(c) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

/// Whole numbers below this print without a decimal point.
const WHOLE_LIMIT: f64 = 1e15;

fn number(n: &serde_json::Number, out: &mut String) {
    match n.as_f64() {
        Some(v) if !n.is_u64() && !n.is_i64() && v == libm::trunc(v) && v.abs() < WHOLE_LIMIT => {
            // `{}` prints a whole f64 without a fraction ("4", "-70"); 0 for -0.
            let _ = write!(out, "{}", if v == 0.0 { 0.0 } else { v });
        }
        _ => out.push_str(&n.to_string()),
    }
}

fn is_scalar(v: &Value) -> bool {
    !matches!(v, Value::Array(_) | Value::Object(_))
}

fn indent(level: usize, out: &mut String) {
    for _ in 0..level {
        out.push_str("  ");
    }
}

fn write_value(v: &Value, level: usize, out: &mut String) {
    match v {
        Value::Null => out.push_str("null"),
        Value::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
        Value::Number(n) => number(n, out),
        Value::String(s) => quote(s, out),
        Value::Array(items) if items.iter().all(is_scalar) => {
            out.push('[');
            for (k, item) in items.iter().enumerate() {
                if k > 0 {
                    out.push_str(", ");
                }
                write_value(item, level, out);
            }
            out.push(']');
        }
        Value::Array(items) => {
            out.push_str("[\n");
            for (k, item) in items.iter().enumerate() {
                indent(level + 1, out);
                write_value(item, level + 1, out);
                out.push_str(if k + 1 < items.len() { ",\n" } else { "\n" });
            }
            indent(level, out);
            out.push(']');
        }
        Value::Object(map) if map.is_empty() => out.push_str("{}"),
        Value::Object(map) if level > 0 && map.values().all(is_flat) => {
            let mut line = String::from("{ ");
            for (k, (key, item)) in map.iter().enumerate() {
                if k > 0 {
                    line.push_str(", ");
                }
                quote(key, &mut line);
                line.push_str(": ");
                write_value(item, level + 1, &mut line);
            }
            line.push_str(" }");
            if 2 * level + line.chars().count() <= LINE_WIDTH {
                out.push_str(&line);
            } else {
                write_object(map, level, out);
            }
        }
        Value::Object(map) => write_object(map, level, out),
    }
}

/// Objects whose values are all flat, and that fit in this width, print on one line.
const LINE_WIDTH: usize = 96;

/// A scalar, or an array of scalars.
fn is_flat(v: &Value) -> bool {
    match v {
        Value::Array(items) => items.iter().all(is_scalar),
        other => is_scalar(other),
    }
}

fn write_object(map: &Map<String, Value>, level: usize, out: &mut String) {
    out.push_str("{\n");
    for (k, (key, item)) in map.iter().enumerate() {
        indent(level + 1, out);
        quote(key, out);
        out.push_str(": ");
        write_value(item, level + 1, out);
        out.push_str(if k + 1 < map.len() { ",\n" } else { "\n" });
    }
    indent(level, out);
    out.push('}');
}

/// Pretty JSON: two-space indents, arrays of scalars on one line, whole numbers without a
/// decimal point, a final newline.
pub(crate) fn pretty(value: &Value) -> String {
    let mut out = String::new();
    write_value(value, 0, &mut out);
    out.push('\n');
    out
}
