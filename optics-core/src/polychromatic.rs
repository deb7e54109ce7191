//! Broadband imaging: one [`FraunhoferPropagator`] per wavelength of a [`Bandpass`], made once,
//! onto one focal grid fixed in angle (`lambda_ref/D` of the band's centre), and the broadband
//! intensity as the weighted sum of the monochromatic ones,
//!
//! `I(u) = sum_k w_k |F_k(u)|^2`,
//!
//! each `F_k` in [`crate::propagator`]'s convention on the sampling `du lambda_ref / lambda_k`
//! `lambda_k/D` (so a wavelength's image is its energy per fixed detector pixel: Parseval holds
//! per wavelength, and its on-axis value scales as `(lambda_ref / lambda_k)^2`). At the centre
//! wavelength the plan is the zero-padded FFT, elsewhere the MFT (Soummer et al. 2007);
//! [`crate::fraunhofer`] says when. The optics are the caller's: a closure gives the pupil
//! field at each wavelength (OPD elements scale their phase as `1 / lambda`,
//! [`crate::OpdElement`]).

use crate::bandpass::Bandpass;
use crate::error::Result;
use crate::fraunhofer::FraunhoferPropagator;
use crate::grid::Grid;
use crate::wavefront::Wavefront;
use ndarray::Array2;

/// The per-wavelength propagators of a band and their weights (module docs).
#[derive(Debug)]
pub struct Polychromatic {
    bandpass: Bandpass,
    focal: Grid,
    propagators: Vec<FraunhoferPropagator>,
}

/// A broadband image and, per wavelength, the monochromatic images it sums.
#[derive(Debug, Clone)]
pub struct BroadbandImage {
    /// `sum_k w_k I_k`.
    pub image: Array2<f64>,
    /// `I_k`, in the band's order (unweighted).
    pub per_wavelength: Vec<Array2<f64>>,
}

impl Polychromatic {
    /// Plans one propagator per wavelength of `bandpass` from `pupil` onto `focal`; a `focal`
    /// grid without a reference wavelength is fixed in angle at the band's centre.
    pub fn new(pupil: &Grid, focal: &Grid, bandpass: Bandpass) -> Result<Self> {
        let focal = match focal.reference_wavelength() {
            Some(_) => *focal,
            None => focal.with_reference_wavelength(bandpass.centre())?,
        };
        let propagators = FraunhoferPropagator::for_band(pupil, &focal, bandpass.wavelengths())?;
        Ok(Self {
            bandpass,
            focal,
            propagators,
        })
    }

    /// The band.
    pub fn bandpass(&self) -> &Bandpass {
        &self.bandpass
    }

    /// The focal grid, fixed in angle.
    pub fn focal_grid(&self) -> &Grid {
        &self.focal
    }

    /// The propagators, one per wavelength in the band's order.
    pub fn propagators(&self) -> &[FraunhoferPropagator] {
        &self.propagators
    }

    /// The broadband intensity of the pupil fields `pupil_field(lambda)` (one call per
    /// wavelength, each on the pupil grid at that wavelength), holding one monochromatic image
    /// at a time.
    pub fn intensity(
        &self,
        mut pupil_field: impl FnMut(f64) -> Result<Wavefront>,
    ) -> Result<Array2<f64>> {
        let n = self.focal.n();
        let mut sum = Array2::<f64>::zeros((n, n));
        for (prop, (lambda, w)) in self.propagators.iter().zip(self.bandpass.samples()) {
            let img = prop.intensity(&pupil_field(lambda)?)?;
            sum.zip_mut_with(&img, |s, &i| *s += w * i);
        }
        Ok(sum)
    }

    /// [`Polychromatic::intensity`], keeping every monochromatic image (a FITS cube).
    pub fn intensity_cube(
        &self,
        mut pupil_field: impl FnMut(f64) -> Result<Wavefront>,
    ) -> Result<BroadbandImage> {
        let per_wavelength = self
            .propagators
            .iter()
            .map(|prop| prop.intensity(&pupil_field(prop.wavelength())?))
            .collect::<Result<Vec<_>>>()?;
        Ok(BroadbandImage {
            image: self.weighted_sum(&per_wavelength),
            per_wavelength,
        })
    }

    /// `sum_k w_k images[k]` (images in the band's order, on the focal grid).
    pub fn weighted_sum(&self, images: &[Array2<f64>]) -> Array2<f64> {
        let n = self.focal.n();
        let mut sum = Array2::<f64>::zeros((n, n));
        for (img, w) in images.iter().zip(self.bandpass.weights()) {
            sum.zip_mut_with(img, |s, &i| *s += w * i);
        }
        sum
    }
}
