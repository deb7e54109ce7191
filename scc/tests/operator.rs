//! Physics checks of the SCC camera (and of its science camera, the hole closed) as an
//! operator: its adjoint (`<A x, y> = <x, A* y>` to 1e-12 on random fields), its image path
//! with reused buffers, and the interaction matrix computed from the operator model (the
//! forward of each mode's linearised field, `dI = 2 Re(conj(A E0) A(i a phi E0))`, then the
//! I- extraction: the model's Jacobian of `I-`, one propagation per mode) against the exact
//! linear response of `calibration.rs` (the SCC's fast path), every mode to 1e-10.

mod common;

use common::{field, half_dh, lyot_model, phase_screen, reference_hole, rel};
use dm::FourierModeSet;
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::testkit::{assert_adjoint, random_field};
use optics_core::{Operator, Wavefront};
use scc::LinearResponse;

#[test]
fn scc_camera_has_an_adjoint() {
    for angle in [0.0, 30.0] {
        let model = lyot_model(24, 96, 0.95, 3.0, reference_hole(1.5, 0.1, angle));
        // The dot-product test, and `forward_into` / `backward_into` twice with one scratch
        // into junk-filled outputs equal to the allocating calls bit for bit (the image
        // transform's buffers are the scratch's: the second call finds the first's data).
        assert_adjoint(&model, 1.65e-6, 7, 1e-12);
        let gi = *model.input_grid();
        let x = Wavefront::from_field(random_field(gi.n(), 7), gi, 1.65e-6).unwrap();
        let ax = model.forward(&x).unwrap();
        // The forward equals the model's own image path: |A E|^2 is the SCC image.
        let img = model.image(x.field(), true).unwrap();
        for (a, i) in ax.field().iter().zip(img.iter()) {
            assert!((a.norm_sqr() - i).abs() <= 1e-12 * i.abs().max(1e-300) + 1e-300);
        }
    }
}

#[test]
fn science_camera_has_an_adjoint_and_images_the_closed_hole() {
    for angle in [0.0, 30.0] {
        let model = lyot_model(24, 96, 0.95, 3.0, reference_hole(1.5, 0.1, angle));
        let camera = scc::ScienceCamera::new(std::sync::Arc::new(model));
        assert_adjoint(&camera, 1.65e-6, 11, 1e-12);
        let gi = *camera.input_grid();
        let x = Wavefront::from_field(random_field(gi.n(), 5), gi, 1.65e-6).unwrap();
        let ax = camera.forward(&x).unwrap();
        // |A E|^2 is the science image (reference hole closed).
        let img = camera.model().image(x.field(), false).unwrap();
        for (a, i) in ax.field().iter().zip(img.iter()) {
            assert!((a.norm_sqr() - i).abs() <= 1e-12 * i.abs().max(1e-300) + 1e-300);
        }
    }
}

#[test]
fn interaction_matrix_column_from_the_operator_equals_the_linear_response() {
    let model = lyot_model(32, 128, 0.95, 3.0, reference_hole(1.5, 0.08, 0.0));
    let region = half_dh(&model, 2.0, 10.0, 10.0);
    let ex = model.extractor(&region).unwrap();
    let e0 = field(&model, &phase_screen(&model, 0.05, 8.0, 3));
    let lr = LinearResponse::new(&model, &ex, e0.clone()).unwrap();
    let mut s = lr.make_scratch();
    let modes = FourierModeSet::half_nyquist(16, 0.0, 0.5).unwrap();
    let grid = *model.grid();
    let wl = model.wavelength();
    let a0 = model
        .forward(&Wavefront::from_field(e0.clone(), grid, wl).unwrap())
        .unwrap();
    let amplitude = 0.08;
    // Every mode: the fast path is the model's Jacobian of I-, one propagation per mode.
    for k in 0..modes.len() {
        let phi = modes.modes()[k].phase_map(&grid);
        let de: Array2<Complex64> = ndarray::Zip::from(&e0)
            .and(&phi)
            .map_collect(|e, p| e * Complex64::new(0.0, amplitude * p));
        let exact = lr.response(&de, &mut s).unwrap().to_vec();
        // d(image) = 2 Re(conj(A E0) A dE), through the operator.
        let da = model
            .forward(&Wavefront::from_field(de, grid, wl).unwrap())
            .unwrap();
        let d_image = ndarray::Zip::from(a0.field())
            .and(da.field())
            .map_collect(|a, d| 2.0 * (a.conj() * d).re);
        let from_model = ex.extract_dh(&d_image).unwrap();
        let r = rel(&from_model, &exact);
        assert!(r < 1e-10, "mode {k}: relative difference {r:e}");
    }
}

#[test]
fn the_frame_path_with_reused_buffers_gives_the_allocating_image_bit_for_bit() {
    let model = lyot_model(24, 96, 0.95, 3.0, reference_hole(1.5, 0.1, 20.0));
    let (a, b) = (
        field(&model, &phase_screen(&model, 0.05, 6.0, 1)),
        field(&model, &phase_screen(&model, 0.08, 4.0, 2)),
    );
    let n = model.image_size();
    let mut scratch = model.make_image_scratch();
    let mut out = Array2::from_elem((n, n), f64::NAN);
    // A first image leaves its data in every buffer; the next ones must not see it.
    model
        .image_with_scratch(&b, true, &mut scratch, &mut out)
        .unwrap();
    for hole_open in [true, false, true] {
        out.fill(-7.0);
        model
            .image_with_scratch(&a, hole_open, &mut scratch, &mut out)
            .unwrap();
        assert_eq!(out, model.image(&a, hole_open).unwrap());
    }
    let mut wrong = Array2::zeros((n - 1, n));
    assert!(model
        .image_with_scratch(&a, true, &mut scratch, &mut wrong)
        .is_err());
}
