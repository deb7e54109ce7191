use super::*;
use optics_core::testkit::assert_adjoint;
use optics_core::{FftPropagator, Polychromatic, Wavefront};

const LAMBDA: f64 = 1.6e-6;

/// A grey disc on 32 pixels imaged at beam ratio 4 (128^2), with a ramp aberration and a
/// sine-wave DM given in radians at `LAMBDA`.
fn small_instrument() -> Instrument {
    let grid = Grid::pupil_across(32).unwrap();
    let pupil = AmplitudeMask::new(grid, pupil::circular_pupil(&grid, 4).unwrap()).unwrap();
    let focal = *FftPropagator::new(&grid, 128).unwrap().output_grid_ref();
    let camera = Camera::new(focal, LAMBDA).unwrap();
    let ramp = Array2::from_shape_fn((32, 32), |(r, c)| 2e-8 * (r as f64 - 0.5 * c as f64));
    let sine = Array2::from_shape_fn((32, 32), |(r, c)| {
        0.3 * (0.4 * c as f64 + 0.1 * r as f64).sin()
    });
    Instrument::new(pupil, camera)
        .with_aberration(EntranceAberration::from_opd(grid, ramp).unwrap())
        .unwrap()
        .with_dm(OpdElement::from_phase(grid, sine, LAMBDA).unwrap())
        .unwrap()
}

#[test]
fn the_system_of_one_wavelength_is_adjoint_and_the_shared_stages_too() {
    // Physics check: <A x, y> = <x, A* y> through the whole chain (pupil, aberration, DM,
    // Fraunhofer), at the reference and at a wavelength the FFT padding moves.
    let inst = small_instrument();
    assert_adjoint(&inst.at(LAMBDA).unwrap(), LAMBDA, 1, 1e-12);
    let band = Bandpass::uniform(LAMBDA, 0.2, 3).unwrap();
    let planned = inst.band(&band).unwrap().wavelengths();
    assert_adjoint(&inst.at(planned[0]).unwrap(), planned[0], 2, 1e-12);
    let perfect = coronagraph::PerfectCoronagraph::new(inst.pupil().clone(), 128).unwrap();
    let with = inst.clone().with_coronagraph(Box::new(perfect)).unwrap();
    assert_adjoint(&with.at(LAMBDA).unwrap(), LAMBDA, 3, 1e-12);
    assert!(
        with.at(planned[0]).is_err(),
        "a monochromatic coronagraph images at lambda_ref"
    );
}

#[test]
fn physics_band_image_equals_polychromatic_bit_for_bit() {
    // The band path equals optics-core's Polychromatic (its own tests: Parseval per
    // wavelength, the naive DFT) over the same pupil field, bit for bit: the same plans and the
    // same accumulation order.
    let inst = small_instrument();
    let band = Bandpass::uniform(LAMBDA, 0.2, 5).unwrap();
    let optics = inst.pupil_optics().unwrap();
    let poly = Polychromatic::new(inst.grid(), inst.camera().focal_grid(), band.clone()).unwrap();
    let want = poly
        .intensity(|l| optics.forward(&Wavefront::flat(*inst.grid(), l)?))
        .unwrap();
    let b = inst.band(&band).unwrap();
    assert_eq!(b.wavelengths(), poly.wavelengths());
    let mut scratch = b.make_scratch().unwrap();
    let mut out = Array2::from_elem((128, 128), f64::NAN);
    for _ in 0..2 {
        b.image_into(None, &mut out, &mut scratch).unwrap();
        assert_eq!(out, want);
    }
    // The parallel cube sums to the same bits, and each plane is its wavelength's image.
    let mut cube = vec![Array2::zeros((128, 128)); 5];
    let mut summed = Array2::zeros((128, 128));
    b.cube_into(None, &mut cube, &mut summed, &mut scratch)
        .unwrap();
    assert_eq!(summed, want);
    let l2 = poly.wavelengths()[2];
    let mono = poly.propagators()[2]
        .intensity(
            &optics
                .forward(&Wavefront::flat(*inst.grid(), l2).unwrap())
                .unwrap(),
        )
        .unwrap();
    assert_eq!(cube[2], mono);
}

#[test]
fn physics_a_tilted_entrance_moves_the_image_by_its_tilt() {
    // A plane wave tilted by (4, -2) lambda_ref/D puts the clear pupil's peak 16 and -8
    // pixels (beam ratio 4) from the axis, at the reference wavelength.
    let grid = Grid::pupil_across(32).unwrap();
    let pupil = AmplitudeMask::new(grid, pupil::circular_pupil(&grid, 4).unwrap()).unwrap();
    let focal = *FftPropagator::new(&grid, 128).unwrap().output_grid_ref();
    let inst = Instrument::new(pupil, Camera::new(focal, LAMBDA).unwrap());
    let band = Bandpass::monochromatic(LAMBDA).unwrap();
    let on_axis = inst.band_image(&band, None).unwrap();
    let tilt = EntranceTilt { x: 4.0, y: -2.0 };
    let off = inst.band_image(&band, Some(tilt)).unwrap();
    let argmax = |a: &Array2<f64>| {
        a.indexed_iter().fold(
            ((0, 0), f64::MIN),
            |b, (i, &v)| if v > b.1 { (i, v) } else { b },
        )
    };
    let ((r0, c0), p0) = argmax(&on_axis);
    let ((r1, c1), p1) = argmax(&off);
    assert_eq!((r1 as i64 - r0 as i64, c1 as i64 - c0 as i64), (-8, 16));
    assert!((p1 - p0).abs() < 1e-9 * p0, "{p1} vs {p0}");
    // After a tilted call the scratch images the star again.
    let b = inst.band(&band).unwrap();
    let mut s = b.make_scratch().unwrap();
    let mut out = Array2::zeros((128, 128));
    b.image_into(Some(tilt), &mut out, &mut s).unwrap();
    b.image_into(None, &mut out, &mut s).unwrap();
    assert_eq!(out, on_axis);
}

#[test]
fn a_dm_command_changes_the_next_systems_and_bad_parts_are_refused() {
    let mut inst = small_instrument();
    let before = inst
        .band_image(&Bandpass::monochromatic(LAMBDA).unwrap(), None)
        .unwrap();
    inst.set_dm(0, &Array2::zeros((32, 32))).unwrap();
    let after = inst
        .band_image(&Bandpass::monochromatic(LAMBDA).unwrap(), None)
        .unwrap();
    assert_ne!(before, after);
    assert!(inst.set_dm(1, &Array2::zeros((32, 32))).is_err());
    let other = Grid::pupil_across(16).unwrap();
    assert!(inst
        .clone()
        .with_dm(OpdElement::new(other, Array2::zeros((16, 16))).unwrap())
        .is_err());
    let off_centre = Bandpass::uniform(1.0e-6, 0.1, 3).unwrap();
    assert!(inst.band(&off_centre).is_err());
}
