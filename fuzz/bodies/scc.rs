//! `scc_run`: the super-Nyquist SCC experiment of paper section 3 (`snwfc::super_nyquist::
//! run_with_fields`: the APLC, the reference hole, the calibration, the iterations of the
//! correction, the science images and the complex fields) on a 16- to 24-pixel pupil, a 4- to
//! 8-actuator DM and one to three iterations, with extreme aberrations, phase plates, dark
//! holes, gains, regularisations, photon counts and bands. The calibration cache is off.

use super::finite;
use super::input::{edited, Knob};
use super::Outcome;
use snwfc::super_nyquist::SccConfig;

/// `configs/scc-small.toml` on a 24-pixel pupil in a 96-pixel image with an 8x8 DM, a 3 lambda/D
/// mask, the phase plate at 0.75 times the DM's cycles and two iterations.
const PRESET: &str = r#"
pupil_pixels = 24
image_size = 96
supersampling = 2
n_actuators = 8
[coronagraph.focal_mask]
diameter_lambda_d = 3.0
samples_per_lambda_d = 4.0
[coronagraph.apodizer]
candidates = 3
[aberrations]
phase_rms_nm = 20.0
zernikes_removed = 6
seed = 3
[phase_plate]
cpa_factor = 0.75
[dark_hole]
edge_lambda_d = 0.5
spot_exclusion_lambda_d = 2.0
[control]
iterations = 2
[cache]
enabled = false
"#;

/// The fields the bytes edit and how.
#[rustfmt::skip]
const KNOBS: &[(&str, Knob)] = &[
    ("wavelength_m", Knob::Real(&[1.65e-6, 1e-300, 9.99e-4, 5e-324])),
    ("pupil_pixels", Knob::Int(16, 24)),
    ("image_size", Knob::Int(32, 128)),
    ("supersampling", Knob::Int(1, 3)),
    ("n_actuators", Knob::Int(4, 8)),
    ("coronagraph.pupil", Knob::Choice(&["gpi", "gpi-symmetric", "circular", "keck"])),
    ("coronagraph.focal_mask.diameter_lambda_d", Knob::Real(&[1.0, 4.0, 3.0])),
    ("coronagraph.focal_mask.samples_per_lambda_d", Knob::Real(&[2.0, 4.0, 6.0])),
    ("coronagraph.apodizer.design", Knob::Choice(&["eigen", "none"])),
    ("coronagraph.apodizer.candidates", Knob::Int(1, 4)),
    ("coronagraph.lyot_stop.kind", Knob::Choice(&["gpi-080m12_04", "pupil", "annular"])),
    ("coronagraph.lyot_stop.outer_diameter", Knob::Real(&[1.0, 0.9, 0.5])),
    ("coronagraph.lyot_stop.inner_diameter", Knob::Real(&[0.0, 0.3])),
    ("reference_hole.separation_d", Knob::Real(&[1.5, 3.0, 1e300])),
    ("reference_hole.diameter_d", Knob::Real(&[0.01, 1e-300, 0.5])),
    ("reference_hole.angle_deg", Knob::Real(&[0.0, 45.0, 1e17])),
    ("reference_hole.sideband_radius_d", Knob::Real(&[0.5, 1e-300])),
    ("aberrations.phase_rms_nm", Knob::Real(&[0.0, 500.0, 5e-324])),
    ("aberrations.amplitude_rms", Knob::Real(&[0.0, 0.2])),
    ("aberrations.exponent", Knob::Real(&[-6.0, 0.0])),
    ("aberrations.rms_band", Knob::Choice(&["dm", "all"])),
    ("aberrations.zernikes_removed", Knob::Int(0, 15)),
    ("aberrations.seed", Knob::Seed),
    ("phase_plate.enabled", Knob::Bool),
    ("phase_plate.amplitude_nm", Knob::Real(&[0.0, 500.0])),
    ("phase_plate.cpa_factor", Knob::Real(&[0.5000001, 1.5, 2.0])),
    ("phase_plate.angle_deg", Knob::Real(&[0.0, 90.0, 1e17])),
    ("dark_hole.side", Knob::Choice(&["far", "near"])),
    ("dark_hole.direction_deg", Knob::Real(&[0.0, 180.0, -1e17])),
    ("dark_hole.edge_lambda_d", Knob::Real(&[0.0, 1.0, 1.5])),
    ("dark_hole.spot_exclusion_lambda_d", Knob::Real(&[0.0, 2.0, 3.0])),
    ("control.reference_amplitude_nm", Knob::Real(&[1e-300, 100.0])),
    ("control.mode_offset", Knob::Real(&[0.0, 0.999999])),
    ("control.regularisation", Knob::Choice(&["tikhonov", "truncated"])),
    ("control.regularisation_parameter", Knob::Real(&[1e-300, 0.999999])),
    ("control.weighting", Knob::Choice(&["none", "reference"])),
    ("control.gain", Knob::Real(&[1e-300, 2.0])),
    ("control.iterations", Knob::Int(1, 3)),
    ("control.recalibrate", Knob::Bool),
    ("control.calibration", Knob::Choice(&["unaberrated", "static", "full"])),
    ("control.static_fraction", Knob::Real(&[0.0, 1.0])),
    ("control.reference_response", Knob::Choice(&["full", "frozen"])),
    ("control.precision", Knob::Choice(&["f64", "f32"])),
    ("photon_noise.enabled", Knob::Bool),
    ("photon_noise.peak_photons", Knob::Real(&[1.0, 1e18])),
    ("photon_noise.seed", Knob::Seed),
    ("contrast_estimator", Knob::Choice(&["biweight", "mad"])),
    ("normalisation", Knob::Choice(&["initial", "unaberrated"])),
    ("field_estimator", Knob::Choice(&["scc", "perfect"])),
    ("dm", Knob::Choice(&["fourier", "actuator"])),
    ("bandpass", Knob::Band(2)),
];

/// Whether `config` is small enough for a fuzz input (the sizes the knobs allow and no more).
fn small(config: &SccConfig) -> bool {
    let mask = &config.coronagraph.focal_mask;
    config.pupil_pixels <= 24
        && config.image_size <= 128
        && config.supersampling.get() <= 3
        && config.n_actuators <= 8
        && mask.diameter_lambda_d * mask.samples_per_lambda_d <= 24.0
        && config.coronagraph.apodizer.candidates <= 4
        && config.aberrations.zernikes_removed <= 15
        && config.control.iterations <= 3
        && !config.cache.enabled
        && config.sweep.cpa_factors.is_empty()
        && config.sweep.hole_diameters_d.is_empty()
        && config.bandpass.as_ref().is_none_or(|b| b.samples <= 2)
}

/// One input: the edited preset, run when it validates; panics on a non-finite output.
pub fn run(data: &[u8]) -> Outcome {
    let config = match edited(PRESET, KNOBS, data).try_into::<SccConfig>() {
        Ok(config) => config,
        Err(why) => return super::invalid(why),
    };
    if !small(&config) {
        return Outcome::Invalid;
    }
    if let Err(why) = config.validate() {
        return super::invalid(why);
    }
    let progress = snwfc::NoProgress;
    let result = match snwfc::super_nyquist::run_with_fields(&config, &progress) {
        Ok(result) => result,
        Err(why) => return super::error(why),
    };
    finite::reals("before", &result.before);
    finite::reals("after", &result.after);
    finite::reals("after_first", &result.after_first);
    finite::reals("control_mask", &result.control_mask);
    finite::reals("score_mask", &result.score_mask);
    finite::reals("dm_phase", &result.dm_phase);
    finite::reals("beam_ratio", [&result.beam_ratio]);
    if let Some(fields) = &result.fields {
        finite::complexes("estimate_before", &fields.estimate_before);
        finite::complexes("estimate_after", &fields.estimate_after);
        finite::complexes("field_after", &fields.field_after);
    }
    finite::summary("summary", &result.summary);
    Outcome::Ran
}
