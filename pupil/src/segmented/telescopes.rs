//! The ELT, TMT and Keck primaries as hexagonal-ring apertures ([`super::HexSegmentedAperture`]).
//!
//! Dimensions are those HCIPy states in `hcipy/aperture/realistic.py` (`make_elt_aperture`,
//! `make_tmt_aperture`, `make_keck_aperture`), with the sources it cites; each constant below
//! names its own. HCIPy gives segment sizes corner to corner ("circumscribed"); the flat-to-flat
//! size is that times `sqrt(3) / 2`, and the lattice pitch is flat-to-flat plus the gap.
//!
//! ## The unit D
//! The segments' outer vertices reach beyond the nominal diameters HCIPy uses for `lambda/D`
//! (ELT 39.146 m, TMT 30 m, Keck 10.95 m). So that a pupil fills [`optics_core::Grid::pupil_across`]
//! without clipping, the unit D of these apertures is the **circumscribed diameter of the kept
//! segments** (`diameter_m()` in each module, computed from the constants); the nominal
//! diameter is kept as a constant for reference.
//!
//! Spider angles are given here as HCIPy gives them, counter-clockwise from +x; a
//! [`crate::Spider`] counts from +y, so each is built at `angle - 90` deg.

use super::hex::{HexLayout, HexOrientation, HexSegmentedAperture, OuterClip};
use crate::error::Result;
use crate::obstructed::Spider;

/// Flat-to-flat size of a hexagon of the given corner-to-corner size.
fn flat_to_flat(corner_to_corner: f64) -> f64 {
    corner_to_corner * 3f64.sqrt() / 2.0
}

/// Builds an aperture from a layout in metres: D is the layout's circumscribed diameter, every
/// length is divided by it. `spiders` are `(angle from +x in deg, width in m)`, from the centre.
fn build(
    layout_m: HexLayout,
    obscuration_m: f64,
    spiders: &[(f64, f64)],
) -> Result<(HexSegmentedAperture, f64)> {
    let d = 2.0 * layout_m.circumscribed_radius();
    let spiders = spiders
        .iter()
        .map(|&(angle, width)| Spider::new(angle - 90.0, width / d, 0.0, 0.0))
        .collect::<Result<Vec<_>>>()?;
    let aperture = HexSegmentedAperture::new(layout_m.scaled(1.0 / d), obscuration_m / d, spiders)?;
    Ok((aperture, d))
}

/// The European Extremely Large Telescope: 798 segments, six spiders. HCIPy after Figure 3.66 of
/// the E-ELT Construction Proposal (<https://www.eso.org/sci/facilities/eelt/docs/>).
pub mod elt {
    use super::*;

    /// Segment size corner to corner, m.
    pub const SEGMENT_CORNER_TO_CORNER_M: f64 = 1.45;
    /// Gap between segments, m.
    pub const SEGMENT_GAP_M: f64 = 0.004;
    /// Rings of the lattice before the cuts.
    pub const RINGS: usize = 17;
    /// Nominal (HCIPy) outer diameter, m: the corner cut keeps centres projecting within
    /// 0.99 of its radius onto each neighbour direction.
    pub const NOMINAL_DIAMETER_M: f64 = 39.14634;
    /// HCIPy removes the segments whose centres lie inside a hexagon of this inscribed diameter,
    /// m, its corners along the neighbour directions: rings 0 to 4 (61 segments). Every centre
    /// of ring `k` projects `k x pitch x cos 30 deg` onto the hexagon's flat normals: 4.36 m for
    /// ring 4, inside its 4.71 m inradius, 5.45 m for ring 5, outside.
    pub const INNER_HOLE_INSCRIBED_M: f64 = 9.4136;
    /// Inner rings removed (the central hole, [`INNER_HOLE_INSCRIBED_M`]).
    pub const REMOVED_INNER_RINGS: usize = 5;
    /// Spider width, m.
    pub const SPIDER_WIDTH_M: f64 = 0.4;
    /// Spider angles, deg counter-clockwise from +x, from the centre.
    pub const SPIDER_ANGLES_FROM_X_DEG: [f64; 6] = [30.0, 90.0, 150.0, 210.0, 270.0, 330.0];
    /// Number of segments.
    pub const SEGMENT_COUNT: usize = 798;

    /// The segment layout in metres (flat-top: HCIPy's `pointy_top=False`).
    pub fn layout_m() -> HexLayout {
        HexLayout::new(
            RINGS,
            flat_to_flat(SEGMENT_CORNER_TO_CORNER_M),
            SEGMENT_GAP_M,
            HexOrientation::FlatTop,
        )
        .and_then(|l| l.with_removed_inner_rings(REMOVED_INNER_RINGS))
        .and_then(|l| l.with_outer_clip(OuterClip::CentreHexagon(0.99 * NOMINAL_DIAMETER_M / 2.0)))
        .expect("ELT constants are valid")
    }

    fn built() -> (HexSegmentedAperture, f64) {
        let spiders = SPIDER_ANGLES_FROM_X_DEG.map(|a| (a, SPIDER_WIDTH_M));
        build(layout_m(), 0.0, &spiders).expect("ELT constants are valid")
    }

    /// The ELT aperture in units of D = [`diameter_m`].
    pub fn aperture() -> HexSegmentedAperture {
        built().0
    }

    /// The unit D of [`aperture`], m: the circumscribed diameter of the segments (40.18 m).
    pub fn diameter_m() -> f64 {
        built().1
    }
}

/// The Thirty Meter Telescope: 492 segments, a central obscuration, six spiders. HCIPy after
/// <https://www.tmt.org/page/optics>; secondary and spiders from Figure 5 of Jensen-Clem et al.
/// 2021 (SPIE 11823).
pub mod tmt {
    use super::*;

    /// Segment size corner to corner, m.
    pub const SEGMENT_CORNER_TO_CORNER_M: f64 = 1.44;
    /// Gap between segments, m.
    pub const SEGMENT_GAP_M: f64 = 0.0025;
    /// Rings of the lattice before the cuts.
    pub const RINGS: usize = 13;
    /// Nominal outer diameter, m: centres are kept within 0.98 of its radius.
    pub const NOMINAL_DIAMETER_M: f64 = 30.0;
    /// Inner rings removed: HCIPy removes the centres inside a hexagon of inscribed diameter
    /// 2.5 x 1.44 = 3.6 m, the central segment and ring 1.
    pub const REMOVED_INNER_RINGS: usize = 2;
    /// Central obscuration diameter, m.
    pub const OBSCURATION_DIAMETER_M: f64 = 3.636;
    /// Spider width, m.
    pub const SPIDER_WIDTH_M: f64 = 0.22;
    /// Spider angles, deg counter-clockwise from +x, from the centre.
    pub const SPIDER_ANGLES_FROM_X_DEG: [f64; 6] = [30.0, 90.0, 150.0, 210.0, 270.0, 330.0];
    /// Number of segments.
    pub const SEGMENT_COUNT: usize = 492;

    /// The segment layout in metres (flat-top).
    pub fn layout_m() -> HexLayout {
        HexLayout::new(
            RINGS,
            flat_to_flat(SEGMENT_CORNER_TO_CORNER_M),
            SEGMENT_GAP_M,
            HexOrientation::FlatTop,
        )
        .and_then(|l| l.with_removed_inner_rings(REMOVED_INNER_RINGS))
        .and_then(|l| l.with_outer_clip(OuterClip::CentreRadius(0.98 * NOMINAL_DIAMETER_M / 2.0)))
        .expect("TMT constants are valid")
    }

    fn built() -> (HexSegmentedAperture, f64) {
        let spiders = SPIDER_ANGLES_FROM_X_DEG.map(|a| (a, SPIDER_WIDTH_M));
        build(layout_m(), OBSCURATION_DIAMETER_M, &spiders).expect("TMT constants are valid")
    }

    /// The TMT aperture in units of D = [`diameter_m`].
    pub fn aperture() -> HexSegmentedAperture {
        built().0
    }

    /// The unit D of [`aperture`], m: the circumscribed diameter of the segments (30.23 m).
    pub fn diameter_m() -> f64 {
        built().1
    }
}

/// The Keck primary: 36 segments (three rings, no central segment), a central obscuration, six
/// spiders. HCIPy after van Kooten et al. 2022 (JATIS 8, 029006; ApJ 932, 109).
pub mod keck {
    use super::*;

    /// Segment size corner to corner, m (flat to flat `sqrt(3)/2 x 1.8` m).
    pub const SEGMENT_CORNER_TO_CORNER_M: f64 = 1.8;
    /// Gap between segments, m (the physical gap; HCIPy pads it 10x by default for display).
    pub const SEGMENT_GAP_M: f64 = 0.003;
    /// Rings of the lattice.
    pub const RINGS: usize = 3;
    /// Nominal circumscribed diameter, m.
    pub const NOMINAL_DIAMETER_M: f64 = 10.95;
    /// Central obscuration diameter, m (it covers the central cell, which Keck does not have).
    pub const OBSCURATION_DIAMETER_M: f64 = 2.6;
    /// Spider width, m.
    pub const SPIDER_WIDTH_M: f64 = 0.026;
    /// Spider angles, deg counter-clockwise from +x, from the centre.
    pub const SPIDER_ANGLES_FROM_X_DEG: [f64; 6] = [0.0, 60.0, 120.0, 180.0, 240.0, 300.0];
    /// Number of segments.
    pub const SEGMENT_COUNT: usize = 36;

    /// The segment layout in metres (flat-top, the central cell removed).
    pub fn layout_m() -> HexLayout {
        HexLayout::new(
            RINGS,
            flat_to_flat(SEGMENT_CORNER_TO_CORNER_M),
            SEGMENT_GAP_M,
            HexOrientation::FlatTop,
        )
        .and_then(|l| l.with_removed_inner_rings(1))
        .expect("Keck constants are valid")
    }

    fn built() -> (HexSegmentedAperture, f64) {
        let spiders = SPIDER_ANGLES_FROM_X_DEG.map(|a| (a, SPIDER_WIDTH_M));
        build(layout_m(), OBSCURATION_DIAMETER_M, &spiders).expect("Keck constants are valid")
    }

    /// The Keck aperture in units of D = [`diameter_m`].
    pub fn aperture() -> HexSegmentedAperture {
        built().0
    }

    /// The unit D of [`aperture`], m: the circumscribed diameter of the segments (10.97 m).
    pub fn diameter_m() -> f64 {
        built().1
    }
}
