//! Read access to an [`SccModel`]: its grids, maps, hole and side-lobe geometry (section 3's
//! camera as built), kept apart from the model's construction and propagation.

use super::{LyotPath, SccCoronagraph, SccModel};
use crate::error::Result;
use crate::extract::Extractor;
use crate::geometry::{ReferenceHole, SidebandReport};
use crate::region::Region;
use coronagraph::Coronagraph;
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::Grid;

impl SccModel {
    /// The entrance grid (`P x P`).
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The image grid (`N x N`, `P / N`... i.e. `1 / (N dx)` lambda/D per pixel, axis at `N/2`).
    pub fn image_grid(&self) -> Grid {
        self.image_grid
    }

    /// The APLC (without the hole) of a model built by [`SccModel::new`].
    ///
    /// # Panics
    /// On a model built by [`SccModel::with_coronagraph`] (any coronagraph kind): use
    /// [`SccModel::aplc`] or [`SccModel::general_coronagraph`] there.
    pub fn coronagraph(&self) -> &SccCoronagraph {
        self.aplc()
            .expect("SccModel::coronagraph: a model of SccModel::with_coronagraph has no APLC")
    }

    /// The APLC of the Babinet path ([`SccModel::new`]); `None` on the general path.
    pub fn aplc(&self) -> Option<&SccCoronagraph> {
        match &self.path {
            LyotPath::Babinet(b) => Some(&b.coronagraph),
            LyotPath::General(_) => None,
        }
    }

    /// The coronagraph of the general path ([`SccModel::with_coronagraph`]); `None` on the
    /// Babinet path.
    pub fn general_coronagraph(&self) -> Option<&dyn Coronagraph> {
        match &self.path {
            LyotPath::Babinet(_) => None,
            LyotPath::General(g) => Some(g.coronagraph()),
        }
    }

    /// The pupil window: centred on the entrance grid, the entrance pixel scale; the entrance
    /// grid itself on the Babinet path, the smallest centred square holding the Lyot stop on
    /// the general path. [`SccModel::lyot_stop`] and the `pupil` windows of
    /// [`SccModel::lyot_windows`] live on it.
    pub fn window_grid(&self) -> &Grid {
        &self.window
    }

    /// Image side `N`.
    pub fn image_size(&self) -> usize {
        self.n
    }

    /// Focal pixels per lambda/D.
    pub fn beam_ratio(&self) -> f64 {
        self.n as f64 * self.grid.pixel_scale()
    }

    /// Wavelength, m.
    pub fn wavelength(&self) -> f64 {
        self.wavelength
    }

    /// The entrance pupil amplitude.
    pub fn pupil(&self) -> &Array2<f64> {
        match &self.path {
            LyotPath::Babinet(b) => b.coronagraph.pupil().transmission(),
            LyotPath::General(g) => g.pupil(),
        }
    }

    /// The apodizer transmission on the pupil grid.
    ///
    /// # Panics
    /// On the general path, as [`SccModel::coronagraph`].
    pub fn apodizer(&self) -> &Array2<f64> {
        self.coronagraph().apodizer().transmission()
    }

    /// The focal-plane mask's sample grid.
    ///
    /// # Panics
    /// On the general path, as [`SccModel::coronagraph`].
    pub fn fpm_grid(&self) -> &Grid {
        self.coronagraph().focal_mask().grid()
    }

    /// The focal-plane mask's blocked fraction per sample (1 = opaque), on [`Self::fpm_grid`].
    ///
    /// # Panics
    /// On the general path, as [`SccModel::coronagraph`].
    pub fn fpm_blocked(&self) -> &Array2<f64> {
        self.coronagraph().focal_mask().blocked()
    }

    /// The Lyot stop transmission (the classical stop, without the reference hole) on the
    /// pupil window ([`SccModel::window_grid`]).
    pub fn lyot_stop(&self) -> &Array2<f64> {
        match &self.path {
            LyotPath::Babinet(b) => b.coronagraph.lyot_stop().transmission(),
            LyotPath::General(g) => g.window_stop(),
        }
    }

    /// The reference hole.
    pub fn hole(&self) -> &ReferenceHole {
        &self.hole
    }

    /// Where the side lobe lies, and whether it wraps.
    pub fn sideband(&self) -> &SidebandReport {
        &self.sideband
    }

    /// The extraction mask: `(row, col, weight)` FFT indices of the side lobe, by column.
    pub fn sideband_mask(&self) -> &[(usize, usize, f64)] {
        &self.mask
    }

    /// Outer radius of the sampled Lyot stop, D.
    pub fn stop_radius_d(&self) -> f64 {
        self.stop_radius_px * self.grid.pixel_scale()
    }

    /// Radius of the sampled hole, D.
    pub fn hole_radius_d(&self) -> f64 {
        self.hole_radius_px * self.grid.pixel_scale()
    }

    /// Side of the hole window, pixels.
    pub fn hole_side(&self) -> usize {
        self.hole_side
    }

    /// `(row, col)` of the hole window's first pixel relative to the pupil window's.
    pub fn hole_origin(&self) -> (isize, isize) {
        self.hole_origin
    }

    /// The unaberrated entrance field `P` (real pupil amplitude).
    pub fn entrance(&self) -> Array2<Complex64> {
        self.pupil().mapv(|t| Complex64::new(t, 0.0))
    }

    /// The extractor of `I-` for this model's side lobe and a dark-hole `region`.
    pub fn extractor(&self, region: &Region) -> Result<Extractor> {
        Extractor::new(self.n, self.mask.clone(), region, self.sideband)
    }
}
