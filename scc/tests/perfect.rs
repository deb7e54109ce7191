//! The perfect estimator: its measurement is the science field (reference hole closed) at the
//! dark-hole pixels to rounding, computed by the model's full FFT, and its interaction matrix
//! is the field's response to each mode, checked against the nonlinear central difference.

mod common;

use common::*;
use ndarray::Array2;
use num_complex::Complex64;
use scc::TrueField;

#[test]
fn the_true_field_is_the_science_field_at_the_pixels() {
    let model = lyot_model(32, 128, 0.9, 3.0, reference_hole(1.7, 0.1, 0.0));
    let phase = phase_screen(&model, 0.05, 8.0, 3);
    let e = field(&model, &phase);
    let region = half_dh(&model, 1.0, 12.0, 12.0);
    let truth = TrueField::new(&model, region.pixels()).unwrap();
    let mut s = truth.make_scratch(&model);
    let npix = region.len();
    let mut y = vec![0.0; 2 * npix];
    truth.measure(&model, &e, &mut s, &mut y).unwrap();
    let mut lyot = model.make_scratch();
    model.lyot_windows(&e, true, &mut lyot).unwrap();
    let full = model.focal_field(&lyot.pupil, None);
    let max = full.iter().fold(0.0f64, |a, z| a.max(z.norm()));
    for (k, &(r, c)) in region.pixels().iter().enumerate() {
        let d = (Complex64::new(y[k], y[npix + k]) - full[[r, c]]).norm();
        assert!(d < 1e-13 * max, "pixel ({r}, {c}): {d} of {max}");
    }
    assert!(TrueField::new(&model, &[]).is_err());
    assert!(TrueField::new(&model, &[(128, 0)]).is_err());
    assert!(truth.measure(&model, &e, &mut s, &mut y[1..]).is_err());
}

#[test]
fn its_interaction_matrix_is_the_fields_response_to_each_mode() {
    let model = lyot_model(32, 128, 0.9, 3.0, reference_hole(1.7, 0.1, 0.0));
    let e0 = field(&model, &phase_screen(&model, 0.05, 8.0, 5));
    let region = half_dh(&model, 1.0, 12.0, 12.0);
    let truth = TrueField::new(&model, region.pixels()).unwrap();
    let modes = dm::FourierModeSet::half_nyquist(8, 0.0, 0.5).unwrap();
    let grid = *model.grid();
    let phase_of = |m: usize, phi: &mut Array2<f64>| phi.assign(&modes.modes()[m].phase_map(&grid));
    let a = 1e-4;
    let im = truth
        .interaction_matrix(&model, &e0, modes.len(), a, &phase_of, &|| {})
        .unwrap();
    let mut s = truth.make_scratch(&model);
    let rows = 2 * region.len();
    let (mut plus, mut minus) = (vec![0.0; rows], vec![0.0; rows]);
    for (m, mode) in modes.modes().iter().enumerate() {
        let phi = mode.phase_map(&grid);
        let poke = |sign: f64| {
            ndarray::Zip::from(&e0)
                .and(&phi)
                .map_collect(|e, p| e * Complex64::from_polar(1.0, sign * a * p))
        };
        truth
            .measure(&model, &poke(1.0), &mut s, &mut plus)
            .unwrap();
        truth
            .measure(&model, &poke(-1.0), &mut s, &mut minus)
            .unwrap();
        let col = im.response(m);
        let scale = col.iter().fold(0.0f64, |x, v| x.max(v.abs()));
        for ((c, p), q) in col.iter().zip(&plus).zip(&minus) {
            // The central difference's error is O(a^2) of the response.
            assert!((c - 0.5 * (p - q)).abs() < 1e-6 * scale, "mode {m}");
        }
    }
}
