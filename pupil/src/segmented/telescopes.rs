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

/// A hexagonal-segment telescope's published dimensions (metres; spiders from the centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HexTelescope {
    segment_corner_to_corner_m: f64,
    segment_gap_m: f64,
    rings: usize,
    removed_inner_rings: usize,
    outer_clip_m: OuterClip,
    obscuration_diameter_m: f64,
    spider_width_m: f64,
    spider_angles_from_x_deg: [f64; 6],
}

impl HexTelescope {
    /// The segment layout in metres (flat-top: HCIPy's `pointy_top=False` for all three).
    pub fn layout_m(&self) -> HexLayout {
        HexLayout::new(
            self.rings,
            flat_to_flat(self.segment_corner_to_corner_m),
            self.segment_gap_m,
            HexOrientation::FlatTop,
        )
        .and_then(|l| l.with_removed_inner_rings(self.removed_inner_rings))
        .and_then(|l| l.with_outer_clip(self.outer_clip_m))
        .expect("the telescope constants are valid")
    }

    /// The unit D, m: the circumscribed diameter of the kept segments.
    pub fn diameter_m(&self) -> f64 {
        2.0 * self.layout_m().circumscribed_radius()
    }

    /// The aperture in units of D = [`HexTelescope::diameter_m`]: every length divided by D,
    /// each spider built at `angle - 90` deg from +y.
    pub fn aperture(&self) -> HexSegmentedAperture {
        let d = self.diameter_m();
        let spiders = self
            .spider_angles_from_x_deg
            .iter()
            .map(|&angle| Spider::new(angle - 90.0, self.spider_width_m / d, 0.0, 0.0))
            .collect::<Result<Vec<_>>>()
            .expect("the telescope constants are valid");
        HexSegmentedAperture::new(
            self.layout_m().scaled(1.0 / d),
            self.obscuration_diameter_m / d,
            spiders,
        )
        .expect("the telescope constants are valid")
    }
}

/// The constants of a telescope module as a [`HexTelescope`] (`TELESCOPE`) and its
/// `aperture()` and `diameter_m()`; the module defines the constants the struct reads.
macro_rules! hex_telescope {
    ($name:literal, $d:literal, clip: $clip:expr, obscuration: $obscuration:expr) => {
        /// The published dimensions.
        pub const TELESCOPE: HexTelescope = HexTelescope {
            segment_corner_to_corner_m: SEGMENT_CORNER_TO_CORNER_M,
            segment_gap_m: SEGMENT_GAP_M,
            rings: RINGS,
            removed_inner_rings: REMOVED_INNER_RINGS,
            outer_clip_m: $clip,
            obscuration_diameter_m: $obscuration,
            spider_width_m: SPIDER_WIDTH_M,
            spider_angles_from_x_deg: SPIDER_ANGLES_FROM_X_DEG,
        };

        #[doc = concat!("The ", $name, " aperture in units of D = [`diameter_m`].")]
        pub fn aperture() -> HexSegmentedAperture {
            TELESCOPE.aperture()
        }

        #[doc = concat!(
                    "The unit D of [`aperture`], m: the circumscribed diameter of the segments (",
                    $d,
                    ")."
                )]
        pub fn diameter_m() -> f64 {
            TELESCOPE.diameter_m()
        }
    };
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

    hex_telescope!(
        "ELT",
        "40.18 m",
        clip: OuterClip::CentreHexagon(0.99 * NOMINAL_DIAMETER_M / 2.0),
        obscuration: 0.0
    );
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

    hex_telescope!(
        "TMT",
        "30.23 m",
        clip: OuterClip::CentreRadius(0.98 * NOMINAL_DIAMETER_M / 2.0),
        obscuration: OBSCURATION_DIAMETER_M
    );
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
    /// Inner rings removed: the central cell (Keck has no central segment).
    pub const REMOVED_INNER_RINGS: usize = 1;
    /// Central obscuration diameter, m (it covers the central cell, which Keck does not have).
    pub const OBSCURATION_DIAMETER_M: f64 = 2.6;
    /// Spider width, m.
    pub const SPIDER_WIDTH_M: f64 = 0.026;
    /// Spider angles, deg counter-clockwise from +x, from the centre.
    pub const SPIDER_ANGLES_FROM_X_DEG: [f64; 6] = [0.0, 60.0, 120.0, 180.0, 240.0, 300.0];
    /// Number of segments.
    pub const SEGMENT_COUNT: usize = 36;

    hex_telescope!(
        "Keck",
        "10.97 m",
        clip: OuterClip::None,
        obscuration: OBSCURATION_DIAMETER_M
    );
}
