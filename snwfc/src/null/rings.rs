//! The rings of the Airy pattern of a clear circular pupil (paper section 2.2: the speckle sits
//! on a dark or a bright ring of Table 1): the dark rings are the zeros of `J1(pi r)`, the
//! bright rings' maxima the zeros of `J2(pi r)`, `r` in lambda/D.

use optics_core::bessel::bessel_j;
use std::f64::consts::PI;

/// The first `count` zeros of `J_n(pi r)` for `r > 0.3` (n = 1: dark rings; n = 2: bright-ring
/// maxima of the Airy pattern), by bracketing on a 0.01 grid and bisection.
fn bessel_zeros(bessel_order: i32, count: usize) -> Vec<f64> {
    let f = |r: f64| bessel_j(bessel_order, PI * r);
    let mut zeros = Vec::with_capacity(count);
    let step = 0.01;
    let mut r = 0.3;
    let mut fr = f(r);
    while zeros.len() < count && r < 1000.0 {
        let fnext = f(r + step);
        if fr * fnext < 0.0 {
            let (mut lo, mut hi) = (r, r + step);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if f(lo) * f(mid) <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            zeros.push(0.5 * (lo + hi));
        }
        r += step;
        fr = fnext;
    }
    zeros
}

/// The zero of `J_n(pi r)` (`n = bessel_order`) nearest `r`, lambda/D.
pub(crate) fn nearest_ring(r: f64, bessel_order: i32) -> f64 {
    bessel_zeros(bessel_order, r.ceil() as usize + 3)
        .into_iter()
        .min_by(|a, b| (a - r).abs().total_cmp(&(b - r).abs()))
        .unwrap_or(f64::NAN)
}

/// The dark rings (zeros of `J1(pi r)`) of a clear circular pupil, lambda/D.
pub fn dark_rings(count: usize) -> Vec<f64> {
    bessel_zeros(1, count)
}

/// The bright rings (maxima, zeros of `J2(pi r)`) of a clear circular pupil, lambda/D.
pub fn bright_rings(count: usize) -> Vec<f64> {
    bessel_zeros(2, count)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Physics check (tabulated zeros): the first three zeros of `J1(pi r)` and `J2(pi r)`.
    #[test]
    fn rings_of_a_clear_pupil() {
        let d = dark_rings(3);
        let b = bright_rings(3);
        for (x, y) in d.iter().zip([1.2197, 2.2331, 3.2383]) {
            assert!((x - y).abs() < 1e-4);
        }
        for (x, y) in b.iter().zip([1.6347, 2.6793, 3.6987]) {
            assert!((x - y).abs() < 1e-4);
        }
        assert_eq!(nearest_ring(2.0, 1), d[1]);
    }
}
