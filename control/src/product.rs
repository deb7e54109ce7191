//! The dot products of the stored solution's product `S y`: eight interleaved partial sums
//! combined pairwise in a fixed order, so that the product streams `S` at memory bandwidth
//! instead of waiting on one addition chain, and gives the same bytes on every run. Each
//! differs from the sequential sum by rounding only: both lie within `n eps sum |a_i b_i|` of
//! the exact value.

const LANES: usize = 8;

/// `sum a_i b_i` with eight running sums (module docs), every product and sum in f64: `a` is
/// the stored solution's row, f64 or f32 (widened exactly).
pub(crate) fn dot<T: Copy + Into<f64>>(a: &[T], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; LANES];
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..LANES {
            acc[k] += x[k].into() * y[k];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in ra.iter().zip(rb) {
        s += (*x).into() * y;
    }
    s
}

/// Runs `f` on a one-thread rayon pool, so that faer's factorisations (which split their
/// reductions by the number of threads) give the same bytes whatever `RAYON_NUM_THREADS` is.
/// Falls back to the current pool if a pool cannot be built.
pub(crate) fn single_threaded<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        Ok(pool) => pool.install(f),
        Err(_) => f(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(optics_core::testkit::fixed_seed_config(64, 0x5eed0d07, "proptest-regressions/product.txt"))]

        /// The eight-sum dot product is the sequential sum up to rounding: both lie within
        /// `n eps sum |a_i b_i|` of the exact value, so within twice that of each other; the
        /// f32 variant equals the f64 one on the widened values.
        #[test]
        fn eight_sums_equal_the_sequential_sum(
            v in prop::collection::vec((-1e3f64..1e3, -1e3f64..1e3), 0..300)
        ) {
            let (a, b): (Vec<f64>, Vec<f64>) = v.into_iter().unzip();
            let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            let bound = 2.0 * a.len() as f64 * f64::EPSILON
                * a.iter().zip(&b).map(|(x, y)| (x * y).abs()).sum::<f64>();
            prop_assert!((dot(&a, &b) - plain).abs() <= bound);
            let a32: Vec<f32> = a.iter().map(|x| *x as f32).collect();
            let wide: Vec<f64> = a32.iter().map(|x| *x as f64).collect();
            prop_assert_eq!(dot(&a32, &b).to_bits(), dot(&wide, &b).to_bits());
        }
    }
}
