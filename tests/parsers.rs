//! Property tests of the parsers of outside input (scenario and sweep files, job bodies, live
//! client messages) through the fuzz targets (`grasplab::fuzz`), which check each answer:
//! nothing panics, a refused JSON object names a field path in the document (or a missing
//! field's place), and what is accepted reads back equal. Inputs: any bytes, arbitrary JSON
//! made of the files' own keys and tags, and mutations of valid files (a value removed,
//! replaced, negated, scaled, zeroed, made huge, turned into a string or duplicated; a key
//! added). Cases and seeds are fixed, so runs are reproducible.

#![expect(
    clippy::expect_used,
    reason = "tests: a failed expectation is a failed test, with its message"
)]

#[expect(
    dead_code,
    reason = "this test uses only `repo()` of the shared helpers"
)]
mod common;

use std::collections::BTreeSet;

use grasplab::fuzz::{self, Outcome, Target};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};
use serde_json::{Value, json};
use sim_core::scenario::presets;

/// Cases per target and kind of input.
const CASES: u32 = 256;

fn runner(seed: u64) -> TestRunner {
    TestRunner::new(Config {
        cases: CASES,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    })
}

/// The presets' scenario files, as JSON values.
fn scenarios() -> Vec<Value> {
    presets::names()
        .iter()
        .map(|n| {
            let s = presets::get(n).expect("preset");
            serde_json::from_str(&s.to_json_pretty()).expect("JSON")
        })
        .collect()
}

/// Valid sweep files: the examples in `scenarios/sweeps/` and one with an inline base.
fn sweeps() -> Vec<Value> {
    let dir = common::repo().join("scenarios/sweeps");
    let mut out: Vec<Value> = std::fs::read_dir(&dir)
        .expect("scenarios/sweeps")
        .map(|e| {
            let text = std::fs::read_to_string(e.expect("entry").path()).expect("read");
            serde_json::from_str(&text).expect("JSON")
        })
        .collect();
    out.sort_by_key(Value::to_string);
    out.push(json!({
        "$schema": "/api/v1/schema/sweep.json",
        "base": scenarios()[0],
        "parameters": [
            {"path": "controller.kv", "from": 0.004, "to": 0.008, "steps": 3},
            {"path": "controller.gamma_s_deg", "values": [45, 90]}
        ]
    }));
    out
}

/// Valid bodies of `POST /api/v1/jobs`.
fn job_bodies() -> Vec<Value> {
    vec![
        json!({"preset": "fig7_shaping_90"}),
        json!({"scenario": scenarios()[1]}),
        json!({"sweep": sweeps()[0]}),
    ]
}

/// Valid live client messages, one of each kind.
fn live_messages() -> Vec<Value> {
    let mut short = scenarios()[4].clone();
    short["duration_secs"] = json!(1);
    vec![
        json!({"type": "start", "preset": "fig7_shaping_90", "rate_hz": 30, "speed": 2}),
        json!({"type": "start", "scenario": short, "columns": ["t_s", "phi_o_rad"], "format": "binary"}),
        json!({"type": "subscribe", "columns": ["t_s"], "format": "json"}),
        json!({"type": "set", "gamma_s_deg": 45, "gamma_s_ramp_secs": 0.5}),
        json!({"type": "set", "f_d_n": 3, "kv": 0.005}),
        json!({"type": "pause"}),
        json!({"type": "resume"}),
        json!({"type": "step"}),
        json!({"type": "reset"}),
        json!({"type": "stop"}),
    ]
}

/// Every key and every string value of `docs`: the alphabet of the arbitrary documents.
fn vocabulary(docs: &[Value]) -> (Vec<String>, Vec<String>) {
    fn walk(v: &Value, keys: &mut BTreeSet<String>, strings: &mut BTreeSet<String>) {
        match v {
            Value::Object(map) => {
                for (k, item) in map {
                    keys.insert(k.clone());
                    walk(item, keys, strings);
                }
            }
            Value::Array(items) => items.iter().for_each(|i| walk(i, keys, strings)),
            Value::String(s) => {
                strings.insert(s.clone());
            }
            _ => {}
        }
    }
    let (mut keys, mut strings) = (BTreeSet::new(), BTreeSet::new());
    for d in docs {
        walk(d, &mut keys, &mut strings);
    }
    for tag in [
        "circle",
        "ellipse",
        "half_disk",
        "rounded_polygon",
        "superellipse",
        "smooth_curve",
        "random_convex",
        "shaping",
        "tactile",
        "estimator",
        "rk4",
        "dopri5",
        "grid",
        "random",
        "start",
        "subscribe",
        "set",
        "pause",
        "resume",
        "step",
        "reset",
        "stop",
        "auto",
    ] {
        strings.insert(tag.into());
    }
    (keys.into_iter().collect(), strings.into_iter().collect())
}

fn all_docs() -> Vec<Value> {
    let mut docs = scenarios();
    docs.extend(sweeps());
    docs.extend(live_messages());
    docs
}

/// A number as the files hold them, or an extreme one.
fn number() -> impl Strategy<Value = Value> {
    prop_oneof![
        (-1e3..1e3_f64).prop_map(|x| json!(x)),
        (-1.0..1.0_f64).prop_map(|x| json!(x * 1e-3)),
        any::<i64>().prop_map(|x| json!(x)),
        any::<u64>().prop_map(|x| json!(x)),
        any::<f64>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(|x| json!(x)),
        Just(json!(0)),
        Just(json!(-0.0)),
        Just(json!(1e308)),
        Just(json!(5e-324)),
    ]
}

/// Arbitrary JSON made of the files' keys and strings (and random ones).
fn arbitrary_json(keys: Vec<String>, strings: Vec<String>) -> BoxedStrategy<Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        number(),
        proptest::sample::select(strings).prop_map(Value::String),
        "\\PC{0,12}".prop_map(Value::String),
    ];
    let key = prop_oneof![
        4 => proptest::sample::select(keys),
        1 => "\\PC{0,8}",
    ];
    leaf.prop_recursive(5, 64, 8, move |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            proptest::collection::vec((key.clone(), inner), 0..8)
                .prop_map(|kv| Value::Object(kv.into_iter().collect())),
        ]
    })
    .boxed()
}

/// The JSON pointers of every value in `doc` (the root first).
fn pointers(doc: &Value, at: &str, out: &mut Vec<String>) {
    out.push(at.to_owned());
    match doc {
        Value::Object(map) => {
            for (k, v) in map {
                let k = k.replace('~', "~0").replace('/', "~1");
                pointers(v, &format!("{at}/{k}"), out);
            }
        }
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                pointers(v, &format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
}

/// One change to one value of a document.
#[derive(Clone, Debug)]
enum Mutation {
    Remove,
    Replace(Value),
    AddKey(String, Value),
    Negate,
    Scale(f64),
    Zero,
    Huge,
    Stringify,
    Duplicate,
}

fn mutation(keys: Vec<String>, strings: Vec<String>) -> impl Strategy<Value = Mutation> {
    let any_json = arbitrary_json(keys.clone(), strings);
    prop_oneof![
        Just(Mutation::Remove),
        any_json.clone().prop_map(Mutation::Replace),
        (proptest::sample::select(keys), any_json).prop_map(|(k, v)| Mutation::AddKey(k, v)),
        Just(Mutation::Negate),
        (-1e3..1e3_f64).prop_map(Mutation::Scale),
        Just(Mutation::Zero),
        Just(Mutation::Huge),
        Just(Mutation::Stringify),
        Just(Mutation::Duplicate),
    ]
}

/// `doc` with `m` applied at its `selector`-th value (modulo their count).
fn mutate(doc: &Value, selector: usize, m: &Mutation) -> Value {
    let mut doc = doc.clone();
    let mut all = Vec::new();
    pointers(&doc, "", &mut all);
    let at = all[selector % all.len()].clone();
    if let Mutation::Remove = m {
        if let Some((parent, last)) = at.rsplit_once('/') {
            let last = last.replace("~1", "/").replace("~0", "~");
            match doc.pointer_mut(parent) {
                Some(Value::Object(map)) => {
                    map.shift_remove(&last);
                }
                Some(Value::Array(items)) => {
                    if let Ok(i) = last.parse::<usize>() {
                        items.remove(i);
                    }
                }
                _ => {}
            }
            return doc;
        }
        return Value::Null;
    }
    let Some(v) = doc.pointer_mut(&at) else {
        return doc;
    };
    let number = v.as_f64();
    match m {
        Mutation::Remove => {}
        Mutation::Replace(new) => *v = new.clone(),
        Mutation::AddKey(k, new) => match v {
            Value::Object(map) => {
                map.insert(k.clone(), new.clone());
            }
            other => {
                let mut map = serde_json::Map::new();
                map.insert(k.clone(), new.clone());
                *other = Value::Object(map);
            }
        },
        Mutation::Negate => *v = number.map_or(Value::Null, |x| json!(-x)),
        Mutation::Scale(f) => *v = number.map_or_else(|| json!(f), |x| json!(x * f)),
        Mutation::Zero => *v = json!(0),
        Mutation::Huge => *v = json!(1e300),
        Mutation::Stringify => *v = Value::String(v.to_string()),
        Mutation::Duplicate => match v {
            Value::Array(items) if !items.is_empty() => items.push(items[0].clone()),
            other => *other = json!([other.clone(), other.clone()]),
        },
    }
    doc
}

/// Runs `target` over `inputs`; fails on a violated property (a panic fails the test too).
/// Returns how many inputs were refused with a field.
fn run<S: Strategy<Value = Vec<u8>>>(name: &str, target: Target, inputs: &S, seed: u64) -> u32 {
    let refused_with_field = std::cell::Cell::new(0);
    let result = runner(seed).run(inputs, |bytes| {
        match target(&bytes) {
            Ok(Outcome::Refused(Some(_))) => refused_with_field.set(refused_with_field.get() + 1),
            Ok(_) => {}
            Err(v) => {
                return Err(TestCaseError::fail(format!(
                    "{v}\ninput: {}",
                    String::from_utf8_lossy(&bytes)
                )));
            }
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
    refused_with_field.get()
}

fn target(name: &str) -> Target {
    fuzz::TARGETS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
        .expect("a target")
}

fn valid_docs(name: &str) -> Vec<Value> {
    match name {
        "scenario" => scenarios(),
        "sweep" => sweeps(),
        "job_body" => job_bodies(),
        _ => live_messages(),
    }
}

#[test]
fn the_valid_files_are_accepted() {
    for (name, t) in fuzz::TARGETS {
        for doc in valid_docs(name) {
            assert_eq!(
                t(doc.to_string().as_bytes()),
                Ok(Outcome::Accepted),
                "{name}: {doc}"
            );
        }
    }
}

#[test]
fn any_bytes_are_answered_without_a_panic() {
    let bytes = proptest::collection::vec(any::<u8>(), 0..256);
    for (k, (name, t)) in fuzz::TARGETS.into_iter().enumerate() {
        run(name, t, &bytes, 1 + k as u64);
    }
}

#[test]
fn arbitrary_json_is_refused_with_a_field_path_in_it() {
    let (keys, strings) = vocabulary(&all_docs());
    for (k, (name, t)) in fuzz::TARGETS.into_iter().enumerate() {
        let docs =
            arbitrary_json(keys.clone(), strings.clone()).prop_map(|v| v.to_string().into_bytes());
        run(name, t, &docs, 100 + k as u64);
        // The same inside the envelope of a job body and of a live `start`.
        let wrapped = arbitrary_json(keys.clone(), strings.clone()).prop_map(move |v| {
            match name {
                "job_body" => json!({"scenario": v}),
                "live_message" => json!({"type": "start", "scenario": v}),
                _ => v,
            }
            .to_string()
            .into_bytes()
        });
        run(name, t, &wrapped, 200 + k as u64);
    }
}

#[test]
fn mutated_valid_files_are_refused_with_a_field_path_in_them() {
    let (keys, strings) = vocabulary(&all_docs());
    for (k, name) in ["scenario", "sweep", "job_body", "live_message"]
        .into_iter()
        .enumerate()
    {
        let docs = valid_docs(name);
        let n = docs.len();
        let inputs = (
            0..n,
            any::<usize>(),
            mutation(keys.clone(), strings.clone()),
        )
            .prop_map(move |(d, selector, m)| {
                mutate(&docs[d], selector, &m).to_string().into_bytes()
            });
        let refused = run(name, target(name), &inputs, 300 + k as u64);
        assert!(
            refused > CASES / 4,
            "{name}: only {refused} of {CASES} mutations refused with a field"
        );
    }
}
