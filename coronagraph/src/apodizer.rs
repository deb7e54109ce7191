//! The APLC apodizer and its numerical design (Soummer, Aime & Falloon 2003; Soummer 2005):
//! the eigenfunction of the pupil -> focal mask -> pupil operator with the largest eigenvalue.
//!
//! ## The operator
//! With `P` the (grey) pupil, `A` the MFT onto the focal-mask samples and `b` the blocked
//! fraction of each sample ([`crate::FocalPlaneMask`]), the part of an apodized field
//! `E = P psi` stopped by the mask and sent back to the pupil is `K E = A^H b A E`, and the
//! design operator is `P K P`. Its eigenfunction `psi` with `P K P psi = Lambda psi` is the
//! apodizer: where `P = 1` the Lyot-plane field is `E - K E = (1 - Lambda) E`, so a Lyot stop
//! inside the pupil sees a scaled copy of the apodized pupil whose diffraction is
//! `(1 - Lambda)^2` times the non-coronagraphic image.
//!
//! ## The solver (paper-notes.md, section 3: power iteration drifts on the GPI pupil)
//! `P K P = B^T B` (restricted to real apodizers) with `B` the `m x npix` map from pupil samples
//! to the `m` blocked focal samples. Its non-zero spectrum is that of the small `m x m` matrix
//! `B B^T`, solved exactly with faer's self-adjoint eigendecomposition; the eigenvector maps back
//! with `B^T`. Two facts keep it small and cheap:
//! - because the sampled mask is point-symmetric, `(B psi)(-u) = conj((B psi)(u))` for a real
//!   `psi`, so the real and imaginary parts on half of the mask (plus the axis sample) are `m`
//!   real unknowns, and `B B^T` is a real symmetric `m x m` matrix;
//! - its entries depend on the pupil only through `H(w) = dx du MFT[P^2](w)` at sums and
//!   differences `w = u +- u'` of mask samples, which lie on one `(4K + 1)^2` grid: a single
//!   MFT, no `m x npix` matrix is ever stored.
//!
//! The design reports the top eigenvalues (to show how close to degenerate the spectrum is),
//! uses the criterion "largest eigenvalue", makes the apodizer real (exactly, by construction),
//! signs it to a positive mean and normalises it to a maximum of 1.

use crate::error::{Error, Result};
use crate::fpm::FocalPlaneMask;
use faer::Mat;
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{AmplitudeMask, Grid, MftPropagator, Operator, ParamError, Wavefront};

/// Largest eigenproblem accepted (blocked focal samples): about 10 s of eigen-solve.
pub const MAX_DESIGN_SAMPLES: usize = 6000;

/// A real apodizer transmission on the entrance-pupil grid.
#[derive(Debug, Clone)]
pub struct Apodizer {
    mask: AmplitudeMask,
}

impl Apodizer {
    /// Wraps a transmission map on `grid` (finite values; a negative value is a pi phase).
    pub fn new(grid: Grid, transmission: Array2<f64>) -> Result<Self> {
        Ok(Self {
            mask: AmplitudeMask::new(grid, transmission)?,
        })
    }

    /// No apodization (transmission 1): a classical Lyot coronagraph.
    pub fn clear(grid: Grid) -> Self {
        Self {
            mask: AmplitudeMask::new(grid, Array2::ones((grid.n(), grid.n())))
                .expect("ones are finite"),
        }
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        self.mask.grid()
    }

    /// Transmission `[row (y), col (x)]`.
    pub fn transmission(&self) -> &Array2<f64> {
        self.mask.transmission()
    }
}

/// The result of [`design_apodizer`].
#[derive(Debug, Clone)]
pub struct ApodizerDesign {
    /// The apodizer (max 1, real).
    pub apodizer: Apodizer,
    /// The eigenvalue `Lambda` of the chosen eigenfunction: the fraction of the apodized
    /// pupil's energy that falls on the focal mask.
    pub eigenvalue: f64,
    /// The largest eigenvalues, descending (the first is [`ApodizerDesign::eigenvalue`]).
    pub top_eigenvalues: Vec<f64>,
    /// Energy throughput `sum (P a)^2 / sum P^2`.
    pub throughput: f64,
    /// Peak throughput `(sum P a)^2 / (sum P)^2`: the off-axis PSF peak relative to the
    /// unapodized pupil's.
    pub peak_throughput: f64,
    /// Number of blocked focal samples `m` (the size of the eigenproblem).
    pub mask_samples: usize,
    /// `max |P K P psi - Lambda psi| / max |psi|` of the returned apodizer, a self-check.
    pub residual: f64,
    /// The criterion that chose the eigenfunction.
    pub criterion: DesignCriterion,
    /// `(eigenvalue, peak throughput)` of every candidate examined, by descending eigenvalue.
    pub candidates: Vec<(f64, f64)>,
    /// The minimum over the open pupil (`P > 0`) of every candidate (normalised to a maximum
    /// of 1), in the order of [`ApodizerDesign::candidates`]: below [`NEGATIVE_LOBE_TOLERANCE`]
    /// the candidate has a negative (pi-phase) lobe and is rejected.
    pub candidate_minima: Vec<f64>,
    /// The minimum of the chosen apodizer over the open pupil (at least
    /// `-NEGATIVE_LOBE_TOLERANCE`: the design is an amplitude mask).
    pub minimum: f64,
}

/// The most negative value (relative to the maximum, 1) an apodizer may take on the open pupil
/// and still count as an amplitude mask: an eigenfunction whose minimum is below
/// `-NEGATIVE_LOBE_TOLERANCE` has a pi-phase lobe (a phase apodizer, not GPI's amplitude
/// mask) and [`design_apodizer`] rejects it. 1e-6 is far above the eigen-solve's rounding
/// (its residual is ~1e-13) and far below any lobe that changes the image (a lobe of 1e-6 in
/// amplitude is 1e-12 of the pupil's energy).
pub const NEGATIVE_LOBE_TOLERANCE: f64 = 1e-6;

/// How the apodizer is chosen among the eigenfunctions.
///
/// The largest eigenvalue is the textbook choice, but on a pupil with spiders the spectrum is
/// nearly degenerate and the top eigenfunction can be a zero-mean mode; the planet-friendly
/// choice is the mode with the most light in the core among the top few.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DesignCriterion {
    /// The eigenfunction with the largest eigenvalue.
    LargestEigenvalue,
    /// Among the `candidates` largest eigenvalues, the eigenfunction with the largest peak
    /// throughput `(sum P a)^2 / (sum P)^2`.
    MaxPeakThroughput {
        /// How many of the top eigenfunctions are examined.
        candidates: usize,
    },
}

/// Designs the APLC apodizer for `pupil` and `fpm` by the exact eigen-solve (module docs).
/// `n_report` eigenvalues are returned in [`ApodizerDesign::top_eigenvalues`]. Candidates with
/// a negative lobe on the open pupil ([`NEGATIVE_LOBE_TOLERANCE`]) are rejected; when every
/// candidate the criterion examines has one, the design fails with [`Error::Design`] naming the
/// minima.
pub fn design_apodizer(
    pupil: &AmplitudeMask,
    fpm: &FocalPlaneMask,
    criterion: DesignCriterion,
    n_report: usize,
) -> Result<ApodizerDesign> {
    let grid = *pupil.grid();
    let p = pupil.transmission();
    let fgrid = *fpm.grid();
    let side = fgrid.n();
    let half = (side / 2) as isize;
    let b = fpm.blocked();
    // Unknowns: the axis sample, then the half plane (l > 0, or l = 0 and k > 0), each with
    // its real and imaginary part. Offsets (k, l) in samples from the axis.
    let mut rows: Vec<(isize, isize, bool, f64)> = Vec::new(); // (k, l, is_imag, weight)
    for l in -half..=half {
        for k in -half..=half {
            let bv = b[[(l + half) as usize, (k + half) as usize]];
            if bv <= 0.0 {
                continue;
            }
            let root2 = std::f64::consts::SQRT_2;
            if k == 0 && l == 0 {
                rows.push((0, 0, false, 1.0));
            } else if l > 0 || (l == 0 && k > 0) {
                rows.push((k, l, false, root2));
                rows.push((k, l, true, root2));
            }
        }
    }
    let m = rows.len();
    if m == 0 {
        return Err(Error::Design {
            reason: "the focal mask blocks no sample".into(),
        });
    }
    if m > MAX_DESIGN_SAMPLES {
        return Err(ParamError::new(
            "focal mask samples for the apodizer design",
            m,
            format!(
                "at most {MAX_DESIGN_SAMPLES} (lower samples_per_lambda_d or the mask diameter)"
            ),
        )
        .into());
    }
    // H on the grid of sums and differences, (4K + 1)^2 samples at the mask's pitch.
    let hgrid = Grid::focal(4 * half as usize + 1, fgrid.pixel_scale())?;
    let hh = 2 * half;
    let mft = MftPropagator::new(&grid, &hgrid)?;
    let p2 = Wavefront::from_field(p.mapv(|t| Complex64::new(t * t, 0.0)), grid, 1.0)?;
    let mut hw = Wavefront::zeros(hgrid, 1.0)?;
    mft.forward_into(&p2, &mut hw, &mut Operator::make_scratch(&mft))?;
    let c = grid.pixel_scale() * fgrid.pixel_scale();
    let h = |dk: isize, dl: isize| hw.field()[[(dl + hh) as usize, (dk + hh) as usize]] * c;
    let sb: Vec<f64> = rows
        .iter()
        .map(|&(k, l, _, _)| b[[(l + half) as usize, (k + half) as usize]].sqrt())
        .collect();
    // S = B_r B_r^T from G = B B^H (differences) and G' = B B^T (sums).
    let s = Mat::<f64>::from_fn(m, m, |i, j| {
        let (ki, li, imi, wi) = rows[i];
        let (kj, lj, imj, wj) = rows[j];
        let scale = sb[i] * sb[j] * wi * wj;
        let g = h(ki - kj, li - lj);
        let gp = h(ki + kj, li + lj);
        let v = match (imi, imj) {
            (false, false) => 0.5 * (g.re + gp.re),
            (true, true) => 0.5 * (g.re - gp.re),
            (true, false) => 0.5 * (g.im + gp.im),
            (false, true) => 0.5 * (gp.im - g.im),
        };
        scale * v
    });
    let (values, u) = symmetric_eigen(&s)?;
    let top_eigenvalues: Vec<f64> = values.iter().rev().take(n_report.max(1)).copied().collect();
    let u = u.as_ref();
    let mft_mask = MftPropagator::new(&grid, &fgrid)?;
    // psi_j = B_r^T w_j for the candidate eigenvectors, and the one the criterion picks.
    let n_candidates = match criterion {
        DesignCriterion::LargestEigenvalue => 1,
        DesignCriterion::MaxPeakThroughput { candidates } => candidates.clamp(1, m),
    };
    let mut best: Option<(f64, usize, Array2<f64>)> = None;
    let mut candidates = Vec::with_capacity(n_candidates);
    let mut candidate_minima = Vec::with_capacity(n_candidates);
    for j in 0..n_candidates {
        let col = m - 1 - j;
        let psi = eigenfunction(
            &rows,
            &sb,
            |i| u[(i, col)],
            half,
            p,
            &grid,
            &fgrid,
            &mft_mask,
        )?;
        let pa = p * &psi;
        let peak_tp = (pa.sum() / p.sum()).powi(2);
        let minimum = open_minimum(&psi, p);
        candidates.push((values[col], peak_tp));
        candidate_minima.push(minimum);
        if minimum >= -NEGATIVE_LOBE_TOLERANCE && best.as_ref().is_none_or(|(t, _, _)| peak_tp > *t)
        {
            best = Some((peak_tp, col, psi));
        }
    }
    let Some((_, chosen, psi)) = best else {
        let minima: Vec<String> = candidate_minima
            .iter()
            .map(|m| format!("{m:.3e}"))
            .collect();
        return Err(Error::Design {
            reason: format!(
                "every candidate eigenfunction has a negative lobe (minima over the open pupil \
                 [{}], below -{NEGATIVE_LOBE_TOLERANCE:e}): examine more \
                 candidates",
                minima.join(", ")
            ),
        });
    };
    let minimum = open_minimum(&psi, p);
    let eigenvalue = values[chosen];
    // Self-check: apply P K P to psi.
    let residual = {
        let e = Wavefront::from_field(
            Array2::from_shape_fn(p.dim(), |(r, cc)| {
                Complex64::new(p[[r, cc]] * psi[[r, cc]], 0.0)
            }),
            grid,
            1.0,
        )?;
        let mut f = Wavefront::zeros(fgrid, 1.0)?;
        mft_mask.forward_into(&e, &mut f, &mut Operator::make_scratch(&mft_mask))?;
        ndarray::Zip::from(f.field_mut())
            .and(b)
            .for_each(|x, &bb| *x *= bb);
        let mut k = Wavefront::zeros(grid, 1.0)?;
        mft_mask.backward_into(&f, &mut k, &mut Operator::make_scratch(&mft_mask))?;
        let mut worst = 0.0f64;
        for ((r, cc), v) in k.field().indexed_iter() {
            let d = Complex64::new(p[[r, cc]], 0.0) * v - eigenvalue * psi[[r, cc]];
            worst = worst.max(d.norm());
        }
        worst
    };
    let pa = p * &psi;
    let throughput = pa.iter().map(|v| v * v).sum::<f64>() / p.iter().map(|v| v * v).sum::<f64>();
    let peak_throughput = (pa.sum() / p.sum()).powi(2);
    Ok(ApodizerDesign {
        apodizer: Apodizer::new(grid, psi)?,
        eigenvalue,
        top_eigenvalues,
        throughput,
        peak_throughput,
        mask_samples: m,
        residual,
        criterion,
        candidates,
        candidate_minima,
        minimum,
    })
}

/// The minimum of `psi` where the pupil transmits (`p > 0`).
fn open_minimum(psi: &Array2<f64>, p: &Array2<f64>) -> f64 {
    psi.iter()
        .zip(p)
        .filter(|(_, &t)| t > 0.0)
        .fold(f64::INFINITY, |m, (&v, _)| m.min(v))
}

/// Eigenvalues (ascending) and eigenvectors of the real symmetric `s` (lower triangle read).
///
/// Sequential on purpose (same input, same bytes): faer's parallel tridiagonalisation
/// splits its reductions by the thread count, so the last bits of the eigenvectors (and the
/// apodizer) would change with `RAYON_NUM_THREADS`. The design matrix is at most
/// [`MAX_DESIGN_SAMPLES`] across (the GPI H mask at 6 samples per lambda/D: about 900), where the
/// sequential solve costs well under the rest of a run.
fn symmetric_eigen(s: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>)> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors};
    let m = s.nrows();
    let mut u = Mat::<f64>::zeros(m, m);
    let mut values = faer::diag::Diag::<f64>::zeros(m);
    let par = faer::Par::Seq;
    let req =
        evd::self_adjoint_evd_scratch::<f64>(m, ComputeEigenvectors::Yes, par, Default::default());
    let mut buf = MemBuffer::new(req);
    evd::self_adjoint_evd(
        s.as_ref(),
        values.as_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .map_err(|e| Error::Design {
        reason: format!("self-adjoint eigendecomposition: {e:?}"),
    })?;
    let values: Vec<f64> = values.column_vector().iter().copied().collect();
    Ok((values, u))
}

/// `psi = P Re(MFT^H[F])` with `F = sqrt(b) conj(z)`, `z = alpha - i beta` from the eigenvector
/// components `w(i)`; signed to a positive mean and normalised to a maximum of 1.
#[allow(clippy::too_many_arguments)]
fn eigenfunction(
    rows: &[(isize, isize, bool, f64)],
    sb: &[f64],
    w: impl Fn(usize) -> f64,
    half: isize,
    p: &Array2<f64>,
    grid: &Grid,
    fgrid: &Grid,
    mft_mask: &MftPropagator,
) -> Result<Array2<f64>> {
    let mut focal = Wavefront::zeros(*fgrid, 1.0)?;
    for (i, &(k, l, im, weight)) in rows.iter().enumerate() {
        let coeff = w(i) * weight * sb[i];
        let cell = &mut focal.field_mut()[[(l + half) as usize, (k + half) as usize]];
        // conj(alpha - i beta) = alpha + i beta.
        if im {
            cell.im += coeff;
        } else {
            cell.re += coeff;
        }
    }
    let mut back = Wavefront::zeros(*grid, 1.0)?;
    mft_mask.backward_into(&focal, &mut back, &mut Operator::make_scratch(mft_mask))?;
    let mut psi = Array2::from_shape_fn(p.dim(), |(r, cc)| p[[r, cc]] * back.field()[[r, cc]].re);
    let sum: f64 = psi.sum();
    let peak = psi.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if peak.is_nan() || peak <= 0.0 {
        return Err(Error::Design {
            reason: "the eigenfunction vanishes on the pupil".into(),
        });
    }
    let sign = if sum < 0.0 { -1.0 } else { 1.0 };
    psi.mapv_inplace(|v| sign * v / peak);
    Ok(psi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Same inputs, same bytes: the design does not depend on the rayon thread count.
    #[test]
    fn the_design_is_bit_identical_on_one_and_two_threads() {
        let grid = Grid::pupil_across(40).unwrap();
        let pupil = AmplitudeMask::new(grid, pupil::gpi::pupil(&grid, 2).unwrap()).unwrap();
        let fpm = FocalPlaneMask::occulting_disk(5.6, 4.0).unwrap();
        let crit = DesignCriterion::MaxPeakThroughput { candidates: 4 };
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| design_apodizer(&pupil, &fpm, crit, 6).unwrap())
        };
        let (one, two) = (on(1), on(2));
        assert!(
            one.mask_samples > 100,
            "a real eigenproblem: {}",
            one.mask_samples
        );
        let bits = |d: &ApodizerDesign| {
            d.apodizer
                .transmission()
                .iter()
                .chain(&d.top_eigenvalues)
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&one), bits(&two));
        assert_eq!(one.eigenvalue.to_bits(), two.eigenvalue.to_bits());
    }
}
