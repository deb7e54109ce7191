//! Bessel functions of the first kind of integer order, `J_n(x)`, from Bessel's integral
//! `J_n(x) = (1/pi) int_0^pi cos(n t - x sin t) dt`. The integrand is smooth and periodic, so
//! the trapezoid rule converges exponentially: with `M` nodes the error falls like
//! `(e x / 2M)^(2M)`; [`bessel_j`] picks `M` from `|x|` so that it is below 1e-15 for
//! `|x| <= 100`. The cost grows like `|x| + |n|`, so arguments beyond [`MAX_ARGUMENT`] (and
//! non-finite ones) give NaN instead of an endless sum, and orders far beyond the argument give
//! exactly 0 (found by the `constructors` fuzz target: `J_1(inf)` used to loop `usize::MAX`
//! times). Used for the Airy pattern and the Jacobi-Anger expansion of a sine-wave phase,
//! `exp(i a sin t) = sum_n J_n(a) exp(i n t)`.

use std::f64::consts::PI;

/// Largest `|x|` evaluated (about 2e7 integrand samples, a fraction of a second); beyond it, and
/// for a non-finite `x`, the functions return NaN.
pub const MAX_ARGUMENT: f64 = 1e7;

/// True when `|J_n(x)|` is below the smallest subnormal f64, so exactly 0 in floating point:
/// `|J_n(x)| <= (|x| / 2)^n / n!`, and for `n >= 2 |x| + 1100` the ratio of successive bounds is
/// at most 1/4, so the bound is below `4^-1100`.
fn negligible_order(n: u64, x: f64) -> bool {
    n as f64 >= 2.0 * x.abs() + 1100.0
}

/// `J_n(x)` for integer order `n` (negative orders by `J_{-n} = (-1)^n J_n`); NaN when `x` is
/// not finite or `|x| > MAX_ARGUMENT`.
pub fn bessel_j(n: i32, x: f64) -> f64 {
    if !(x.is_finite() && x.abs() <= MAX_ARGUMENT) {
        return f64::NAN;
    }
    if negligible_order(n.unsigned_abs() as u64, x) {
        return 0.0;
    }
    let m = 32 + (2.0 * x.abs()) as usize + 2 * n.unsigned_abs() as usize;
    // Trapezoid over the full period [0, 2 pi) of cos(n t - x sin t) / (2 pi).
    let h = 2.0 * PI / m as f64;
    let s: f64 = (0..m)
        .map(|k| {
            let t = k as f64 * h;
            (n as f64 * t - x * t.sin()).cos()
        })
        .sum();
    s / m as f64
}

/// `[J_0(x), J_1(x), ..., J_{n_max}(x)]` in one pass of the same trapezoid rule: with nodes
/// `t_k`, `J_n(x) = (1/M) sum_k Re(e^{i n t_k} e^{-i x sin t_k})`, the powers `e^{i n t_k}`
/// by recurrence, so all orders cost `M (n_max + 1)` complex products instead of
/// `M (n_max + 1)` cosines. Agrees with [`bessel_j`] to ~1e-15. NaN for every order when `x` is
/// not finite or `|x| > MAX_ARGUMENT`; orders beyond `2 |x| + 1100` are exactly 0.
pub fn bessel_j_all(n_max: usize, x: f64) -> Vec<f64> {
    if !(x.is_finite() && x.abs() <= MAX_ARGUMENT) {
        return vec![f64::NAN; n_max + 1];
    }
    let computed = (0..=n_max)
        .take_while(|&n| !negligible_order(n as u64, x))
        .count();
    if computed < n_max + 1 {
        let mut out = bessel_j_all(computed.saturating_sub(1), x);
        out.truncate(computed);
        out.resize(n_max + 1, 0.0);
        return out;
    }
    let m = 32 + (2.0 * x.abs()) as usize + 2 * n_max;
    let h = 2.0 * PI / m as f64;
    let mut out = vec![0.0; n_max + 1];
    for k in 0..m {
        let t = k as f64 * h;
        let (s, c) = (-x * t.sin()).sin_cos();
        let base = num_complex::Complex64::new(c, s);
        let step = num_complex::Complex64::from_polar(1.0, t);
        let mut z = base;
        for o in out.iter_mut() {
            *o += z.re;
            z *= step;
        }
    }
    for o in out.iter_mut() {
        *o /= m as f64;
    }
    out
}

/// `J_0(x)`.
pub fn j0(x: f64) -> f64 {
    bessel_j(0, x)
}

/// `J_1(x)`.
pub fn j1(x: f64) -> f64 {
    bessel_j(1, x)
}

/// The Airy intensity of a clear circular pupil at `r` lambda/D, normalised to 1 on axis:
/// `(2 J_1(pi r) / (pi r))^2`.
pub fn airy_intensity(r: f64) -> f64 {
    if r.abs() < 1e-12 {
        return 1.0;
    }
    let z = PI * r;
    (2.0 * j1(z) / z).powi(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (fuzz `constructors`, artifact timeout-0e22c416: `bessel_amplitude` with an
    /// infinite amplitude looped `usize::MAX` times in `J_1(inf)`).
    #[test]
    fn non_finite_huge_arguments_and_huge_orders_return_at_once() {
        let t = std::time::Instant::now();
        assert!(bessel_j(1, f64::INFINITY).is_nan());
        assert!(bessel_j(0, f64::NEG_INFINITY).is_nan());
        assert!(bessel_j(0, 1e300).is_nan());
        assert!(bessel_j(1, f64::NAN).is_nan());
        assert_eq!(bessel_j(i32::MAX, 1.0), 0.0);
        assert_eq!(bessel_j(i32::MIN, 3.0), 0.0);
        assert!(bessel_j_all(3, f64::INFINITY).iter().all(|v| v.is_nan()));
        // Orders past 2|x| + 1100 are exactly zero, the ones before them unchanged.
        let all = bessel_j_all(1200, 2.0);
        assert_eq!(all.len(), 1201);
        assert_eq!(all[1200], 0.0);
        assert!((all[1] - bessel_j(1, 2.0)).abs() < 1e-15);
        assert!((all[0] - 0.223_890_779_141_235_67).abs() < 1e-14);
        assert!(t.elapsed().as_secs_f64() < 5.0);
    }

    #[test]
    fn known_values() {
        // Abramowitz & Stegun table 9.1.
        assert!((j0(1.0) - 0.765_197_686_557_966_6).abs() < 1e-15);
        assert!((j1(1.0) - 0.440_050_585_744_933_5).abs() < 1e-15);
        assert!((bessel_j(2, 5.0) - 0.046_565_116_277_752_2).abs() < 1e-14);
        // First zero of J1: 3.831705970207512.
        assert!(j1(3.831_705_970_207_512).abs() < 1e-14);
        assert!((bessel_j(-1, 0.3) + j1(0.3)).abs() < 1e-16);
    }

    #[test]
    fn all_orders_at_once_agree_with_each_order() {
        for &x in &[0.0, 0.13, 0.9, 1.77, 5.0, 12.0] {
            let all = bessel_j_all(30, x);
            for (n, v) in all.iter().enumerate() {
                assert!((v - bessel_j(n as i32, x)).abs() < 1e-14, "J_{n}({x})");
            }
        }
    }

    #[test]
    fn airy_first_dark_ring() {
        assert!(airy_intensity(1.219_669_891_266_504_5) < 1e-28);
    }
}
