//! Criterion benchmarks of the hot paths of optics-core: a 2048x2048 c64 FFT-based PSF.

use criterion::{criterion_main, Criterion};
use optics_core::{FftPropagator, Grid, Wavefront};

fn psf_2048(c: &mut Criterion) {
    let g = Grid::pupil_across(512).unwrap();
    let wf = Wavefront::flat(g, 1e-6).unwrap();
    let fft = FftPropagator::new(&g, 2048).unwrap();
    let mut scratch = fft.make_scratch();
    let mut out = ndarray::Array2::zeros((2048, 2048));
    let mut group = c.benchmark_group("psf");
    group.sample_size(10);
    group.bench_function("psf_512_in_2048", |b| {
        b.iter(|| {
            fft.intensity_with_scratch(&wf, &mut out, &mut scratch)
                .unwrap()
        })
    });
    group.finish();
}

mod group {
    criterion::criterion_group!(benches, super::psf_2048);
}
criterion_main!(group::benches);
