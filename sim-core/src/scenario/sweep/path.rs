//! A swept parameter's path in a scenario's JSON (`a.b[0].c`) and the replacement of the value
//! it addresses: any JSON value replaces the fragment there (a number, a string, a whole
//! `controller` object); the last field may be absent from an existing object.

use serde_json::Value;

use super::super::json;

/// One segment of a parameter path.
#[derive(Clone, Debug, PartialEq)]
enum Segment {
    Key(String),
    Index(usize),
}

/// A parsed parameter path.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Path {
    text: String,
    segments: Vec<Segment>,
}

impl Path {
    /// Splits `a.b[0].c` into segments.
    pub(super) fn parse(path: &str) -> Result<Self, String> {
        let mut segments = Vec::new();
        for part in path.split('.') {
            let (key, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
            if key.is_empty() {
                return Err(format!("`{path}` has an empty field name"));
            }
            segments.push(Segment::Key(key.to_owned()));
            while !rest.is_empty() {
                let Some(close) = rest.find(']') else {
                    return Err(format!("`{path}` has an unclosed `[`"));
                };
                let index = rest[1..close]
                    .parse::<usize>()
                    .map_err(|_| format!("`{path}`: `{}` is not an index", &rest[1..close]))?;
                segments.push(Segment::Index(index));
                rest = &rest[close + 1..];
                if !rest.is_empty() && !rest.starts_with('[') {
                    return Err(format!("`{path}`: expected `[` or `.` after `]`"));
                }
            }
        }
        Ok(Self {
            text: path.to_owned(),
            segments,
        })
    }

    /// The path as written.
    pub(super) fn as_str(&self) -> &str {
        &self.text
    }

    /// Whether the field path `field` (a scenario error's) lies at or under this path, or
    /// this path under it.
    pub(super) fn overlaps(&self, field: &str) -> bool {
        let under = |a: &str, b: &str| {
            a == b || (a.starts_with(b) && matches!(a.as_bytes().get(b.len()), Some(b'.' | b'[')))
        };
        under(field, &self.text) || under(&self.text, field)
    }

    /// Whether `root` has a value at this path (before [`Path::set`] creates a last field).
    pub(super) fn is_in(&self, root: &Value) -> bool {
        let mut at = root;
        for seg in &self.segments {
            let next = match (seg, at) {
                (Segment::Key(key), Value::Object(map)) => map.get(key),
                (Segment::Index(i), Value::Array(items)) => items.get(*i),
                _ => None,
            };
            let Some(next) = next else {
                return false;
            };
            at = next;
        }
        true
    }

    /// Replaces the value at this path in `root` by `v`; the last field may be created in an
    /// existing object.
    pub(super) fn set(&self, root: &mut Value, v: Value) -> Result<(), String> {
        let path = &self.text;
        let mut at = root;
        let mut walked = String::new();
        let last = self.segments.len() - 1;
        for (k, seg) in self.segments.iter().enumerate() {
            let here = match seg {
                Segment::Key(key) => json::join_path(&walked, key),
                Segment::Index(i) => format!("{walked}[{i}]"),
            };
            let parent = if walked.is_empty() { "." } else { &walked };
            at = match (seg, at) {
                (Segment::Key(key), Value::Object(map)) => {
                    if k == last && !map.contains_key(key) {
                        map.insert(key.clone(), Value::Null);
                    }
                    if !map.contains_key(key) {
                        return Err(format!(
                            "`{path}`: the scenario has no field `{here}` (fields of `{parent}`: {})",
                            map.keys().cloned().collect::<Vec<_>>().join(", ")
                        ));
                    }
                    map.get_mut(key)
                        .ok_or_else(|| format!("`{path}`: no field `{here}`"))?
                }
                (Segment::Index(i), Value::Array(items)) => {
                    let len = items.len();
                    items.get_mut(*i).ok_or_else(|| {
                        format!("`{path}`: index {i} is out of range, `{walked}` has {len} entries")
                    })?
                }
                (_, other) => {
                    return Err(format!(
                        "`{path}`: `{parent}` is {}, which has no {}",
                        json::kind(other),
                        match seg {
                            Segment::Key(key) => format!("field `{key}`"),
                            Segment::Index(i) => format!("index {i}"),
                        }
                    ));
                }
            };
            walked = here;
        }
        *at = v;
        Ok(())
    }
}

/// A JSON number for `v`: an integer when `v` is whole (so integer fields such as a seed
/// accept it), else a float.
pub(super) fn number(v: f64) -> Value {
    const EXACT: f64 = 9_007_199_254_740_992.0; // 2^53
    if v == libm::trunc(v) && v.abs() <= EXACT {
        #[expect(
            clippy::cast_possible_truncation,
            reason = "whole and within ±2^53: exact in i64"
        )]
        Value::from(v as i64)
    } else {
        Value::from(v)
    }
}
