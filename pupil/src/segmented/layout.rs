//! The cells of a hexagonal-ring layout ([`HexLayout`]): which lattice cells carry a segment,
//! before any obscuration or spider (the lattice conventions are in [`super::hex`]).

use super::geometry::{self, Point};
use crate::error::Result;
use optics_core::error::{check, check_range};
use std::f64::consts::{FRAC_PI_3, FRAC_PI_6};

/// Largest number of rings accepted.
pub const MAX_RINGS: usize = 64;

/// The six axial steps to a cell's neighbours.
pub(crate) const NEIGHBOURS: [(i32, i32); 6] = [(1, 0), (0, 1), (-1, 1), (-1, 0), (0, -1), (1, -1)];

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
    pub(crate) fn first_axis(self) -> f64 {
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
    pub(crate) fn axes(&self) -> [Point; 3] {
        let t = self.orientation.first_axis();
        [
            (t.cos(), t.sin()),
            ((t + FRAC_PI_3).cos(), (t + FRAC_PI_3).sin()),
            ((t + 2.0 * FRAC_PI_3).cos(), (t + 2.0 * FRAC_PI_3).sin()),
        ]
    }

    /// Centre of cell `(a, b)`.
    pub(crate) fn centre(&self, a: i32, b: i32) -> Point {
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
pub(crate) fn ring(a: i32, b: i32) -> i32 {
    a.abs().max(b.abs()).max((a + b).abs())
}
