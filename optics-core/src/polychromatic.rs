//! Broadband imaging: one [`FraunhoferPropagator`] per wavelength of a [`Bandpass`], made once,
//! onto one focal grid fixed in angle (`lambda_ref/D` of the band's centre), and the broadband
//! intensity as the weighted sum of the monochromatic ones,
//!
//! `I(u) = sum_k w_k |F_k(u)|^2`,
//!
//! each `F_k` in [`crate::propagator`]'s convention on the sampling `du lambda_ref / lambda_k`
//! `lambda_k/D` (so a wavelength's image is its energy per fixed detector pixel: Parseval holds
//! per wavelength, and its on-axis value scales as `(lambda_ref / lambda_k)^2`).
//!
//! Each wavelength is planned by [`FraunhoferPropagator::snapped`]: moved to the nearest
//! wavelength whose sampling is an integer padding `M_k = round(N_ref lambda_k / lambda_ref)` of
//! the pupil (at most `1 / (2 M_k)` relative; the band's centre, an integer padding already,
//! does not move) and imaged by the `M_k`-point FFT kept on the focal grid, exact there; or
//! by the MFT (Soummer et al. 2007) at the requested wavelength where that costs less (small
//! focal grids). [`Polychromatic::wavelengths`] are the propagated wavelengths, the
//! [`Bandpass`] keeps the requested ones, [`Polychromatic::propagated_bandpass`] is the band
//! actually imaged (what an independent model of the image must use). Plans and their buffers
//! are made once; [`Polychromatic::intensity`] accumulates `w_k |F_k|^2` in the FFT's last
//! pass, without allocating per wavelength. The optics are the caller's: a closure gives the
//! pupil field at each (propagated) wavelength (OPD elements scale their phase as
//! `1 / lambda`, [`crate::OpdElement`]).

use crate::bandpass::Bandpass;
use crate::error::{Error, Result};
use crate::fraunhofer::FraunhoferPropagator;
use crate::grid::Grid;
use crate::operator::Scratch;
use crate::wavefront::Wavefront;
use ndarray::Array2;
use std::sync::Mutex;

/// The per-wavelength propagators of a band and their weights (module docs).
pub struct Polychromatic {
    bandpass: Bandpass,
    focal: Grid,
    propagators: Vec<FraunhoferPropagator>,
    /// One intensity scratch per propagator, made by the first [`Polychromatic::intensity_into`]
    /// and reused by every later call (a call that finds it in use by another thread makes its
    /// own); none for a user that only borrows the propagators (a broadband coronagraph's
    /// channels have their own).
    scratch: Mutex<Option<Vec<Scratch>>>,
}

impl std::fmt::Debug for Polychromatic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Polychromatic")
            .field("bandpass", &self.bandpass)
            .field("focal", &self.focal)
            .field("propagators", &self.propagators)
            .finish()
    }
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
        Self::with_fft_size_tolerance(pupil, focal, bandpass, 0.0)
    }

    /// [`Polychromatic::new`], each wavelength free to move by up to `tolerance` (relative, in
    /// `[0, 0.05]`) to a cheaper FFT size ([`FraunhoferPropagator::snapped_within`]); 0 (what
    /// `new` does) takes the nearest integer padding, at most `1 / (2 M_k)`.
    pub fn with_fft_size_tolerance(
        pupil: &Grid,
        focal: &Grid,
        bandpass: Bandpass,
        tolerance: f64,
    ) -> Result<Self> {
        let focal = match focal.reference_wavelength() {
            Some(_) => *focal,
            None => focal.with_reference_wavelength(bandpass.centre())?,
        };
        let propagators = FraunhoferPropagator::for_band_snapped(
            pupil,
            &focal,
            bandpass.wavelengths(),
            tolerance,
        )?;
        Ok(Self {
            bandpass,
            focal,
            propagators,
            scratch: Mutex::new(None),
        })
    }

    /// The propagated wavelengths (metres), in the band's order: the band's own, each moved to
    /// its plan's integer padding (module docs).
    pub fn wavelengths(&self) -> Vec<f64> {
        self.propagators.iter().map(|p| p.wavelength()).collect()
    }

    /// The largest relative move `|lambda_k' / lambda_k - 1|` of a propagated wavelength.
    pub fn largest_wavelength_move(&self) -> f64 {
        self.propagators
            .iter()
            .map(|p| (p.wavelength() / p.requested_wavelength() - 1.0).abs())
            .fold(0.0, f64::max)
    }

    /// The band actually imaged: the propagated wavelengths with the band's weights, about its
    /// centre (an explicit list; the band itself when nothing moved).
    pub fn propagated_bandpass(&self) -> Result<Bandpass> {
        if self.largest_wavelength_move() == 0.0 {
            return Ok(self.bandpass.clone());
        }
        let samples: Vec<(f64, f64)> = self
            .wavelengths()
            .into_iter()
            .zip(self.bandpass.weights().iter().cloned())
            .collect();
        Bandpass::explicit(self.bandpass.centre(), &samples)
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
        pupil_field: impl FnMut(f64) -> Result<Wavefront>,
    ) -> Result<Array2<f64>> {
        let n = self.focal.n();
        let mut sum = Array2::<f64>::zeros((n, n));
        self.intensity_into(pupil_field, &mut sum)?;
        Ok(sum)
    }

    /// [`Polychromatic::intensity`] written into `out` (the focal grid's side squared, any
    /// previous content overwritten): no allocation after the first call (which makes the
    /// plans' scratch), for loops
    /// that image the band many times (a fresh 2048^2 result costs its page faults, about as
    /// much as one wavelength's FFT, measured in the `psf_broadband` bench row).
    pub fn intensity_into(
        &self,
        mut pupil_field: impl FnMut(f64) -> Result<Wavefront>,
        out: &mut Array2<f64>,
    ) -> Result<()> {
        let n = self.focal.n();
        if out.dim() != (n, n) {
            return Err(Error::GridMismatch {
                context: "Polychromatic::intensity_into output",
                expected: format!("{n}x{n}"),
                found: format!("{}x{}", out.nrows(), out.ncols()),
            });
        }
        out.fill(0.0);
        let make = || -> Vec<Scratch> {
            self.propagators
                .iter()
                .map(|p| p.make_intensity_scratch())
                .collect()
        };
        let mut own: Vec<Scratch>;
        let mut guard = self.scratch.try_lock().ok();
        let scratch: &mut Vec<Scratch> = match guard.as_deref_mut() {
            Some(held) => held.get_or_insert_with(make),
            None => {
                own = make();
                &mut own
            }
        };
        for ((prop, w), s) in self
            .propagators
            .iter()
            .zip(self.bandpass.weights())
            .zip(scratch.iter_mut())
        {
            let wf = pupil_field(prop.wavelength())?;
            prop.add_intensity_with_scratch(&wf, *w, out, s)?;
        }
        Ok(())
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
