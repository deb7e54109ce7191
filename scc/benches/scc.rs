//! Criterion benches of the SCC hot paths at the paper's size (253-px GPI pupil and stop,
//! 1012 x 1012 image, hole at 1.5 D, the far half dark hole of the 35.2 lambda/D spot):
//! one calibration mode (exact linear response), the SCC image, the I- extraction at the
//! dark-hole pixels, and the least-squares product with a 1024-mode solution.
//! `cargo bench -p scc`.

use criterion::{criterion_main, Criterion};
use dm::FourierModeSet;
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{AmplitudeMask, Grid};
use scc::{
    classical_lyot, Extractor, HalfDarkHole, InteractionMatrix, LinearResponse, Method,
    Reconstructor, ReferenceHole, Region, Regularisation, SccModel,
};

fn paper_model() -> SccModel {
    let grid = Grid::pupil_across(253).unwrap();
    let pupil = pupil::gpi::pupil(&grid, 2).unwrap();
    let stop = pupil::gpi::lyot_stop_080m12_04().mask(&grid, 2).unwrap();
    let coronagraph = classical_lyot(
        AmplitudeMask::new(grid, pupil).unwrap(),
        stop,
        5.6,
        6.0,
        8,
        1012,
    )
    .unwrap();
    let hole = ReferenceHole::mazoyer(32).unwrap();
    SccModel::new(coronagraph, hole, 1.65e-6, None).unwrap()
}

fn benches(c: &mut Criterion) {
    let model = paper_model();
    let dh = HalfDarkHole::new((35.2, 0.0), 0.0, (0.0, 16.0), 16.0).unwrap();
    let region =
        Region::from_half_dark_hole(&model.image_grid(), &dh, &[((35.2, 0.0), 5.0)], "dh").unwrap();
    let ex = model.extractor(&region).unwrap();
    let modes = FourierModeSet::half_nyquist(32, 0.0, 0.5).unwrap();
    let e0 = model.entrance();
    let lr = LinearResponse::new(&model, &ex, e0.clone()).unwrap();
    let mut s = lr.make_scratch();
    let phi = modes.modes()[300].phase_map(model.grid());
    let de: Array2<Complex64> = ndarray::Zip::from(&e0)
        .and(&phi)
        .map_collect(|e, p| e * Complex64::new(0.0, 0.08 * p));
    let mut g = c.benchmark_group("scc_paper_size");
    g.sample_size(10);
    g.bench_function("calibration_mode_linear_response", |b| {
        b.iter(|| lr.response(&de, &mut s).unwrap().len())
    });
    let img = model.image(&e0, true).unwrap();
    g.bench_function("scc_image_1012", |b| {
        b.iter(|| model.image(&e0, true).unwrap())
    });
    g.bench_function("i_minus_dark_hole", |b| {
        b.iter(|| ex.extract_dh(&img).unwrap())
    });
    let rows = 2 * ex.pixels().len();
    let data: Vec<f64> = (0..rows * 1024)
        .map(|i| ((i * 2654435761) % 1000) as f64 - 500.0)
        .collect();
    let im = InteractionMatrix::from_responses(rows, 1024, data).unwrap();
    let sol = Reconstructor::new(
        &im,
        Regularisation::Truncated { rcond: 1e-4 },
        Method::NormalEquations,
    )
    .unwrap();
    let y = Extractor::measurement(&ex.extract_dh(&img).unwrap());
    g.bench_function("least_squares_1024_modes", |b| {
        b.iter(|| sol.apply(&y).unwrap())
    });
    g.finish();
}

#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(scc_benches, super::benches);
}
use group::scc_benches;
criterion_main!(scc_benches);
