//! Shack-Hartmann geometry and slopes (paper section 2.3, eq. 4 and its footnote).
//!
//! ## Geometry
//! `N` square subapertures across (the lab used 29 of the HASO's 32 x 40), each of side
//! `d = D / N`, in the footnote's coordinates: **the lower-left corner of the lower-left
//! subaperture is `(0, 0)` and the upper-right corner of the upper-right subaperture is
//! `(D, D)`**, x along columns, y along rows (up). Subaperture `(row, col)` has its centre at
//! `((col + 1/2) d, (row + 1/2) d)`. The pupil is the disc inscribed in that square (centre
//! `(D/2, D/2)`, radius `D/2`), the same D as the DM's pupil and the science camera's.
//!
//! **Used subapertures** ([`UsedCriterion`]): by default a subaperture is used when at least half
//! of its area is inside the pupil ([`UsedCriterion::IlluminatedFraction`]`(0.5)`, the fraction
//! computed on a 32 x 32 sub-grid); [`UsedCriterion::CentreInside`] is the other common choice.
//! Slopes are listed for used subapertures only, row-major from the bottom-left.
//!
//! ## Slopes (eq. 4), in radians of phase per D
//! `x_slope(i) = <dPhi/dx>_i`, the mean of the phase gradient over subaperture `i`.
//!
//! **Closed form for a sine of eq. 5.** Let `Phi = a sin(2 pi (kx x + ky y) - phi)` with the
//! wave vector `(kx, ky) = cpa (cos alpha, -sin alpha)` in cycles per D. Then
//! `dPhi/dx = 2 pi kx a cos(theta(x, y))`. Writing `x = x_i + u`, `y = y_i + v` with
//! `|u|, |v| <= d/2` and `theta_i = theta(x_i, y_i)`:
//!
//! `<cos theta> = (1/d^2) int int cos(theta_i + 2 pi kx u + 2 pi ky v) du dv`
//! `            = cos(theta_i) [ (1/d) int cos(2 pi kx u) du ] [ (1/d) int cos(2 pi ky v) dv ]`
//!
//! because the `sin(2 pi kx u)` terms are odd and integrate to zero over the symmetric square;
//! `(1/d) int_{-d/2}^{d/2} cos(2 pi k u) du = sin(pi k d) / (pi k d) = sinc(pi k d)`. Hence
//!
//! `<dPhi/dx>_i = dPhi/dx(x_i, y_i) sinc(pi kx d) sinc(pi ky d)`, and the same for y:
//!
//! the gradient at the subaperture centre times two sinc factors ([`ShackHartmann::closed_form_slopes`]).
//! Sums of sines add (linearity). The subaperture Nyquist limit is `N / 2` cycles per aperture.
//!
//! **Numeric, for any sampled phase.** By the fundamental theorem of calculus,
//! `int int dPhi/dx dx dy = int [Phi(x_R, y) - Phi(x_L, y)] dy`: the mean x slope is the
//! difference of the right-edge and left-edge integrals divided by the area `d^2` (and the
//! top minus bottom edge for y). The phase is therefore sampled on the *edge lattice*
//! ([`EdgeLattice`]): `m` intervals per subaperture side, points at `(j d / m, i d / m)`,
//! `j, i = 0 ..= N m`, so every subaperture edge is a lattice line. The edge integrals use the
//! trapezoid rule (exact for the bilinear interpolant of the samples) or Simpson's rule
//! (`m` even; error `O((k d / m)^4)`); both integrate constants exactly, so a sampled tilt gives
//! exactly its slope in every subaperture and a piston exactly zero.

use crate::error::{Error, Result};
use dm::{Origin, SineWaveSet};
use ndarray::Array2;
use optics_core::error::{check, ParamError};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Largest number of subapertures across accepted.
pub const MAX_SUBAPERTURES_ACROSS: usize = 256;

/// Which subapertures of the square array are used for a circular pupil.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UsedCriterion {
    /// The subaperture centre lies inside the pupil disc.
    CentreInside,
    /// At least this fraction (in (0, 1]) of the subaperture's area lies inside the disc.
    IlluminatedFraction(f64),
}

impl Default for UsedCriterion {
    /// Half the area illuminated.
    fn default() -> Self {
        UsedCriterion::IlluminatedFraction(0.5)
    }
}

/// `x` and `y` slopes (radians of phase per D) of the used subapertures, in the sensor's order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Slopes {
    /// Mean `dPhi/dx` per used subaperture.
    pub x: Vec<f64>,
    /// Mean `dPhi/dy` per used subaperture.
    pub y: Vec<f64>,
}

impl Slopes {
    /// Zero slopes for `n` subapertures.
    pub fn zeros(n: usize) -> Self {
        Self {
            x: vec![0.0; n],
            y: vec![0.0; n],
        }
    }

    /// Number of subapertures.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when there are no subapertures.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The measurement vector `[x..., y...]` (length `2 n`).
    pub fn to_vector(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(2 * self.len());
        v.extend_from_slice(&self.x);
        v.extend_from_slice(&self.y);
        v
    }

    /// Slopes from a measurement vector `[x..., y...]` of even length.
    pub fn from_vector(v: &[f64]) -> Self {
        let n = v.len() / 2;
        Self {
            x: v[..n].to_vec(),
            y: v[n..2 * n].to_vec(),
        }
    }

    /// Root mean square over all `2 n` values.
    pub fn rms(&self) -> f64 {
        rms(&self.to_vector())
    }
}

/// Root mean square of a vector (0 for an empty one).
pub(crate) fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt()
}

/// Quadrature rule for the edge integrals of the numeric slopes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeRule {
    /// Trapezoid: exact for the bilinear interpolant of the samples.
    Trapezoid,
    /// Simpson (needs an even number of intervals per side): fourth-order accurate.
    Simpson,
}

/// The sampling of the numeric slopes: `m` intervals per subaperture side on the edge lattice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeLattice {
    intervals: usize,
    rule: EdgeRule,
    weights: [f64; 65],
}

impl EdgeLattice {
    /// `intervals` per subaperture side (1..=64; even for Simpson) and the quadrature rule.
    pub fn new(intervals: usize, rule: EdgeRule) -> Result<Self> {
        let even = rule == EdgeRule::Simpson;
        if !(1..=64).contains(&intervals) || (even && intervals % 2 == 1) {
            return Err(ParamError::new(
                "lattice intervals per subaperture",
                intervals,
                if even {
                    "an even integer in [2, 64] for Simpson's rule"
                } else {
                    "an integer in [1, 64]"
                },
            )
            .into());
        }
        // Weights in units of the lattice step h = d / m.
        let mut weights = [0.0; 65];
        for (k, w) in weights.iter_mut().enumerate().take(intervals + 1) {
            *w = match rule {
                EdgeRule::Trapezoid => {
                    if k == 0 || k == intervals {
                        0.5
                    } else {
                        1.0
                    }
                }
                EdgeRule::Simpson => {
                    if k == 0 || k == intervals {
                        1.0 / 3.0
                    } else if k % 2 == 1 {
                        4.0 / 3.0
                    } else {
                        2.0 / 3.0
                    }
                }
            };
        }
        Ok(Self {
            intervals,
            rule,
            weights,
        })
    }

    /// Intervals per subaperture side.
    pub fn intervals(&self) -> usize {
        self.intervals
    }

    /// The quadrature rule.
    pub fn rule(&self) -> EdgeRule {
        self.rule
    }
}

/// A Shack-Hartmann sensor of `N x N` square subapertures over the pupil's bounding square.
#[derive(Debug, Clone, PartialEq)]
pub struct ShackHartmann {
    n: usize,
    criterion: UsedCriterion,
    /// `(row, col)` of each used subaperture, row-major from the bottom-left.
    used: Vec<(usize, usize)>,
    /// Illuminated fraction of every subaperture of the square, row-major.
    fraction: Vec<f64>,
}

impl ShackHartmann {
    /// A sensor of `n_across` subapertures across (1..=256) with the used mask of a circular
    /// pupil chosen by `criterion`.
    pub fn new(n_across: usize, criterion: UsedCriterion) -> Result<Self> {
        if !(1..=MAX_SUBAPERTURES_ACROSS).contains(&n_across) {
            return Err(ParamError::new(
                "subapertures_across",
                n_across,
                format!("an integer in [1, {MAX_SUBAPERTURES_ACROSS}]"),
            )
            .into());
        }
        if let UsedCriterion::IlluminatedFraction(f) = criterion {
            check(
                "illuminated fraction",
                f,
                f.is_finite() && f > 0.0 && f <= 1.0,
                "finite, in (0, 1]",
            )?;
        }
        let d = 1.0 / n_across as f64;
        const SUB: usize = 32;
        let fraction: Vec<f64> = (0..n_across * n_across)
            .into_par_iter()
            .map(|k| {
                let (row, col) = (k / n_across, k % n_across);
                let mut inside = 0usize;
                for i in 0..SUB {
                    let y = (row as f64 + (i as f64 + 0.5) / SUB as f64) * d - 0.5;
                    for j in 0..SUB {
                        let x = (col as f64 + (j as f64 + 0.5) / SUB as f64) * d - 0.5;
                        inside += usize::from(x * x + y * y < 0.25);
                    }
                }
                inside as f64 / (SUB * SUB) as f64
            })
            .collect();
        let mut used = Vec::new();
        for row in 0..n_across {
            for col in 0..n_across {
                let ok = match criterion {
                    UsedCriterion::CentreInside => {
                        let (x, y) = ((col as f64 + 0.5) * d - 0.5, (row as f64 + 0.5) * d - 0.5);
                        x * x + y * y < 0.25
                    }
                    UsedCriterion::IlluminatedFraction(f) => {
                        fraction[row * n_across + col] >= f - 1e-12
                    }
                };
                if ok {
                    used.push((row, col));
                }
            }
        }
        if used.is_empty() {
            return Err(ParamError::new(
                "illuminated fraction",
                match criterion {
                    UsedCriterion::IlluminatedFraction(f) => f,
                    UsedCriterion::CentreInside => 0.0,
                },
                format!(
                    "a criterion that keeps at least one of {n_across}x{n_across} subapertures"
                ),
            )
            .into());
        }
        Ok(Self {
            n: n_across,
            criterion,
            used,
            fraction,
        })
    }

    /// The lab's sensor: 29 subapertures across, half-illuminated criterion.
    pub fn lab() -> Self {
        Self::new(29, UsedCriterion::default()).expect("29 across is valid")
    }

    /// Subapertures across.
    pub fn n_across(&self) -> usize {
        self.n
    }

    /// The used-subaperture criterion.
    pub fn criterion(&self) -> UsedCriterion {
        self.criterion
    }

    /// Subaperture side `d = D / N` (units of D).
    pub fn subaperture_side(&self) -> f64 {
        1.0 / self.n as f64
    }

    /// Subaperture Nyquist frequency, `N / 2` cycles per aperture.
    pub fn nyquist_cpa(&self) -> f64 {
        0.5 * self.n as f64
    }

    /// Number of used subapertures.
    pub fn n_used(&self) -> usize {
        self.used.len()
    }

    /// `(row, col)` of used subaperture `i`.
    pub fn index(&self, i: usize) -> (usize, usize) {
        self.used[i]
    }

    /// Illuminated fraction of used subaperture `i` (area inside the pupil / `d^2`).
    pub fn illuminated_fraction(&self, i: usize) -> f64 {
        let (r, c) = self.used[i];
        self.fraction[r * self.n + c]
    }

    /// Centre of used subaperture `i` in the footnote's corner coordinates (units of D).
    pub fn centre(&self, i: usize) -> (f64, f64) {
        let (r, c) = self.used[i];
        let d = self.subaperture_side();
        ((c as f64 + 0.5) * d, (r as f64 + 0.5) * d)
    }

    /// The used mask over the `N x N` array, `[row, col]`.
    pub fn used_mask(&self) -> Array2<bool> {
        let mut m = Array2::from_elem((self.n, self.n), false);
        for &(r, c) in &self.used {
            m[[r, c]] = true;
        }
        m
    }

    /// Eq. 4 closed form for the sine waves of `set` (see the module docs): the gradient at each
    /// subaperture centre times `sinc(pi kx d) sinc(pi ky d)`, summed over the waves. Centres
    /// are converted from corner coordinates to the set's origin.
    pub fn closed_form_slopes(&self, set: &SineWaveSet) -> Slopes {
        let d = self.subaperture_side();
        let shift = set.origin().offset() - Origin::Corner.offset();
        let mut out = Slopes::zeros(self.n_used());
        for wave in set.waves() {
            let (kx, ky) = wave.wave_vector();
            let factor = sinc(PI * kx * d) * sinc(PI * ky * d);
            for i in 0..self.n_used() {
                let (x, y) = self.centre(i);
                let (gx, gy) = wave.gradient(x + shift, y + shift);
                out.x[i] += gx * factor;
                out.y[i] += gy * factor;
            }
        }
        out
    }

    /// Lattice coordinates along either axis, corner coordinates: `j d / m`, `j = 0 ..= N m`.
    pub fn lattice_coords(&self, lattice: &EdgeLattice) -> Vec<f64> {
        let nm = self.n * lattice.intervals;
        (0..=nm).map(|j| j as f64 / nm as f64).collect()
    }

    /// Samples `phase(x, y)` (corner coordinates, units of D) on the edge lattice,
    /// `[row (y), col (x)]`.
    pub fn sample_lattice(
        &self,
        lattice: &EdgeLattice,
        phase: impl Fn(f64, f64) -> f64 + Sync,
    ) -> Array2<f64> {
        let t = self.lattice_coords(lattice);
        let len = t.len();
        let mut out = Array2::zeros((len, len));
        out.axis_iter_mut(ndarray::Axis(0))
            .into_par_iter()
            .enumerate()
            .for_each(|(r, mut row)| {
                for (c, v) in row.iter_mut().enumerate() {
                    *v = phase(t[c], t[r]);
                }
            });
        out
    }

    /// The phase of a sine-wave set on the edge lattice (coordinates converted to its origin).
    pub fn sample_sine_set(&self, lattice: &EdgeLattice, set: &SineWaveSet) -> Array2<f64> {
        let shift = set.origin().offset() - Origin::Corner.offset();
        self.sample_lattice(lattice, |x, y| {
            set.waves()
                .iter()
                .map(|w| w.value(x + shift, y + shift))
                .sum()
        })
    }

    /// Numeric slopes of a phase map sampled on the edge lattice (`(N m + 1)` square):
    /// difference of the opposite edge integrals over the area (see the module docs).
    pub fn numeric_slopes(&self, lattice: &EdgeLattice, phase: &Array2<f64>) -> Result<Slopes> {
        let len = self.n * lattice.intervals + 1;
        if phase.dim() != (len, len) {
            return Err(Error::Shape {
                what: "lattice phase map",
                expected: format!("{len} x {len}"),
                found: format!("{} x {}", phase.nrows(), phase.ncols()),
            });
        }
        let mut out = Slopes::zeros(self.n_used());
        self.numeric_slopes_into(lattice, phase, &mut out);
        Ok(out)
    }

    /// [`ShackHartmann::numeric_slopes`] into an existing [`Slopes`] of the right length, without
    /// allocation or shape checks (the hot path of the closed loop).
    pub fn numeric_slopes_into(
        &self,
        lattice: &EdgeLattice,
        phase: &Array2<f64>,
        out: &mut Slopes,
    ) {
        let m = lattice.intervals;
        let w = &lattice.weights[..=m];
        // h / d^2 with h = d / m: the edge integral's step over the area.
        let scale = self.n as f64 / m as f64;
        for (i, &(r, c)) in self.used.iter().enumerate() {
            let (r0, c0) = (r * m, c * m);
            let mut sx = 0.0;
            let mut sy = 0.0;
            for (k, &wk) in w.iter().enumerate() {
                sx += wk * (phase[[r0 + k, c0 + m]] - phase[[r0 + k, c0]]);
                sy += wk * (phase[[r0 + m, c0 + k]] - phase[[r0, c0 + k]]);
            }
            out.x[i] = sx * scale;
            out.y[i] = sy * scale;
        }
    }
}

/// `sin(t) / t`, with its Taylor series near 0.
fn sinc(t: f64) -> f64 {
    if t.abs() < 1e-4 {
        1.0 - t * t / 6.0
    } else {
        t.sin() / t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dm::SineWave;

    #[test]
    fn lab_geometry_counts_and_symmetry() {
        let s = ShackHartmann::lab();
        let centre = ShackHartmann::new(29, UsedCriterion::CentreInside).unwrap();
        // Both close to pi/4 of 841 = 660.5.
        for n in [s.n_used(), centre.n_used()] {
            assert!((600..=700).contains(&n), "{n}");
        }
        let m = s.used_mask();
        for ((r, c), &u) in m.indexed_iter() {
            assert_eq!(u, m[[28 - r, c]]);
            assert_eq!(u, m[[c, r]]);
        }
        // Footnote: lower-left corner (0,0), upper-right (D,D); the centre subaperture at D/2.
        assert!(m[[14, 14]] && !m[[0, 0]]);
        let i = (0..s.n_used()).find(|&i| s.index(i) == (14, 14)).unwrap();
        let (x, y) = s.centre(i);
        assert!((x - 0.5).abs() < 1e-15 && (y - 0.5).abs() < 1e-15);
    }

    #[test]
    fn bad_input_is_rejected() {
        assert!(ShackHartmann::new(0, UsedCriterion::default()).is_err());
        assert!(ShackHartmann::new(29, UsedCriterion::IlluminatedFraction(1.5)).is_err());
        assert!(EdgeLattice::new(3, EdgeRule::Simpson).is_err());
        assert!(EdgeLattice::new(0, EdgeRule::Trapezoid).is_err());
        let s = ShackHartmann::lab();
        let l = EdgeLattice::new(2, EdgeRule::Simpson).unwrap();
        assert!(s.numeric_slopes(&l, &Array2::zeros((10, 10))).is_err());
    }

    #[test]
    fn origin_choice_moves_the_closed_form() {
        let s = ShackHartmann::lab();
        let w = SineWave::new(0.1, 28.7, 2.95, 0.0).unwrap();
        let a = s.closed_form_slopes(&SineWaveSet::new(vec![w], Origin::Corner));
        let b = s.closed_form_slopes(&SineWaveSet::new(vec![w], Origin::Centre));
        let diff: Vec<f64> = a
            .to_vector()
            .iter()
            .zip(b.to_vector())
            .map(|(p, q)| p - q)
            .collect();
        assert!(rms(&diff) > 0.1 * a.rms());
    }
}
