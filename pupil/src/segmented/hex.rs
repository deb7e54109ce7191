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
use super::{LyotMargins, SegmentedAperture};
use crate::error::Result;
use crate::grey::Aperture;
use crate::obstructed::Spider;
use ndarray::Array2;
use optics_core::error::{check, check_range, ParamError};
use optics_core::{AmplitudeMask, Grid};
use std::f64::consts::{FRAC_PI_3, FRAC_PI_6};

/// Largest number of rings accepted.
pub const MAX_RINGS: usize = 64;

/// The six axial steps to a cell's neighbours.
const NEIGHBOURS: [(i32, i32); 6] = [(1, 0), (0, 1), (-1, 1), (-1, 0), (0, -1), (1, -1)];

/// How the hexagons sit on the grid (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HexOrientation {
    /// Vertices at top and bottom; neighbours along x.
    PointyTop,
    /// Flats at top and bottom; neighbours along y.
    FlatTop,
}

impl HexOrientation {
    /// Angle (radians, counter-clockwise from +x) of the first neighbour direction `e1`.
    fn first_axis(self) -> f64 {
        match self {
            HexOrientation::PointyTop => 0.0,
            HexOrientation::FlatTop => FRAC_PI_6,
        }
    }
}

/// Which outer cells are kept (a test on the segment centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OuterClip {
    /// Every cell of the rings.
    None,
    /// Cells whose centre lies strictly within this radius of the pupil centre.
    CentreRadius(f64),
    /// Cells whose centre projects strictly within this distance onto each of the three
    /// neighbour directions: cuts the six corners of the hexagonal envelope (the ELT).
    CentreHexagon(f64),
}

/// The cells of a hexagonal-ring layout, in any length unit (metres for a telescope's
/// constants, D for an aperture).
#[derive(Debug, Clone, PartialEq)]
pub struct HexLayout {
    rings: usize,
    flat_to_flat: f64,
    gap: f64,
    orientation: HexOrientation,
    removed_inner_rings: usize,
    outer_clip: OuterClip,
}

impl HexLayout {
    /// `rings` rings (in `[0, 64]`) of hexagons of `flat_to_flat` size (finite, > 0) with
    /// `gap` between neighbours (finite, in `[0, flat_to_flat]`), every cell kept.
    pub fn new(
        rings: usize,
        flat_to_flat: f64,
        gap: f64,
        orientation: HexOrientation,
    ) -> Result<Self> {
        check(
            "rings",
            rings,
            rings <= MAX_RINGS,
            format!("an integer in [0, {MAX_RINGS}]"),
        )?;
        check(
            "segment flat_to_flat",
            flat_to_flat,
            flat_to_flat.is_finite() && flat_to_flat > 0.0,
            "finite and > 0",
        )?;
        check_range("segment gap", gap, 0.0, flat_to_flat)?;
        Ok(Self {
            rings,
            flat_to_flat,
            gap,
            orientation,
            removed_inner_rings: 0,
            outer_clip: OuterClip::None,
        })
    }

    /// Removes the `count` innermost rings (ring 0 is the central segment; `count` in
    /// `[0, rings]`).
    pub fn with_removed_inner_rings(mut self, count: usize) -> Result<Self> {
        check(
            "removed_inner_rings",
            count,
            count <= self.rings,
            format!("an integer in [0, rings = {}]", self.rings),
        )?;
        self.removed_inner_rings = count;
        Ok(self)
    }

    /// Keeps only the outer cells `clip` allows (its length finite and > 0).
    pub fn with_outer_clip(mut self, clip: OuterClip) -> Result<Self> {
        if let OuterClip::CentreRadius(r) | OuterClip::CentreHexagon(r) = clip {
            check(
                "outer clip distance",
                r,
                r.is_finite() && r > 0.0,
                "finite and > 0",
            )?;
        }
        self.outer_clip = clip;
        Ok(self)
    }

    /// Number of rings around the central cell.
    pub fn rings(&self) -> usize {
        self.rings
    }

    /// Segment flat-to-flat size.
    pub fn flat_to_flat(&self) -> f64 {
        self.flat_to_flat
    }

    /// Gap between neighbouring segments.
    pub fn gap(&self) -> f64 {
        self.gap
    }

    /// Lattice pitch, `flat_to_flat + gap`.
    pub fn pitch(&self) -> f64 {
        self.flat_to_flat + self.gap
    }

    /// Orientation of the hexagons.
    pub fn orientation(&self) -> HexOrientation {
        self.orientation
    }

    /// The unit neighbour directions `e1`, `e2` (60 deg further) and `e2 - e1`.
    fn axes(&self) -> [Point; 3] {
        let t = self.orientation.first_axis();
        [
            (t.cos(), t.sin()),
            ((t + FRAC_PI_3).cos(), (t + FRAC_PI_3).sin()),
            ((t + 2.0 * FRAC_PI_3).cos(), (t + 2.0 * FRAC_PI_3).sin()),
        ]
    }

    /// Centre of cell `(a, b)`.
    fn centre(&self, a: i32, b: i32) -> Point {
        let [e1, e2, _] = self.axes();
        let p = self.pitch();
        (
            p * (a as f64 * e1.0 + b as f64 * e2.0),
            p * (a as f64 * e1.1 + b as f64 * e2.1),
        )
    }

    /// The kept cells `(a, b)`, sorted by ring then by angle from +x (the segment ids' order).
    pub fn cells(&self) -> Vec<(i32, i32)> {
        let n = self.rings as i32;
        let axes = self.axes();
        let mut cells: Vec<(i32, i32, f64)> = Vec::new();
        for a in -n..=n {
            for b in -n..=n {
                let ring = ring(a, b);
                if ring > n || ring < self.removed_inner_rings as i32 {
                    continue;
                }
                let c = self.centre(a, b);
                let keep = match self.outer_clip {
                    OuterClip::None => true,
                    OuterClip::CentreRadius(r) => c.0.hypot(c.1) < r,
                    OuterClip::CentreHexagon(h) => {
                        axes.iter().all(|u| (c.0 * u.0 + c.1 * u.1).abs() < h)
                    }
                };
                if keep {
                    let angle = c.1.atan2(c.0).rem_euclid(std::f64::consts::TAU);
                    cells.push((a, b, ring as f64 * 10.0 + angle));
                }
            }
        }
        cells.sort_by(|x, y| x.2.total_cmp(&y.2));
        cells.into_iter().map(|(a, b, _)| (a, b)).collect()
    }

    /// The same layout with every length multiplied by `k` (> 0).
    pub(crate) fn scaled(&self, k: f64) -> Self {
        let clip = match self.outer_clip {
            OuterClip::None => OuterClip::None,
            OuterClip::CentreRadius(r) => OuterClip::CentreRadius(r * k),
            OuterClip::CentreHexagon(h) => OuterClip::CentreHexagon(h * k),
        };
        Self {
            flat_to_flat: self.flat_to_flat * k,
            gap: self.gap * k,
            outer_clip: clip,
            ..self.clone()
        }
    }

    /// Largest distance from the centre of any segment vertex.
    pub fn circumscribed_radius(&self) -> f64 {
        let first_vertex = self.orientation.first_axis() + FRAC_PI_6;
        self.cells()
            .iter()
            .flat_map(|&(a, b)| {
                geometry::hexagon(self.centre(a, b), 0.5 * self.flat_to_flat, first_vertex)
            })
            .map(|v| v.0.hypot(v.1))
            .fold(0.0, f64::max)
    }
}

/// Hexagonal distance of cell `(a, b)` from the centre.
fn ring(a: i32, b: i32) -> i32 {
    a.abs().max(b.abs()).max((a + b).abs())
}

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
        let n = layout.rings as i32;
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

    /// The segment id of cell `(a, b)`, 0 for none.
    fn id_of(&self, a: i32, b: i32) -> u32 {
        let n = self.layout.rings as i32;
        if a.abs() > n || b.abs() > n {
            return 0;
        }
        let side = (2 * n + 1) as usize;
        self.lookup[(a + n) as usize * side + (b + n) as usize]
    }

    /// The lattice cell whose hexagonal Voronoi cell (inradius `pitch / 2`) holds `(x, y)`:
    /// the axial coordinates solved from `v = a e1 + b e2`, then cube rounding.
    fn nearest_cell(&self, x: f64, y: f64) -> Option<(i32, i32)> {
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
        Ok(HexLyotStop {
            pupil: self.clone(),
            margins,
            spiders,
        })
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
        let h = 0.5 * self.layout.flat_to_flat;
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
        self.segment_centre(id).map(|_| self.layout.flat_to_flat)
    }

    fn extent_radius(&self) -> f64 {
        self.extent_radius
    }

    fn analytic_area(&self) -> f64 {
        let first_vertex = self.layout.orientation.first_axis() + FRAC_PI_6;
        let h = 0.5 * self.layout.flat_to_flat;
        self.centres
            .iter()
            .map(|&c| {
                let hex = geometry::hexagon(c, h, first_vertex);
                open_area_of(&hex, &self.spiders, self.obscuration_radius, 1.0)
            })
            .sum()
    }
}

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
    /// The margins used.
    pub fn margins(&self) -> LyotMargins {
        self.margins
    }

    /// The grey-scale transmission on `grid` by supersampled binning.
    pub fn mask(&self, grid: &Grid, supersampling: usize) -> Result<Array2<f64>> {
        super::stop_mask(grid, self, self.pupil.extent_radius, supersampling)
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
        let first_vertex = p.layout.orientation.first_axis() + FRAC_PI_6;
        let half_pitch = 0.5 * p.layout.pitch();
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
                let cell = geometry::hexagon(p.layout.centre(na, nb), half_pitch, first_vertex);
                if geometry::distance_to(&cell, (x, y)) < margin {
                    return false;
                }
            }
        }
        if p.obscuration_radius > 0.0 {
            let r = p.obscuration_radius + self.margins.inner();
            if x * x + y * y < r * r {
                return false;
            }
        }
        !self.spiders.iter().any(|s| s.covers(x, y))
    }
}
