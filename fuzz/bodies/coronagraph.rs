//! `coronagraph_run`: what `snwfc coronagraph` computes (the APLC or the vortex of
//! `snwfc::coronagraph`: the pupil, the apodizer design, the Lyot stop, the aberrations, the
//! contrast images and fields, and the broadband images of a band) on a 8- to 32-pixel pupil
//! and an image of at most 96 pixels, with every pupil, stop, apodizer and vortex choice and
//! extreme aberrations and wavelengths.

use super::finite;
use super::input::{edited, Knob};
use super::Outcome;
use optics_core::Bandpass;
use snwfc::coronagraph::{
    aplc_broadband, vortex_broadband, vortex_contrast_images, Aberrations, BroadbandContrast,
    ContrastImages, CoronagraphConfig, CoronagraphKind,
};
use snwfc::null::optional_bandpass;

/// `configs/gpi-aplc.toml` on a 16-pixel pupil in a 64-pixel image, a 3 lambda/D mask at 4
/// samples per lambda/D and 10 Zernike modes removed.
const PRESET: &str = r#"
wavelength_m = 1.65e-6
pupil_pixels = 16
image_size = 64
supersampling = 2
[coronagraph]
pupil = "gpi"
[coronagraph.focal_mask]
diameter_lambda_d = 3.0
samples_per_lambda_d = 4.0
[coronagraph.apodizer]
design = "eigen"
criterion = "max-peak-throughput"
candidates = 3
[coronagraph.lyot_stop]
kind = "gpi-080m12_04"
[aberrations]
phase_rms_nm = 40.0
amplitude_rms = 0.01
exponent = -2.0
rms_band = "dm"
n_actuators = 8
zernikes_removed = 10
seed = 1
[contrast]
bin_width_lambda_d = 1.0
max_radius_lambda_d = 8.0
"#;

/// The fields the bytes edit and how.
#[rustfmt::skip]
const KNOBS: &[(&str, Knob)] = &[
    ("wavelength_m", Knob::Real(&[1.65e-6, 1e-300, 1e300, 5e-324])),
    ("pupil_pixels", Knob::Int(8, 32)),
    ("image_size", Knob::Int(8, 96)),
    ("supersampling", Knob::Int(1, 4)),
    ("lyot_pixels", Knob::Int(8, 32)),
    ("lyot_pixels", Knob::Remove),
    ("precision", Knob::Choice(&["f64", "f32"])),
    ("kind", Knob::Choice(&["aplc", "vortex"])),
    ("vortex.charge", Knob::Int(0, 8)),
    ("vortex.compare_aplc", Knob::Bool),
    (
        "coronagraph.pupil",
        Knob::Choice(&["gpi", "gpi-symmetric", "circular", "elt", "tmt", "keck", "gmt"]),
    ),
    ("coronagraph.focal_mask.diameter_lambda_d", Knob::Real(&[1.0, 6.0, 3.0])),
    ("coronagraph.focal_mask.samples_per_lambda_d", Knob::Real(&[2.0, 4.0, 8.0])),
    ("coronagraph.apodizer.design", Knob::Choice(&["eigen", "none"])),
    (
        "coronagraph.apodizer.criterion",
        Knob::Choice(&["max-peak-throughput", "largest-eigenvalue"]),
    ),
    ("coronagraph.apodizer.candidates", Knob::Int(1, 4)),
    (
        "coronagraph.lyot_stop.kind",
        Knob::Choice(&["gpi-080m12_04", "pupil", "annular", "segmented"]),
    ),
    ("coronagraph.lyot_stop.outer_diameter", Knob::Real(&[1.0, 0.9, 2.0, 1e-300])),
    ("coronagraph.lyot_stop.inner_diameter", Knob::Real(&[0.0, 0.3, 0.8999])),
    ("coronagraph.lyot_stop.spider_width", Knob::Real(&[0.0, 1.0, 0.05])),
    ("coronagraph.lyot_stop.outer_margin", Knob::Real(&[0.0, 0.25])),
    ("coronagraph.lyot_stop.inner_margin", Knob::Real(&[0.0, 0.25])),
    ("coronagraph.lyot_stop.spider_margin", Knob::Real(&[0.0, 0.25])),
    ("aberrations.phase_rms_nm", Knob::Real(&[0.0, 1e300, 1e6, 5e-324])),
    ("aberrations.amplitude_rms", Knob::Real(&[0.0, 0.5, 0.4999])),
    ("aberrations.exponent", Knob::Real(&[-6.0, 0.0, -2.0])),
    ("aberrations.rms_band", Knob::Choice(&["dm", "all"])),
    ("aberrations.n_actuators", Knob::Int(1, 16)),
    ("aberrations.zernikes_removed", Knob::Int(0, 36)),
    ("aberrations.seed", Knob::Seed),
    ("contrast.bin_width_lambda_d", Knob::Real(&[1.0, 1e-300, 1e300])),
    ("contrast.max_radius_lambda_d", Knob::Real(&[8.0, 1e300])),
    ("bandpass", Knob::Band(3)),
];

/// Whether `config` is small enough for a fuzz input (the sizes the knobs allow and no more).
fn small(config: &CoronagraphConfig) -> bool {
    let mask = &config.coronagraph.focal_mask;
    config.pupil_pixels <= 32
        && config.image_size <= 96
        && config.lyot_pixels.unwrap_or(0) <= 32
        && config.supersampling.get() <= 4
        && mask.diameter_lambda_d * mask.samples_per_lambda_d <= 24.0
        && config.coronagraph.apodizer.candidates <= 4
        && config.aberrations.zernikes_removed <= 36
        && config.bandpass.as_ref().is_none_or(|b| b.samples <= 3)
}

/// One input: the edited preset, built and imaged when it validates; panics on a non-finite
/// output.
pub fn run(data: &[u8]) -> Outcome {
    let config = match edited(PRESET, KNOBS, data).try_into::<CoronagraphConfig>() {
        Ok(config) => config,
        Err(why) => return super::invalid(why),
    };
    if !small(&config) {
        return Outcome::Invalid;
    }
    if let Err(why) = config.validate() {
        return super::invalid(why);
    }
    let Ok(band) = optional_bandpass(&config.bandpass, config.wavelength_m.get()) else {
        return Outcome::Invalid;
    };
    let ran = if config.kind == CoronagraphKind::Vortex {
        vortex(&config, band)
    } else {
        aplc(&config, band)
    };
    match ran {
        Ok(()) => Outcome::Ran,
        Err(why) => super::error(why),
    }
}

/// The APLC path of `snwfc coronagraph`: build, aberrations, images, the band's images.
fn aplc(config: &CoronagraphConfig, band: Option<Bandpass>) -> snwfc::Result<()> {
    let setup = config.build()?;
    finite::reals("pupil", &setup.pupil);
    finite::reals("apodizer", setup.aplc.apodizer().transmission());
    finite::reals("lyot stop", setup.aplc.lyot_stop().transmission());
    let aberrations = config.aberrations(&setup)?;
    check_aberrations(&aberrations);
    check_images(&config.images(&setup, &aberrations)?);
    if let Some(band) = band {
        check_broadband(&aplc_broadband(setup, band, &aberrations)?);
    }
    Ok(())
}

/// The vortex path of `snwfc coronagraph`.
fn vortex(config: &CoronagraphConfig, band: Option<Bandpass>) -> snwfc::Result<()> {
    let setup = config.build_vortex()?;
    finite::reals("vortex pupil", &setup.pupil);
    let aberrations = config.aberrations_on(&setup.grid, &setup.pupil)?;
    check_aberrations(&aberrations);
    let (phase, amplitude) = (&aberrations.phase, &aberrations.amplitude);
    let wavelength = config.wavelength_m.get();
    check_images(&vortex_contrast_images(
        &setup.vortex,
        wavelength,
        phase,
        amplitude,
    )?);
    if let Some(band) = band {
        check_broadband(&vortex_broadband(setup, band, &aberrations)?);
    }
    Ok(())
}

fn check_aberrations(aberrations: &Aberrations) {
    finite::reals("raw phase", &aberrations.raw_phase);
    finite::reals("phase", &aberrations.phase);
    finite::reals("amplitude", &aberrations.amplitude);
}

fn check_images(images: &ContrastImages) {
    finite::reals("image", &images.image);
    finite::reals("image_aberrated", &images.image_aberrated);
    finite::reals("peak", [&images.peak]);
    finite::complexes("field", &images.field);
    finite::complexes("field_aberrated", &images.field_aberrated);
}

fn check_broadband(broadband: &BroadbandContrast) {
    finite::reals("broadband image", &broadband.image);
    finite::reals("broadband image_aberrated", &broadband.image_aberrated);
    finite::reals("broadband peak", [&broadband.peak]);
    for (k, image) in broadband
        .cube
        .iter()
        .chain(&broadband.cube_aberrated)
        .enumerate()
    {
        finite::reals(&format!("broadband cube[{k}]"), image);
    }
    // `coronagraph::annulus_mean` is NaN by design when its annulus holds no pixel (the
    // 19-51 lambda/D annulus beyond a small image's edge); an infinity is still a failure.
    let empty_annulus = |path: &str| path.contains(".mean_contrast_");
    finite::summary_except("per_wavelength", &broadband.per_wavelength, &empty_annulus);
}
