//! The `snwfc null` config loader: parse arbitrary TOML, then validate; never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(c) = toml::from_str::<snwfc::null::NullConfig>(text) {
            let _ = c.validate();
        }
    }
});
