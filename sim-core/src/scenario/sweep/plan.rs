//! A checked sweep whose runs are built on demand ([`SweepPlan::run`]): run `i` is derived
//! from its index alone (grid decoding, or the per-run random stream), so a sweep of 10^7 runs
//! needs no more memory than one, and any subset (a shard) can be run anywhere.

use serde_json::Value;

use super::path::{Path, number};
use super::{MAX_RUNS, PRESET_PATH, Sweep, SweepMode, SweepRun};
use crate::rng::splitmix64;
use crate::scenario::{Scenario, ScenarioError, json, presets};

/// What one parameter may take.
#[derive(Clone, Debug)]
enum Values {
    /// Listed values (grid: each in turn; random: one drawn uniformly).
    List(Vec<Value>),
    /// `steps` evenly spaced numbers from `from` to `to`, both included (grid).
    Steps { from: f64, to: f64, steps: usize },
    /// A number drawn uniformly in `[from, to]` (random).
    Range { from: f64, to: f64 },
}

impl Values {
    /// How many values a grid takes from this parameter.
    fn grid_len(&self) -> usize {
        match self {
            Self::List(l) => l.len(),
            Self::Steps { steps, .. } => *steps,
            Self::Range { .. } => 1,
        }
    }

    /// The grid's `i`-th value.
    fn grid_value(&self, i: usize) -> Value {
        match self {
            Self::List(l) => l[i].clone(),
            Self::Steps { from, steps: 1, .. } | Self::Range { from, .. } => number(*from),
            Self::Steps { from, to, steps } => {
                number(lerp(*from, *to, i as f64 / (*steps - 1) as f64))
            }
        }
    }

    /// The value drawn at the uniform number `u` in `[0, 1)`.
    fn drawn(&self, u: f64) -> Value {
        match self {
            Self::Range { from, to } | Self::Steps { from, to, .. } => number(lerp(*from, *to, u)),
            Self::List(l) => {
                #[expect(
                    clippy::cast_possible_truncation,
                    clippy::cast_sign_loss,
                    reason = "u in [0, 1): the index lies in 0..len"
                )]
                let i = ((u * l.len() as f64) as usize).min(l.len() - 1);
                l[i].clone()
            }
        }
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

/// A swept parameter, checked.
#[derive(Clone, Debug)]
struct Planned {
    path: Path,
    values: Values,
}

/// A sweep checked once, whose runs are made one at a time, in any order, from their index.
#[derive(Clone, Debug)]
pub struct SweepPlan {
    parameters: Vec<Planned>,
    mode: SweepMode,
    runs: usize,
    /// The base scenario's JSON; with a swept `preset`, the JSON of each listed preset instead.
    bases: Vec<Value>,
    /// The index of the parameter that picks the preset, if one does, and the names it lists
    /// (in the order of `bases`).
    preset_parameter: Option<(usize, Vec<Value>)>,
    /// The sweep with its presets expanded, as canonical JSON.
    resolved: String,
}

impl SweepPlan {
    /// Checks `sweep`: its base, each parameter's path and values, the number of runs, run 0
    /// and every listed value in run 0's company.
    pub(super) fn new(sweep: &Sweep) -> Result<Self, ScenarioError> {
        if sweep.parameters.is_empty() {
            return Err(ScenarioError::invalid(
                "parameters",
                "needs at least one parameter",
            ));
        }
        let values = parameter_values(sweep)?;
        let preset_parameter = sweep.parameters.iter().position(|p| p.path == PRESET_PATH);
        let (bases, preset_parameter) = match preset_parameter {
            None => (vec![json::to_value(&sweep.base_scenario()?)], None),
            Some(k) => {
                let (names, bases) = preset_bases(sweep, k, &values[k])?;
                (bases, Some((k, names)))
            }
        };
        let preset_k = preset_parameter.as_ref().map(|(k, _)| *k);
        let runs = match sweep.mode {
            SweepMode::Grid => values.iter().try_fold(1usize, |acc, v| {
                acc.checked_mul(v.grid_len()).filter(|n| *n <= MAX_RUNS)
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
        let mut parameters = Vec::with_capacity(values.len());
        for (k, (p, values)) in sweep.parameters.iter().zip(values).enumerate() {
            let path = Path::parse(&p.path).map_err(|reason| {
                ScenarioError::invalid(format!("parameters[{k}].path"), reason)
            })?;
            if Some(k) != preset_k {
                // A bad path is reported as such, before any value is tried.
                path.set(&mut bases[0].clone(), Value::Null)
                    .map_err(|reason| {
                        ScenarioError::invalid(format!("parameters[{k}].path"), reason)
                    })?;
            }
            parameters.push(Planned { path, values });
        }
        let resolved = resolved_json(sweep, &bases, preset_k);
        let plan = Self {
            parameters,
            mode: sweep.mode,
            runs,
            bases,
            preset_parameter,
            resolved,
        };
        plan.run(0).map_err(|e| plan.refused_run_zero(&e))?;
        plan.check_listed_values()?;
        Ok(plan)
    }

    /// Run 0's error, at the field of the sweep document that made it: the value (or `from`) of
    /// the parameter that sets the scenario's refused field; the scenario's own path, which is
    /// not a field of the sweep file, stays in the message; the parameter's path when it names a
    /// field the base does not have. Unchanged when no parameter sets the field.
    fn refused_run_zero(&self, e: &ScenarioError) -> ScenarioError {
        let picks = self.assignment(0);
        let field = e.field();
        let Some((k, p)) =
            (self.parameters.iter().enumerate()).find(|(_, p)| p.path.overlaps(field))
        else {
            return e.clone();
        };
        if field == p.path.as_str() && !self.bases.iter().all(|b| p.path.is_in(b)) {
            // The path names a field the base does not have: the path is at fault.
            return ScenarioError::invalid(format!("parameters[{k}].path"), e.to_string());
        }
        let at = match &p.values {
            Values::List(list) => list.iter().position(|v| *v == picks[k]).map_or_else(
                || format!("parameters[{k}].values"),
                |i| format!("parameters[{k}].values[{i}]"),
            ),
            Values::Steps { .. } | Values::Range { .. } => format!("parameters[{k}].from"),
        };
        ScenarioError::invalid(at, format!("gives an invalid scenario (run 0): {e}"))
    }

    /// Each listed value that is not a number, with the other parameters at run 0's values,
    /// gives a scenario: the error of one that does not names the value (and, on a grid, the
    /// run it first occurs in). Numbers are not tried here (a list of 10^6 seeds would cost
    /// 10^6 parses before the first run): one that a field refuses is its run's error row.
    fn check_listed_values(&self) -> Result<(), ScenarioError> {
        let first = self.assignment(0);
        // On a grid, value `i` of parameter `k` first occurs in run `i * strides[k]`.
        let mut strides = vec![1usize; self.parameters.len()];
        for k in (0..strides.len().saturating_sub(1)).rev() {
            strides[k] = strides[k + 1].saturating_mul(self.parameters[k + 1].values.grid_len());
        }
        for (k, p) in self.parameters.iter().enumerate() {
            let Values::List(list) = &p.values else {
                continue;
            };
            for (i, v) in list.iter().enumerate().skip(1) {
                if v.is_number() {
                    continue;
                }
                let mut picks = first.clone();
                picks[k] = v.clone();
                if let Err(e) = self.scenario_of(&picks) {
                    let at = match self.mode {
                        SweepMode::Grid => format!("run {}", i * strides[k]),
                        SweepMode::Random { .. } => {
                            "with the other parameters at run 0's values".to_owned()
                        }
                    };
                    return Err(ScenarioError::invalid(
                        format!("parameters[{k}].values[{i}]"),
                        format!("gives an invalid scenario ({at}): {e}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The number of runs.
    pub fn len(&self) -> usize {
        self.runs
    }

    /// Whether the sweep has no runs (never: a plan has at least one).
    pub fn is_empty(&self) -> bool {
        self.runs == 0
    }

    /// The swept parameters' paths, in column order.
    pub fn paths(&self) -> impl Iterator<Item = &str> {
        self.parameters.iter().map(|p| p.path.as_str())
    }

    /// Whether each parameter's values are all numbers (ranges always are).
    pub fn numeric_parameters(&self) -> Vec<bool> {
        self.parameters
            .iter()
            .map(|p| match &p.values {
                Values::List(l) => l.iter().all(Value::is_number),
                Values::Steps { .. } | Values::Range { .. } => true,
            })
            .collect()
    }

    /// The sweep with its presets expanded (the base inline; a swept preset's names beside
    /// their scenarios) as canonical JSON: what a content hash of the sweep is taken over.
    pub fn resolved_json(&self) -> &str {
        &self.resolved
    }

    /// The number of runs of shard `shard` of `shards` (the runs whose index is `shard` modulo
    /// `shards`); 0 for `shard >= shards`.
    pub fn shard_len(&self, shard: usize, shards: usize) -> usize {
        if shard >= shards || shard >= self.runs {
            0
        } else {
            (self.runs - 1 - shard) / shards + 1
        }
    }

    /// `(path, value)` of each parameter in run `index` (also for a run whose values do not
    /// make a scenario).
    pub fn parameters_of(&self, index: usize) -> Vec<(String, Value)> {
        self.paths()
            .map(str::to_owned)
            .zip(self.assignment(index))
            .collect()
    }

    /// Each parameter's value in run `index`.
    fn assignment(&self, index: usize) -> Vec<Value> {
        match self.mode {
            SweepMode::Grid => {
                let mut rest = index;
                let mut picked = vec![Value::Null; self.parameters.len()];
                for (k, p) in self.parameters.iter().enumerate().rev() {
                    let n = p.values.grid_len();
                    picked[k] = p.values.grid_value(rest % n);
                    rest /= n;
                }
                picked
            }
            SweepMode::Random { seed, .. } => self
                .parameters
                .iter()
                .enumerate()
                .map(|(k, p)| p.values.drawn(uniform(seed, index, k)))
                .collect(),
        }
    }

    /// The scenario with these parameter values applied to its base.
    fn scenario_of(&self, picks: &[Value]) -> Result<Scenario, ScenarioError> {
        let (mut value, preset_k) = match &self.preset_parameter {
            None => (self.bases[0].clone(), None),
            Some((k, names)) => {
                let at = names.iter().position(|n| *n == picks[*k]).unwrap_or(0);
                (self.bases[at].clone(), Some(*k))
            }
        };
        for (k, (p, v)) in self.parameters.iter().zip(picks).enumerate() {
            if Some(k) != preset_k {
                p.path.set(&mut value, v.clone()).map_err(|reason| {
                    ScenarioError::invalid(format!("parameters[{k}].path"), reason)
                })?;
            }
        }
        json::from_value(value)
    }

    /// Run `index`: its parameter values and its scenario (parsed, not built: call
    /// [`Scenario::build`]).
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] at `index` for an index past the end; the scenario's error,
    /// at its field path, for values that do not make a scenario, with the run index and the
    /// parameter that set that field in its message.
    pub fn run(&self, index: usize) -> Result<SweepRun, ScenarioError> {
        if index >= self.runs {
            return Err(ScenarioError::invalid(
                "index",
                format!("the sweep has {} runs, there is no run {index}", self.runs),
            ));
        }
        let picks = self.assignment(index);
        let scenario = self.scenario_of(&picks).map_err(|e| {
            let field = e.field().to_owned();
            let culprit = self
                .parameters
                .iter()
                .enumerate()
                .find(|(_, p)| p.path.overlaps(&field))
                .map_or_else(String::new, |(k, p)| {
                    format!(
                        ", set by parameters[{k}] `{}` = {}",
                        p.path.as_str(),
                        picks[k]
                    )
                });
            let note = format!("(sweep run {index}{culprit})");
            match e {
                ScenarioError::Json { path, message } => ScenarioError::Json {
                    path,
                    message: format!("{message} {note}"),
                },
                ScenarioError::Invalid { path, reason } => ScenarioError::Invalid {
                    path,
                    reason: format!("{reason} {note}"),
                },
                other @ ScenarioError::InitialState { .. } => other,
            }
        })?;
        Ok(SweepRun {
            index,
            parameters: self
                .parameters
                .iter()
                .map(|p| p.path.as_str().to_owned())
                .zip(picks)
                .collect(),
            scenario,
        })
    }
}

/// The names a swept `preset` parameter lists, and each one's scenario JSON.
fn preset_bases(
    sweep: &Sweep,
    k: usize,
    values: &Values,
) -> Result<(Vec<Value>, Vec<Value>), ScenarioError> {
    if sweep.base.is_some() || sweep.preset.is_some() {
        return Err(ScenarioError::invalid(
            format!("parameters[{k}].path"),
            "`preset` is swept, so the sweep gives neither base nor preset",
        ));
    }
    let Values::List(names) = values else {
        return Err(ScenarioError::invalid(
            format!("parameters[{k}].values"),
            "a swept preset lists its presets' names",
        ));
    };
    let bases = names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            name.as_str()
                .and_then(presets::get)
                .map(|s| json::to_value(&s))
                .ok_or_else(|| {
                    ScenarioError::invalid(
                        format!("parameters[{k}].values[{i}]"),
                        format!(
                            "{name} is not a preset's name, expected one of {}",
                            presets::names().join(", ")
                        ),
                    )
                })
        })
        .collect::<Result<_, _>>()?;
    Ok((names.clone(), bases))
}

/// The sweep with its base inline (a swept preset's scenarios listed beside it), as JSON.
fn resolved_json(sweep: &Sweep, bases: &[Value], preset_parameter: Option<usize>) -> String {
    let mut resolved = json::to_value(&Sweep {
        base: None,
        preset: None,
        ..sweep.clone()
    });
    if let Value::Object(map) = &mut resolved {
        match preset_parameter {
            None => {
                map.insert("base".into(), bases[0].clone());
            }
            Some(_) => {
                map.insert("presets".into(), Value::Array(bases.to_vec()));
            }
        }
    }
    resolved.to_string()
}

/// Each parameter's values, checked.
fn parameter_values(sweep: &Sweep) -> Result<Vec<Values>, ScenarioError> {
    let grid = sweep.mode == SweepMode::Grid;
    let mut out = Vec::with_capacity(sweep.parameters.len());
    for (k, p) in sweep.parameters.iter().enumerate() {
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
                Values::List(list.iter().map(whole_floats_as_integers).collect())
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
                        return Err(ScenarioError::invalid(path("steps"), "must be >= 1, got 0"));
                    }
                    (true, Some(n)) if n > MAX_RUNS => {
                        return Err(ScenarioError::invalid(
                            path("steps"),
                            format!("must be <= {MAX_RUNS} (the most runs), got {n}"),
                        ));
                    }
                    (true, Some(steps)) => Values::Steps { from, to, steps },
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

/// A listed value as the scenario should see it: a whole float (`90.0`) as the integer it is,
/// so that integer fields such as a seed accept it; anything else as given.
fn whole_floats_as_integers(v: &Value) -> Value {
    match v.as_f64() {
        Some(x) if v.is_f64() => number(x),
        _ => v.clone(),
    }
}
