//! The generic hexagonal-ring segmented aperture: `rings` rings of hexagonal segments around a
//! central one (`3 n (n + 1) + 1` cells), segments of a flat-to-flat size separated by a gap,
//! the inner rings removed (the ELT's hole) and/or a circular central obscuration, the outer
//! corners clipped, spiders ([`Spider`]) across it.
//!
//! ## Lattice
//! Segment centres sit on a hexagonal lattice of pitch `flat_to_flat + gap`, at `a e1 + b e2`
//! (integers `a, b`; the ring of a cell is `max(|a|, |b|, |a + b|)`), with `e1` along the first
//! neighbour direction and `e2` 60 deg further. A segment's flats face its six neighbours, so
//! two neighbouring segments are separated by exactly `gap`.
//! - [`HexOrientation::PointyTop`]: neighbours along +-x, segment vertices at +-y.
//! - [`HexOrientation::FlatTop`]: neighbours along +-y (and +-30 deg), flats at top and bottom.
//!
//! Segment ids run from 1 at the innermost kept ring outwards, counter-clockwise from +x within
//! a ring.

use super::geometry::{self, Point};
use super::hex_lyot::HexLyotStop;
pub use super::layout::{HexLayout, HexOrientation, OuterClip, MAX_RINGS};
use super::{LyotMargins, SegmentedAperture};
use crate::error::Result;
use crate::grey::Aperture;
use crate::obstructed::Spider;
use ndarray::Array2;
use optics_core::error::{check, check_range, ParamError};
use optics_core::Grid;
use std::f64::consts::FRAC_PI_6;

/// A hexagonal-ring segmented aperture in units of D (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct HexSegmentedAperture {
    layout: HexLayout,
    cells: Vec<(i32, i32)>,
    centres: Vec<Point>,
    /// Segment id per cell of the `(2 rings + 1)^2` axial square, 0 for no segment.
    lookup: Vec<u32>,
    axes: [Point; 3],
    obscuration_radius: f64,
    spiders: Vec<Spider>,
    extent_radius: f64,
}

impl HexSegmentedAperture {
    /// The aperture of `layout` (lengths in D) with a circular central obscuration of
    /// `obscuration_diameter` (D, in `[0, 16]`; 0 for none) and `spiders`. Errors if no cell
    /// is left.
    pub fn new(layout: HexLayout, obscuration_diameter: f64, spiders: Vec<Spider>) -> Result<Self> {
        check_range("obscuration_diameter", obscuration_diameter, 0.0, 16.0)?;
        let cells = layout.cells();
        if cells.is_empty() {
            return Err(ParamError::new(
                "outer clip distance",
                "the given layout",
                "a clip and removed_inner_rings that leave at least one segment",
            )
            .into());
        }
        let n = layout.rings() as i32;
        let side = (2 * n + 1) as usize;
        let mut lookup = vec![0u32; side * side];
        for (k, &(a, b)) in cells.iter().enumerate() {
            lookup[(a + n) as usize * side + (b + n) as usize] = k as u32 + 1;
        }
        let centres = cells.iter().map(|&(a, b)| layout.centre(a, b)).collect();
        let extent_radius = layout.circumscribed_radius();
        Ok(Self {
            axes: layout.axes(),
            layout,
            cells,
            centres,
            lookup,
            obscuration_radius: 0.5 * obscuration_diameter,
            spiders,
            extent_radius,
        })
    }

    /// The layout of the segments (D).
    pub fn layout(&self) -> &HexLayout {
        &self.layout
    }

    /// Diameter of the circular central obscuration, D (0 for none).
    pub fn obscuration_diameter(&self) -> f64 {
        2.0 * self.obscuration_radius
    }

    /// The spider vanes.
    pub fn spiders(&self) -> &[Spider] {
        &self.spiders
    }

    /// Radius of the circular central obscuration, D.
    pub(crate) fn obscuration_radius(&self) -> f64 {
        self.obscuration_radius
    }

    /// The segment id of cell `(a, b)`, 0 for none.
    pub(crate) fn id_of(&self, a: i32, b: i32) -> u32 {
        let n = self.layout.rings() as i32;
        if a.abs() > n || b.abs() > n {
            return 0;
        }
        let side = (2 * n + 1) as usize;
        self.lookup[(a + n) as usize * side + (b + n) as usize]
    }

    /// The lattice cell whose hexagonal Voronoi cell (inradius `pitch / 2`) holds `(x, y)`:
    /// the axial coordinates solved from `v = a e1 + b e2`, then cube rounding.
    pub(crate) fn nearest_cell(&self, x: f64, y: f64) -> Option<(i32, i32)> {
        let [e1, e2, _] = self.axes;
        let p = self.layout.pitch();
        let det = p * (e1.0 * e2.1 - e1.1 * e2.0);
        let fa = (x * e2.1 - y * e2.0) / det;
        let fb = (e1.0 * y - e1.1 * x) / det;
        // Far outside every ring (at most 64): no cell, and no overflow below.
        if fa.abs() > 512.0 || fb.abs() > 512.0 {
            return None;
        }
        let fc = -fa - fb;
        // Nearest integer by truncation of a positive shifted value (no libm call).
        let nearest = |v: f64| ((v + 1024.5) as i64 - 1024) as f64;
        let (mut ra, mut rb, rc) = (nearest(fa), nearest(fb), nearest(fc));
        let (da, db, dc) = ((ra - fa).abs(), (rb - fb).abs(), (rc - fc).abs());
        if da > db && da > dc {
            ra = -rb - rc;
        } else if db > dc {
            rb = -ra - rc;
        }
        Some((ra as i32, rb as i32))
    }

    /// The grey-scale transmission on `grid` (without the index map: [`super::SegmentedPupil`]
    /// gives both).
    pub fn mask(&self, grid: &Grid, supersampling: usize) -> Result<Array2<f64>> {
        super::stop_mask(grid, self, self.extent_radius, supersampling)
    }

    /// The Lyot stop made from this pupil's geometry ([`HexLyotStop`]); the outer and inner
    /// margins must be below half the segment pitch.
    pub fn lyot_stop(&self, margins: LyotMargins) -> Result<HexLyotStop> {
        let half_pitch = 0.5 * self.layout.pitch();
        for (name, v) in [
            ("lyot outer margin", margins.outer()),
            ("lyot inner margin", margins.inner()),
        ] {
            check(
                name,
                v,
                v < half_pitch,
                format!("below half the segment pitch, {half_pitch} D"),
            )?;
        }
        let spiders = self
            .spiders
            .iter()
            .map(|s| s.with_width(s.width() + 2.0 * margins.spider()))
            .collect::<Result<Vec<_>>>()?;
        Ok(HexLyotStop::new(self.clone(), margins, spiders))
    }
}

/// Area of `poly` outside the disc of radius `r` and outside every spider, by
/// inclusion-exclusion over the spiders (each `poly` and spider intersection is convex, exact).
fn open_area_of(poly: &[Point], spiders: &[Spider], r: f64, sign: f64) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    let mut total = sign * (geometry::area(poly) - geometry::area_in_disc(poly, r));
    for (i, s) in spiders.iter().enumerate() {
        let a = s.angle_deg().to_radians();
        let d = (-a.sin(), a.cos());
        let nrm = (-d.1, d.0);
        let o = s.offset();
        let (od, on) = (o.0 * d.0 + o.1 * d.1, o.0 * nrm.0 + o.1 * nrm.1);
        let mut part = geometry::clip(poly, (-d.0, -d.1), -od);
        part = geometry::clip(&part, nrm, on + 0.5 * s.width());
        part = geometry::clip(&part, (-nrm.0, -nrm.1), -on + 0.5 * s.width());
        if geometry::area(&part) > 0.0 {
            total += open_area_of(&part, &spiders[i + 1..], r, -sign);
        }
    }
    total
}

impl Aperture for HexSegmentedAperture {
    #[inline]
    fn contains(&self, x: f64, y: f64) -> bool {
        self.segment_at(x, y) != 0
    }
}

impl SegmentedAperture for HexSegmentedAperture {
    fn segment_count(&self) -> usize {
        self.cells.len()
    }

    #[inline]
    fn segment_at(&self, x: f64, y: f64) -> u32 {
        let Some((a, b)) = self.nearest_cell(x, y) else {
            return 0;
        };
        let id = self.id_of(a, b);
        if id == 0 {
            return 0;
        }
        let c = self.centres[id as usize - 1];
        let (dx, dy) = (x - c.0, y - c.1);
        let h = 0.5 * self.layout.flat_to_flat();
        if self.axes.iter().any(|u| (dx * u.0 + dy * u.1).abs() >= h) {
            return 0;
        }
        if x * x + y * y < self.obscuration_radius * self.obscuration_radius {
            return 0;
        }
        if self.spiders.iter().any(|s| s.covers(x, y)) {
            return 0;
        }
        id
    }

    fn segment_centre(&self, id: u32) -> Option<(f64, f64)> {
        (id as usize)
            .checked_sub(1)
            .and_then(|k| self.centres.get(k).copied())
    }

    fn segment_size(&self, id: u32) -> Option<f64> {
        self.segment_centre(id).map(|_| self.layout.flat_to_flat())
    }

    fn extent_radius(&self) -> f64 {
        self.extent_radius
    }

    fn analytic_area(&self) -> f64 {
        let first_vertex = self.layout.orientation().first_axis() + FRAC_PI_6;
        let h = 0.5 * self.layout.flat_to_flat();
        self.centres
            .iter()
            .map(|&c| {
                let hex = geometry::hexagon(c, h, first_vertex);
                open_area_of(&hex, &self.spiders, self.obscuration_radius, 1.0)
            })
            .sum()
    }
}
