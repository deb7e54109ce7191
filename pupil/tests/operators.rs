//! The apertures as operators: each grey pupil and stop is an amplitude
//! element that passes the dot-product test of its adjoint and applies the same numbers as its
//! mask multiplied by hand.

use ndarray::Array2;
use optics_core::testkit::{assert_adjoint, random_wavefront};
use optics_core::{AmplitudeMask, Complex64, FftPropagator, Grid, Operator, System};
use pupil::{gpi, grey_element, Circular};

const LAMBDA: f64 = 1.65e-6;

/// Applies `mask` by hand and compares with the element, bit for bit.
fn check_same_numbers(element: &AmplitudeMask, mask: &Array2<f64>, seed: u64) {
    let x = random_wavefront(*element.grid(), LAMBDA, seed);
    let by_hand: Array2<Complex64> =
        Array2::from_shape_fn(mask.dim(), |(r, c)| x.field()[[r, c]] * mask[[r, c]]);
    assert_eq!(element.forward(&x).unwrap().field(), &by_hand);
    assert_eq!(element.backward(&x).unwrap().field(), &by_hand);
}

#[test]
fn grey_pupils_and_stops_are_self_adjoint_amplitude_elements() {
    let g = Grid::pupil_across(48).unwrap();
    let circle = grey_element(&g, &Circular::unit(), 10).unwrap();
    check_same_numbers(&circle, &pupil::circular_pupil(&g, 10).unwrap(), 1);
    assert_adjoint(&circle, LAMBDA, 2, 1e-12);
    let gpi_pupil = gpi::pupil_aperture().element(&g, 4).unwrap();
    check_same_numbers(&gpi_pupil, &gpi::pupil(&g, 4).unwrap(), 3);
    assert_adjoint(&gpi_pupil, LAMBDA, 4, 1e-12);
    let stop = gpi::lyot_stop_080m12_04().element(&g, 4).unwrap();
    assert_adjoint(&stop, LAMBDA, 5, 1e-12);
    // An aperture larger than the grid is refused, as by `mask`.
    let wide = pupil::ObstructedAperture::new(1.5, 0.1, vec![]).unwrap();
    assert!(wide.element(&g, 4).is_err());
}

#[test]
fn a_pupil_then_a_propagator_is_a_system_with_an_adjoint() {
    let g = Grid::pupil_across(16).unwrap();
    let sys = System::new(g)
        .then(gpi::pupil_aperture().element(&g, 4).unwrap())
        .unwrap()
        .then(FftPropagator::new(&g, 40).unwrap())
        .unwrap();
    assert_adjoint(&sys, LAMBDA, 6, 1e-12);
}
