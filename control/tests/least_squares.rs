//! Algebra checks of the regularised least squares: against a brute-force solve of the normal
//! equations (Gaussian elimination written out here), the limits of the regularisations
//! (Tikhonov with `alpha -> 0` is the pseudo-inverse of a full-rank matrix, the minimum-norm
//! split of two identical modes, `alpha -> inf` is `R^T / (alpha lambda_max)`), the two
//! factorisations against each other, and a property test of the linearity of the product.

use control::{InteractionMatrix, LinearEstimator, Method, Reconstructor, Regularisation};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const METHODS: [Method; 2] = [Method::Svd, Method::NormalEquations];

/// A random well-conditioned `meas x modes` matrix: uniform entries in [-1, 1) plus 3 on the
/// first `modes` rows' diagonal.
fn random_matrix(meas: usize, modes: usize, seed: u64) -> InteractionMatrix {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut data: Vec<f64> = (0..meas * modes)
        .map(|_| rng.gen_range(-1.0..1.0))
        .collect();
    for m in 0..modes {
        data[m * meas + m] += 3.0;
    }
    InteractionMatrix::from_responses(meas, modes, data).unwrap()
}

fn random_vector(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect()
}

/// Solves `(R^T R + damping I) c = R^T y` by Gaussian elimination with partial pivoting.
fn brute_force(im: &InteractionMatrix, y: &[f64], damping: f64) -> Vec<f64> {
    let (meas, n) = (im.measurements(), im.modes());
    let mut a = vec![vec![0.0; n + 1]; n];
    for (i, row) in a.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate().take(n) {
            *v = (0..meas).map(|k| im.get(k, i) * im.get(k, j)).sum();
        }
        row[i] += damping;
        row[n] = (0..meas).map(|k| im.get(k, i) * y[k]).sum();
    }
    for col in 0..n {
        let p = (col..n)
            .max_by(|x, z| a[*x][col].abs().total_cmp(&a[*z][col].abs()))
            .unwrap();
        a.swap(col, p);
        let pivot = a[col].clone();
        for row in a.iter_mut().skip(col + 1) {
            let f = row[col] / pivot[col];
            for (v, p) in row.iter_mut().zip(&pivot).skip(col) {
                *v -= f * p;
            }
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|c| a[r][c] * x[c]).sum();
        x[r] = (a[r][n] - s) / a[r][r];
    }
    x
}

/// The largest eigenvalue of `R^T R` by power iteration.
fn lambda_max(im: &InteractionMatrix) -> f64 {
    let n = im.modes();
    let mut v = vec![1.0; n];
    let mut lambda = 0.0;
    for _ in 0..500 {
        let rv = im.apply(&v).unwrap();
        let w: Vec<f64> = (0..n)
            .map(|i| (0..im.measurements()).map(|k| im.get(k, i) * rv[k]).sum())
            .collect();
        let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        lambda = norm / v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v = w.iter().map(|x| x / norm).collect();
    }
    lambda
}

fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().map(|x| x.abs()).fold(0.0, f64::max);
    a.iter()
        .zip(b)
        .map(|(x, z)| (x - z).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn least_squares_equals_the_brute_force_normal_equations() {
    for (seed, (meas, modes)) in [(40, 8), (25, 25), (300, 17)].into_iter().enumerate() {
        let im = random_matrix(meas, modes, seed as u64);
        let y = random_vector(meas, 100 + seed as u64);
        let want = brute_force(&im, &y, 0.0);
        for method in METHODS {
            let rec =
                Reconstructor::new(&im, Regularisation::Truncated { rcond: 0.0 }, method).unwrap();
            let got = rec.apply(&y).unwrap();
            let d = max_rel_diff(&got, &want);
            assert!(d < 1e-11, "{meas}x{modes} {method:?}: {d:e}");
            assert_eq!(rec.kept(), modes);
        }
        // Tikhonov: the damped normal equations, damping alpha lambda_max.
        let alpha = 1e-2;
        let want = brute_force(&im, &y, alpha * lambda_max(&im));
        for method in METHODS {
            let rec = Reconstructor::new(&im, Regularisation::Tikhonov { alpha }, method).unwrap();
            let d = max_rel_diff(&rec.apply(&y).unwrap(), &want);
            assert!(d < 1e-11, "Tikhonov {meas}x{modes} {method:?}: {d:e}");
            let lmax = rec.eigenvalues()[0];
            assert!((lmax - lambda_max(&im)).abs() < 1e-12 * lmax);
        }
    }
}

#[test]
fn tikhonov_tends_to_the_pseudo_inverse_and_to_the_scaled_transpose() {
    let im = random_matrix(60, 12, 7);
    let y = random_vector(60, 8);
    let pinv = brute_force(&im, &y, 0.0);
    for method in METHODS {
        // The damping moves the solution by about alpha kappa^2 relative.
        let mut last = f64::INFINITY;
        for alpha in [1e-4, 1e-7, 1e-10, 1e-13] {
            let rec = Reconstructor::new(&im, Regularisation::Tikhonov { alpha }, method).unwrap();
            let d = max_rel_diff(&rec.apply(&y).unwrap(), &pinv);
            assert!(d < last, "{method:?} alpha {alpha:e}: {d:e} after {last:e}");
            last = d;
        }
        assert!(last < 1e-10, "{method:?}: {last:e}");
        // alpha -> inf: S -> R^T / (alpha lambda_max).
        let alpha = 1e8;
        let rec = Reconstructor::new(&im, Regularisation::Tikhonov { alpha }, method).unwrap();
        let scale = alpha * lambda_max(&im);
        let rt_y: Vec<f64> = (0..12)
            .map(|m| (0..60).map(|k| im.get(k, m) * y[k]).sum::<f64>() / scale)
            .collect();
        let d = max_rel_diff(&rec.apply(&y).unwrap(), &rt_y);
        assert!(d < 1e-6, "{method:?}: {d:e}");
    }
}

/// Two identical modes: `R^T R` is singular; the truncated pseudo-inverse gives the
/// minimum-norm solution, the signal split equally between the two, and drops one mode.
#[test]
fn truncation_gives_the_minimum_norm_split_of_identical_modes() {
    let base = random_matrix(30, 3, 11);
    let mut data = base.data().to_vec();
    data.extend_from_slice(base.response(1));
    let im = InteractionMatrix::from_responses(30, 4, data).unwrap();
    let c = [0.4, 1.0, -0.7, 0.0];
    let y = im.apply(&c).unwrap();
    for method in METHODS {
        let rec =
            Reconstructor::new(&im, Regularisation::Truncated { rcond: 1e-12 }, method).unwrap();
        assert_eq!(rec.kept(), 3, "{method:?}");
        let got = rec.apply(&y).unwrap();
        let want = [0.4, 0.5, -0.7, 0.5];
        assert!(max_rel_diff(&got, &want) < 1e-9, "{method:?}: {got:?}");
        // rcond = 1 keeps the largest mode only.
        let one = Reconstructor::new(&im, Regularisation::Truncated { rcond: 1.0 }, method);
        assert_eq!(one.unwrap().kept(), 1);
    }
}

#[test]
fn both_factorisations_and_the_weighted_solve_agree_with_brute_force() {
    let im = random_matrix(80, 10, 21);
    let y = random_vector(80, 22);
    let reg = Regularisation::Tikhonov { alpha: 1e-3 };
    let svd = Reconstructor::new(&im, reg, Method::Svd).unwrap();
    let ne = Reconstructor::new(&im, reg, Method::NormalEquations).unwrap();
    assert!(max_rel_diff(ne.data(), svd.data()) < 1e-12);
    assert!(max_rel_diff(ne.eigenvalues(), svd.eigenvalues()) < 1e-12);
    // Weighted: the unweighted solve of W R against W y.
    let w: Vec<f64> = (0..80).map(|k| 0.5 + (k % 7) as f64 * 0.3).collect();
    let wr = im.weighted_rows(&w).unwrap();
    let wy: Vec<f64> = y.iter().zip(&w).map(|(a, b)| a * b).collect();
    let want = brute_force(&wr, &wy, 1e-3 * lambda_max(&wr));
    for method in METHODS {
        let rec = Reconstructor::weighted(&im, reg, method, &w).unwrap();
        let d = max_rel_diff(&rec.apply(&y).unwrap(), &want);
        assert!(d < 1e-11, "{method:?}: {d:e}");
    }
}

#[test]
fn errors_name_the_problem() {
    let zero = InteractionMatrix::zeros(4, 2).unwrap();
    for method in METHODS {
        let e = Reconstructor::new(&zero, Regularisation::default(), method).unwrap_err();
        assert!(e.to_string().contains("zero"), "{e}");
    }
    let im = random_matrix(6, 2, 1);
    let rec = Reconstructor::new(&im, Regularisation::default(), Method::Svd).unwrap();
    assert!(rec.apply(&[0.0; 5]).is_err());
    let bad = Regularisation::Tikhonov { alpha: -1.0 };
    assert!(Reconstructor::new(&im, bad, Method::Svd).is_err());
    assert!(InteractionMatrix::from_responses(3, 2, vec![0.0; 5]).is_err());
    assert!(
        Reconstructor::weighted(&im, Regularisation::default(), Method::Svd, &[1.0; 6]).is_ok()
    );
    assert!(
        Reconstructor::weighted(&im, Regularisation::default(), Method::Svd, &[0.0; 6]).is_err()
    );
}

proptest! {
    #![proptest_config(optics_core::testkit::fixed_seed_config(48, 0x5eed0c01, "proptest-regressions/least_squares.txt"))]

    /// `S (a y1 + b y2) = a S y1 + b S y2` up to the rounding of the two sides (each dot
    /// product within `n eps sum |S_i y_i|` of the exact value), for both factorisations, and
    /// the f32 copy within `2^-24` of the f64 product's magnitude; the parallel eight-sum
    /// product equals the sequential sum to the same bound.
    #[test]
    fn the_product_is_linear(
        meas in 1usize..120, modes in 1usize..20, seed in 0u64..1000,
        a in -10.0f64..10.0, b in -10.0f64..10.0,
    ) {
        let modes = modes.min(meas);
        let im = random_matrix(meas, modes, seed);
        let (y1, y2) = (random_vector(meas, seed + 1), random_vector(meas, seed + 2));
        let y: Vec<f64> = y1.iter().zip(&y2).map(|(p, q)| a * p + b * q).collect();
        for method in METHODS {
            let rec = Reconstructor::new(&im, Regularisation::Tikhonov { alpha: 1e-6 }, method)
                .unwrap();
            let (s, s1, s2) = (rec.apply(&y).unwrap(), rec.apply(&y1).unwrap(),
                rec.apply(&y2).unwrap());
            let single = rec.to_f32();
            let mut s32 = vec![0.0; modes];
            single.estimate_into(&y, &mut s32).unwrap();
            for m in 0..modes {
                let row = &rec.data()[m * meas..(m + 1) * meas];
                let mag = |v: &[f64]| row.iter().zip(v).map(|(p, q)| (p * q).abs()).sum::<f64>();
                let eps = 4.0 * (meas as f64 + 2.0) * f64::EPSILON;
                let bound = eps * (mag(&y) + a.abs() * mag(&y1) + b.abs() * mag(&y2));
                prop_assert!((s[m] - (a * s1[m] + b * s2[m])).abs() <= bound,
                    "{:?} mode {}: {} vs {}", method, m, s[m], a * s1[m] + b * s2[m]);
                let plain: f64 = row.iter().zip(&y).map(|(p, q)| p * q).sum();
                prop_assert!((s[m] - plain).abs() <= 2.0 * meas as f64 * f64::EPSILON * mag(&y));
                prop_assert!((s32[m] - s[m]).abs() <= (2f64.powi(-24) + eps) * mag(&y));
            }
        }
        // The interaction matrix's product too.
        let c1 = random_vector(modes, seed + 3);
        let c2 = random_vector(modes, seed + 4);
        let c: Vec<f64> = c1.iter().zip(&c2).map(|(p, q)| a * p + b * q).collect();
        let (r, r1, r2) = (im.apply(&c).unwrap(), im.apply(&c1).unwrap(), im.apply(&c2).unwrap());
        for k in 0..meas {
            let scale = (0..modes).map(|m| im.get(k, m).abs() * (c[m].abs() + a.abs() * c1[m].abs()
                + b.abs() * c2[m].abs())).sum::<f64>();
            prop_assert!((r[k] - (a * r1[k] + b * r2[k])).abs()
                <= 4.0 * (modes as f64 + 2.0) * f64::EPSILON * scale);
        }
    }
}
