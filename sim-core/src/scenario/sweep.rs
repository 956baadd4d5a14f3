//! Parameter sweeps: a base scenario (inline or a preset), numeric parameters addressed by dotted paths, expanded on a grid or by seeded uniform sampling into scenarios, each re-parsed through its JSON form.
//!
//! ```json
//! {
//!   "preset": "fig7_shaping_90",
//!   "parameters": [
//!     { "path": "controller.gamma_s_deg", "values": [0, 45, 90, 140] },
//!     { "path": "initial.object.x_m", "from": 0.0174, "to": 0.0177, "steps": 3 }
//!   ],
//!   "mode": "grid"
//! }
//! ```
//!
//! `"mode": {"random": {"count": 50, "seed": 1}}` draws each parameter uniformly in
//! `[from, to]` (or uniformly among its `values`) instead.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{Scenario, ScenarioError, json, presets};
use crate::rng::splitmix64;

/// Most runs a sweep may expand to.
pub const MAX_RUNS: usize = 100_000;
/// Most numbers all the expanded scenarios may hold together (runs × numbers of the base):
/// bounds the memory of an expansion.
pub const MAX_SWEEP_NUMBERS: usize = 20_000_000;

/// A set of runs derived from one scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// The base scenario, inline. Give exactly one of `base` and `preset`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<Scenario>,
    /// The name of a preset to use as the base (see [`presets::names`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// The swept parameters (at least one).
    pub parameters: Vec<SweepParameter>,
    /// How values are combined. Optional, default `"grid"`.
    #[serde(default)]
    pub mode: SweepMode,
}

/// One swept number: its path in the scenario's JSON and its values. Give either `values`, or
/// `from` and `to` (with `steps` on a grid).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SweepParameter {
    /// Dotted path with `[i]` indices, e.g. `initial.object.x_m`,
    /// `hand.fingers[0].links[2].length_m`, `controller.sensor.angle_error_deg[0]`. The last
    /// field may be absent from the base (e.g. an optional `friction_coefficient`).
    pub path: String,
    /// The values, listed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
    /// Start of the range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<f64>,
    /// End of the range (included).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<f64>,
    /// Number of evenly spaced grid values from `from` to `to`, both included (>= 1; 1 gives
    /// `from`). Grid mode only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
}

/// How the parameters' values are combined.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum SweepMode {
    /// Every combination (the last parameter varies fastest): `"grid"`.
    #[default]
    Grid,
    /// `count` runs, each parameter drawn independently and uniformly, reproducibly from
    /// `seed`: `{"random": {"count": n, "seed": s}}`.
    Random {
        /// Number of runs (1 to [`MAX_RUNS`]).
        count: usize,
        /// Seed of the generator.
        seed: u64,
    },
}

/// One run of an expanded sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRun {
    /// Position in the expansion, from 0.
    pub index: usize,
    /// The value given to each parameter, by path.
    pub parameters: Vec<(String, f64)>,
    /// The scenario with those values applied (parsed, not yet built).
    pub scenario: Scenario,
}

/// One segment of a parameter path.
#[derive(Clone, Debug, PartialEq)]
enum Segment {
    Key(String),
    Index(usize),
}

/// Splits `a.b[0].c` into segments.
fn parse_path(path: &str) -> Result<Vec<Segment>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if key.is_empty() {
            return Err(format!("`{path}` has an empty field name"));
        }
        out.push(Segment::Key(key.to_owned()));
        while !rest.is_empty() {
            let Some(close) = rest.find(']') else {
                return Err(format!("`{path}` has an unclosed `[`"));
            };
            let index = rest[1..close]
                .parse::<usize>()
                .map_err(|_| format!("`{path}`: `{}` is not an index", &rest[1..close]))?;
            out.push(Segment::Index(index));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(format!("`{path}`: expected `[` or `.` after `]`"));
            }
        }
    }
    Ok(out)
}

/// A JSON number for `v`: an integer when `v` is whole (so integer fields such as a seed
/// accept it), else a float.
fn number(v: f64) -> Value {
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

/// Sets the number at `path` in `root`; the last field may be created in an existing object.
fn set_number(root: &mut Value, path: &str, v: f64) -> Result<(), String> {
    let segments = parse_path(path)?;
    let mut at = root;
    let mut walked = String::new();
    let last = segments.len() - 1;
    for (k, seg) in segments.iter().enumerate() {
        let here = match seg {
            Segment::Key(key) => json::join_path(&walked, key),
            Segment::Index(i) => format!("{walked}[{i}]"),
        };
        at = match (seg, at) {
            (Segment::Key(key), Value::Object(map)) => {
                if k == last && !map.contains_key(key) {
                    map.insert(key.clone(), Value::Null);
                }
                if !map.contains_key(key) {
                    return Err(format!(
                        "`{path}`: the scenario has no field `{here}` (fields of `{}`: {})",
                        if walked.is_empty() { "." } else { &walked },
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
                    "`{path}`: `{}` is {}, which has no {}",
                    if walked.is_empty() { "." } else { &walked },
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
    match at {
        Value::Number(_) | Value::Null => {
            *at = number(v);
            Ok(())
        }
        other => Err(format!(
            "`{path}` is {}, not a number; only numbers can be swept",
            json::kind(other)
        )),
    }
}

/// A uniform number in `[0, 1)` determined by `(seed, run, parameter)`.
fn uniform(seed: u64, run: usize, parameter: usize) -> f64 {
    let bits = splitmix64(seed ^ splitmix64((run as u64) << 16 ^ parameter as u64));
    (bits >> 11) as f64 / (1u64 << 53) as f64
}

/// `from` to `to` at fraction `t` in `[0, 1]`, without overflow; exact at both ends.
fn lerp(from: f64, to: f64, t: f64) -> f64 {
    from * (1.0 - t) + to * t
}

/// Counts the numbers in a JSON value.
fn count_numbers(v: &Value) -> usize {
    match v {
        Value::Number(_) => 1,
        Value::Array(items) => items.iter().map(count_numbers).sum(),
        Value::Object(map) => map.values().map(count_numbers).sum(),
        _ => 0,
    }
}

/// What one parameter may take.
enum Values {
    List(Vec<f64>),
    Range { from: f64, to: f64 },
}

impl Sweep {
    /// Parses a sweep file.
    ///
    /// # Errors
    /// [`ScenarioError::Json`] naming the field path (inside `base`, as for a scenario).
    pub fn from_json(text: &str) -> Result<Self, ScenarioError> {
        json::parse(text)
    }

    /// The sweep as pretty JSON.
    pub fn to_json_pretty(&self) -> String {
        json::pretty(&json::to_value(self))
    }

    /// The base scenario: `base`, or the preset named by `preset`.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] at `base` or `preset` when neither or both are given, or the
    /// preset is unknown.
    pub fn base_scenario(&self) -> Result<Scenario, ScenarioError> {
        match (&self.base, &self.preset) {
            (Some(base), None) => Ok(base.clone()),
            (None, Some(name)) => presets::get(name).ok_or_else(|| {
                ScenarioError::invalid(
                    "preset",
                    format!(
                        "unknown preset `{name}`, expected one of {}",
                        presets::names().join(", ")
                    ),
                )
            }),
            (Some(_), Some(_)) => Err(ScenarioError::invalid(
                "preset",
                "base is given too; give exactly one of base and preset",
            )),
            (None, None) => Err(ScenarioError::invalid(
                "base",
                "missing: give base (a scenario) or preset (a preset's name)",
            )),
        }
    }

    fn parameter_values(&self) -> Result<Vec<Values>, ScenarioError> {
        let grid = self.mode == SweepMode::Grid;
        let mut out = Vec::with_capacity(self.parameters.len());
        for (k, p) in self.parameters.iter().enumerate() {
            let path = |name: &str| format!("parameters[{k}].{name}");
            let finite = |name: &str, v: f64| {
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(ScenarioError::invalid(
                        path(name),
                        format!("must be finite, got {v}"),
                    ))
                }
            };
            let values = match (&p.values, p.from, p.to) {
                (Some(list), None, None) => {
                    if p.steps.is_some() {
                        return Err(ScenarioError::invalid(
                            path("steps"),
                            "goes with from and to, not with values",
                        ));
                    }
                    if list.is_empty() {
                        return Err(ScenarioError::invalid(
                            path("values"),
                            "needs at least one value",
                        ));
                    }
                    for (i, v) in list.iter().enumerate() {
                        finite(&format!("values[{i}]"), *v)?;
                    }
                    Values::List(list.clone())
                }
                (None, Some(from), Some(to)) => {
                    let from = finite("from", from)?;
                    let to = finite("to", to)?;
                    match (grid, p.steps) {
                        (true, None) => {
                            return Err(ScenarioError::invalid(
                                path("steps"),
                                "missing: a grid over from..to needs steps",
                            ));
                        }
                        (true, Some(0)) => {
                            return Err(ScenarioError::invalid(
                                path("steps"),
                                "must be >= 1, got 0",
                            ));
                        }
                        (true, Some(n)) if n > MAX_RUNS => {
                            return Err(ScenarioError::invalid(
                                path("steps"),
                                format!("must be <= {MAX_RUNS} (the most runs), got {n}"),
                            ));
                        }
                        (true, Some(1)) => Values::List(vec![from]),
                        (true, Some(n)) => Values::List(
                            (0..n)
                                .map(|i| lerp(from, to, i as f64 / (n - 1) as f64))
                                .collect(),
                        ),
                        (false, Some(_)) => {
                            return Err(ScenarioError::invalid(
                                path("steps"),
                                "is for grid mode; random mode draws from [from, to]",
                            ));
                        }
                        (false, None) => Values::Range { from, to },
                    }
                }
                (Some(_), _, _) => {
                    return Err(ScenarioError::invalid(
                        path("values"),
                        "give either values or from and to, not both",
                    ));
                }
                (None, None, _) => {
                    return Err(ScenarioError::invalid(
                        path("values"),
                        "missing: give values, or from and to",
                    ));
                }
                (None, Some(_), None) => {
                    return Err(ScenarioError::invalid(path("to"), "missing: from needs to"));
                }
            };
            out.push(values);
        }
        Ok(out)
    }

    /// The runs of the sweep: each assignment of parameter values applied to the base
    /// scenario through its JSON form, and parsed again. The scenarios are not built: call
    /// [`Scenario::build`] on each.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming the sweep field (`parameters[0].path`, `mode`, …) for
    /// a bad or non-numeric path, a bad range, or too many runs; for a value the scenario
    /// refuses, the scenario's [`ScenarioError::Json`] with its path.
    pub fn expand(&self) -> Result<Vec<SweepRun>, ScenarioError> {
        let base = self.base_scenario()?;
        if self.parameters.is_empty() {
            return Err(ScenarioError::invalid(
                "parameters",
                "needs at least one parameter",
            ));
        }
        let values = self.parameter_values()?;
        let runs = match self.mode {
            SweepMode::Grid => values.iter().try_fold(1usize, |acc, v| match v {
                Values::List(l) => acc.checked_mul(l.len()).filter(|n| *n <= MAX_RUNS),
                Values::Range { .. } => Some(acc),
            }),
            SweepMode::Random { count, .. } => Some(count).filter(|n| *n <= MAX_RUNS),
        };
        let Some(runs) = runs else {
            return Err(ScenarioError::invalid(
                "parameters",
                format!("the sweep gives more than {MAX_RUNS} runs; sweep fewer values"),
            ));
        };
        if runs == 0 {
            return Err(ScenarioError::invalid(
                "mode.random.count",
                "must be >= 1, got 0",
            ));
        }
        let base_value = json::to_value(&base);
        let numbers = count_numbers(&base_value).max(1);
        if runs.saturating_mul(numbers) > MAX_SWEEP_NUMBERS {
            return Err(ScenarioError::invalid(
                "parameters",
                format!(
                    "{runs} runs of a base with {numbers} numbers would hold more than \
                     {MAX_SWEEP_NUMBERS} numbers; sweep fewer values or use a smaller base"
                ),
            ));
        }
        // Check every path once on the base, so that a bad path is reported as such.
        for (k, p) in self.parameters.iter().enumerate() {
            let mut probe = base_value.clone();
            set_number(&mut probe, &p.path, 0.0).map_err(|reason| {
                ScenarioError::invalid(format!("parameters[{k}].path"), reason)
            })?;
        }
        let mut out = Vec::with_capacity(runs);
        for index in 0..runs {
            let assignment: Vec<f64> = match self.mode {
                SweepMode::Grid => {
                    let mut rest = index;
                    let mut picked = vec![0.0; values.len()];
                    for (k, v) in values.iter().enumerate().rev() {
                        if let Values::List(l) = v {
                            picked[k] = l[rest % l.len()];
                            rest /= l.len();
                        }
                    }
                    picked
                }
                SweepMode::Random { seed, .. } => values
                    .iter()
                    .enumerate()
                    .map(|(k, v)| {
                        let u = uniform(seed, index, k);
                        match v {
                            Values::Range { from, to } => lerp(*from, *to, u),
                            Values::List(l) => {
                                #[expect(
                                    clippy::cast_possible_truncation,
                                    clippy::cast_sign_loss,
                                    reason = "u in [0, 1): the index lies in 0..len"
                                )]
                                let i = ((u * l.len() as f64) as usize).min(l.len() - 1);
                                l[i]
                            }
                        }
                    })
                    .collect(),
            };
            let mut value = base_value.clone();
            let mut parameters = Vec::with_capacity(assignment.len());
            for (p, v) in self.parameters.iter().zip(&assignment) {
                set_number(&mut value, &p.path, *v)
                    .map_err(|reason| ScenarioError::invalid("parameters", reason))?;
                parameters.push((p.path.clone(), *v));
            }
            let scenario: Scenario = json::from_value(value).map_err(|e| match e {
                ScenarioError::Json { path, message } => ScenarioError::Json {
                    path,
                    message: format!("{message} (sweep run {index})"),
                },
                other => other,
            })?;
            out.push(SweepRun {
                index,
                parameters,
                scenario,
            });
        }
        Ok(out)
    }
}
