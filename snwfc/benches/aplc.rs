//! The APLC hot paths at the paper's section 3 size: one propagation (253-px GPI pupil,
//! 5.6 lambda/D mask by MFT, 1012 x 1012 image by one FFT) and the apodizer design.
//! Goal: one propagation under 40 ms. Benchmarks never assert times.

// `criterion_group!` defines a public function that cannot carry a doc comment.
#![allow(missing_docs)]

use coronagraph::{Aplc, FocalPlaneMask};
use criterion::{criterion_group, criterion_main, Criterion};
use ndarray::Array2;
use optics_core::AmplitudeMask;
use snwfc::coronagraph::CoronagraphConfig;

/// The paper's coronagraph ([`CoronagraphConfig::gpi_paper`]) with its pupil mask and focal mask,
/// for timing the design again.
fn gpi_aplc() -> (CoronagraphConfig, Aplc, AmplitudeMask, FocalPlaneMask) {
    let config = CoronagraphConfig::gpi_paper();
    let setup = config.build().unwrap();
    let pupil = AmplitudeMask::new(setup.grid, setup.pupil.clone()).unwrap();
    let fpm = config.coronagraph.focal_mask.build().unwrap();
    (config, setup.aplc, pupil, fpm)
}

fn bench(c: &mut Criterion) {
    let (config, aplc, pupil, fpm) = gpi_aplc();
    let wl = config.wavelength_m.get();
    let star = aplc.entrance(wl).unwrap();
    let mut s = aplc.make_scratch(wl).unwrap();
    let mut img = Array2::zeros((1012, 1012));
    let mut g = c.benchmark_group("aplc_gpi_253_to_1012");
    g.sample_size(20);
    g.bench_function("image", |b| {
        b.iter(|| aplc.image_with_scratch(&star, &mut img, &mut s).unwrap())
    });
    let mut lyot = optics_core::Wavefront::zeros(*aplc.lyot_grid(), wl).unwrap();
    g.bench_function("lyot_field_only", |b| {
        b.iter(|| {
            aplc.lyot_field_with_scratch(&star, &mut lyot, &mut s)
                .unwrap()
        })
    });
    g.sample_size(10);
    g.bench_function("apodizer_design_6_per_lambda_d", |b| {
        b.iter(|| config.coronagraph.apodizer.build(&pupil, &fpm).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
