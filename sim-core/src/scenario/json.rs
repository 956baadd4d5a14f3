//! The JSON edge of scenarios: parsing with full field paths (through [`crate::json`], the
//! one field-path parser, also for tagged enums and "a number or a list" fields), and the
//! pretty printer of scenario files.

use core::fmt::Write as _;

use serde::Serialize;
use serde::de::{self, DeserializeOwned, SeqAccess, Visitor};
use serde_json::{Map, Value};

use crate::json::{PathError, from_value_with_path, parse_with_path};
pub(crate) use crate::json::{inner, join_path, kind, tagged};

use super::ScenarioError;

impl From<PathError> for ScenarioError {
    fn from(e: PathError) -> Self {
        Self::Json {
            path: e.path,
            message: e.message,
        }
    }
}

/// Parses `text` as a `T`, with errors naming the field path.
pub(crate) fn parse<T: DeserializeOwned>(text: &str) -> Result<T, ScenarioError> {
    Ok(parse_with_path(text)?)
}

/// Deserializes a `T` from a JSON value, with errors naming the field path.
pub(crate) fn from_value<T: DeserializeOwned>(value: Value) -> Result<T, ScenarioError> {
    Ok(from_value_with_path(value)?)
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

/// Reads a number or a list of numbers (`N > 0`: exactly `N` of them) as `one(x)` or
/// `many(list)`; `expecting` says what the field takes, in errors.
///
/// # Errors
/// Anything else, or a list of another length.
pub(crate) fn number_or_list<'de, D: de::Deserializer<'de>, const N: usize, T>(
    d: D,
    expecting: &'static str,
    one: impl FnOnce(f64) -> T,
    many: impl FnOnce(Vec<f64>) -> T,
) -> Result<T, D::Error> {
    Ok(
        match d.deserialize_any(NumberOrList::<N>::new(expecting))? {
            OneOrMany::One(x) => one(x),
            OneOrMany::Many(v) => many(v),
        },
    )
}

/// Implements `Deserialize` for an enum of newtype variants tagged by the field `$tag`: the
/// tag's value names the variant (`$what` names the tag in errors, which list the names), the
/// other fields are the variant's, read with their field paths ([`tagged`], [`inner`]).
macro_rules! deserialize_tagged {
    ($enum:ident, $tag:literal, $what:literal, { $($name:literal => $variant:ident),+ $(,)? }) => {
        impl<'de> serde::Deserialize<'de> for $enum {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                const NAMES: &[&str] = &[$($name),+];
                let (index, rest) = json::tagged(d, $tag, $what, NAMES)?;
                match NAMES.get(index).copied() {
                    $(Some($name) => Ok(Self::$variant(json::inner(rest)?)),)+
                    _ => Err(serde::de::Error::custom(concat!("unknown ", $what))),
                }
            }
        }
    };
}
pub(crate) use deserialize_tagged;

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
