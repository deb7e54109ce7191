//! The regularised least squares: the stored solution `S` of `min |R c - y|^2` (regularised),
//! computed once with faer and applied as one matrix-vector product `c = S y`.
//!
//! With `R = U diag(s) V^T` (`measurements x modes`) and the filter `f` of the
//! [`Regularisation`], `S = V diag(f(s)) U^T` (`modes x measurements`). Two factorisations
//! give it ([`Method`]):
//!
//! - [`Method::Svd`]: faer's thin SVD of `R`, then `S_ai = sum_j V_aj f(s_j) U_ij`. The
//!   accurate path (condition number `kappa(R)`), for small matrices (the lab's 97 actuators).
//! - [`Method::NormalEquations`]: `R^T R = V diag(lambda) V^T` (faer's self-adjoint
//!   eigendecomposition, `lambda = s^2`), then `S = V diag(f(lambda)) V^T R^T`, computed as
//!   `S^T = R T` with `T = V diag(f) V^T`. Its cost is the `modes^2 measurements` of the Gram
//!   product and of `R T`, not an SVD of the tall matrix: the path for thousands of
//!   measurements per mode (the SCC's dark hole), at the price of `kappa(R)^2`, which the
//!   regularisation bounds.
//!
//! The factorisations run on one rayon thread (faer splits their reductions by the thread
//! count): the same bytes for any `RAYON_NUM_THREADS`.
//!
//! **Storage: one contiguous row of `S` per mode** (row-major `modes x measurements`): the
//! product `S y` is one dot product per mode (the private `product` module: eight running
//! sums), in parallel over modes, each reading its row once, with a fixed summation order (same
//! bytes for any thread count). [`ReconstructorF32`] stores `S` in f32 for that product (half
//! the bytes it reads; products and sums in f64).

use crate::controller::LinearEstimator;
use crate::error::{check_len, Error, Result};
use crate::interaction::InteractionMatrix;
use crate::product::{dot, single_threaded};
use crate::regularisation::Regularisation;
use faer::{Accum, Mat, MatRef, Par, Side};
use optics_core::error::check_range;
use rayon::prelude::*;

/// The factorisation that computes the regularised inverse (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Thin SVD of `R` (accurate; small matrices).
    #[default]
    Svd,
    /// Eigendecomposition of `R^T R` (fast for many measurements per mode).
    NormalEquations,
}

/// The stored least-squares solution `S` (`modes x measurements`, row-major) and the spectrum
/// of `R^T R` it was built from.
#[derive(Debug, Clone, PartialEq)]
pub struct Reconstructor {
    modes: usize,
    measurements: usize,
    data: Vec<f64>,
    eigenvalues: Vec<f64>,
    kept: usize,
    regularisation: Regularisation,
}

impl Reconstructor {
    /// The regularised inverse of `im` (module docs).
    pub fn new(
        im: &InteractionMatrix,
        regularisation: Regularisation,
        method: Method,
    ) -> Result<Self> {
        regularisation.validate()?;
        if im.data().iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                stage: "interaction matrix",
            });
        }
        match method {
            Method::Svd => svd_solution(im, regularisation),
            Method::NormalEquations => normal_equations_solution(im, regularisation),
        }
    }

    /// The weighted least squares `min |W (R c - y)|^2` with `W = diag(weights)` (one finite,
    /// positive weight per measurement): `S = (W R)^+ W`, so that [`Reconstructor::apply_into`]
    /// still takes the raw measurement.
    pub fn weighted(
        im: &InteractionMatrix,
        regularisation: Regularisation,
        method: Method,
        weights: &[f64],
    ) -> Result<Self> {
        regularisation.validate()?;
        check_len("weights", im.measurements(), weights.len())?;
        for w in weights {
            check_range("weights", *w, f64::MIN_POSITIVE, f64::MAX)?;
        }
        let mut s = Self::new(&im.weighted_rows(weights)?, regularisation, method)?;
        for row in s.data.chunks_exact_mut(s.measurements) {
            for (v, wi) in row.iter_mut().zip(weights) {
                *v *= wi;
            }
        }
        Ok(s)
    }

    /// Rebuilds a stored solution (from a cache), checking the sizes: `data` row-major
    /// `modes x measurements`, `eigenvalues` the `modes` eigenvalues of `R^T R`, descending.
    pub fn from_parts(
        modes: usize,
        measurements: usize,
        data: Vec<f64>,
        eigenvalues: Vec<f64>,
        kept: usize,
        regularisation: Regularisation,
    ) -> Result<Self> {
        check_len("solution", modes.saturating_mul(measurements), data.len())?;
        check_len("eigenvalues", modes, eigenvalues.len())?;
        if kept > modes || modes == 0 || measurements == 0 {
            return Err(Error::Shape {
                what: "solution (kept modes)",
                expected: modes,
                found: kept,
            });
        }
        Ok(Self {
            modes,
            measurements,
            data,
            eigenvalues,
            kept,
            regularisation,
        })
    }

    /// Number of modes (rows of `S`).
    pub fn modes(&self) -> usize {
        self.modes
    }

    /// Measurement length (columns of `S`).
    pub fn measurements(&self) -> usize {
        self.measurements
    }

    /// Row-major `S`.
    pub fn data(&self) -> &[f64] {
        &self.data
    }

    /// The eigenvalues of `R^T R` (squared singular values of `R`), descending, one per mode.
    pub fn eigenvalues(&self) -> &[f64] {
        &self.eigenvalues
    }

    /// Modes with a non-zero filter (all of them for Tikhonov on a full-rank matrix).
    pub fn kept(&self) -> usize {
        self.kept
    }

    /// The regularisation.
    pub fn regularisation(&self) -> Regularisation {
        self.regularisation
    }

    /// `out = S y` (one eight-sum dot product per mode, in parallel; no allocation; the same
    /// bytes for any thread count).
    pub fn apply_into(&self, y: &[f64], out: &mut [f64]) -> Result<()> {
        product_into(&self.data, self.modes, self.measurements, y, out)
    }

    /// `S y`, allocated.
    pub fn apply(&self, y: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.modes];
        self.apply_into(y, &mut out)?;
        Ok(out)
    }

    /// `S` rounded to f32.
    pub fn to_f32(&self) -> ReconstructorF32 {
        ReconstructorF32 {
            modes: self.modes,
            measurements: self.measurements,
            data: self.data.iter().map(|v| *v as f32).collect(),
        }
    }
}

/// The solution stored in f32 (module docs): only the storage rounding of `S` (relative
/// `2^-24`) separates its product from [`Reconstructor`]'s.
#[derive(Debug, Clone, PartialEq)]
pub struct ReconstructorF32 {
    modes: usize,
    measurements: usize,
    data: Vec<f32>,
}

impl ReconstructorF32 {
    /// Number of modes.
    pub fn modes(&self) -> usize {
        self.modes
    }

    /// Measurement length.
    pub fn measurements(&self) -> usize {
        self.measurements
    }

    /// `out = S y` as [`Reconstructor::apply_into`], reading the f32 copy.
    pub fn apply_into(&self, y: &[f64], out: &mut [f64]) -> Result<()> {
        product_into(&self.data, self.modes, self.measurements, y, out)
    }
}

/// `out = S y` for a row-major `S` of `modes` rows of `measurements` samples: one `dot` per
/// row, in parallel (the same bytes for any thread count).
fn product_into<T: Copy + Into<f64> + Sync>(
    data: &[T],
    modes: usize,
    measurements: usize,
    y: &[f64],
    out: &mut [f64],
) -> Result<()> {
    check_len("measurement", measurements, y.len())?;
    check_len("mode estimate", modes, out.len())?;
    out.par_iter_mut()
        .zip(data.par_chunks(measurements))
        .with_min_len(8)
        .for_each(|(o, row)| *o = dot(row, y));
    Ok(())
}

/// Both stored solutions are [`LinearEstimator`]s: the estimate is their product `S y`.
macro_rules! stored_solution_estimator {
    ($($t:ty),+) => {$(
        impl LinearEstimator for $t {
            fn measurements(&self) -> usize {
                self.measurements
            }

            fn modes(&self) -> usize {
                self.modes
            }

            fn estimate_into(&self, measurement: &[f64], estimate: &mut [f64]) -> Result<()> {
                self.apply_into(measurement, estimate)
            }
        }
    )+};
}

stored_solution_estimator!(Reconstructor, ReconstructorF32);

/// The regularisation's filter of each of `values` (singular values or eigenvalues) against
/// the largest, `max`, and how many it keeps; an error when the matrix is zero (`max` not
/// positive).
fn filters(
    values: &[f64],
    max: f64,
    filter: impl Fn(f64, f64) -> f64,
) -> Result<(Vec<f64>, usize)> {
    if max.is_nan() || max <= 0.0 {
        return Err(zero_matrix());
    }
    let f: Vec<f64> = values.iter().map(|&v| filter(v, max)).collect();
    let kept = f.iter().filter(|f| **f != 0.0).count();
    Ok((f, kept))
}

fn zero_matrix() -> Error {
    Error::LinearAlgebra {
        context: "least squares",
        reason: "the interaction matrix is zero: no mode reaches the measurement".into(),
    }
}

/// [`Method::Svd`]: `S = V f(s) U^T`, accumulated per mode in the order of the singular values.
fn svd_solution(im: &InteractionMatrix, regularisation: Regularisation) -> Result<Reconstructor> {
    let (meas, modes) = (im.measurements(), im.modes());
    let m = Mat::<f64>::from_fn(meas, modes, |r, c| im.get(r, c));
    let (sv, u, v) = thin_svd_sequential(&m)?;
    let smax = sv.first().copied().unwrap_or(0.0);
    let (filter, kept) = filters(&sv, smax, |s, max| regularisation.singular_filter(s, max))?;
    let mut data = vec![0.0; modes * meas];
    for (a, row) in data.chunks_exact_mut(meas).enumerate() {
        for (j, &f) in filter.iter().enumerate() {
            if f == 0.0 {
                continue;
            }
            let vf = v[(a, j)] * f;
            for (r, out) in row.iter_mut().enumerate() {
                *out += vf * u[(r, j)];
            }
        }
    }
    // The eigenvalues of R^T R: s^2, and zeros for the modes beyond the rank bound.
    let mut eigenvalues: Vec<f64> = sv.iter().map(|s| s * s).collect();
    eigenvalues.resize(modes, 0.0);
    Ok(Reconstructor {
        modes,
        measurements: meas,
        data,
        eigenvalues,
        kept,
        regularisation,
    })
}

/// Singular values (descending) and the thin `U`, `V` of `m`, computed sequentially: faer's
/// parallel bidiagonalisation splits its reductions by the rayon thread count, which would
/// change the last bits of the solution with `RAYON_NUM_THREADS`.
fn thin_svd_sequential(m: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>, Mat<f64>)> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::svd::{self, ComputeSvdVectors};
    let (rows, cols) = (m.nrows(), m.ncols());
    let k = rows.min(cols);
    let mut s = faer::diag::Diag::<f64>::zeros(k);
    let mut u = Mat::<f64>::zeros(rows, k);
    let mut v = Mat::<f64>::zeros(cols, k);
    let par = Par::Seq;
    let req = svd::svd_scratch::<f64>(
        rows,
        cols,
        ComputeSvdVectors::Thin,
        ComputeSvdVectors::Thin,
        par,
        Default::default(),
    );
    let mut buf = MemBuffer::new(req);
    svd::svd(
        m.as_ref(),
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .map_err(|e| Error::LinearAlgebra {
        context: "least squares (SVD)",
        reason: format!("{e:?}"),
    })?;
    let sv = s.column_vector().iter().copied().collect();
    Ok((sv, u, v))
}

/// [`Method::NormalEquations`]: `S^T = R V f(lambda) V^T`, its columns the rows of `S`.
fn normal_equations_solution(
    im: &InteractionMatrix,
    regularisation: Regularisation,
) -> Result<Reconstructor> {
    let (rows, cols) = (im.measurements(), im.modes());
    let r = MatRef::from_column_major_slice(im.data(), rows, cols);
    let mut g = Mat::<f64>::zeros(cols, cols);
    faer::linalg::matmul::matmul(&mut g, Accum::Replace, r.transpose(), r, 1.0, Par::rayon(0));
    let evd = single_threaded(|| g.self_adjoint_eigen(Side::Lower)).map_err(|e| {
        Error::LinearAlgebra {
            context: "least squares (normal equations)",
            reason: format!("eigendecomposition of R^T R: {e:?}"),
        }
    })?;
    // Ascending, as faer returns them.
    let lambda: Vec<f64> = evd.S().column_vector().iter().copied().collect();
    let lmax = lambda.iter().cloned().fold(0.0, f64::max);
    let (filter, kept) = filters(&lambda, lmax, |l, max| {
        regularisation.eigenvalue_filter(l, max)
    })?;
    let u = evd.U();
    let w = Mat::<f64>::from_fn(cols, cols, |i, k| u[(i, k)] * filter[k]);
    let mut t = Mat::<f64>::zeros(cols, cols);
    faer::linalg::matmul::matmul(
        &mut t,
        Accum::Replace,
        &w,
        u.transpose(),
        1.0,
        Par::rayon(0),
    );
    // S^T = R T (T symmetric): its columns are the rows of S, contiguous.
    let mut st = Mat::<f64>::zeros(rows, cols);
    faer::linalg::matmul::matmul(&mut st, Accum::Replace, r, &t, 1.0, Par::rayon(0));
    let mut data = Vec::with_capacity(rows * cols);
    for m in 0..cols {
        data.extend(st.col(m).iter().copied());
    }
    let mut eigenvalues = lambda;
    eigenvalues.reverse();
    Ok(Reconstructor {
        modes: cols,
        measurements: rows,
        data,
        eigenvalues,
        kept,
        regularisation,
    })
}
