//! The `snwfc lab` config loader: parse arbitrary TOML, then validate; never panic. (A lab run
//! builds the closed loop and scans: too slow per input, not fuzzed.)
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(c) = toml::from_str::<snwfc::lab::LabConfig>(text) {
            let _ = c.validate();
        }
    }
});
