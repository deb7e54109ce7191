//! Zernike polynomials in Noll's order (Noll 1976, JOSA 66, 207), orthonormal on the unit disc,
//! and least-squares removal of the first `N` over a (grey) pupil.
//!
//! Paper section 3: "To simulate the effect of an AO system, we removed the first 21 Zernike
//! polynomials"; in Noll's order the first 21 are every radial order `n <= 5`
//! (literature.md section 4). The paper fits them on the image with Zernike reference images;
//! a pupil-plane least squares, weighted by the pupil transmission, is the clean equivalent.
//!
//! ## Normalisation and signs (Noll)
//! `Z_j = sqrt(n + 1) R_n^0(rho)` for `m = 0`, else `sqrt(2 (n + 1)) R_n^m(rho) cos(m theta)`
//! for even `j` and `... sin(m theta)` for odd `j`, so `(1 / pi) int_disc Z_i Z_j = delta_ij`.
//! `rho = r / radius`, `theta` counter-clockwise from +x, with `x, y` the grid coordinates (in D
//! for a pupil grid; `radius = 0.5` for the full pupil).

use crate::error::{check_positive, check_size, Error, Result};
use crate::grid::Grid;
use faer::{Mat, Side};
use ndarray::{Array2, Array3, Axis};

/// Largest Noll index accepted (radial order about 44).
pub const MAX_NOLL: usize = 1035;

/// `(n, m)` of Noll index `j` (1-based); `m` is signed: positive for the cosine (even `j`),
/// negative for the sine (odd `j`), 0 for rotationally symmetric terms.
pub fn noll_to_nm(j: usize) -> Result<(usize, isize)> {
    check_size("Noll index", j, 1, MAX_NOLL)?;
    // Radial order: the largest n with n (n + 1) / 2 < j.
    let mut n = 0usize;
    while (n + 1) * (n + 2) / 2 < j {
        n += 1;
    }
    let first = n * (n + 1) / 2 + 1; // first j of order n
    let k = j - first; // 0..=n
                       // Within order n the |m| run from (n mod 2) upwards, two j per |m| > 0.
    let m_abs = if n % 2 == 0 {
        2 * k.div_ceil(2)
    } else {
        2 * (k / 2) + 1
    };
    let m = if m_abs == 0 {
        0
    } else if j % 2 == 0 {
        m_abs as isize
    } else {
        -(m_abs as isize)
    };
    Ok((n, m))
}

/// Radial polynomial `R_n^|m|(rho)`.
pub fn radial(n: usize, m: usize, rho: f64) -> f64 {
    if m > n || (n - m) % 2 == 1 {
        return 0.0;
    }
    let mut sum = 0.0;
    for s in 0..=(n - m) / 2 {
        let num = factorial(n - s);
        let den = factorial(s) * factorial((n + m) / 2 - s) * factorial((n - m) / 2 - s);
        let c = num / den;
        let term = c * rho.powi((n - 2 * s) as i32);
        sum += if s % 2 == 0 { term } else { -term };
    }
    sum
}

fn factorial(k: usize) -> f64 {
    (1..=k).map(|i| i as f64).product()
}

/// Zernike `Z_j` (Noll) at polar coordinates `(rho, theta)`. The polynomial is evaluated for
/// any `rho` (not clipped at 1), so a grey pupil edge sees a smooth continuation.
pub fn zernike(j: usize, rho: f64, theta: f64) -> Result<f64> {
    let (n, m) = noll_to_nm(j)?;
    Ok(zernike_nm(n, m, rho, theta))
}

fn zernike_nm(n: usize, m: isize, rho: f64, theta: f64) -> f64 {
    let ma = m.unsigned_abs();
    let r = radial(n, ma, rho);
    if m == 0 {
        ((n + 1) as f64).sqrt() * r
    } else if m > 0 {
        (2.0 * (n + 1) as f64).sqrt() * r * (ma as f64 * theta).cos()
    } else {
        (2.0 * (n + 1) as f64).sqrt() * r * (ma as f64 * theta).sin()
    }
}

/// The first `n_modes` Zernikes sampled on a grid, with the least-squares machinery to fit and
/// remove them over a weighted pupil.
#[derive(Debug, Clone)]
pub struct ZernikeBasis {
    grid: Grid,
    radius: f64,
    /// `modes[[j - 1, row, col]]`.
    modes: Array3<f64>,
}

impl ZernikeBasis {
    /// `Z_1 .. Z_n_modes` on `grid` over a disc of `radius` (grid units, e.g. 0.5 D). The maps
    /// cover the whole grid (no clipping at the disc edge): the pupil weights of
    /// [`ZernikeBasis::fit`] restrict them, so grey edge pixels are fitted consistently.
    pub fn new(grid: &Grid, n_modes: usize, radius: f64) -> Result<Self> {
        check_size("number of Zernike modes", n_modes, 1, MAX_NOLL)?;
        check_positive("Zernike radius", radius)?;
        let n = grid.n();
        let nm: Vec<(usize, isize)> = (1..=n_modes).map(noll_to_nm).collect::<Result<_>>()?;
        let mut modes = Array3::zeros((n_modes, n, n));
        for (k, mut plane) in modes.axis_iter_mut(Axis(0)).enumerate() {
            let (nn, mm) = nm[k];
            for ((r, c), v) in plane.indexed_iter_mut() {
                let (x, y) = (grid.coord(c), grid.coord(r));
                let rho = x.hypot(y) / radius;
                *v = zernike_nm(nn, mm, rho, y.atan2(x));
            }
        }
        Ok(Self {
            grid: *grid,
            radius,
            modes,
        })
    }

    /// Number of modes.
    pub fn len(&self) -> usize {
        self.modes.len_of(Axis(0))
    }

    /// True when the basis holds no mode (never, by construction).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Disc radius in grid units.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Mode `j` (Noll, 1-based) as a map.
    pub fn mode(&self, j: usize) -> Result<ndarray::ArrayView2<'_, f64>> {
        check_size("Noll index", j, 1, self.len())?;
        Ok(self.modes.index_axis(Axis(0), j - 1))
    }

    fn check_map(&self, map: &Array2<f64>, what: &'static str) -> Result<()> {
        if map.dim() != (self.grid.n(), self.grid.n()) {
            return Err(Error::GridMismatch {
                context: what,
                expected: format!("{0}x{0}", self.grid.n()),
                found: format!("{:?}", map.dim()),
            });
        }
        Ok(())
    }

    /// Weighted inner products `<Z_i, Z_j>_w / sum w` (the Gram matrix on the pupil `weight`).
    pub fn gram(&self, weight: &Array2<f64>) -> Result<Array2<f64>> {
        self.check_map(weight, "ZernikeBasis::gram weight")?;
        let wsum = weight.sum();
        check_positive("pupil weight sum", wsum)?;
        let k = self.len();
        let mut g = Array2::zeros((k, k));
        for i in 0..k {
            let zi = self.modes.index_axis(Axis(0), i);
            for j in 0..=i {
                let zj = self.modes.index_axis(Axis(0), j);
                let v = ndarray::Zip::from(&zi)
                    .and(&zj)
                    .and(weight)
                    .fold(0.0, |acc, a, b, w| acc + a * b * w)
                    / wsum;
                g[[i, j]] = v;
                g[[j, i]] = v;
            }
        }
        Ok(g)
    }

    /// Least-squares coefficients of the first `n` modes fitted to `map` with the pupil weights
    /// `weight` (normal equations, Cholesky by faer).
    pub fn fit(&self, map: &Array2<f64>, weight: &Array2<f64>, n: usize) -> Result<Vec<f64>> {
        check_size("number of Zernikes fitted", n, 0, self.len())?;
        self.check_map(map, "ZernikeBasis::fit map")?;
        if n == 0 {
            return Ok(Vec::new());
        }
        let g = self.gram(weight)?;
        let wsum = weight.sum();
        let rhs: Vec<f64> = (0..n)
            .map(|i| {
                ndarray::Zip::from(&self.modes.index_axis(Axis(0), i))
                    .and(map)
                    .and(weight)
                    .fold(0.0, |acc, z, m, w| acc + z * m * w)
                    / wsum
            })
            .collect();
        let a = Mat::<f64>::from_fn(n, n, |i, j| g[[i, j]]);
        let llt = a.llt(Side::Lower).map_err(|e| Error::LinearAlgebra {
            context: "Zernike fit",
            reason: format!(
                "the first {n} Zernikes are not independent on this pupil (Cholesky: {e:?})"
            ),
        })?;
        let b = Mat::<f64>::from_fn(n, 1, |i, _| rhs[i]);
        let x = faer::linalg::solvers::Solve::solve(&llt, &b);
        Ok((0..n).map(|i| x[(i, 0)]).collect())
    }

    /// `map` minus its least-squares fit on the first `n` modes over the pupil `weight`; also
    /// returns the coefficients. The residual has zero weighted projection on each removed mode.
    pub fn remove(
        &self,
        map: &Array2<f64>,
        weight: &Array2<f64>,
        n: usize,
    ) -> Result<(Array2<f64>, Vec<f64>)> {
        let coeffs = self.fit(map, weight, n)?;
        let mut out = map.clone();
        for (i, c) in coeffs.iter().enumerate() {
            out.scaled_add(-c, &self.modes.index_axis(Axis(0), i));
        }
        Ok((out, coeffs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noll_table_matches_the_literature() {
        // literature.md section 4, j = 1..21.
        let n = [
            0, 1, 1, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 4, 5, 5, 5, 5, 5, 5,
        ];
        let m = [
            0, 1, 1, 0, 2, 2, 1, 1, 3, 3, 0, 2, 2, 4, 4, 1, 1, 3, 3, 5, 5,
        ];
        for j in 1..=21 {
            let (nn, mm) = noll_to_nm(j).unwrap();
            assert_eq!((nn, mm.unsigned_abs()), (n[j - 1], m[j - 1]), "j = {j}");
            if mm != 0 {
                assert_eq!(
                    mm > 0,
                    j % 2 == 0,
                    "cos for even j, sin for odd j (j = {j})"
                );
            }
        }
        assert!(noll_to_nm(0).is_err());
        // Z2 is x-tilt 2 rho cos(theta), Z4 defocus sqrt(3)(2 rho^2 - 1).
        assert!((zernike(2, 0.5, 0.0).unwrap() - 1.0).abs() < 1e-15);
        assert!((zernike(4, 0.0, 0.0).unwrap() + 3f64.sqrt()).abs() < 1e-15);
        assert!((zernike(3, 1.0, std::f64::consts::FRAC_PI_2).unwrap() - 2.0).abs() < 1e-15);
    }
}
