//! Physics checks of the coronagraph operators: the adjoint of each (`<A x, y> = <x, A* y>`,
//! to 1e-12 relative, on random complex fields and small grids), and the one Lyot kernel
//! against a brute-force Babinet propagation through explicit DFT sums.

use coronagraph::{Aplc, Apodizer, FocalPlaneMask, LyotKernel, LyotStop, PerfectCoronagraph};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::testkit::random_field;
use optics_core::{AmplitudeMask, Grid, Operator, Wavefront};

/// The dot-product test (1e-12 relative) and the scratch-reusing path against the allocating
/// one, at the H band.
fn assert_adjoint(op: &dyn Operator, seed: u64) {
    optics_core::testkit::assert_adjoint(op, 1.65e-6, seed, 1e-12);
}

fn small_aplc(p: usize, l: usize) -> Aplc {
    let grid = Grid::pupil_across(p).unwrap();
    let pupil = AmplitudeMask::new(grid, pupil::circular_pupil(&grid, 2).unwrap()).unwrap();
    let apod = Array2::from_shape_fn((p, p), |(r, c)| 0.5 + 0.5 * ((r * 3 + c) % 7) as f64 / 7.0);
    let lyot = coronagraph::lyot_grid_for(&grid, l).unwrap();
    let stop = Array2::from_shape_fn((l, l), |(r, c)| ((r + 2 * c) % 5) as f64 / 4.0);
    Aplc::new(
        pupil,
        Apodizer::new(grid, apod).unwrap(),
        FocalPlaneMask::occulting_disk(3.0, 3.0).unwrap(),
        LyotStop::new(lyot, stop).unwrap(),
        2 * l,
    )
    .unwrap()
}

#[test]
fn aplc_and_its_kernel_have_adjoints() {
    for (p, l) in [(16, 16), (16, 22)] {
        let aplc = small_aplc(p, l);
        assert_adjoint(aplc.kernel(), 11);
        assert_adjoint(&aplc, 21);
    }
}

#[test]
fn perfect_coronagraph_has_an_adjoint() {
    let grid = Grid::pupil_across(16).unwrap();
    let pupil = AmplitudeMask::new(grid, pupil::circular_pupil(&grid, 2).unwrap()).unwrap();
    assert_adjoint(&PerfectCoronagraph::new(pupil, 40).unwrap(), 31);
}

#[test]
fn kernel_equals_a_brute_force_babinet_propagation() {
    // Physics check: E_L(x) = a E(x) - sum_u b(u) exp(2 pi i u x) sum_x' a E(x') exp(-2 pi i
    // u x') dx du, evaluated as explicit sums, on a Lyot grid larger than the entrance grid.
    let (p, l) = (12, 16);
    let grid = Grid::pupil_across(p).unwrap();
    let lyot = coronagraph::lyot_grid_for(&grid, l).unwrap();
    let apod = Array2::from_shape_fn((p, p), |(r, c)| 1.0 - 0.02 * (r + c) as f64);
    let fpm = FocalPlaneMask::occulting_disk(2.5, 2.0).unwrap();
    let (fg, b) = (*fpm.grid(), fpm.blocked().clone());
    let kernel =
        LyotKernel::new(grid, Apodizer::new(grid, apod.clone()).unwrap(), fpm, lyot).unwrap();
    let e = Wavefront::from_field(random_field(p, 5), grid, 1e-6).unwrap();
    let got = kernel.forward(&e).unwrap();
    let m = fg.n();
    let ae = Array2::from_shape_fn((p, p), |(r, c)| e.field()[[r, c]] * apod[[r, c]]);
    let w = grid.pixel_scale() * fg.pixel_scale();
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut focal = Array2::<Complex64>::zeros((m, m));
    for ((kv, ku), f) in focal.indexed_iter_mut() {
        for ((r, c), v) in ae.indexed_iter() {
            let ph = -two_pi * (fg.coord(ku) * grid.coord(c) + fg.coord(kv) * grid.coord(r));
            *f += v * Complex64::from_polar(w, ph);
        }
        *f *= b[[kv, ku]];
    }
    let off = (l - p) / 2;
    for ((r, c), g) in got.field().indexed_iter() {
        let mut want = Complex64::default();
        for ((kv, ku), f) in focal.indexed_iter() {
            let ph = two_pi * (fg.coord(ku) * lyot.coord(c) + fg.coord(kv) * lyot.coord(r));
            want -= f * Complex64::from_polar(w, ph);
        }
        if (off..off + p).contains(&r) && (off..off + p).contains(&c) {
            want += ae[[r - off, c - off]];
        }
        assert!((g - want).norm() < 1e-12, "({r}, {c}): {g} vs {want}");
    }
}
