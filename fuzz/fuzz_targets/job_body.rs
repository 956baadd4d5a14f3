//! `cargo +nightly fuzz run job_body`: any bytes through `grasplab::fuzz::job_body`; a broken
//! property panics with the `Violation`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Err(violation) = grasplab::fuzz::job_body(data) {
        panic!("{violation}");
    }
});
