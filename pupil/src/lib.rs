//! # pupil
//!
//! Telescope apertures as grey-scale amplitude masks on an [`optics_core::Grid`]: the clear
//! circular pupil of the paper's section 2 ([`circular`]), the obstructed pupils with
//! spiders of section 3 (the GPI pupil, Lyot stops: [`obstructed`]), and the segmented pupils
//! the paper's conclusion points to (ELT, TMT, Keck, GMT, a generic hexagonal-ring builder,
//! segment index maps, a segmented mirror and Lyot stops from the same geometry:
//! [`segmented`]). Every mask is made by
//! supersampled mean binning ([`grey`]) without allocating the supersampled array, and is an
//! amplitude [`optics_core::Element`] ([`grey_element`]; self-adjoint, a real mask).
//!
//! ```
//! use optics_core::Grid;
//! let g = Grid::pupil_across(128).unwrap();
//! let m = pupil::circular_pupil(&g, 10).unwrap();
//! let area = pupil::open_area(&g, &m);
//! assert!((area - std::f64::consts::PI / 4.0).abs() < 1e-3);
//! ```
//!
//! ## Conventions
//! Coordinates in units of the pupil diameter D from the pupil centre, x along columns, y along
//! rows (up). Transmission in [0, 1].

pub mod circular;
pub mod error;
pub mod grey;
pub mod obstructed;
pub mod segmented;

pub use circular::{circular_pupil, Circular};
pub use error::{Error, Result};
pub use grey::{as_element, grey_element, grey_mask, open_area, Aperture};
pub use obstructed::{gpi, ObstructedAperture, Spider};
pub use segmented::{
    elt, keck, tmt, GmtAperture, HexLayout, HexLyotStop, HexOrientation, HexSegmentedAperture,
    LyotMargins, OuterClip, SegmentPose, SegmentedAperture, SegmentedMirror, SegmentedPupil,
};
