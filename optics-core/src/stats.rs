//! Robust statistics and contrast helpers.
//!
//! The paper's section 3 contrast is "the robust standard deviation" of the contrast image in
//! the dark hole. Two estimators are offered, and every report says which one it used:
//! - [`robust_sigma`]: Tukey's biweight, as IDL Astrolib's `ROBUST_SIGMA` (Freudenreich 1990),
//!   most likely what the authors (IDL users) meant;
//! - [`mad_sigma`]: the median absolute deviation times 1.4826.

/// Which robust standard deviation to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobustStd {
    /// Tukey biweight (IDL `ROBUST_SIGMA`).
    Biweight,
    /// `1.4826 * median(|y - median(y)|)`.
    Mad,
}

impl RobustStd {
    /// Applies the estimator.
    pub fn of(self, values: &[f64]) -> f64 {
        match self {
            RobustStd::Biweight => robust_sigma(values),
            RobustStd::Mad => mad_sigma(values),
        }
    }

    /// Name used in reports (`biweight` or `mad`).
    pub fn name(self) -> &'static str {
        match self {
            RobustStd::Biweight => "biweight",
            RobustStd::Mad => "mad",
        }
    }
}

/// Median of a slice (mean of the two middle values for even length); NaN for an empty slice.
pub fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// `1.4826 * MAD`: equals the standard deviation for Gaussian data.
pub fn mad_sigma(values: &[f64]) -> f64 {
    let m = median(values);
    let dev: Vec<f64> = values.iter().map(|y| (y - m).abs()).collect();
    median(&dev) / 0.6745
}

/// Tukey-biweight robust sigma, step for step IDL Astrolib `ROBUST_SIGMA`:
/// `y0 = median`, `MAD = median|y - y0| / 0.6745` (or `mean|y - y0| / 0.80` if tiny),
/// `u = (y - y0) / (6 MAD)`, and over `u^2 <= 1`:
/// `sigma^2 = N sum (y - y0)^2 (1 - u^2)^4 / (D (D - 1))` with `D = sum (1 - u^2)(1 - 5 u^2)`
/// and `N` the total count. Returns 0 for a constant input and NaN for fewer than 3 values.
pub fn robust_sigma(values: &[f64]) -> f64 {
    let n = values.len();
    if n < 3 {
        return f64::NAN;
    }
    let y0 = median(values);
    let dev: Vec<f64> = values.iter().map(|y| (y - y0).abs()).collect();
    let mut mad = median(&dev) / 0.6745;
    if mad < 1e-20 {
        mad = dev.iter().sum::<f64>() / n as f64 / 0.80;
    }
    if mad < 1e-20 {
        return 0.0;
    }
    let mut num = 0.0;
    let mut den = 0.0;
    let mut kept = 0usize;
    for y in values {
        let d = y - y0;
        let u = d / (6.0 * mad);
        let u2 = u * u;
        if u2 <= 1.0 {
            kept += 1;
            num += d * d * (1.0 - u2).powi(4);
            den += (1.0 - u2) * (1.0 - 5.0 * u2);
        }
    }
    if kept < 3 {
        return f64::NAN;
    }
    let sigma2 = n as f64 * num / (den * (den - 1.0));
    if sigma2 > 0.0 {
        sigma2.sqrt()
    } else {
        0.0
    }
}

/// Mean of a slice (NaN when empty).
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn both_estimators_recover_a_gaussian_sigma_and_ignore_outliers() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let d = Normal::new(3.0, 2.0).unwrap();
        let mut v: Vec<f64> = (0..20000).map(|_| d.sample(&mut rng)).collect();
        for x in v.iter_mut().take(200) {
            *x = 1e6; // 1% wild outliers
        }
        let b = robust_sigma(&v);
        let m = mad_sigma(&v);
        assert!((b - 2.0).abs() < 0.06, "biweight {b}");
        assert!((m - 2.0).abs() < 0.08, "mad {m}");
    }

    #[test]
    fn degenerate_inputs() {
        assert_eq!(robust_sigma(&[1.0, 1.0, 1.0, 1.0]), 0.0);
        assert!(robust_sigma(&[1.0, 2.0]).is_nan());
        assert_eq!(median(&[3.0, 1.0, 2.0, 4.0]), 2.5);
    }
}
