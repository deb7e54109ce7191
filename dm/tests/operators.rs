//! The DM shapes as operators: sine waves (eq. 5), Fourier mode sets
//! with coefficients and the actuator DM's surface are phase elements defined by an optical
//! path; each passes the dot-product test of its adjoint, applies its inherent API's numbers
//! at the design wavelength, and scales its phase as `1 / lambda`.

use dm::{ActuatorDm, FourierModeSet, ModalPhase, Origin, SineWave, SineWaveSet};
use ndarray::Array2;
use optics_core::testkit::{assert_adjoint, random_wavefront};
use optics_core::{Grid, Operator};
use std::f64::consts::PI;

const LAMBDA: f64 = 1.65e-6;

fn max_abs_difference(a: &Array2<f64>, b: &Array2<f64>) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn sine_waves_are_phase_elements_in_radians_at_the_design_wavelength() {
    let g = Grid::pupil_across(32).unwrap();
    let set = SineWaveSet::new(
        vec![
            SineWave::new(0.13, 28.7, 2.95, 0.4).unwrap(),
            SineWave::new(0.05, -60.0, 7.5, 1.0).unwrap(),
        ],
        Origin::Corner,
    );
    let el = set.opd_element(&g, LAMBDA).unwrap();
    // At the design wavelength: the phase screen of `SineWaveSet::element`, bit for bit.
    let x = random_wavefront(g, LAMBDA, 1);
    let screen = set.element(&g).unwrap();
    assert_eq!(
        el.forward(&x).unwrap().field(),
        screen.forward(&x).unwrap().field()
    );
    assert_adjoint(&el, LAMBDA, 2, 1e-12);
    assert_adjoint(&el, 2.2e-6, 3, 1e-12);
    // At another wavelength the phase (measured on the field) is Phi lambda_ref / lambda.
    let flat = optics_core::Wavefront::flat(g, 2.0 * LAMBDA).unwrap();
    let out = el.forward(&flat).unwrap();
    let phi = set.phase_map(&g).unwrap();
    for (e, p) in out.field().iter().zip(&phi) {
        assert!((e.arg() - 0.5 * p).abs() < 1e-13);
    }
    let single = set.waves()[0]
        .opd_element(&g, Origin::Corner, LAMBDA)
        .unwrap();
    let one = SineWaveSet::new(vec![set.waves()[0]], Origin::Corner);
    assert_eq!(single.map(), &one.phase_map(&g).unwrap());
}

#[test]
fn fourier_mode_coefficients_apply_as_one_phase_element() {
    let g = Grid::pupil_across(24).unwrap();
    let set = FourierModeSet::half_nyquist(6, 0.0, 0.5).unwrap();
    let coeffs: Vec<f64> = (0..set.len()).map(|i| (i as f64 * 0.61).sin()).collect();
    let mut dm = ModalPhase::new(set.clone(), &g, 0.02, LAMBDA).unwrap();
    // Flat at first: the identity.
    let x = random_wavefront(g, LAMBDA, 4);
    assert_eq!(dm.forward(&x).unwrap().field(), x.field());
    dm.set_coefficients(&coeffs).unwrap();
    assert_eq!(dm.coefficients(), &coeffs[..]);
    assert_eq!(dm.element().map(), &set.phase(&g, &coeffs, 0.02).unwrap());
    assert_adjoint(&dm, LAMBDA, 5, 1e-12);
    // The in-place re-set (no allocation: the synthesis buffers and the map are the
    // element's) finds the last call's data in its buffers and still gives the same bits.
    let other: Vec<f64> = coeffs.iter().map(|c| -3.0 * c + 0.5).collect();
    dm.set_coefficients(&other).unwrap();
    assert_eq!(dm.element().map(), &set.phase(&g, &other, 0.02).unwrap());
    dm.set_coefficients(&coeffs).unwrap();
    assert_eq!(dm.element().map(), &set.phase(&g, &coeffs, 0.02).unwrap());
    assert!(dm.set_coefficients(&[1.0]).is_err());
}

#[test]
fn the_actuator_surface_is_a_reflective_element_with_4_pi_s_over_lambda() {
    let g = Grid::pupil_across(40).unwrap();
    let mut dm = ActuatorDm::alpao_dm97();
    let c: Vec<f64> = (0..97)
        .map(|k| ((k * 37 % 11) as f64 - 5.0) * 2e-8)
        .collect();
    dm.set_commands(&c).unwrap();
    let mut el = dm.surface_element(&g).unwrap();
    // The same phase as `ActuatorDm::phase_map`, bit for bit, at two wavelengths.
    for lambda in [LAMBDA, 0.7e-6] {
        assert_eq!(el.phase_at(lambda).unwrap(), dm.phase_map(&g, lambda));
        assert_adjoint(&el, lambda, 6, 1e-12);
    }
    // Reflection counts twice: phase = 4 pi s / lambda against the surface itself.
    let s = dm.surface_on(&g.coords(), &g.coords());
    let phase = el.phase_at(LAMBDA).unwrap();
    assert!(max_abs_difference(&phase, &s.mapv(|v| 4.0 * PI * v / LAMBDA)) < 1e-12);
    // A new command re-writes the element in place.
    dm.flatten();
    dm.update_surface_element(&mut el).unwrap();
    assert!(el.map().iter().all(|&v| v == 0.0));
}
