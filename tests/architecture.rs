//! ARCHITECTURE.md stays true: every path its code map names exists, and every folder of source
//! files in the repository is in the map (the folder itself, a folder above it, or a file in it).

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

#[expect(
    dead_code,
    reason = "this test uses only `repo()` of the shared helpers"
)]
mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use common::repo;

/// Folders whose files are built, fetched or vendored, never written by hand.
const SKIPPED: [&str; 6] = [
    "target",
    "node_modules",
    "web/pkg",
    "web/vendor",
    "fuzz/target",
    ".git",
];

/// File endings of source files.
const SOURCE: [&str; 6] = ["rs", "js", "mjs", "sh", "py", "html"];

/// The paths in the first column of the code map's table. A name without `/` (but a trailing
/// one) after another in the same cell is relative to that one's folder
/// (`server/src/summary.rs`, `csv.rs`).
fn mapped_paths(architecture: &str) -> Vec<String> {
    let section = architecture
        .split("\n## Code map")
        .nth(1)
        .expect("a '## Code map' section");
    let section = section.split("\n## ").next().unwrap_or(section);
    let mut paths = Vec::new();
    for line in section.lines().filter(|l| l.starts_with("| `")) {
        let cell = line.split('|').nth(1).unwrap_or_default();
        let mut folder = String::new();
        for (k, token) in cell.split('`').enumerate() {
            if k % 2 == 0 || token.is_empty() {
                continue;
            }
            let path = if token.trim_end_matches('/').contains('/') {
                token.to_owned()
            } else {
                format!("{folder}{token}")
            };
            folder = if path.ends_with('/') {
                path.clone()
            } else {
                path.rfind('/')
                    .map_or_else(String::new, |i| path[..=i].to_owned())
            };
            paths.push(path);
        }
    }
    paths
}

fn source_folders(root: &Path, dir: &Path, out: &mut BTreeSet<String>) {
    let rel = dir
        .strip_prefix(root)
        .expect("under the root")
        .to_string_lossy()
        .replace('\\', "/");
    if SKIPPED.contains(&rel.as_str()) || rel.starts_with('.') && !rel.is_empty() {
        return;
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("read_dir")
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            source_folders(root, &path, out);
        } else if path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| SOURCE.contains(&e))
            && !rel.is_empty()
        {
            out.insert(format!("{rel}/"));
        }
    }
}

#[test]
fn the_code_map_names_only_paths_that_exist_and_every_source_folder() {
    let root = repo();
    let architecture =
        std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let paths = mapped_paths(&architecture);
    assert!(paths.len() > 30, "the code map lists {} paths", paths.len());
    let missing: Vec<&String> = paths
        .iter()
        .filter(|p| !root.join(p.trim_end_matches('/')).exists())
        .collect();
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md names missing paths: {missing:?}"
    );

    let mut folders = BTreeSet::new();
    source_folders(&root, &root, &mut folders);
    let unlisted: Vec<&String> = folders
        .iter()
        .filter(|folder| {
            !paths.iter().any(|p| {
                // The folder or one above it, or a file directly in it.
                (p.ends_with('/') && folder.starts_with(p.as_str()))
                    || p.strip_prefix(folder.as_str())
                        .is_some_and(|rest| !rest.is_empty() && !rest.contains('/'))
            })
        })
        .collect();
    assert!(
        unlisted.is_empty(),
        "source folders missing from ARCHITECTURE.md's code map: {unlisted:?}"
    );
}

#[test]
fn relative_names_in_a_cell_follow_the_folder_of_the_one_before() {
    let map = "\n## Code map\n\n| path | what |\n| --- | --- |\n\
               | `server/src/summary.rs`, `csv.rs` | a |\n| `web/` | b |\n\n## Next\n| `x/y` | c |\n";
    assert_eq!(
        mapped_paths(map),
        ["server/src/summary.rs", "server/src/csv.rs", "web/"]
    );
}
