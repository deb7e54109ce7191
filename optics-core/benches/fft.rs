//! Criterion benchmarks of the hot paths of optics-core: the full 2048x2048 FFT propagation
//! (c64 through wavefronts, c32 through f32 arrays) and the 512-px-pupil PSF in 2048 (f64 and
//! f32 FFT). The repository's `bench/` tool, `snwfc-bench --only fft --fftw target/fftw_bench`,
//! puts the same work next to FFTW in one run. Benchmarks never assert times.

use criterion::{criterion_main, Criterion};
use ndarray::Array2;
use num_complex::{Complex, Complex64};
use optics_core::{FftPropagator, Grid, Wavefront};

fn fft_2048(c: &mut Criterion) {
    let g = Grid::pupil_across(2048).unwrap();
    let wf = Wavefront::from_field(
        Array2::from_elem((2048, 2048), Complex64::new(0.5, 0.25)),
        g,
        1e-6,
    )
    .unwrap();
    let mut group = c.benchmark_group("fft_2048");
    group.sample_size(10);
    let fft = FftPropagator::new(&g, 2048).unwrap();
    let mut s = fft.make_scratch();
    let mut out = fft.output_wavefront(1e-6).unwrap();
    group.bench_function("c64_forward", |b| {
        b.iter(|| fft.forward_with_scratch(&wf, &mut out, &mut s).unwrap())
    });
    let mut back = Wavefront::zeros(g, 1e-6).unwrap();
    group.bench_function("c64_backward", |b| {
        b.iter(|| fft.backward_with_scratch(&out, &mut back, &mut s).unwrap())
    });
    drop(s);
    let f32p = FftPropagator::<f32>::in_precision(&g, 2048).unwrap();
    let mut s32 = f32p.make_scratch();
    let input = Array2::from_elem((2048, 2048), Complex::<f32>::new(0.5, 0.25));
    let mut out32 = Array2::from_elem((2048, 2048), Complex::<f32>::new(0.0, 0.0));
    group.bench_function("c32_forward_array", |b| {
        b.iter(|| {
            f32p.forward_array_with_scratch(&input, &mut out32, &mut s32)
                .unwrap()
        })
    });
    group.finish();
}

fn psf_2048(c: &mut Criterion) {
    let g = Grid::pupil_across(512).unwrap();
    let wf = Wavefront::flat(g, 1e-6).unwrap();
    let mut out = Array2::zeros((2048, 2048));
    let mut group = c.benchmark_group("psf");
    group.sample_size(10);
    let fft = FftPropagator::new(&g, 2048).unwrap();
    let mut scratch = fft.make_scratch();
    group.bench_function("psf_512_in_2048", |b| {
        b.iter(|| {
            fft.intensity_with_scratch(&wf, &mut out, &mut scratch)
                .unwrap()
        })
    });
    let f32p = FftPropagator::<f32>::in_precision(&g, 2048).unwrap();
    let mut s32 = f32p.make_scratch();
    group.bench_function("psf_512_in_2048_f32", |b| {
        b.iter(|| {
            f32p.intensity_with_scratch(&wf, &mut out, &mut s32)
                .unwrap()
        })
    });
    group.finish();
}

mod group {
    criterion::criterion_group!(benches, super::fft_2048, super::psf_2048);
}
criterion_main!(group::benches);
