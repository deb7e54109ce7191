//! Lyot stops built from a hexagonal-ring pupil's own geometry ([`HexLyotStop`]): the paper's
//! section 3 stop (undersized outer edge, oversized obscuration and spiders) for a segmented
//! pupil, made from its segment cells rather than a circle.

use super::geometry;
use super::hex::HexSegmentedAperture;
use super::layout::{ring, NEIGHBOURS};
use super::{LyotMargins, SegmentedAperture};
use crate::error::Result;
use crate::grey::Aperture;
use crate::obstructed::Spider;
use ndarray::Array2;
use optics_core::{AmplitudeMask, Grid};
use std::f64::consts::FRAC_PI_6;

/// A Lyot stop built from a [`HexSegmentedAperture`]: the union of its segments' lattice cells
/// (gaps closed: the stop is one opening), minus a band of width `margins.outer` along the
/// outer edge and `margins.inner` along the edge of the removed inner rings, minus the circular
/// obscuration grown by `margins.inner` (if the pupil has one) and the spiders widened by
/// `margins.spider` on each side. A missing neighbour in a lower ring is the inner edge, any
/// other the outer edge.
#[derive(Debug, Clone, PartialEq)]
pub struct HexLyotStop {
    pupil: HexSegmentedAperture,
    margins: LyotMargins,
    /// The pupil's spiders widened by `2 margins.spider`.
    spiders: Vec<Spider>,
}

impl HexLyotStop {
    /// The stop of `pupil` with `margins` and the widened `spiders` (checked by
    /// [`HexSegmentedAperture::lyot_stop`]).
    pub(crate) fn new(
        pupil: HexSegmentedAperture,
        margins: LyotMargins,
        spiders: Vec<Spider>,
    ) -> Self {
        Self {
            pupil,
            margins,
            spiders,
        }
    }

    /// The margins used.
    pub fn margins(&self) -> LyotMargins {
        self.margins
    }

    /// The grey-scale transmission on `grid` by supersampled binning.
    pub fn mask(&self, grid: &Grid, supersampling: usize) -> Result<Array2<f64>> {
        super::stop_mask(grid, self, self.pupil.extent_radius(), supersampling)
    }

    /// [`HexLyotStop::mask`] as an amplitude element (self-adjoint).
    pub fn element(&self, grid: &Grid, supersampling: usize) -> Result<AmplitudeMask> {
        crate::grey::as_element(grid, self.mask(grid, supersampling)?)
    }
}

impl Aperture for HexLyotStop {
    fn contains(&self, x: f64, y: f64) -> bool {
        let p = &self.pupil;
        let Some((a, b)) = p.nearest_cell(x, y) else {
            return false;
        };
        if p.id_of(a, b) == 0 {
            return false;
        }
        let here = ring(a, b);
        let first_vertex = p.layout().orientation().first_axis() + FRAC_PI_6;
        let half_pitch = 0.5 * p.layout().pitch();
        for (da, db) in NEIGHBOURS {
            let (na, nb) = (a + da, b + db);
            if p.id_of(na, nb) != 0 {
                continue;
            }
            let margin = if ring(na, nb) < here {
                self.margins.inner()
            } else {
                self.margins.outer()
            };
            if margin > 0.0 {
                let cell = geometry::hexagon(p.layout().centre(na, nb), half_pitch, first_vertex);
                if geometry::distance_to(&cell, (x, y)) < margin {
                    return false;
                }
            }
        }
        if p.obscuration_radius() > 0.0 {
            let r = p.obscuration_radius() + self.margins.inner();
            if x * x + y * y < r * r {
                return false;
            }
        }
        !self.spiders.iter().any(|s| s.covers(x, y))
    }
}
