//! Properties of the propagators: Parseval, agreement with a naive DFT, MFT = FFT, adjointness,
//! allocation-free paths equal to the allocating ones with junk in the scratch.

use ndarray::Array2;
use num_complex::Complex64;
use optics_core::testkit::{assert_field_close, naive_dft, random_field};
use optics_core::{FftPropagator, FocalPoints, Grid, MftPropagator, Operator, Wavefront};
use proptest::prelude::*;

fn inner(a: &Array2<Complex64>, b: &Array2<Complex64>) -> Complex64 {
    a.iter().zip(b.iter()).map(|(x, y)| x.conj() * y).sum()
}

/// A random field on a `p`-pixel pupil, the FFT propagator padding it to `p * q`, and the
/// field's forward transform by the allocating path.
fn random_fft(p: usize, q: usize, seed: u64) -> (Grid, Wavefront, FftPropagator, Wavefront) {
    let g = Grid::pupil_across(p).unwrap();
    let wf = Wavefront::from_field(random_field(p, seed), g, 1e-6).unwrap();
    let fft = FftPropagator::new(&g, p * q).unwrap();
    let mut out = fft.output_wavefront(1e-6).unwrap();
    fft.forward_into(&wf, &mut out, &mut Operator::make_scratch(&fft))
        .unwrap();
    (g, wf, fft, out)
}

proptest! {
    #![proptest_config(optics_core::testkit::fixed_seed_config(24, 0x5eed0101, "proptest-regressions/propagators.txt"))]

    #[test]
    fn fft_is_unitary_and_equals_the_naive_dft(p in 3usize..14, q in 2usize..5, seed in any::<u64>()) {
        let (_, wf, fft, out) = random_fft(p, q, seed);
        let rel = (out.power() - wf.power()).abs() / wf.power();
        prop_assert!(rel < 1e-10, "Parseval broken: {rel:e}");
        let reference = naive_dft(&wf, fft.output_grid());
        assert_field_close(out.field(), &reference, 1e-11);
    }

    #[test]
    fn mft_is_unitary_on_the_fft_sampling_and_equals_the_fft(p in 3usize..14, q in 2usize..5, seed in any::<u64>()) {
        let (g, wf, fft, a) = random_fft(p, q, seed);
        let mft = MftPropagator::new(&g, fft.output_grid()).unwrap();
        let mut b = fft.output_wavefront(1e-6).unwrap();
        mft.forward_into(&wf, &mut b, &mut Operator::make_scratch(&mft)).unwrap();
        let rel = (b.power() - wf.power()).abs() / wf.power();
        prop_assert!(rel < 1e-10, "MFT Parseval broken: {rel:e}");
        assert_field_close(b.field(), a.field(), 1e-11);
    }

    #[test]
    fn mft_on_any_sampling_equals_the_naive_dft(p in 3usize..12, m in 1usize..12, du in 0.05f64..1.5, seed in any::<u64>()) {
        let g = Grid::pupil_across(p).unwrap();
        let focal = Grid::focal_centred(m, du).unwrap();
        let wf = Wavefront::from_field(random_field(p, seed), g, 1e-6).unwrap();
        let mft = MftPropagator::new(&g, &focal).unwrap();
        let mut out = Wavefront::zeros(focal, 1e-6).unwrap();
        mft.forward_into(&wf, &mut out, &mut Operator::make_scratch(&mft)).unwrap();
        assert_field_close(out.field(), &naive_dft(&wf, &focal), 1e-11);
    }

    #[test]
    fn backward_is_the_adjoint(p in 3usize..12, q in 2usize..4, s1 in any::<u64>(), s2 in any::<u64>()) {
        let g = Grid::pupil_across(p).unwrap();
        let x = Wavefront::from_field(random_field(p, s1), g, 1e-6).unwrap();
        let fft = FftPropagator::new(&g, p * q + 1).unwrap();
        let y = Wavefront::from_field(random_field(p * q + 1, s2), *fft.output_grid(), 1e-6).unwrap();
        let mft = MftPropagator::new(&g, &Grid::focal_centred(7, 0.37).unwrap()).unwrap();
        let ym = Wavefront::from_field(random_field(7, s2 ^ 1), *mft.output_grid(), 1e-6).unwrap();
        for (prop, yy) in [(&fft as &dyn Operator, &y), (&mft as &dyn Operator, &ym)] {
            let mut ax = Wavefront::zeros(*prop.output_grid(), 1e-6).unwrap();
            let mut aty = Wavefront::zeros(g, 1e-6).unwrap();
            prop.forward_into(&x, &mut ax, &mut prop.make_scratch()).unwrap();
            prop.backward_into(yy, &mut aty, &mut prop.make_scratch()).unwrap();
            let lhs = inner(ax.field(), yy.field());
            let rhs = inner(x.field(), aty.field());
            prop_assert!((lhs - rhs).norm() < 1e-10 * lhs.norm().max(1.0), "{lhs} vs {rhs}");
        }
    }

    #[test]
    fn with_scratch_paths_agree_with_allocating_paths_despite_junk(p in 4usize..12, q in 2usize..4, seed in any::<u64>()) {
        let (g, wf, fft, clean) = random_fft(p, q, seed);
        // Junk scratch: fill it by running on an unrelated field first.
        let mut scratch = fft.make_scratch();
        let junk = Wavefront::from_field(random_field(p, seed ^ 0xdead), g, 1e-6).unwrap();
        let mut out = fft.output_wavefront(1e-6).unwrap();
        fft.forward_with_scratch(&junk, &mut out, &mut scratch).unwrap();
        let mut back = Wavefront::zeros(g, 1e-6).unwrap();
        fft.backward_with_scratch(&out, &mut back, &mut scratch).unwrap();
        out.field_mut().fill(Complex64::new(f64::NAN, 7.0));
        fft.forward_with_scratch(&wf, &mut out, &mut scratch).unwrap();
        prop_assert_eq!(out.field(), clean.field());
        let mut intensity = Array2::from_elem((p * q, p * q), f64::NAN);
        fft.intensity_with_scratch(&wf, &mut intensity, &mut scratch).unwrap();
        let reference = clean.intensity();
        prop_assert!(intensity.iter().zip(reference.iter()).all(|(a, b)| (a - b).abs() <= 1e-15 * (1.0 + b.abs())));
        // backward inverts forward on the pupil window (unitary, pupil fully inside the image).
        fft.backward_with_scratch(&clean, &mut back, &mut scratch).unwrap();
        assert_field_close(back.field(), wf.field(), 1e-12);
    }

    #[test]
    fn focal_points_equal_fft_pixels(p in 3usize..14, q in 2usize..5, seed in any::<u64>(), kx in 0usize..100, ky in 0usize..100) {
        let g = Grid::pupil_across(p).unwrap();
        let wf = Wavefront::from_field(random_field(p, seed), g, 1e-6).unwrap();
        let fft = FftPropagator::new(&g, p * q).unwrap();
        let mut out = fft.output_wavefront(1e-6).unwrap();
        fft.forward_into(&wf, &mut out, &mut Operator::make_scratch(&fft)).unwrap();
        let fg = *fft.output_grid();
        let (kx, ky) = (kx % fg.n(), ky % fg.n());
        let pts = FocalPoints::new(&g, &[(fg.coord(kx), fg.coord(ky))]).unwrap();
        let v = pts.field(&wf).unwrap()[0] * (fg.pixel_scale() / g.pixel_scale());
        let peak = out.field().iter().map(|c| c.norm()).fold(0.0, f64::max);
        prop_assert!((v - out.field()[[ky, kx]]).norm() < 1e-11 * peak);
    }
}

#[test]
fn grid_mismatch_is_an_error_not_a_panic() {
    let g = Grid::pupil_across(8).unwrap();
    let other = Grid::pupil_across(9).unwrap();
    let fft = FftPropagator::new(&g, 32).unwrap();
    let wf = Wavefront::flat(other, 1e-6).unwrap();
    let mut out = fft.output_wavefront(1e-6).unwrap();
    assert!(fft
        .forward_into(&wf, &mut out, &mut Operator::make_scratch(&fft))
        .is_err());
    assert!(FftPropagator::new(&g, 4).is_err());
    assert!(FftPropagator::with_beam_ratio(&g, 1.5).is_err());
    assert!(FftPropagator::with_beam_ratio(&g, 4.1).is_err());
}
