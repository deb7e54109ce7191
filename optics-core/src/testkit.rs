//! Test support shared by every crate (feature `testkit`): proptest strategies, a naive DFT
//! reference, a field comparison and the dot-product test of an operator's adjoint
//! ([`assert_adjoint`], `<A x, y> = <x, A* y>` on random complex inputs).

use crate::grid::Grid;
use crate::operator::Operator;
use crate::wavefront::Wavefront;
use ndarray::Array2;
use num_complex::Complex64;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;

/// A pseudo-random complex field (uniform real and imaginary parts in [-1, 1]) from `seed`.
pub fn random_field(n: usize, seed: u64) -> Array2<Complex64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    Array2::from_shape_fn((n, n), |_| {
        Complex64::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0))
    })
}

/// The propagator convention evaluated by brute force: `F(u_k, v_l) = norm * sum E exp(-2 pi i
/// (u x + v y))` on every pixel of `focal`, with `norm = dx du`.
pub fn naive_dft(wf: &Wavefront, focal: &Grid) -> Array2<Complex64> {
    let g = wf.grid();
    let norm = g.pixel_scale() * focal.pixel_scale();
    let m = focal.n();
    Array2::from_shape_fn((m, m), |(ky, kx)| {
        let (u, v) = (focal.coord(kx), focal.coord(ky));
        let mut s = Complex64::default();
        for ((r, c), e) in wf.field().indexed_iter() {
            let ph = -2.0 * PI * (u * g.coord(c) + v * g.coord(r));
            s += e * Complex64::from_polar(1.0, ph);
        }
        s * norm
    })
}

/// Largest `|a - b|` over two fields, divided by the largest `|b|`.
pub fn max_relative_difference(a: &Array2<Complex64>, b: &Array2<Complex64>) -> f64 {
    let scale = b.iter().map(|c| c.norm()).fold(0.0, f64::max).max(1e-300);
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
        / scale
}

/// Panics unless the two fields agree to `tol` relative to the peak of `b`.
pub fn assert_field_close(a: &Array2<Complex64>, b: &Array2<Complex64>, tol: f64) {
    assert_eq!(a.dim(), b.dim(), "field shapes differ");
    let d = max_relative_difference(a, b);
    assert!(
        d <= tol,
        "fields differ by {d:e} relative to the peak (tolerance {tol:e})"
    );
}

/// The workspace's proptest configuration: `cases` cases drawn from the fixed seed `seed` (every
/// run draws the same cases), failures persisted in `regressions` (a path relative
/// to the crate, e.g. `"proptest-regressions/product.txt"`).
pub fn fixed_seed_config(cases: u32, seed: u64, regressions: &'static str) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct(regressions),
        )),
        ..ProptestConfig::default()
    }
}

/// Strategy: a pupil size in `lo..=hi` and a seed.
pub fn pupil_size_and_seed(lo: usize, hi: usize) -> impl Strategy<Value = (usize, u64)> {
    (lo..=hi, any::<u64>())
}

/// Strategy: a sine wave `(amplitude rad, angle deg, cpa, phase rad)` with cpa in
/// `cpa_lo..cpa_hi`.
pub fn sine_wave_params(
    max_amplitude: f64,
    cpa_lo: f64,
    cpa_hi: f64,
) -> impl Strategy<Value = (f64, f64, f64, f64)> {
    (
        0.0..max_amplitude,
        -180.0..180.0f64,
        cpa_lo..cpa_hi,
        -PI..PI,
    )
}

/// The zero-padded FFT propagation done the straightforward way, as the reference for the
/// fused [`crate::FftPropagator`]: embed the pupil field at offset `(N - P) / 2` of an `N x N`
/// array, multiply by the input phase, a plain 2D FFT (every row, a full transpose, every row
/// again, a transpose back), multiply by the output phase and `dx du`. The phases come from
/// the grids' coordinates: with `u_k = u_0 + k du`, `x_c = x_0 + c dx` and `du dx = 1 / N`,
/// `u_k x_c = k m / N + u_0 (x_0 + c dx) + k (du x_0 - off / N)` for the padded index
/// `m = c + off`. `inverse` gives the adjoint (focal `N x N` -> pupil `P x P`).
pub fn reference_fft(
    field: &Array2<Complex64>,
    pupil: &Grid,
    focal: &Grid,
    inverse: bool,
) -> Array2<Complex64> {
    let (p, n) = (pupil.n(), focal.n());
    let off = (n - p) / 2;
    let (u0, x0, dx, du) = (
        focal.coord(0),
        pupil.coord(0),
        pupil.pixel_scale(),
        focal.pixel_scale(),
    );
    let sign = if inverse { -1.0 } else { 1.0 };
    let g = |c: usize| Complex64::from_polar(1.0, -sign * 2.0 * PI * u0 * (x0 + c as f64 * dx));
    let f = |k: usize| {
        Complex64::from_polar(
            1.0,
            -sign * 2.0 * PI * k as f64 * (du * x0 - off as f64 / n as f64),
        )
    };
    let mut planner = rustfft::FftPlanner::new();
    let plan = if inverse {
        planner.plan_fft_inverse(n)
    } else {
        planner.plan_fft_forward(n)
    };
    let mut a = Array2::<Complex64>::zeros((n, n));
    if inverse {
        for ((ky, kx), v) in field.indexed_iter() {
            a[[ky, kx]] = v * f(kx) * f(ky);
        }
    } else {
        for ((r, c), v) in field.indexed_iter() {
            a[[r + off, c + off]] = v * g(c) * g(r);
        }
    }
    for _ in 0..2 {
        for mut row in a.rows_mut() {
            let mut v = row.to_vec();
            plan.process(&mut v);
            row.assign(&ndarray::Array1::from(v));
        }
        a = a.t().to_owned();
    }
    let norm = dx * du;
    if inverse {
        Array2::from_shape_fn((p, p), |(r, c)| a[[r + off, c + off]] * g(c) * g(r) * norm)
    } else {
        Array2::from_shape_fn((n, n), |(ky, kx)| a[[ky, kx]] * f(kx) * f(ky) * norm)
    }
}

/// A pseudo-random wavefront on `grid` at `wavelength` (samples as [`random_field`]).
pub fn random_wavefront(grid: Grid, wavelength: f64, seed: u64) -> Wavefront {
    Wavefront::from_field(random_field(grid.n(), seed), grid, wavelength)
        .expect("the field has the grid's shape and the wavelength is checked by the caller")
}

/// The inner product `<a, b> = sum a conj(b)` of two fields.
pub fn inner_product(a: &Wavefront, b: &Wavefront) -> Complex64 {
    a.as_slice()
        .iter()
        .zip(b.as_slice())
        .map(|(x, y)| x * y.conj())
        .sum()
}

/// The dot-product test of an operator's adjoint on random complex inputs: with `x` random on
/// the input grid and `y` random on the output grid (both from `seed`, at `wavelength`),
/// returns `|<A x, y> - <x, A* y>| / max(|<A x, y>|, |<x, A* y>|)`.
pub fn adjoint_mismatch(op: &dyn Operator, wavelength: f64, seed: u64) -> crate::Result<f64> {
    let x = random_wavefront(*op.input_grid(), wavelength, seed);
    let y = random_wavefront(*op.output_grid(), wavelength, seed ^ 0x9e37_79b9_7f4a_7c15);
    let lhs = inner_product(&op.forward(&x)?, &y);
    let rhs = inner_product(&x, &op.backward(&y)?);
    Ok((lhs - rhs).norm() / lhs.norm().max(rhs.norm()).max(1e-300))
}

/// Panics unless `op` passes the dot-product test `<A x, y> = <x, A* y>` to `tol` (relative,
/// see [`adjoint_mismatch`]) and its non-allocating `forward_into` / `backward_into`, called
/// twice with one scratch into junk-filled outputs on another grid, give the allocating
/// `forward` / `backward` bit for bit (RustFFT's habit).
pub fn assert_adjoint(op: &dyn Operator, wavelength: f64, seed: u64, tol: f64) {
    let d = adjoint_mismatch(op, wavelength, seed).expect("the operator applies");
    assert!(
        d <= tol,
        "<Ax, y> and <x, A*y> differ by {d:e} (tolerance {tol:e})"
    );
    let x = random_wavefront(*op.input_grid(), wavelength, seed.wrapping_add(1));
    let y = random_wavefront(*op.output_grid(), wavelength, seed.wrapping_add(2));
    let (ax, aty) = (op.forward(&x).unwrap(), op.backward(&y).unwrap());
    let junk_grid = Grid::pupil_across(3).expect("a valid grid");
    let mut scratch = op.make_scratch();
    for _ in 0..2 {
        let mut out = Wavefront::flat(junk_grid, 1.0).expect("a valid wavefront");
        out.field_mut().fill(Complex64::new(f64::NAN, 7.0));
        op.forward_into(&x, &mut out, &mut scratch).unwrap();
        assert_eq!(out.field(), ax.field(), "forward_into differs from forward");
        assert_eq!(out.grid(), op.output_grid());
        assert_eq!(out.wavelength(), wavelength);
        out.field_mut().fill(Complex64::new(f64::NAN, 7.0));
        op.backward_into(&y, &mut out, &mut scratch).unwrap();
        assert_eq!(
            out.field(),
            aty.field(),
            "backward_into differs from backward"
        );
        assert_eq!(out.grid(), op.input_grid());
    }
}
