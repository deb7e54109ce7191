//! Power-law random screens for the aberrations of paper section 3: "a 40 nm rms phase screen
//! wavefront error and 1% amplitude errors, both with a -2 power law in spatial frequency".
//!
//! ## Synthesis
//! A screen is PSD-filtered complex white noise, `s = Re FFT^-1[ W sqrt(PSD(f)) ]`, with `W`
//! complex Gaussian from a `ChaCha8Rng` seeded by the caller (same seed, same bytes), on a
//! periodic `M x M` array `M = oversize x n` times larger than the pupil grid (default 4, the
//! paper's 1012-px image for a 253-px pupil), then cropped to the grid's centre. Frequencies are
//! in cycles per aperture (cycles per D): `f = |k| / (M dx)`. The PSD is
//! `PSD(f) = (f^2 + 1 / L0^2)^(exponent / 2) exp(-(f l0)^2)` with the optional outer scale `L0`
//! and inner scale `l0` (in D; absent = infinite / zero), and `PSD(0) = 0` (no piston).
//!
//! ## Normalisation (literature.md section 4, paper-notes.md section 3)
//! The screen is shifted to a zero weighted mean over the pupil and scaled so that its rms
//! inside the pupil (weighted by the pupil transmission) equals the target, measured either
//! over **all** frequencies ([`RmsBand::All`]) or over the **DM-controllable band** only
//! ([`RmsBand::Below`]): the rms of the same screen low-passed to `f < cutoff` cycles per
//! aperture. The first author's scripts normalise the band below `N_act / 2` (a Butterworth of
//! order 100 at `0.99 N_act / 2`), so "40 nm rms" is the correctable part; that is our default
//! ([`RmsBand::dm_band`] with 32 actuators: 16 cycles per aperture, a sharp cut). Use
//! [`RmsBand::All`] for the total rms.

use crate::element::{AmplitudeMask, PhaseScreen};
use crate::error::{
    check, check_non_negative, check_positive, check_range, check_size, Error, Result,
};
use crate::grid::Grid;
use crate::opd::OpdElement;
use ndarray::Array2;
use num_complex::Complex64;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use rustfft::FftPlanner;

/// Largest generation array side.
const MAX_SCREEN: usize = 8192;

/// Which frequencies the rms normalisation counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RmsBand {
    /// Every frequency of the screen.
    All,
    /// Only `f < cutoff_cpa` cycles per aperture (the DM's control band).
    Below {
        /// Cut-off in cycles per aperture.
        cutoff_cpa: f64,
    },
}

impl RmsBand {
    /// The control band of an `n_actuators`-across DM: below `n_actuators / 2` cycles per
    /// aperture (the first author's normalisation; the default of [`PowerLawScreen::new`] with
    /// 32 actuators).
    pub fn dm_band(n_actuators: usize) -> Self {
        RmsBand::Below {
            cutoff_cpa: n_actuators as f64 / 2.0,
        }
    }
}

/// Parameters of a power-law screen (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerLawScreen {
    exponent: f64,
    rms: f64,
    band: RmsBand,
    outer_scale: Option<f64>,
    inner_scale: Option<f64>,
    oversize: usize,
}

/// A generated screen: the map and its band-limited part, both scaled.
#[derive(Debug, Clone)]
pub struct Screen {
    /// The screen on the grid (zero weighted mean over the pupil).
    pub map: Array2<f64>,
    /// The part below the normalisation band's cut-off (equal to `map` for [`RmsBand::All`]).
    pub band_limited: Array2<f64>,
}

impl PowerLawScreen {
    /// A screen with `PSD ~ f^exponent` (exponent in [-6, 0]; the paper: -2) and `rms` (>= 0, in
    /// the caller's unit: radians, metres or a fractional amplitude) over the default band,
    /// [`RmsBand::dm_band`]`(32)`, oversize 4.
    pub fn new(exponent: f64, rms: f64) -> Result<Self> {
        check_range("PSD exponent", exponent, -6.0, 0.0)?;
        check_non_negative("rms", rms)?;
        Ok(Self {
            exponent,
            rms,
            band: RmsBand::dm_band(32),
            outer_scale: None,
            inner_scale: None,
            oversize: 4,
        })
    }

    /// The rms normalisation band; a cut-off must be finite and > 0.
    pub fn with_band(mut self, band: RmsBand) -> Result<Self> {
        if let RmsBand::Below { cutoff_cpa } = band {
            check_positive("rms band cutoff (cycles per aperture)", cutoff_cpa)?;
        }
        self.band = band;
        Ok(self)
    }

    /// An outer scale `L0` in D (> 0): the PSD flattens below `1 / L0` cycles per aperture.
    pub fn with_outer_scale(mut self, outer_scale: f64) -> Result<Self> {
        self.outer_scale = Some(check_positive("outer scale (D)", outer_scale)?);
        Ok(self)
    }

    /// An inner scale `l0` in D (> 0): a Gaussian roll-off `exp(-(f l0)^2)`.
    pub fn with_inner_scale(mut self, inner_scale: f64) -> Result<Self> {
        self.inner_scale = Some(check_positive("inner scale (D)", inner_scale)?);
        Ok(self)
    }

    /// The generation array is `oversize` (1 to 16) times the grid side.
    pub fn with_oversize(mut self, oversize: usize) -> Result<Self> {
        self.oversize = check_size("screen oversize", oversize, 1, 16)?;
        Ok(self)
    }

    /// The PSD exponent.
    pub fn exponent(&self) -> f64 {
        self.exponent
    }

    /// The target rms.
    pub fn rms(&self) -> f64 {
        self.rms
    }

    /// The normalisation band.
    pub fn band(&self) -> RmsBand {
        self.band
    }

    fn psd(&self, f: f64) -> f64 {
        if f == 0.0 {
            return 0.0;
        }
        let f2 = f * f + self.outer_scale.map_or(0.0, |l| 1.0 / (l * l));
        let mut p = f2.powf(0.5 * self.exponent);
        if let Some(l0) = self.inner_scale {
            p *= (-(f * l0).powi(2)).exp();
        }
        p
    }

    /// The raw periodic screen on an `m x m` array of pixel `dx` D (no crop, no normalisation),
    /// and its part below `cutoff` cycles per aperture (if any).
    pub fn periodic(
        &self,
        m: usize,
        dx: f64,
        cutoff: Option<f64>,
        seed: u64,
    ) -> Result<(Array2<f64>, Option<Array2<f64>>)> {
        self.periodic_window(m, dx, cutoff, seed, 0, m)
    }

    /// [`PowerLawScreen::periodic`]'s rows and columns `off..off + n` only, the same bytes as
    /// cropping the whole array: the white noise is drawn over all `m x m` frequencies in the
    /// same order, the PSD is evaluated once per `|f_x|, |f_y|` pair (the spectrum's four
    /// quadrants share it, and `hypot` of the negated frequencies is the same number), and the
    /// inverse FFT's column pass runs on the kept columns only.
    fn periodic_window(
        &self,
        m: usize,
        dx: f64,
        cutoff: Option<f64>,
        seed: u64,
        off: usize,
        n: usize,
    ) -> Result<(Array2<f64>, Option<Array2<f64>>)> {
        check_size("screen array size", m, 2, MAX_SCREEN)?;
        check_positive("screen pixel", dx)?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let df = 1.0 / (m as f64 * dx);
        // |f| of index k is that of index m - k: `(k - m) df` is `-(m - k) df` exactly.
        let half = m / 2;
        let fold = |k: usize| if k <= half { k } else { m - k };
        let q = half + 1;
        let freq = |k: usize| k as f64 * df;
        let radius = Array2::from_shape_fn((q, q), |(r, c)| freq(c).hypot(freq(r)));
        let amplitude = radius.mapv(|f| self.psd(f).sqrt());
        let mut spec = Array2::<Complex64>::zeros((m, m));
        let mut low = cutoff.map(|_| Array2::<Complex64>::zeros((m, m)));
        for ((r, c), v) in spec.indexed_iter_mut() {
            let re: f64 = StandardNormal.sample(&mut rng);
            let im: f64 = StandardNormal.sample(&mut rng);
            let (fr, fc) = (fold(r), fold(c));
            *v = Complex64::new(re, im) * amplitude[[fr, fc]];
            if let (Some(l), Some(cut)) = (low.as_mut(), cutoff) {
                if radius[[fr, fc]] < cut {
                    l[[r, c]] = *v;
                }
            }
        }
        let full = inverse_fft2_real(spec, off, n);
        Ok((full, low.map(|l| inverse_fft2_real(l, off, n))))
    }

    /// Generates the screen on `grid`, normalised over the pupil `weight` (its transmission).
    pub fn generate_parts(&self, grid: &Grid, weight: &Array2<f64>, seed: u64) -> Result<Screen> {
        let n = grid.n();
        if weight.dim() != (n, n) {
            return Err(Error::GridMismatch {
                context: "PowerLawScreen pupil weight",
                expected: format!("{n}x{n}"),
                found: format!("{:?}", weight.dim()),
            });
        }
        let wsum = weight.sum();
        check(
            "pupil weight",
            wsum,
            weight.iter().all(|w| w.is_finite() && *w >= 0.0) && !wsum.is_nan() && wsum > 0.0,
            "finite, non-negative weights with a positive sum",
        )?;
        let m = n * self.oversize;
        let cutoff = match self.band {
            RmsBand::All => None,
            RmsBand::Below { cutoff_cpa } => Some(cutoff_cpa),
        };
        let off = (m - n) / 2;
        let (mut map, low) = self.periodic_window(m, grid.pixel_scale(), cutoff, seed, off, n)?;
        let mut band_limited = low.unwrap_or_else(|| map.clone());
        let mean_full = weighted_mean(&map, weight);
        let mean_low = weighted_mean(&band_limited, weight);
        map.mapv_inplace(|v| v - mean_full);
        band_limited.mapv_inplace(|v| v - mean_low);
        let measured = weighted_rms(&band_limited, weight);
        let scale = if self.rms == 0.0 {
            0.0
        } else if measured > 0.0 {
            self.rms / measured
        } else {
            return Err(Error::LinearAlgebra {
                context: "screen normalisation",
                reason: "the screen has no power in the normalisation band".into(),
            });
        };
        map.mapv_inplace(|v| v * scale);
        band_limited.mapv_inplace(|v| v * scale);
        Ok(Screen { map, band_limited })
    }

    /// The normalised screen on `grid` (see [`PowerLawScreen::generate_parts`]).
    pub fn generate(&self, grid: &Grid, weight: &Array2<f64>, seed: u64) -> Result<Array2<f64>> {
        Ok(self.generate_parts(grid, weight, seed)?.map)
    }

    /// A phase screen element (the screen in radians).
    pub fn phase_screen(
        &self,
        grid: &Grid,
        weight: &Array2<f64>,
        seed: u64,
    ) -> Result<PhaseScreen> {
        PhaseScreen::new(*grid, self.generate(grid, weight, seed)?)
    }

    /// An optical path difference element (the screen in metres: `rms` is metres of OPD, e.g.
    /// the paper's 40 nm), giving `2 pi s / lambda` at each wavefront's wavelength.
    pub fn opd_screen(&self, grid: &Grid, weight: &Array2<f64>, seed: u64) -> Result<OpdElement> {
        OpdElement::new(*grid, self.generate(grid, weight, seed)?)
    }

    /// An amplitude error element `1 + s` (the screen as a fractional amplitude error).
    pub fn amplitude_screen(
        &self,
        grid: &Grid,
        weight: &Array2<f64>,
        seed: u64,
    ) -> Result<AmplitudeMask> {
        let s = self.generate(grid, weight, seed)?;
        AmplitudeMask::new(*grid, s.mapv(|v| 1.0 + v))
    }
}

/// Weighted mean `sum w s / sum w`.
pub fn weighted_mean(map: &Array2<f64>, weight: &Array2<f64>) -> f64 {
    let ws: f64 = weight.sum();
    map.iter()
        .zip(weight.iter())
        .map(|(s, w)| s * w)
        .sum::<f64>()
        / ws
}

/// Weighted rms about the weighted mean: `sqrt(sum w (s - mean)^2 / sum w)`.
pub fn weighted_rms(map: &Array2<f64>, weight: &Array2<f64>) -> f64 {
    let mu = weighted_mean(map, weight);
    let ws: f64 = weight.sum();
    (map.iter()
        .zip(weight.iter())
        .map(|(s, w)| w * (s - mu) * (s - mu))
        .sum::<f64>()
        / ws)
        .sqrt()
}

/// `Re` of the inverse 2-D DFT (unnormalised) of a square array, rows then columns.
/// The real part of the unnormalised 2-D inverse FFT of `a` (`m x m`), at rows and columns
/// `off..off + n`: every row is transformed, then only the kept columns.
fn inverse_fft2_real(mut a: Array2<Complex64>, off: usize, n: usize) -> Array2<f64> {
    let m = a.nrows();
    let fft = FftPlanner::new().plan_fft_inverse(m);
    let rows = a.as_slice_mut().expect("owned arrays are contiguous");
    rows.par_chunks_mut(m).for_each(|row| fft.process(row));
    // The kept columns as contiguous rows of `t`: t[j][r] holds the value at (r, off + j).
    let mut t = a
        .slice(ndarray::s![.., off..off + n])
        .t()
        .as_standard_layout()
        .into_owned();
    t.as_slice_mut()
        .expect("contiguous")
        .par_chunks_mut(m)
        .for_each(|col| fft.process(col));
    Array2::from_shape_fn((n, n), |(r, c)| t[[c, off + r]].re)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The direct synthesis (signed frequencies, the PSD at every element, the whole inverse
    /// FFT, then the crop): the reference the windowed, quadrant-folded one must equal.
    fn direct_window(
        s: &PowerLawScreen,
        m: usize,
        dx: f64,
        cutoff: Option<f64>,
        seed: u64,
        (off, n): (usize, usize),
    ) -> (Array2<f64>, Option<Array2<f64>>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let df = 1.0 / (m as f64 * dx);
        let freq = |k: usize| {
            let s = if k <= m / 2 {
                k as f64
            } else {
                k as f64 - m as f64
            };
            s * df
        };
        let mut spec = Array2::<Complex64>::zeros((m, m));
        for ((r, c), v) in spec.indexed_iter_mut() {
            let re: f64 = StandardNormal.sample(&mut rng);
            let im: f64 = StandardNormal.sample(&mut rng);
            *v = Complex64::new(re, im) * s.psd(freq(c).hypot(freq(r))).sqrt();
        }
        let low = cutoff.map(|fc| {
            let mut l = spec.clone();
            for ((r, c), v) in l.indexed_iter_mut() {
                if freq(c).hypot(freq(r)) >= fc {
                    *v = Complex64::default();
                }
            }
            l
        });
        let crop = |a: Array2<Complex64>| {
            let full = inverse_fft2_real(a, 0, m);
            full.slice(ndarray::s![off..off + n, off..off + n])
                .to_owned()
        };
        (crop(spec), low.map(crop))
    }

    #[test]
    fn windowed_synthesis_is_the_direct_one_bit_for_bit() {
        // Regression of the fast path (same seed, same bytes): odd and even sizes, a band.
        let s = PowerLawScreen::new(-2.0, 1.0).unwrap();
        for (m, n, cut) in [(64, 16, Some(5.0)), (63, 21, Some(3.0)), (48, 48, None)] {
            let off = (m - n) / 2;
            let (a, al) = s
                .periodic_window(m, 1.0 / n as f64, cut, 9, off, n)
                .unwrap();
            let (b, bl) = direct_window(&s, m, 1.0 / n as f64, cut, 9, (off, n));
            let bits = |x: &Array2<f64>| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "m = {m}");
            assert_eq!(
                al.as_ref().map(bits),
                bl.as_ref().map(bits),
                "m = {m} (band)"
            );
        }
    }

    #[test]
    fn same_seed_same_bytes_and_different_seeds_differ() {
        let g = Grid::pupil_across(32).unwrap();
        let w = Array2::ones((32, 32));
        let s = PowerLawScreen::new(-2.0, 1.0).unwrap();
        let a = s.generate(&g, &w, 5).unwrap();
        let b = s.generate(&g, &w, 5).unwrap();
        let c = s.generate(&g, &w, 6).unwrap();
        assert!(a
            .iter()
            .zip(b.iter())
            .all(|(x, y)| x.to_bits() == y.to_bits()));
        assert!(a.iter().zip(c.iter()).any(|(x, y)| x != y));
    }

    #[test]
    fn screens_are_elements_with_adjoints_and_the_opd_screen_is_in_metres() {
        use crate::testkit::{assert_adjoint, random_wavefront};
        use crate::Operator;
        let g = Grid::pupil_across(24).unwrap();
        let w = Array2::ones((24, 24));
        let phase = PowerLawScreen::new(-2.0, 0.3).unwrap();
        let opd = PowerLawScreen::new(-2.0, 40e-9).unwrap();
        let amp = PowerLawScreen::new(-2.0, 0.01).unwrap();
        assert_adjoint(&phase.phase_screen(&g, &w, 1).unwrap(), 1.6e-6, 1, 1e-12);
        assert_adjoint(&amp.amplitude_screen(&g, &w, 2).unwrap(), 1.6e-6, 2, 1e-12);
        let el = opd.opd_screen(&g, &w, 3).unwrap();
        assert_adjoint(&el, 1.6e-6, 3, 1e-12);
        // Same map as `generate`; at 1.6 um its 40 nm rms is 2 pi 40e-9 / 1.6e-6 rad rms.
        let map = opd.generate(&g, &w, 3).unwrap();
        assert_eq!(el.map(), &map);
        let rad = el.phase_at(1.6e-6).unwrap();
        let expected = 2.0 * std::f64::consts::PI * 40e-9 / 1.6e-6;
        let band = opd.generate_parts(&g, &w, 3).unwrap().band_limited;
        let ratio = weighted_rms(&rad, &w) / weighted_rms(&map, &w);
        assert!((ratio * weighted_rms(&band, &w) - expected).abs() < 1e-12);
        let x = random_wavefront(g, 1.6e-6, 4);
        assert_eq!(el.forward(&x).unwrap().grid(), &g);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        assert!(PowerLawScreen::new(-2.0, -1.0).is_err());
        assert!(PowerLawScreen::new(f64::NAN, 1.0).is_err());
        assert!(PowerLawScreen::new(1.0, 1.0).is_err());
        let s = PowerLawScreen::new(-2.0, 1.0).unwrap();
        assert!(s.with_band(RmsBand::Below { cutoff_cpa: 0.0 }).is_err());
        assert!(s.with_outer_scale(-1.0).is_err());
        assert!(s.with_oversize(0).is_err());
        let e = PowerLawScreen::new(-2.0, -0.5).unwrap_err();
        assert!(e.to_string().contains("rms"));
    }
}
