//! Every optimised FFT path agrees with the straightforward one it replaces. The
//! two-pass fused propagator (column blocks, zero padding and phase factors fused, row groups,
//! no separate transpose) against a naive DFT and against the unfused reference (pad, phase,
//! full 2D FFT with transposes, phase: `testkit::reference_fft`), forward and backward; and the
//! f32 propagator against the f64 one to the stated f32 tolerance. Sizes run past one column
//! block (128 c64 / 256 c32 columns through the tiles, 32 / 64 in place) and one row group
//! (16 rows), with partial blocks and odd sizes, so every edge of the blocking is exercised; the in-place kernel against junk in its
//! output, and its streaming stores at the sizes that use them.

use ndarray::Array2;
use num_complex::{Complex, Complex64};
use optics_core::testkit::{
    assert_field_close, max_relative_difference, naive_dft, random_field, reference_fft,
};
use optics_core::{FftPropagator, Grid, Operator, Precision, Wavefront};
use proptest::prelude::*;

/// f32 tolerance, relative to the peak of the f64 result: f32 rounding (6e-8) times the
/// growth of a length-N FFT's error (~ sqrt(log2 N)) and the conversions, with margin.
const F32_TOL: f64 = 2e-6;

fn field(p: usize, seed: u64) -> Wavefront {
    let g = Grid::pupil_across(p).unwrap();
    Wavefront::from_field(random_field(p, seed), g, 1e-6).unwrap()
}

proptest! {
    #![proptest_config(optics_core::testkit::fixed_seed_config(12, 0x5eed0102, "proptest-regressions/fft_fast_paths.txt"))]

    #[test]
    fn fused_forward_equals_the_naive_dft(p in 20usize..44, extra in 0usize..30, seed in any::<u64>()) {
        let wf = field(p, seed);
        let fft = FftPropagator::new(wf.grid(), p + extra).unwrap();
        let mut out = fft.output_wavefront(1e-6).unwrap();
        fft.forward_into(&wf, &mut out, &mut Operator::make_scratch(&fft)).unwrap();
        assert_field_close(out.field(), &naive_dft(&wf, fft.output_grid()), 1e-11);
    }

    #[test]
    fn fused_paths_equal_the_unfused_reference(p in 8usize..300, q in 1.0f64..2.5, seed in any::<u64>()) {
        let wf = field(p, seed);
        let n = ((p as f64) * q).round() as usize;
        let fft = FftPropagator::new(wf.grid(), n).unwrap();
        let mut out = fft.output_wavefront(1e-6).unwrap();
        fft.forward_into(&wf, &mut out, &mut Operator::make_scratch(&fft)).unwrap();
        let reference = reference_fft(wf.field(), wf.grid(), fft.output_grid(), false);
        assert_field_close(out.field(), &reference, 1e-12);
        // Intensity: |.|^2 fused into the last pass.
        let img = fft.intensity(&wf).unwrap();
        let peak = reference.iter().map(|c| c.norm_sqr()).fold(0.0, f64::max);
        let d = img.iter().zip(reference.iter()).map(|(a, b)| (a - b.norm_sqr()).abs()).fold(0.0, f64::max);
        prop_assert!(d <= 1e-12 * peak, "intensity differs by {d:e} of the peak");
        // Backward: the adjoint, against the reference adjoint of an arbitrary focal field.
        let y = Wavefront::from_field(random_field(n, seed ^ 5), *fft.output_grid(), 1e-6).unwrap();
        let mut back = Wavefront::zeros(*wf.grid(), 1e-6).unwrap();
        fft.backward_into(&y, &mut back, &mut Operator::make_scratch(&fft)).unwrap();
        let reference = reference_fft(y.field(), wf.grid(), fft.output_grid(), true);
        assert_field_close(back.field(), &reference, 1e-12);
    }

    #[test]
    fn f32_agrees_with_f64_to_the_stated_tolerance(p in 8usize..300, q in 1.0f64..2.5, seed in any::<u64>()) {
        let wf = field(p, seed);
        let n = ((p as f64) * q).round() as usize;
        let f64p = FftPropagator::new(wf.grid(), n).unwrap();
        let f32p = FftPropagator::<f32>::in_precision(wf.grid(), n).unwrap();
        prop_assert_eq!(f32p.precision(), Precision::F32);
        prop_assert_eq!(f32p.output_grid(), f64p.output_grid());
        let (mut a, mut b) = (f64p.output_wavefront(1e-6).unwrap(), f64p.output_wavefront(1e-6).unwrap());
        f64p.forward_into(&wf, &mut a, &mut Operator::make_scratch(&f64p)).unwrap();
        f32p.forward_into(&wf, &mut b, &mut Operator::make_scratch(&f32p)).unwrap();
        let d = max_relative_difference(b.field(), a.field());
        prop_assert!(d < F32_TOL && d > 0.0, "f32 forward differs by {d:e}");
        // Unitary in f32 too, to f32 rounding.
        let rel = (b.power() - wf.power()).abs() / wf.power();
        prop_assert!(rel < 1e-5, "f32 Parseval {rel:e}");
        let (i64, i32) = (f64p.intensity(&wf).unwrap(), f32p.intensity(&wf).unwrap());
        let peak = i64.iter().cloned().fold(0.0, f64::max);
        let d = i32.iter().zip(i64.iter()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        prop_assert!(d < 2.0 * F32_TOL * peak, "f32 intensity differs by {d:e} of the peak");
        let (mut ba, mut bb) = (Wavefront::zeros(*wf.grid(), 1e-6).unwrap(), Wavefront::zeros(*wf.grid(), 1e-6).unwrap());
        f64p.backward_into(&a, &mut ba, &mut Operator::make_scratch(&f64p)).unwrap();
        f32p.backward_into(&a, &mut bb, &mut Operator::make_scratch(&f32p)).unwrap();
        let d = max_relative_difference(bb.field(), ba.field());
        prop_assert!(d < F32_TOL, "f32 backward differs by {d:e}");
    }

    #[test]
    fn f32_scratch_paths_and_the_array_path_agree_despite_junk(p in 8usize..300, extra in 0usize..70, seed in any::<u64>()) {
        let wf = field(p, seed);
        let n = p + extra;
        let f32p = FftPropagator::<f32>::in_precision(wf.grid(), n).unwrap();
        let mut clean = f32p.output_wavefront(1e-6).unwrap();
        f32p.forward_into(&wf, &mut clean, &mut Operator::make_scratch(&f32p)).unwrap();
        let mut s = f32p.make_scratch();
        let mut out = f32p.output_wavefront(1e-6).unwrap();
        f32p.forward_with_scratch(&field(p, seed ^ 9), &mut out, &mut s).unwrap();
        let mut back = Wavefront::zeros(*wf.grid(), 1e-6).unwrap();
        f32p.backward_with_scratch(&out, &mut back, &mut s).unwrap();
        out.field_mut().fill(Complex64::new(f64::NAN, 1.0));
        f32p.forward_with_scratch(&wf, &mut out, &mut s).unwrap();
        prop_assert_eq!(out.field(), clean.field());
        // The working-precision array path computes the same numbers from the rounded input.
        let input: Array2<Complex<f32>> = wf.field().mapv(|c| Complex::new(c.re as f32, c.im as f32));
        let mut arr = Array2::from_elem((n, n), Complex::new(f32::NAN, 0.0));
        f32p.forward_array_with_scratch(&input, &mut arr, &mut s).unwrap();
        let widened = arr.mapv(|c| Complex64::new(c.re as f64, c.im as f64));
        prop_assert_eq!(&widened, clean.field());
    }
}

#[test]
fn non_standard_layout_is_an_error_not_a_panic() {
    let wf = field(16, 1);
    let fft = FftPropagator::new(wf.grid(), 32).unwrap();
    let mut s = fft.make_scratch();
    // A wavefront is always in standard layout (its field is private); a bare output array in
    // another layout must be refused.
    let mut img = Array2::zeros((32, 32)).reversed_axes();
    assert!(fft.intensity_with_scratch(&wf, &mut img, &mut s).is_err());
    let f32p = FftPropagator::<f32>::in_precision(wf.grid(), 32).unwrap();
    let mut s32 = f32p.make_scratch();
    let a = Array2::zeros((16, 16));
    let mut wrong = Array2::zeros((31, 31));
    assert!(f32p
        .forward_array_with_scratch(&a, &mut wrong, &mut s32)
        .is_err());
    // A scratch made for another size is refused too.
    assert!(f32p
        .forward_array_with_scratch(
            &a,
            &mut Array2::zeros((32, 32)),
            &mut FftPropagator::<f32>::in_precision(wf.grid(), 40)
                .unwrap()
                .make_scratch()
        )
        .is_err());
}

#[test]
fn several_blocks_and_groups_in_both_precisions() {
    // 300 input columns: three c64 blocks (the last partial), two c32 blocks; 515 output rows:
    // 32 full row groups and a partial one.
    let wf = field(300, 42);
    let f64p = FftPropagator::new(wf.grid(), 515).unwrap();
    let f32p = FftPropagator::<f32>::in_precision(wf.grid(), 515).unwrap();
    let reference = reference_fft(wf.field(), wf.grid(), f64p.output_grid(), false);
    let mut out = f64p.output_wavefront(1e-6).unwrap();
    f64p.forward_into(&wf, &mut out, &mut Operator::make_scratch(&f64p))
        .unwrap();
    assert_field_close(out.field(), &reference, 1e-12);
    f32p.forward_into(&wf, &mut out, &mut Operator::make_scratch(&f32p))
        .unwrap();
    assert_field_close(out.field(), &reference, F32_TOL);
    let mut back = Wavefront::zeros(*wf.grid(), 1e-6).unwrap();
    f32p.backward_into(&out, &mut back, &mut Operator::make_scratch(&f32p))
        .unwrap();
    assert_field_close(back.field(), wf.field(), F32_TOL);
}

proptest! {
    #![proptest_config(optics_core::testkit::fixed_seed_config(8, 0x5eed0102, "proptest-regressions/fft_fast_paths.txt"))]

    /// The in-place forward kernel (f64 wavefronts, f32 arrays) overwrites whatever the output
    /// held, the zero columns of a padded transform included, at even `N` (input factor as a
    /// half shift) and odd `N` (multiplied).
    #[test]
    fn in_place_forward_ignores_junk_in_the_output(p in 8usize..200, extra in 0usize..60, seed in any::<u64>()) {
        let wf = field(p, seed);
        let n = p + extra;
        let fft = FftPropagator::new(wf.grid(), n).unwrap();
        let mut clean = fft.output_wavefront(1e-6).unwrap();
        fft.forward_into(&wf, &mut clean, &mut Operator::make_scratch(&fft)).unwrap();
        let mut s = fft.make_scratch();
        let mut out = fft.output_wavefront(1e-6).unwrap();
        out.field_mut().fill(Complex64::new(f64::NAN, f64::INFINITY));
        fft.forward_with_scratch(&wf, &mut out, &mut s).unwrap();
        prop_assert_eq!(out.field(), clean.field());
        let reference = reference_fft(wf.field(), wf.grid(), fft.output_grid(), false);
        assert_field_close(out.field(), &reference, 1e-12);
    }
}

/// Outputs of at least `STREAM_MIN_BYTES` (32 MiB, crate-private; its unit test checks that
/// both sizes here reach it) are written by the column pass with streaming stores: the same
/// numbers as the reference, in f64 (1500^2 c64, 36 MB) and in f32 (2048^2 c32, 32 MiB),
/// padded so that only some columns are streamed and the rest zeroed later.
#[test]
fn streamed_outputs_equal_the_reference() {
    let wf = field(1000, 7);
    let f64p = FftPropagator::new(wf.grid(), 1500).unwrap();
    let mut out = f64p.output_wavefront(1e-6).unwrap();
    out.field_mut().fill(Complex64::new(f64::NAN, 0.0));
    let mut s = f64p.make_scratch();
    f64p.forward_with_scratch(&wf, &mut out, &mut s).unwrap();
    let reference = reference_fft(wf.field(), wf.grid(), f64p.output_grid(), false);
    // 1e-11, not 1e-12: the reference's input factors are `exp(i x)` at arguments up to
    // ~5e3 rad here, each rounded to ~x eps = 1e-12, where the kernel uses exact +-1 (measured
    // 2.0e-12).
    assert_field_close(out.field(), &reference, 1e-11);

    let wf = field(700, 8);
    let f32p = FftPropagator::<f32>::in_precision(wf.grid(), 2048).unwrap();
    let input: Array2<Complex<f32>> = wf.field().mapv(|c| Complex::new(c.re as f32, c.im as f32));
    let mut arr = Array2::from_elem((2048, 2048), Complex::new(f32::NAN, 0.0));
    let mut s = f32p.make_scratch();
    f32p.forward_array_with_scratch(&input, &mut arr, &mut s)
        .unwrap();
    let f64p = FftPropagator::new(wf.grid(), 2048).unwrap();
    let mut reference = f64p.output_wavefront(1e-6).unwrap();
    f64p.forward_into(&wf, &mut reference, &mut Operator::make_scratch(&f64p))
        .unwrap();
    let widened = arr.mapv(|c| Complex64::new(c.re as f64, c.im as f64));
    assert_field_close(&widened, reference.field(), F32_TOL);
}
