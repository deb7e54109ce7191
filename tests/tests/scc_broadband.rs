//! The SCC of paper section 3 in broadband light, at `configs/scc-small.toml`'s
//! size (64-px GPI pupil, 256^2 image, 16 x 16 DM), with the reference hole at 1.75 D and
//! 45 degrees (clear of the central MTF peak over a 20% band, and unwrapped).

use optics_core::Bandpass;
use scc::LinearResponse;
use snwfc::null::BandpassConfig;
use snwfc::super_nyquist::broadband::{broadband_setup, run_broadband, spot_smear};
use snwfc::super_nyquist::{setup, NoProgress, SccConfig};

/// The small configuration with the broadband hole (1.75 D at 45 degrees) and a band.
fn small(width: f64, samples: usize) -> SccConfig {
    let mut c = SccConfig::small();
    c.cache.enabled = false;
    c.reference_hole.separation_d = 1.75;
    c.reference_hole.angle_deg = 45.0;
    c.bandpass = Some(BandpassConfig::uniform(width, samples));
    c
}

/// Physics check (an independent computation): the fixed-angle image of one wavelength,
/// `lambda = (240 / 256) lambda_ref`, computed by the broadband camera's matrix Fourier
/// transform on the 256-px detector grid, equals the monochromatic model's own zero-padded FFT
/// image at that wavelength with a 240-px image (the same pixel in angle: `1/(240 dx)
/// lambda/D = 1/(256 dx) lambda_ref/D`) and the occulter scaled to the same angular size, on
/// the 240 central pixels, to 1e-12 of the peak (rounding of two different transforms).
#[test]
fn physics_fixed_angle_image_equals_the_fft_image_of_the_matching_size() {
    // A classical Lyot coronagraph: the same clear apodizer at both sizes (the eigen design
    // would be redone for the scaled occulter).
    let mut c = SccConfig::small();
    c.coronagraph.apodizer.design = snwfc::coronagraph::ApodizerKind::Clear;
    let centre = c.wavelength_m.get();
    let l = centre * 240.0 / 256.0;
    let mut b = c.clone();
    b.reference_hole.separation_d = 1.75;
    b.reference_hole.angle_deg = 45.0;
    b.bandpass = Some(BandpassConfig {
        wavelengths_m: Some(vec![l]),
        ..BandpassConfig::uniform(0.0, 1)
    });
    let band = Bandpass::explicit(centre, &[(l, 1.0)]).unwrap();
    let bb = broadband_setup(&b, &band).unwrap();
    let e = bb.setup.model.entrance();
    let mut s = bb.scc.make_scratch();
    let wide = bb
        .scc
        .image(std::slice::from_ref(&e), true, true, &mut s)
        .unwrap();
    let mut m = b.clone();
    m.bandpass = None;
    m.wavelength_m = snwfc::bounded::Real::of(l);
    m.image_size = 240;
    m.coronagraph.focal_mask.diameter_lambda_d *= centre / l;
    let mono = setup(&m).unwrap();
    let narrow = mono.model.image(&e, true).unwrap();
    let peak = narrow.iter().fold(0.0f64, |a, v| a.max(*v));
    let mut worst = 0.0f64;
    for ((r, c), v) in narrow.indexed_iter() {
        worst = worst.max((wide[[r + 8, c + 8]] - v).abs() / peak);
    }
    eprintln!("max |MFT - FFT| / peak = {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
}

/// Physics check (analytic value): a one-sample band at the centre wavelength is the
/// monochromatic image, bit for bit (the centre wavelength takes the model's FFT path).
#[test]
fn physics_one_sample_band_is_the_monochromatic_image() {
    let c = small(0.0, 1);
    let band = Bandpass::monochromatic(c.wavelength_m.get()).unwrap();
    let bb = broadband_setup(&c, &band).unwrap();
    let e = bb.setup.model.entrance();
    let mut s = bb.scc.make_scratch();
    let img = bb
        .scc
        .image(std::slice::from_ref(&e), true, true, &mut s)
        .unwrap();
    assert_eq!(img, bb.setup.model.image(&e, true).unwrap());
}

/// Bad input: a 20% band with the paper's hole (1.5 D) violates the side-lobe separation
/// condition; the error names `reference_hole.separation_d` and the band's limit
/// `D_L (lambda_max/lambda_min + 1/2) + D_R/2` from the sampled stop and hole.
#[test]
fn a_hole_too_close_for_the_band_is_refused_with_the_limit() {
    let mut c = small(0.2, 5);
    c.reference_hole.separation_d = 1.5;
    let band = c
        .bandpass
        .as_ref()
        .unwrap()
        .bandpass(c.wavelength_m.get())
        .unwrap();
    let err = broadband_setup(&c, &band).err().unwrap().to_string();
    eprintln!("{err}");
    assert!(err.contains("reference_hole.separation_d"), "{err}");
    let mut mono = c.clone();
    mono.bandpass = None;
    let s = setup(&mono).unwrap();
    let (lmin, lmax) = (band.wavelengths()[0], band.wavelengths()[4]);
    let limit =
        scc::minimum_separation_d(s.model.stop_radius_d(), s.model.hole_radius_d(), lmin, lmax);
    assert!(err.contains(&format!("{limit:.4}")), "{err} vs {limit}");
}

/// Physics check (analytic value): each wavelength's copy of the plate's spot sits at
/// `f lambda / lambda_ref` on the fixed grid (`f = 1.1 x 16 = 17.6` cycles per D), to 0.02
/// lambda_ref/D (a parabolic peak fit on a 4-px-per-lambda/D grid, the copy's core slightly
/// pulled by the other copy's and the coronagraph's diffraction), so a uniform 20% band of 5
/// samples spreads the copies over `f x 0.2 x 4/5 = 2.816` lambda_ref/D.
#[test]
fn physics_spot_copies_move_as_lambda_over_lambda_ref() {
    let c = small(0.2, 5);
    let band = c
        .bandpass
        .as_ref()
        .unwrap()
        .bandpass(c.wavelength_m.get())
        .unwrap();
    let bb = broadband_setup(&c, &band).unwrap();
    let smear = spot_smear(&bb).unwrap();
    eprintln!("{smear:?}");
    for (m, e) in smear.measured_lambda_d.iter().zip(&smear.expected_lambda_d) {
        assert!((m - e).abs() < 0.02, "{m} vs {e}");
    }
    assert!((smear.expected_smear_lambda_d - 17.6 * 0.2 * 0.8).abs() < 1e-9);
    assert!((smear.smear_lambda_d - smear.expected_smear_lambda_d).abs() < 0.04);
}

/// Physics check (an independent computation): in one wavelength, the broadband calibration's
/// lobe model (`I- = A conj R`, each field by a matrix Fourier transform on the dark hole)
/// agrees with the monochromatic exact linear response through the FFT extraction
/// ([`LinearResponse`]) when the mask holds the whole lobe and the lobe does not wrap (the
/// 45-degree hole at 1.75 D): the relative Frobenius difference of the two interaction
/// matrices is below 1e-6 (the extraction's mask cuts nothing but the lobe's zero rim).
#[test]
fn physics_lobe_model_calibration_matches_the_exact_response_in_one_wavelength() {
    let c = small(0.0, 1);
    let band = Bandpass::monochromatic(c.wavelength_m.get()).unwrap();
    let bb = broadband_setup(&c, &band).unwrap();
    let s = &bb.setup;
    let ex = scc::Extractor::new(
        s.model.image_size(),
        bb.scc.sideband_mask().to_vec(),
        &s.control,
        *s.model.sideband(),
    )
    .unwrap();
    let e0 = s.model.entrance();
    let amplitude = 0.08;
    let exact = LinearResponse::new(&s.model, &ex, e0.clone())
        .unwrap()
        .interaction_matrix(&s.modes, amplitude, &|| {})
        .unwrap();
    let grid = *s.model.grid();
    let lobe = scc::BroadbandResponse::new(&bb.scc, vec![e0], ex.pixels())
        .unwrap()
        .interaction_matrix(
            s.modes.len(),
            amplitude,
            &|m, phi| phi.assign(&s.modes.modes()[m].phase_map(&grid)),
            &|| {},
        )
        .unwrap();
    let (a, b) = (exact.data(), lobe.data());
    let diff: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let norm: f64 = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    eprintln!(
        "relative difference {:e} over {} modes",
        diff / norm,
        s.modes.len()
    );
    assert!(diff / norm < 1e-6, "{:e}", diff / norm);
}

/// A look at the small case's numbers over the issue's bandwidths (not an assertion on them:
/// `snwfc reproduce` prints the paper-size table).
#[test]
#[ignore]
fn print_small_bandwidth_sweep() {
    for w in [0.0, 0.02, 0.05, 0.1, 0.2] {
        let samples = if w == 0.0 { 1 } else { 5 };
        let r = run_broadband(&small(w, samples), &NoProgress).unwrap();
        eprintln!("{w}: {}", serde_json::to_string(&r).unwrap());
    }
}

/// Physics check (the SCC's geometry with a segmented pupil): the small set-up with the TMT
/// pupil (4 lambda/D occulter, the apodizer designed for it, its segmented Lyot stop) builds,
/// the reference hole lies outside the segmented stop's circumscribed radius, and one
/// monochromatic correction lowers the dark hole's contrast (gain > 1).
#[test]
fn physics_tmt_pupil_runs_behind_the_scc() {
    let mut c: SccConfig = toml::from_str(
        r#"
pupil_pixels = 64
image_size = 256
supersampling = 2
n_actuators = 16
[coronagraph]
pupil = "tmt"
[coronagraph.focal_mask]
diameter_lambda_d = 4.0
samples_per_lambda_d = 4.0
[coronagraph.apodizer]
candidates = 6
[coronagraph.lyot_stop]
kind = "segmented"
[aberrations]
phase_rms_nm = 20.0
seed = 3
"#,
    )
    .unwrap();
    c.cache.enabled = false;
    let s = setup(&c).unwrap();
    let stop = s.model.stop_radius_d();
    eprintln!(
        "TMT stop radius {stop} D, hole at {} D",
        s.model.hole().separation_d()
    );
    assert!(s.model.hole().separation_d() - s.model.hole_radius_d() > stop);
    let r = snwfc::super_nyquist::run(&c, &NoProgress).unwrap().summary;
    eprintln!(
        "TMT raw {:e} -> corrected {:e}",
        r.raw_contrast, r.corrected_contrast
    );
    assert!(r.corrected_contrast < r.raw_contrast);
}
