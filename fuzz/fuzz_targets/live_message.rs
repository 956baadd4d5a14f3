//! `cargo +nightly fuzz run live_message`: any bytes through `grasplab::fuzz::live_message`; a broken
//! property panics with the `Violation`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Err(violation) = grasplab::fuzz::live_message(data) {
        panic!("{violation}");
    }
});
