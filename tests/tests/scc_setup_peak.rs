//! The contrast normalisation a [`Setup`] holds is the one its run divides by (the
//! setup's `peak` used to be the unaberrated one until `run` replaced it): `setup` computes the
//! paper's "peak value in the initial non-coronagraphic image" once, and keeps the
//! unaberrated, plate-free peak in its own field. At `configs/scc-small.toml`'s size.

use ndarray::Array2;
use optics_core::bessel::j0;
use optics_core::{Operator, Wavefront};
use snwfc::super_nyquist::{
    run, science_image, setup, Aberrated, NoProgress, Normalisation, SccConfig,
};

fn small() -> SccConfig {
    let mut c = SccConfig::small();
    c.cache.enabled = false;
    c
}

/// Physics check: with the aberrations off, the setup's peak over its unaberrated peak is
/// `J0(a)^2` for the plate's phase amplitude `a` (the plate's first orders take `1 - J0(a)^2`
/// of the on-axis light; 1e-5 covers the finite pupil's edge effects, 1e-7 measured in
/// `snwfc/tests/scc_like_for_like.rs`), and 1 without the plate or with the `unaberrated`
/// normalisation.
#[test]
fn physics_the_setup_peak_is_the_initial_non_coronagraphic_peak() {
    let mut c = small();
    c.aberrations.phase_rms_nm = 0.0;
    c.aberrations.amplitude_rms = 0.0;
    let s = setup(&c).unwrap();
    let a = 2.0 * std::f64::consts::PI * c.phase_plate.amplitude_nm * 1e-9 / c.wavelength_m.get();
    let ratio = s.peak / s.unaberrated_peak;
    eprintln!(
        "peak / unaberrated peak {ratio}, J0(a)^2 = {}",
        j0(a).powi(2)
    );
    assert!((ratio / j0(a).powi(2) - 1.0).abs() < 1e-5, "{ratio}");
    let mut off = c.clone();
    off.phase_plate.enabled = false;
    let s_off = setup(&off).unwrap();
    assert!((s_off.peak / s_off.unaberrated_peak - 1.0).abs() < 1e-12);
    let mut un = small();
    un.normalisation = Normalisation::Unaberrated;
    let s_un = setup(&un).unwrap();
    assert_eq!(s_un.peak, s_un.unaberrated_peak);
}

/// What a reader of the setup sees is what the run uses: the raw science image made from the
/// setup (its aberrations, its plate, a flat DM, divided by its `peak`) is the run's `before`
/// image bit for bit, and the run's reported peak ratio is the setup's.
#[test]
fn the_run_divides_by_the_setup_peak() {
    let c = small();
    let s = setup(&c).unwrap();
    let zero = Array2::zeros(s.pupil.dim());
    let flat = Wavefront::flat(*s.model.grid(), s.model.wavelength()).unwrap();
    let e = s
        .optics
        .pupil_optics(Aberrated::Truth, true, &zero)
        .unwrap()
        .forward(&flat)
        .unwrap()
        .into_field();
    let before = science_image(&s, &e).unwrap();
    let r = run(&c, &NoProgress).unwrap();
    assert_eq!(before, r.before);
    assert_eq!(
        r.summary.normalisation.initial_over_unaberrated,
        s.peak / s.unaberrated_peak
    );
}
