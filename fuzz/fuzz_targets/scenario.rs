//! `cargo +nightly fuzz run scenario`: any bytes through `grasplab::fuzz::scenario_file`; a broken
//! property panics with the `Violation`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Err(violation) = grasplab::fuzz::scenario_file(data) {
        panic!("{violation}");
    }
});
