//! The snapped Fraunhofer plan of a band (`FraunhoferPropagator::snapped`): each wavelength
//! moved to its nearest integer FFT padding of the focal grid fixed in angle, checked against a
//! naive DFT at the moved wavelength.

use optics_core::testkit::{assert_adjoint, assert_field_close, naive_dft, random_wavefront};
use optics_core::{FraunhoferPropagator, Grid, Operator, Plane};

const LAMBDA_REF: f64 = 1.6e-6;

/// Physics check: the snapped plan at a wavelength whose padding is not the focal side
/// (a crop, `M > n`, and the periodic continuation, `M < n`; odd and even sizes, an axis
/// off the centre) is the naive DFT at the moved wavelength, its adjoint is the adjoint,
/// and the wavelength moved by at most `1 / (2 M)` relative.
#[test]
fn physics_snapped_window_is_the_naive_dft_at_the_moved_wavelength() {
    for (p, n, origin, lambda) in [
        (20, 64, 32.0, 1.13 * LAMBDA_REF),
        (20, 64, 32.0, 0.87 * LAMBDA_REF),
        (21, 75, 30.0, 0.61 * LAMBDA_REF),
        (16, 48, 24.0, 1.07 * LAMBDA_REF),
    ] {
        let pupil = Grid::pupil_across(p).unwrap();
        // A focal grid that is an integer padding (n) at lambda_ref.
        let focal = Grid::new(n, p as f64 / n as f64, origin, Plane::Focal)
            .unwrap()
            .with_reference_wavelength(LAMBDA_REF)
            .unwrap();
        let prop = FraunhoferPropagator::snapped(&pupil, &focal, lambda).unwrap();
        let m = prop.fft_size().expect("an FFT plan");
        assert_ne!(m, n);
        let moved = prop.wavelength();
        assert_eq!(prop.requested_wavelength(), lambda);
        assert!(
            (moved / lambda - 1.0).abs() <= 0.5 / m as f64 + 1e-15,
            "{moved} {lambda} {m}"
        );
        let sampled = focal.at_wavelength(moved).unwrap();
        let x = random_wavefront(pupil, moved, 3);
        let out = prop.forward(&x).unwrap();
        assert_eq!(out.grid(), &focal);
        assert_field_close(out.field(), &naive_dft(&x, &sampled), 1e-11);
        let i = prop.intensity(&x).unwrap();
        let want = naive_dft(&x, &sampled).mapv(|z| z.norm_sqr());
        let peak = want.iter().cloned().fold(0.0, f64::max);
        let err = (&i - &want).iter().fold(0.0_f64, |a, d| a.max(d.abs()));
        assert!(err < 1e-12 * peak, "intensity {err:e} of {peak:e}");
        assert_adjoint(&prop, moved, 4, 1e-12);
    }
}

#[test]
fn the_centre_does_not_move_and_small_grids_keep_the_mft() {
    let pupil = Grid::pupil_across(24).unwrap();
    let focal = Grid::focal(96, 0.25)
        .unwrap()
        .with_reference_wavelength(LAMBDA_REF)
        .unwrap();
    let centre = FraunhoferPropagator::snapped(&pupil, &focal, LAMBDA_REF).unwrap();
    assert_eq!(centre.wavelength(), LAMBDA_REF);
    assert_eq!(centre.fft_size(), Some(96));
    // 8 pixels of 1/32 lambda_ref/D: the 768-point FFT costs more than the MFT.
    let small = Grid::focal(8, 1.0 / 32.0)
        .unwrap()
        .with_reference_wavelength(LAMBDA_REF)
        .unwrap();
    let p = FraunhoferPropagator::snapped(&pupil, &small, 1.1 * LAMBDA_REF).unwrap();
    assert!(!p.uses_fft());
    assert_eq!(p.wavelength(), 1.1 * LAMBDA_REF);
}
