//! The Lyot stop: a real amplitude mask in the Lyot (re-imaged pupil) plane.
//!
//! It lives on the APLC's *Lyot grid*: a pupil-plane grid with the entrance pupil's pixel
//! scale, at least as large as the entrance grid and centred on it, so a stop may reach beyond
//! the geometric pupil (the SCC's off-axis reference hole at 1.5 D, section 3). Build one from any
//! [`pupil::Aperture`] (GPI 080m12_04 preset: [`LyotStop::gpi_080m12_04`]) or from a map.

use crate::error::Result;
use ndarray::Array2;
use optics_core::{AmplitudeMask, Grid};
use pupil::{gpi, grey_mask, Aperture, ObstructedAperture};

/// A Lyot stop transmission map on a Lyot-plane grid.
#[derive(Debug, Clone)]
pub struct LyotStop {
    mask: AmplitudeMask,
}

impl LyotStop {
    /// Wraps a transmission map (finite values) sampled on the pupil-plane `grid`.
    pub fn new(grid: Grid, transmission: Array2<f64>) -> Result<Self> {
        Ok(Self {
            mask: AmplitudeMask::new(grid, transmission)?,
        })
    }

    /// The grey-scale stop of any aperture (lengths in D from the centre).
    pub fn from_aperture(
        grid: &Grid,
        aperture: &impl Aperture,
        supersampling: usize,
    ) -> Result<Self> {
        Self::new(*grid, grey_mask(grid, aperture, supersampling)?)
    }

    /// An annular stop with spiders (outer and inner diameters, spider width, in D; spider angles
    /// and offsets of `template`, usually the entrance pupil). Errors when the stop does not fit
    /// the grid.
    pub fn annular(
        grid: &Grid,
        template: &ObstructedAperture,
        outer_diameter: f64,
        inner_diameter: f64,
        spider_width: f64,
        supersampling: usize,
    ) -> Result<Self> {
        let ap = template.lyot_stop(outer_diameter, inner_diameter, spider_width)?;
        Self::new(*grid, ap.mask(grid, supersampling)?)
    }

    /// GPI's H-band stop 080m12_04 (see [`pupil::gpi::lyot_stop_080m12_04`]).
    pub fn gpi_080m12_04(grid: &Grid, supersampling: usize) -> Result<Self> {
        Self::new(*grid, gpi::lyot_stop_080m12_04().mask(grid, supersampling)?)
    }

    /// The stop's grid.
    pub fn grid(&self) -> &Grid {
        self.mask.grid()
    }

    /// Transmission map `[row (y), col (x)]`.
    pub fn transmission(&self) -> &Array2<f64> {
        self.mask.transmission()
    }

    /// The stop as an optical element.
    pub fn as_mask(&self) -> &AmplitudeMask {
        &self.mask
    }
}
