//! The `snwfc coronagraph` config loader: parse arbitrary TOML, then validate; for small
//! validated configs (pupil <= 24 px, image <= 96 px, a small mask), build the APLC and its
//! images (never the paper-size run); never panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(c) = toml::from_str::<snwfc::coronagraph::CoronagraphConfig>(text) {
            if c.validate().is_ok()
                && c.pupil_pixels <= 24
                && c.image_size <= 96
                && c.lyot_pixels.unwrap_or(0) <= 32
                && c.supersampling.get() <= 4
                && c.coronagraph.focal_mask.diameter_lambda_d
                    * c.coronagraph.focal_mask.samples_per_lambda_d
                    <= 24.0
                && c.aberrations.zernikes_removed <= 36
            {
                if let Ok(s) = c.build() {
                    if let Ok(ab) = c.aberrations(&s) {
                        let _ = c.images(&s, &ab);
                    }
                }
            }
        }
    }
});
