//! `cargo +nightly fuzz run sweep`: any bytes through `grasplab::fuzz::sweep_file`; a broken
//! property panics with the `Violation`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Err(violation) = grasplab::fuzz::sweep_file(data) {
        panic!("{violation}");
    }
});
