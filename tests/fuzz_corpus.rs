//! The committed fuzz corpus (`fuzz/corpus/TARGET/`) replayed through the fuzz targets
//! (`grasplab::fuzz`, the functions `cargo +nightly fuzz run TARGET` calls) on the stable
//! toolchain: no input breaks a property or panics. Each target has its folder and its
//! `fuzz/fuzz_targets/TARGET.rs`, and its corpus holds both accepted and refused inputs.

#[expect(
    dead_code,
    reason = "this test uses only `repo()` of the shared helpers"
)]
mod common;

use grasplab::fuzz::{Outcome, TARGETS};

#[test]
fn the_corpus_replays_through_every_target_without_a_violation() {
    let fuzz = common::repo().join("fuzz");
    for (name, target) in TARGETS {
        let source = fuzz.join("fuzz_targets").join(format!("{name}.rs"));
        let text = std::fs::read_to_string(&source).expect("the cargo-fuzz target's file");
        assert!(
            text.contains("grasplab::fuzz::"),
            "{} calls grasplab::fuzz",
            source.display()
        );
        let dir = fuzz.join("corpus").join(name);
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.expect("entry").path())
            .collect();
        files.sort();
        let (mut accepted, mut refused) = (0, 0);
        for file in &files {
            let data = std::fs::read(file).expect("read");
            match target(&data) {
                Ok(Outcome::Accepted) => accepted += 1,
                Ok(Outcome::Refused(_)) => refused += 1,
                Err(v) => panic!("{}: {v}", file.display()),
            }
        }
        assert!(
            accepted > 0 && refused > 0,
            "{name}: the corpus has {accepted} accepted and {refused} refused inputs; it needs both"
        );
    }
}
