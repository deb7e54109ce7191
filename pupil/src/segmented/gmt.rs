//! The Giant Magellan Telescope: seven circular 8.4 m segments, a central one with a hole for the
//! secondary's baffle and six off-axis ones around it.
//!
//! Dimensions are those HCIPy states in `make_gmt_aperture` (`hcipy/aperture/realistic.py`),
//! from the GMT Observatory Architecture Documentation (GMT-REQ-03215, Rev. F) with GMTO's small
//! corrections. The off-axis segments are tilted by 13.522 deg, so they project onto the pupil
//! as ellipses whose radial axis is `cos 13.522 deg` times their diameter (as in HCIPy); the
//! central segment is a disc. D is HCIPy's 25.448 m, which contains every segment (the outer
//! edge reaches 12.712 m). The central segment's spider truss is not modelled.

use super::{LyotMargins, SegmentedAperture};
use crate::error::Result;
use crate::grey::Aperture;
use ndarray::Array2;
use optics_core::error::check;
use optics_core::{AmplitudeMask, Grid};
use std::f64::consts::PI;

/// Pupil diameter D, m.
pub const DIAMETER_M: f64 = 25.448;
/// Central segment diameter, m (8.365 - 0.072).
pub const CENTRAL_SEGMENT_DIAMETER_M: f64 = 8.365 - 0.072;
/// Off-axis segment diameter, m (8.365 - 0.015).
pub const OFF_AXIS_SEGMENT_DIAMETER_M: f64 = 8.365 - 0.015;
/// Diameter of the central segment's hole, m.
pub const CENTRAL_HOLE_DIAMETER_M: f64 = 3.495;
/// Tilt of the off-axis segments, deg.
pub const OFF_AXIS_TILT_DEG: f64 = 13.522;
/// Gap between the central and each off-axis segment, m (0.359 + 0.088).
pub const SEGMENT_GAP_M: f64 = 0.359 + 0.088;
/// Number of segments.
pub const GMT_SEGMENT_COUNT: usize = 7;

/// One off-axis segment: centre, semi-axes along and across the radial direction, angle.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ellipse {
    centre: (f64, f64),
    radial: f64,
    tangential: f64,
    /// `(cos, sin)` of the radial axis' angle from +x.
    axis: (f64, f64),
}

impl Ellipse {
    fn contains(&self, x: f64, y: f64) -> bool {
        let (dx, dy) = (x - self.centre.0, y - self.centre.1);
        let (c, s) = self.axis;
        let u = (dx * c + dy * s) / self.radial;
        let v = (-dx * s + dy * c) / self.tangential;
        u * u + v * v < 1.0
    }
}

/// The GMT aperture (or a Lyot stop made from it), in units of D = [`DIAMETER_M`]. Segment 1 is
/// the central one, 2 to 7 the off-axis ones at 0, 60, ..., 300 deg from +x.
#[derive(Debug, Clone, PartialEq)]
pub struct GmtAperture {
    central_radius: f64,
    hole_radius: f64,
    off_axis: [Ellipse; 6],
}

impl GmtAperture {
    /// The GMT pupil.
    pub fn new() -> Self {
        let d = DIAMETER_M;
        let tilt = OFF_AXIS_TILT_DEG.to_radians();
        let distance = (CENTRAL_SEGMENT_DIAMETER_M / 2.0
            + OFF_AXIS_SEGMENT_DIAMETER_M / 2.0 * tilt.cos()
            + SEGMENT_GAP_M)
            / d;
        let off_axis = std::array::from_fn(|k| {
            let angle = k as f64 * PI / 3.0;
            Ellipse {
                centre: (distance * angle.cos(), distance * angle.sin()),
                radial: OFF_AXIS_SEGMENT_DIAMETER_M / 2.0 * tilt.cos() / d,
                tangential: OFF_AXIS_SEGMENT_DIAMETER_M / 2.0 / d,
                axis: (angle.cos(), angle.sin()),
            }
        });
        Self {
            central_radius: CENTRAL_SEGMENT_DIAMETER_M / 2.0 / d,
            hole_radius: CENTRAL_HOLE_DIAMETER_M / 2.0 / d,
            off_axis,
        }
    }

    /// The Lyot stop from the same geometry: every segment's edge moved inwards by
    /// `margins.outer` (each semi-axis shortened by it: the inward parallel curve of an ellipse
    /// whose axes differ by 3% is that ellipse to `3% x margin`), the hole grown by
    /// `margins.inner`. The segments stay separate (their gaps are 0.45 m, not a pupil edge
    /// detail a stop would bridge). No spiders are modelled, so `margins.spider` is unused.
    pub fn lyot_stop(&self, margins: LyotMargins) -> Result<Self> {
        let room = self.central_radius - self.hole_radius;
        check(
            "lyot outer margin + inner margin",
            margins.outer() + margins.inner(),
            margins.outer() + margins.inner() < room,
            format!("below the central segment's annulus width {room} D"),
        )?;
        let mut stop = self.clone();
        stop.central_radius -= margins.outer();
        stop.hole_radius += margins.inner();
        for e in &mut stop.off_axis {
            e.radial -= margins.outer();
            e.tangential -= margins.outer();
        }
        Ok(stop)
    }

    /// The grey-scale transmission on `grid` by supersampled binning.
    pub fn mask(&self, grid: &Grid, supersampling: usize) -> Result<Array2<f64>> {
        super::stop_mask(grid, self, self.extent_radius(), supersampling)
    }

    /// [`GmtAperture::mask`] as an amplitude element (self-adjoint).
    pub fn element(&self, grid: &Grid, supersampling: usize) -> Result<AmplitudeMask> {
        crate::grey::as_element(grid, self.mask(grid, supersampling)?)
    }
}

impl Default for GmtAperture {
    fn default() -> Self {
        Self::new()
    }
}

impl Aperture for GmtAperture {
    fn contains(&self, x: f64, y: f64) -> bool {
        self.segment_at(x, y) != 0
    }
}

impl SegmentedAperture for GmtAperture {
    fn segment_count(&self) -> usize {
        GMT_SEGMENT_COUNT
    }

    fn segment_at(&self, x: f64, y: f64) -> u32 {
        let r2 = x * x + y * y;
        if r2 < self.central_radius * self.central_radius {
            return if r2 >= self.hole_radius * self.hole_radius {
                1
            } else {
                0
            };
        }
        self.off_axis
            .iter()
            .position(|e| e.contains(x, y))
            .map_or(0, |k| k as u32 + 2)
    }

    fn segment_centre(&self, id: u32) -> Option<(f64, f64)> {
        match id {
            1 => Some((0.0, 0.0)),
            2..=7 => Some(self.off_axis[id as usize - 2].centre),
            _ => None,
        }
    }

    /// The central segment's diameter, an off-axis segment's unprojected (tangential) one.
    fn segment_size(&self, id: u32) -> Option<f64> {
        match id {
            1 => Some(2.0 * self.central_radius),
            2..=7 => Some(2.0 * self.off_axis[id as usize - 2].tangential),
            _ => None,
        }
    }

    /// The outer segments' farthest point lies on their radial axis (`|c| a > b^2 - a^2` for
    /// centre distance `c` and semi-axes `a < b`), at `|c| + a`.
    fn extent_radius(&self) -> f64 {
        self.off_axis
            .iter()
            .map(|e| e.centre.0.hypot(e.centre.1) + e.radial)
            .fold(self.central_radius, f64::max)
    }

    /// `pi (R^2 - r_hole^2) + sum pi a b` (the segments do not overlap).
    fn analytic_area(&self) -> f64 {
        PI * (self.central_radius.powi(2) - self.hole_radius.powi(2))
            + self
                .off_axis
                .iter()
                .map(|e| PI * e.radial * e.tangential)
                .sum::<f64>()
    }
}
