//! Runs the `snwfc null` experiment's physics on small but extreme configs made from the
//! fuzzer's bytes; never panics, and every number it returns is finite (`bodies/null.rs`, the
//! body the replay test `tests/tests/fuzz_replay.rs` runs on the committed corpus too).
#![no_main]
use libfuzzer_sys::fuzz_target;

#[allow(dead_code)]
#[path = "../bodies/mod.rs"]
mod bodies;

fuzz_target!(|data: &[u8]| {
    bodies::null::run(data);
});
