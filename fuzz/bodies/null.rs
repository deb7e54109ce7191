//! `null_run`: the nulling procedure of paper section 2.1-2.2 (`snwfc::null::run`: the phase
//! curve, the phase and fudge scans and their alternation, the before/after images) at 16 to
//! 96 pixels, with a few scan samples, extreme spot and speckle waves, all three figures of
//! merit, both sides and origins, and bands.

use super::finite;
use super::input::{edited, Knob};
use super::Outcome;
use std::f64::consts::PI;

/// `configs/airy-ring.toml` (Table 1) at 64 pixels (beam ratio 2: a 32-pixel pupil) with a
/// short scan.
const PRESET: &str = r#"
image_size = 64
beam_ratio = 2.0
supersampling = 2
[spot]
amplitude_rad = 0.13
angle_deg = 1.0
cpa = 4.0
[speckle]
amplitude_rad = 0.064
angle_deg = 28.7
cpa = 2.95
[scan]
phase_points = 6
phase_levels = 2
fudge_points = 5
fudge_levels = 2
max_alternations = 2
curve_points = 16
"#;

/// The fields the bytes edit and how.
#[rustfmt::skip]
const KNOBS: &[(&str, Knob)] = &[
    ("image_size", Knob::Int(16, 96)),
    ("beam_ratio", Knob::Real(&[2.0, 4.0, 8.0, 3.0, 2.5, 64.0])),
    ("supersampling", Knob::Int(1, 4)),
    ("origin", Knob::Choice(&["corner", "centre"])),
    ("side", Knob::Choice(&["plus", "minus"])),
    ("figure_of_merit", Knob::Choice(&["point", "pixel", "disc"])),
    ("disc_radius_lambda_d", Knob::Real(&[5.0, 0.5, 1e-300, 4.999])),
    ("initial_amplitude", Knob::Choice(&["bessel", "eq1"])),
    ("wavelength_m", Knob::Real(&[655e-9, 1e-300, 1e300])),
    ("spot.amplitude_rad", Knob::Real(&[3.0, 0.0, 2.9999, 1e-300, 2.404825557695773])),
    ("spot.angle_deg", Knob::Real(&[0.0, 90.0, 180.0, -720.0, 1e17])),
    ("spot.cpa", Knob::Real(&[0.0, 7.999, 1e-300, 0.5])),
    ("spot.phase_rad", Knob::Real(&[1e300, -PI])),
    ("speckle.amplitude_rad", Knob::Real(&[3.0, 0.0, 2.9999, 1e-300, 2.404825557695773])),
    ("speckle.angle_deg", Knob::Real(&[0.0, 1.0, 181.0, -359.0, 1e17])),
    ("speckle.cpa", Knob::Real(&[0.0, 4.0, 7.999, 1e-300])),
    ("speckle.phase_rad", Knob::Real(&[1e300, PI])),
    ("scan.phase_points", Knob::Int(3, 8)),
    ("scan.phase_levels", Knob::Int(1, 3)),
    ("scan.fudge_min", Knob::Real(&[1e-300, 0.5, 9.99])),
    ("scan.fudge_max", Knob::Real(&[10.0, 2.0, 1e-299])),
    ("scan.fudge_points", Knob::Int(3, 8)),
    ("scan.fudge_levels", Knob::Int(1, 3)),
    ("scan.max_alternations", Knob::Int(0, 3)),
    ("scan.tolerance", Knob::Real(&[0.0, 0.999999, 1e-300])),
    ("scan.curve_points", Knob::Int(2, 32)),
    ("bandpass", Knob::Band(3)),
];

/// One input: the edited preset, run when it validates; panics on a non-finite output.
pub fn run(data: &[u8]) -> Outcome {
    let config = match edited(PRESET, KNOBS, data).try_into::<snwfc::null::NullConfig>() {
        Ok(config) => config,
        Err(why) => return super::invalid(why),
    };
    let scan = &config.scan;
    let small = config.image_size <= 96
        && config.supersampling.get() <= 4
        && scan.phase_points.get() * scan.phase_levels <= 24
        && scan.fudge_points.get() * scan.fudge_levels <= 24
        && scan.max_alternations <= 3
        && scan.curve_points.get() <= 32
        && config.bandpass.as_ref().is_none_or(|b| b.samples <= 3);
    if !small {
        return Outcome::Invalid;
    }
    if let Err(why) = config.validate() {
        return super::invalid(why);
    }
    let result = match snwfc::null::run(&config) {
        Ok(result) => result,
        Err(why) => return super::error(why),
    };
    finite::reals("before", &result.before);
    finite::reals("after", &result.after);
    finite::summary("phase_curve", &result.phase_curve);
    finite::summary("summary", &result.summary);
    Outcome::Ran
}
