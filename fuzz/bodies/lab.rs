//! `lab_run`: the simulated lab procedure of paper section 2.3 (`snwfc::lab::run`: the closed
//! loop on a Shack-Hartmann, the noisy camera's phase and amplitude scans, the final images and
//! the noiseless curves) with a 5- to 9-actuator DM, a few subapertures and a 20- to 32-pixel
//! camera pupil, and extreme waves, noise levels, strokes, couplings, gains and bands.

use super::finite;
use super::input::{edited, Knob};
use super::Outcome;
use std::f64::consts::PI;

/// `configs/lab.toml` with the waves at 2 and 1.5 cycles per aperture, a 6-actuator DM, 6
/// subapertures, a 24-pixel camera pupil and short loops and scans.
const PRESET: &str = r#"
wavelength_m = 655e-9
origin = "corner"
seed = 1
[spot]
amplitude_rad = 0.13
angle_deg = 1.0
cpa = 2.0
[speckle]
amplitude_rad = 0.064
angle_deg = 28.7
cpa = 1.5
[camera]
pupil_pixels = 24
beam_ratio = 2
supersampling = 2
flux_photons = 8e5
read_noise_e = 10.0
dark_e = 0.0
background_e = 20.0
calibration_frames = 2
disc_radius_lambda_d = 0.5
[dm]
actuators_across = 6
pupil_diameter_pitches = 6.0
coupling = 0.3
max_stroke_nm = 10000.0
clip = true
[wfs]
subapertures_across = 6
used = "half_illuminated"
lattice_intervals = 2
slope_noise_rad_per_d = 0.1
reference_frames = 2
[loop]
gain = 0.5
poke_nm = 10.0
regularisation_kind = "tsvd"
regularisation = 1e-3
settle_iterations = 3
iterations_per_setting = 2
[scan]
phase_points = 4
max_phase_iterations = 2
floor_factor = 1.0
curve_points = 8
max_fudge_iterations = 1
fudge_points = 3
fudge_min = 0.5
fudge_max = 2.0
"#;

/// The fields the bytes edit and how.
#[rustfmt::skip]
const KNOBS: &[(&str, Knob)] = &[
    ("wavelength_m", Knob::Real(&[1e-8, 1e-4, 655e-9])),
    ("origin", Knob::Choice(&["corner", "centre"])),
    ("seed", Knob::Seed),
    ("spot.amplitude_rad", Knob::Real(&[3.0, 0.0, 2.9999, 1e-300])),
    ("spot.angle_deg", Knob::Real(&[0.0, 90.0, -720.0, 1e17])),
    ("spot.cpa", Knob::Real(&[0.0, 2.999, 1e-300, 0.5])),
    ("spot.phase_rad", Knob::Real(&[1e300, -PI])),
    ("speckle.amplitude_rad", Knob::Real(&[3.0, 0.0, 2.9999, 1e-300])),
    ("speckle.angle_deg", Knob::Real(&[0.0, 1.0, 181.0, 1e17])),
    ("speckle.cpa", Knob::Real(&[0.0, 2.999, 1e-300])),
    ("speckle.phase_rad", Knob::Real(&[1e300, PI])),
    ("camera.pupil_pixels", Knob::Int(16, 32)),
    ("camera.beam_ratio", Knob::Int(2, 4)),
    ("camera.supersampling", Knob::Int(1, 3)),
    ("camera.flux_photons", Knob::Real(&[1e-300, 1e300, 5e-324, 1.0])),
    ("camera.read_noise_e", Knob::Real(&[0.0, 1e6])),
    ("camera.dark_e", Knob::Real(&[0.0, 1e9])),
    ("camera.background_e", Knob::Real(&[0.0, 1e9])),
    ("camera.calibration_frames", Knob::Int(1, 3)),
    ("camera.disc_radius_lambda_d", Knob::Real(&[0.05, 5.0])),
    ("dm.actuators_across", Knob::Int(1, 9)),
    ("dm.pupil_diameter_pitches", Knob::Real(&[1e-3, 9.0, 5.0, 512.0])),
    ("dm.coupling", Knob::Real(&[1e-6, 0.999999])),
    ("dm.max_stroke_nm", Knob::Real(&[1e-3, 1e9])),
    ("dm.clip", Knob::Bool),
    ("wfs.subapertures_across", Knob::Int(2, 9)),
    ("wfs.used", Knob::Choice(&["half_illuminated", "centre_inside"])),
    ("wfs.lattice_intervals", Knob::Int(2, 4)),
    ("wfs.slope_noise_rad_per_d", Knob::Real(&[0.0, 1e3])),
    ("wfs.reference_frames", Knob::Int(1, 3)),
    ("loop.gain", Knob::Real(&[1e-3, 1.999])),
    ("loop.poke_nm", Knob::Real(&[1e-3, 1e4])),
    ("loop.regularisation_kind", Knob::Choice(&["tsvd", "tikhonov"])),
    ("loop.regularisation", Knob::Real(&[0.0, 0.999])),
    ("loop.settle_iterations", Knob::Int(1, 4)),
    ("loop.iterations_per_setting", Knob::Int(1, 3)),
    ("scan.phase_points", Knob::Int(3, 5)),
    ("scan.max_phase_iterations", Knob::Int(1, 2)),
    ("scan.floor_factor", Knob::Real(&[0.0, 1e6])),
    ("scan.curve_points", Knob::Int(2, 8)),
    ("scan.max_fudge_iterations", Knob::Int(0, 2)),
    ("scan.fudge_points", Knob::Int(3, 4)),
    ("scan.fudge_min", Knob::Real(&[1e-300, 0.5, 9.99])),
    ("scan.fudge_max", Knob::Real(&[10.0, 2.0])),
    ("bandpass", Knob::Band(2)),
];

/// One input: the edited preset, run when it validates; panics on a non-finite output.
pub fn run(data: &[u8]) -> Outcome {
    let config = match edited(PRESET, KNOBS, data).try_into::<snwfc::lab::LabConfig>() {
        Ok(config) => config,
        Err(why) => return super::invalid(why),
    };
    let (camera, scan, control) = (&config.camera, &config.scan, &config.control);
    let small = camera.pupil_pixels <= 32
        && camera.beam_ratio <= 4
        && camera.supersampling.get() <= 3
        && camera.calibration_frames <= 3
        && config.dm.actuators_across <= 9
        && config.wfs.subapertures_across <= 9
        && config.wfs.lattice_intervals <= 4
        && config.wfs.reference_frames <= 3
        && control.settle_iterations <= 4
        && control.iterations_per_setting <= 3
        && scan.phase_points.get() <= 5
        && scan.max_phase_iterations <= 2
        && scan.curve_points.get() <= 8
        && scan.max_fudge_iterations <= 2
        && scan.fudge_points.get() <= 4
        && config.bandpass.as_ref().is_none_or(|b| b.samples <= 2);
    if !small {
        return Outcome::Invalid;
    }
    if let Err(why) = config.validate() {
        return super::invalid(why);
    }
    let result = match snwfc::lab::run(&config) {
        Ok(result) => result,
        Err(why) => return super::error(why),
    };
    finite::reals("before", &result.before);
    finite::reals("after", &result.after);
    finite::reals("before_noiseless", &result.before_noiseless);
    finite::reals("after_noiseless", &result.after_noiseless);
    finite::reals("pixel_scale", [&result.pixel_scale]);
    finite::summary("scan", &result.scan);
    finite::summary("fudge_scan", &result.fudge_scan);
    finite::summary("noiseless_curves", &result.noiseless_curves);
    if let Some(cubes) = &result.cubes {
        for (k, image) in cubes.before.iter().chain(&cubes.after).enumerate() {
            finite::reals(&format!("cubes[{k}]"), image);
        }
    }
    // `PerWave::anti_speckle` is NaN by design in the two-wave loop's report (the anti-speckle
    // does not exist yet).
    let two_wave_anti_speckle =
        |path: &str| path.starts_with("summary.two_wave_loop.") && path.ends_with(".anti_speckle");
    finite::summary_except("summary", &result.summary, &two_wave_anti_speckle);
    Outcome::Ran
}
