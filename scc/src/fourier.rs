//! FFT helpers for the SCC: FFT-friendly sizes and a small single-threaded 2D FFT with
//! caller-owned scratch (used per mode in the calibration, so it never allocates there).
//!
//! Convention: rustfft's unnormalised forward transform `X_k = sum_n x_n exp(-2 pi i k n / N)`
//! and inverse with `+i`; callers apply `1 / N^2` where needed.

use crate::error::Result;
use num_complex::Complex64;
use optics_core::error::check_size;
use optics_core::grid::MAX_GRID_SIZE;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// The smallest `m >= min` whose prime factors are 2, 3, 5 or 7 (fast FFT lengths); `min` must
/// be at most `MAX_GRID_SIZE` (16384), and the answer then is too (16384 = 2^14).
pub fn smooth_size(min: usize) -> Result<usize> {
    let mut m = check_size("FFT size", min, 0, MAX_GRID_SIZE)?.max(1);
    loop {
        let mut r = m;
        for p in [2, 3, 5, 7] {
            while r % p == 0 {
                r /= p;
            }
        }
        if r == 1 {
            return Ok(m);
        }
        m += 1;
    }
}

/// Plans for an `n x n` complex 2D FFT, applied in place to row-major buffers.
pub struct Fft2 {
    n: usize,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
}

/// Buffers for [`Fft2`]: a transpose buffer and the FFT scratch.
pub struct Fft2Scratch {
    transpose: Vec<Complex64>,
    fft: Vec<Complex64>,
}

impl Fft2 {
    /// Plans both directions for side `n`, in [1, `MAX_GRID_SIZE`] (16384).
    pub fn new(n: usize) -> Result<Self> {
        let n = check_size("FFT size", n, 1, MAX_GRID_SIZE)?;
        let mut planner = FftPlanner::new();
        Ok(Self {
            n,
            forward: planner.plan_fft_forward(n),
            inverse: planner.plan_fft_inverse(n),
        })
    }

    /// The side.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Scratch for [`Fft2::forward`] / [`Fft2::inverse`].
    pub fn make_scratch(&self) -> Fft2Scratch {
        let len = self
            .forward
            .get_inplace_scratch_len()
            .max(self.inverse.get_inplace_scratch_len());
        Fft2Scratch {
            transpose: vec![Complex64::default(); self.n * self.n],
            fft: vec![Complex64::default(); len],
        }
    }

    /// Unnormalised forward 2D FFT in place. `rows_used` rows from the top hold the data (the
    /// rest must be zero): only those are transformed in the first pass.
    pub fn forward(&self, data: &mut [Complex64], rows_used: usize, s: &mut Fft2Scratch) {
        self.run(data, rows_used, s, true)
    }

    /// Unnormalised inverse 2D FFT in place (`rows_used` as in [`Fft2::forward`]).
    pub fn inverse(&self, data: &mut [Complex64], rows_used: usize, s: &mut Fft2Scratch) {
        self.run(data, rows_used, s, false)
    }

    fn run(&self, data: &mut [Complex64], rows_used: usize, s: &mut Fft2Scratch, fwd: bool) {
        let n = self.n;
        let plan = if fwd { &self.forward } else { &self.inverse };
        let rows_used = rows_used.min(n);
        for row in data[..rows_used * n].chunks_mut(n) {
            plan.process_with_scratch(row, &mut s.fft);
        }
        transpose(data, &mut s.transpose, n);
        for row in s.transpose.chunks_mut(n) {
            plan.process_with_scratch(row, &mut s.fft);
        }
        transpose(&s.transpose, data, n);
    }
}

/// Square transpose `dst[c][r] = src[r][c]` in tiles.
pub fn transpose(src: &[Complex64], dst: &mut [Complex64], n: usize) {
    const T: usize = 32;
    for r0 in (0..n).step_by(T) {
        for c0 in (0..n).step_by(T) {
            for r in r0..(r0 + T).min(n) {
                for c in c0..(c0 + T).min(n) {
                    dst[c * n + r] = src[r * n + c];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_sizes() {
        assert_eq!(smooth_size(267).unwrap(), 270);
        assert_eq!(smooth_size(1).unwrap(), 1);
        assert_eq!(smooth_size(1012).unwrap(), 1024);
        assert_eq!(smooth_size(11).unwrap(), 12);
        assert_eq!(smooth_size(MAX_GRID_SIZE).unwrap(), MAX_GRID_SIZE);
        // Out of range is an error naming the parameter, not an endless search.
        let e = smooth_size(usize::MAX).unwrap_err().to_string();
        assert!(e.contains("FFT size"), "{e}");
        assert!(Fft2::new(0).is_err());
        assert!(Fft2::new(MAX_GRID_SIZE + 1).is_err());
    }

    #[test]
    fn fft2_matches_naive_dft_and_inverts() {
        let n = 6;
        let f = Fft2::new(n).unwrap();
        let mut s = f.make_scratch();
        let x: Vec<Complex64> = (0..n * n)
            .map(|i| Complex64::new((i as f64 * 0.7).sin(), (i as f64 * 0.3).cos()))
            .collect();
        let mut y = x.clone();
        f.forward(&mut y, n, &mut s);
        for (k, v) in y.iter().enumerate() {
            let (ky, kx) = (k / n, k % n);
            let mut acc = Complex64::default();
            for (j, xv) in x.iter().enumerate() {
                let (jy, jx) = (j / n, j % n);
                let ph = -2.0 * std::f64::consts::PI * ((ky * jy + kx * jx) as f64) / n as f64;
                acc += xv * Complex64::from_polar(1.0, ph);
            }
            assert!((acc - v).norm() < 1e-10);
        }
        f.inverse(&mut y, n, &mut s);
        for (a, b) in x.iter().zip(&y) {
            assert!((a * (n * n) as f64 - b).norm() < 1e-9);
        }
    }
}
