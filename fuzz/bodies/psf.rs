//! `psf_run`: the image of the grey circular pupil with up to four sine waves of eq. 5
//! (`snwfc::psf::run_with_cube`), at 16 to 64 pixels, with extreme amplitudes, angles, cycles
//! per aperture, phases, wavelengths and bands.

use super::finite;
use super::input::{edited, Knob};
use super::Outcome;

/// `configs/psf-clear.toml` at 32 pixels.
const PRESET: &str = r#"
image_size = 32
beam_ratio = 4.0
supersampling = 2
wavelength_m = 655e-9
origin = "corner"
view_half_width_lambda_d = 8.0
"#;

/// The fields the bytes edit and how.
#[rustfmt::skip]
const KNOBS: &[(&str, Knob)] = &[
    ("image_size", Knob::Int(16, 64)),
    ("beam_ratio", Knob::Real(&[2.0, 4.0, 8.0, 2.5, 3.2, 16.0, 64.0])),
    ("supersampling", Knob::Int(1, 4)),
    ("wavelength_m", Knob::Real(&[655e-9, 1e-300, 1e300, 5e-324])),
    ("origin", Knob::Choice(&["corner", "centre", "center"])),
    ("sine_waves", Knob::Waves(4)),
    ("view_half_width_lambda_d", Knob::Real(&[])),
    ("bandpass", Knob::Band(3)),
];

/// One input: the edited preset, run when it validates; panics on a non-finite output.
pub fn run(data: &[u8]) -> Outcome {
    let config = match edited(PRESET, KNOBS, data).try_into::<snwfc::psf::PsfConfig>() {
        Ok(config) => config,
        Err(why) => return super::invalid(why),
    };
    let small = config.image_size <= 64
        && config.supersampling.get() <= 4
        && config.bandpass.as_ref().is_none_or(|b| b.samples <= 3);
    if !small {
        return Outcome::Invalid;
    }
    if let Err(why) = config.validate() {
        return super::invalid(why);
    }
    let out = match snwfc::psf::run_with_cube(&config) {
        Ok(out) => out,
        Err(why) => return super::error(why),
    };
    finite::reals("image", &out.image);
    for (k, image) in out.cube.iter().flat_map(|c| c.images.iter()).enumerate() {
        finite::reals(&format!("cube[{k}]"), image);
    }
    finite::summary("summary", &out.summary);
    Outcome::Ran
}
