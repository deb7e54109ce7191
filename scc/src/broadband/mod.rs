//! The SCC in broadband light (paper section 3 beyond the paper): one
//! [`SccModel`] per wavelength of a [`Bandpass`] and the detector image, the weighted sum of
//! the monochromatic images on one focal grid fixed in angle (`lambda_ref/D` of the band's
//! centre, the grid of the centre wavelength's model).
//!
//! **Per wavelength.** The caller builds each model with its own coronagraph: the same pupil,
//! apodizer and Lyot stop (pupil-plane optics are achromatic), the occulter of fixed angular
//! size (`d lambda_ref / D` is `d lambda_ref / lambda` in `lambda/D` at `lambda`), and the same
//! reference hole (a pupil-plane opening, in D). The entrance fields are the caller's too:
//! phases given in radians at `lambda_ref` (OPDs) scale as `lambda_ref / lambda`.
//!
//! **The image on the fixed grid.** With `s = lambda_ref / lambda`, the field at the image
//! pixel `u` (in `lambda_ref/D`) is
//!
//! `A_lambda(u) = (s / N) sum_x E(x) exp(-2 pi i s u x)`
//!
//! over both stopped Lyot windows (pupil and hole, `x` in D from the pupil centre): the
//! model's own image transform ([`SccModel::image_of_windows`], `A = (1/N) sum E ...`) at
//! `s = 1`, a separable matrix Fourier transform (Soummer et al. 2007) elsewhere. The factor
//! `s` makes each image its energy per fixed detector pixel (the on-axis peak scales as
//! `s^2`, Parseval holds per wavelength), as `optics_core::Polychromatic` does. At the centre
//! wavelength the model's FFT path is used, so a one-sample band gives the monochromatic
//! image's bytes.
//!
//! **The side lobe in broadband and the separation condition.** The image's Fourier transform
//! at wavelength `lambda` is the Lyot-plane autocorrelation scaled by `s`: the central peak
//! (the stop's autocorrelation) has radius `D_L s`, the side lobe (the pupil-hole
//! correlation, `I-`) is centred on `xi0 s` with radius `(D_L + D_R) s / 2`. Over a band
//! `[lambda_min, lambda_max]` the lobe's inner edge is nearest the centre at `lambda_max`, the
//! central peak widest at `lambda_min`, so the two stay separated for every wavelength pair iff
//!
//! `xi0 (lambda_ref / lambda_max) - (D_L + D_R)/2 (lambda_ref / lambda_max) >= D_L lambda_ref / lambda_min`,
//!
//! i.e. **`xi0 >= D_L (lambda_max / lambda_min + 1/2) + D_R / 2`** ([`minimum_separation_d`]).
//! Monochromatic it is `xi0 >= 3 D_L / 2 + D_R / 2`, Mazoyer et al.'s `epsilon0 > 1.5 D`
//! (D_R neglected); for a uniform band of fractional width `w = 1 / R_lambda`,
//! `lambda_max / lambda_min = (1 + w/2) / (1 - w/2) ~ 1 + w`, the form
//! `xi0 >= D_L (3/2 + 1/R_lambda) + D_R/2` of Galicher et al. 2010 and Mazoyer et al. 2013
//! (A&A 557, A9) for polychromatic light (derived here, not quoted). The multi-reference SCC
//! of Delorme et al. 2016 relaxes it by combining the lobes of several holes; with one hole,
//! as here, the condition above is the one checked ([`BroadbandScc::new`] refuses a band that
//! violates it, naming `reference_hole.separation_d` and the limit). Beyond separation, the
//! fringes themselves blur: the fringe of period `lambda / xi0` at angle `u` dephases across
//! the band by `2 pi xi0 u dlambda / lambda`, which the extraction mask (the union of the
//! per-wavelength lobes, [`BroadbandScc::sideband_mask`]) cannot undo; it is measured, not
//! modelled ([`calibration`] docs).

pub mod calibration;
mod fixed_angle;

use crate::error::{Error, Result};
use crate::model::{ImageScratch, SccModel};
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::Bandpass;
use rayon::prelude::*;

use fixed_angle::{FixedAngle, FixedAngleScratch};

/// The smallest reference-hole separation (D) for which the side lobe stays clear of the
/// central MTF peak over `[lambda_min, lambda_max]` (module docs): `D_L (lambda_max /
/// lambda_min + 1/2) + D_R / 2` with `D_L = 2 stop_radius_d`, `D_R = 2 hole_radius_d`.
pub fn minimum_separation_d(
    stop_radius_d: f64,
    hole_radius_d: f64,
    lambda_min: f64,
    lambda_max: f64,
) -> f64 {
    2.0 * stop_radius_d * (lambda_max / lambda_min + 0.5) + hole_radius_d
}

/// The SCC in broadband light (module docs).
pub struct BroadbandScc {
    band: Bandpass,
    models: Vec<SccModel>,
    scales: Vec<f64>,
    resample: Vec<FixedAngle>,
    /// Per wavelength: whether the model's own FFT image is used (`s = 1` exactly).
    use_fft: Vec<bool>,
    mask: Vec<(usize, usize, f64)>,
    minimum_separation_d: f64,
}

/// Per-wavelength buffers of [`BroadbandScc`] images.
pub struct BroadbandScratch {
    per: Vec<(ImageScratch, FixedAngleScratch, Array2<f64>)>,
}

impl BroadbandScc {
    /// The camera of `band` from `models`, one per wavelength in the band's order (each
    /// labelled with its wavelength, its occulter scaled as the module docs say). The centre
    /// model's image grid is the detector's. Errors: a model count or wavelength that does not
    /// match the band, models of different sizes or holes, and a hole too close for the band
    /// (`reference_hole.separation_d` and its limit).
    pub fn new(band: Bandpass, models: Vec<SccModel>) -> Result<Self> {
        if models.len() != band.len() {
            return Err(geometry(format!(
                "{} models for a band of {} wavelengths",
                models.len(),
                band.len()
            )));
        }
        let first = &models[0];
        let (n, p, w) = (
            first.image_size(),
            first.grid().n(),
            first.window_grid().n(),
        );
        let hole = *first.hole();
        for (m, &l) in models.iter().zip(band.wavelengths()) {
            let grids = m.image_size() == n && m.grid().n() == p && m.window_grid().n() == w;
            if !grids || *m.hole() != hole {
                return Err(geometry(
                    "every wavelength's model needs the same grids and hole".into(),
                ));
            }
            if (m.wavelength() - l).abs() > 1e-12 * l {
                return Err(geometry(format!(
                    "a model at {} m for the band's wavelength {l} m",
                    m.wavelength()
                )));
            }
        }
        let centre = band.centre();
        let (lmin, lmax) = band
            .wavelengths()
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &l| (a.min(l), b.max(l)));
        let min_sep =
            minimum_separation_d(first.stop_radius_d(), first.hole_radius_d(), lmin, lmax);
        if hole.separation_d() < min_sep {
            return Err(optics_core::ParamError::new(
                "reference_hole.separation_d",
                hole.separation_d(),
                format!(
                    ">= {min_sep:.4} D for this band (lambda_max / lambda_min = {:.4}): \
                     D_L (lambda_max / lambda_min + 1/2) + D_R / 2, the side lobe's separation \
                     from the central MTF peak over the band",
                    lmax / lmin
                ),
            )
            .into());
        }
        let image_grid = first.image_grid();
        let scales: Vec<f64> = band.wavelengths().iter().map(|l| centre / l).collect();
        let resample = models
            .iter()
            .zip(&scales)
            .map(|(m, &s)| FixedAngle::new(m, s, &image_grid))
            .collect();
        let use_fft = scales.iter().map(|&s| s == 1.0).collect();
        let mask = union_mask(first, &scales);
        Ok(Self {
            band,
            models,
            scales,
            resample,
            use_fft,
            mask,
            minimum_separation_d: min_sep,
        })
    }

    /// The band.
    pub fn bandpass(&self) -> &Bandpass {
        &self.band
    }

    /// The per-wavelength models, in the band's order.
    pub fn models(&self) -> &[SccModel] {
        &self.models
    }

    /// `lambda_ref / lambda` per wavelength (what an OPD's radians at `lambda_ref` scale by).
    pub fn scales(&self) -> &[f64] {
        &self.scales
    }

    /// The smallest separation (D) the band allows ([`minimum_separation_d`]).
    pub fn minimum_separation_d(&self) -> f64 {
        self.minimum_separation_d
    }

    /// The side-lobe mask of the broadband image (FFT index units, weight 1): the union of
    /// each wavelength's lobe disk (centre `xi0 s`, radius the lobe's `(D_L + D_R) s / 2` plus a
    /// pixel, cut a pixel clear of the bluest wavelength's central peak, which the separation
    /// condition allows).
    pub fn sideband_mask(&self) -> &[(usize, usize, f64)] {
        &self.mask
    }

    /// Buffers for the image calls.
    pub fn make_scratch(&self) -> BroadbandScratch {
        let n = self.models[0].image_size();
        BroadbandScratch {
            per: self
                .models
                .iter()
                .zip(&self.resample)
                .map(|(m, r)| {
                    (
                        m.make_image_scratch(),
                        r.make_scratch(),
                        Array2::zeros((n, n)),
                    )
                })
                .collect(),
        }
    }

    /// The monochromatic images of `entrances` (one per wavelength, each the entrance field at
    /// its wavelength) on the fixed grid, left in the scratch (`images(s)`); in parallel over
    /// wavelengths. `with_fpm = false` removes the focal mask (the hole then sees no light).
    pub fn compute_images(
        &self,
        entrances: &[Array2<Complex64>],
        hole_open: bool,
        with_fpm: bool,
        s: &mut BroadbandScratch,
    ) -> Result<()> {
        if entrances.len() != self.models.len() || s.per.len() != self.models.len() {
            return Err(geometry(
                "one entrance field and scratch per wavelength".into(),
            ));
        }
        let results: Vec<Result<()>> = s
            .per
            .par_iter_mut()
            .zip(entrances.par_iter())
            .enumerate()
            .map(|(k, ((img, fa, out), e))| {
                let m = &self.models[k];
                m.lyot_windows(e, with_fpm, &mut img.lyot)?;
                let hole = (hole_open && with_fpm).then_some(&img.lyot.hole);
                if self.use_fft[k] {
                    m.intensity_into(&img.lyot.pupil, hole, &mut img.transform, out)
                } else {
                    self.resample[k].intensity(&img.lyot.pupil, hole, fa, out);
                    Ok(())
                }
            })
            .collect();
        results.into_iter().collect()
    }

    /// The per-wavelength images of the last [`BroadbandScc::compute_images`].
    pub fn images<'s>(&self, s: &'s BroadbandScratch) -> Vec<&'s Array2<f64>> {
        s.per.iter().map(|p| &p.2).collect()
    }

    /// The detector image: the weighted sum of the monochromatic images on the fixed grid (in
    /// the band's order, so the bytes do not depend on the thread count).
    pub fn image(
        &self,
        entrances: &[Array2<Complex64>],
        hole_open: bool,
        with_fpm: bool,
        s: &mut BroadbandScratch,
    ) -> Result<Array2<f64>> {
        self.compute_images(entrances, hole_open, with_fpm, s)?;
        if self.models.len() == 1 {
            return Ok(s.per[0].2.clone());
        }
        let n = self.models[0].image_size();
        let mut out = Array2::zeros((n, n));
        for ((_, _, img), &w) in s.per.iter().zip(self.band.weights()) {
            Zip::from(&mut out).and(img).for_each(|o, &v| *o += w * v);
        }
        Ok(out)
    }

    /// The fixed-angle transform of wavelength `k`.
    pub(crate) fn resampler(&self, k: usize) -> &FixedAngle {
        &self.resample[k]
    }
}

/// The union of the per-wavelength lobe disks (module docs of [`BroadbandScc::sideband_mask`]).
fn union_mask(model: &SccModel, scales: &[f64]) -> Vec<(usize, usize, f64)> {
    let n = model.image_size() as isize;
    let dx = model.grid().pixel_scale();
    let (hx, hy) = model.hole().centre();
    let sb = model.sideband();
    let s_max = scales.iter().fold(0.0f64, |a, &s| a.max(s));
    let mut mask = Vec::new();
    for &s in scales {
        // The lobe (one pixel of margin), clear of the bluest central peak by a pixel.
        let clearance = model.hole().separation_d() * s - sb.central_radius_d * s_max - dx;
        let r = ((sb.lobe_radius_d + dx) * s).min(clearance);
        let (cx, cy, r) = (hx * s / dx, hy * s / dx, r / dx);
        let reach = r.ceil() as isize + 1;
        let (ic, jc) = (cy.round() as isize, cx.round() as isize);
        for dy in -reach..=reach {
            for dxp in -reach..=reach {
                let (jy, jx) = (ic + dy, jc + dxp);
                if (jy as f64 - cy).hypot(jx as f64 - cx) <= r {
                    mask.push((jy.rem_euclid(n) as usize, jx.rem_euclid(n) as usize, 1.0));
                }
            }
        }
    }
    mask.sort_by_key(|(jy, jx, _)| (*jx, *jy));
    mask.dedup_by_key(|m| (m.0, m.1));
    mask
}

fn geometry(reason: String) -> Error {
    Error::Geometry {
        context: "broadband SCC",
        reason,
    }
}
