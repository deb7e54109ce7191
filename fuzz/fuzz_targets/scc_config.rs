//! The `snwfc scc` config loader: parse arbitrary TOML, then validate; never panic. (Building
//! the SCC model designs an apodizer and calibrates modes: too slow per input, not fuzzed.)
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(c) = toml::from_str::<snwfc::super_nyquist::SccConfig>(text) {
            let _ = c.validate();
        }
    }
});
