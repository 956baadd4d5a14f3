//! Facts about the dependency graph, from `cargo metadata` over every feature: the workspace's
//! `rust-version` is the true minimum (no dependency declares a newer one, and one declares
//! exactly it), and one WebSocket stack is built (the tests' `tokio-tungstenite` is axum's).

#![expect(
    clippy::expect_used,
    reason = "tests: a failed expectation is a failed test, with its message"
)]

#[expect(
    dead_code,
    reason = "this test uses only `repo()` of the shared helpers"
)]
mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

use serde_json::Value;

/// `cargo metadata` of the workspace with every feature, as the lock file has it.
fn metadata() -> Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--locked",
            "--all-features",
        ])
        .current_dir(common::repo())
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata's JSON")
}

/// The dependencies in the resolved graph (every feature on; not the workspace's own path
/// packages): name, version, `rust-version`.
fn resolved(meta: &Value) -> Vec<(String, String, Option<String>)> {
    let ids: BTreeSet<&str> = meta["resolve"]["nodes"]
        .as_array()
        .expect("resolve.nodes")
        .iter()
        .filter_map(|n| n["id"].as_str())
        .collect();
    meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .filter(|p| p["id"].as_str().is_some_and(|id| ids.contains(id)))
        .filter(|p| p["source"].is_string())
        .map(|p| {
            (
                p["name"].as_str().unwrap_or_default().to_owned(),
                p["version"].as_str().unwrap_or_default().to_owned(),
                p["rust_version"].as_str().map(str::to_owned),
            )
        })
        .collect()
}

/// `1.92` or `1.92.0` as comparable numbers.
fn version(text: &str) -> Vec<u64> {
    let mut v: Vec<u64> = text
        .split('.')
        .map(|p| p.parse().expect("a numeric rust-version"))
        .collect();
    v.resize(3, 0);
    v
}

#[test]
fn no_dependency_needs_a_newer_rust_than_the_workspace_declares() {
    let meta = metadata();
    let members: BTreeSet<&str> = meta["workspace_members"]
        .as_array()
        .expect("workspace_members")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    let packages = meta["packages"].as_array().expect("packages");
    let declared: BTreeSet<&str> = packages
        .iter()
        .filter(|p| p["id"].as_str().is_some_and(|id| members.contains(id)))
        .map(|p| {
            p["rust_version"]
                .as_str()
                .expect("every member declares rust-version")
        })
        .collect();
    assert_eq!(declared.len(), 1, "one rust-version: {declared:?}");
    let ours = declared.into_iter().next().expect("one");
    let newer: Vec<String> = resolved(&meta)
        .into_iter()
        .filter_map(|(name, v, rust)| {
            let rust = rust?;
            (version(&rust) > version(ours)).then(|| format!("{name} {v} needs {rust}"))
        })
        .collect();
    assert!(
        newer.is_empty(),
        "the workspace declares rust-version {ours}, but {newer:?}"
    );
    let highest = resolved(&meta)
        .into_iter()
        .filter_map(|(_, _, rust)| rust)
        .max_by_key(|r| version(r))
        .expect("some package declares one");
    assert_eq!(
        version(&highest),
        version(ours),
        "the true minimum is the highest a dependency needs ({highest}), not {ours}"
    );
}

#[test]
fn one_version_of_the_websocket_stack_is_built() {
    let meta = metadata();
    let mut versions: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (name, v, _) in resolved(&meta) {
        if name == "tokio-tungstenite" || name == "tungstenite" {
            versions.entry(name).or_default().insert(v);
        }
    }
    for name in ["tokio-tungstenite", "tungstenite"] {
        let found = versions.get(name).cloned().unwrap_or_default();
        assert_eq!(
            found.len(),
            1,
            "{name}: {found:?} (the tests' must be axum's)"
        );
    }
}
