//! Segmented pupils: the ELT, TMT, Keck and GMT primaries and a generic hexagonal-ring builder
//! (the paper's conclusion names "using a segmented pupil" as the next step;
//! its section 3 uses the GPI pupil, [`crate::obstructed`]).
//!
//! A segmented aperture ([`SegmentedAperture`]) knows, for every point, which segment (if any)
//! transmits there. [`SegmentedPupil::sample`] bins it like every other pupil of the crate
//! (supersampled mean binning, [`crate::grey`]: the grey transmission is the fraction of the
//! `s x s` sub-pixel centres that are open, without the supersampled array) and at the same
//! time builds the **segment index map**: per pixel, the id (1..=N) of the segment that holds
//! the most open sub-pixel centres, 0 where none is open. A pixel split between segments (it
//! straddles a gap) goes to the majority; a tie goes to the lower id. The map is 0 exactly
//! where the transmission is 0.
//!
//! The [`SegmentedMirror`] puts piston, tip and tilt per segment (metres) on that map as a
//! phase operator ([`optics_core::Operator`], through [`optics_core::Element`]).
//!
//! Lyot stops ([`LyotMargins`]): each aperture type has a `lyot_stop` method that builds the
//! stop from the same geometry (outer edge undersized, obscuration and spiders oversized); a
//! segmented pupil never gets a circular stop by default.
//!
//! Every length is in units of the aperture's diameter `D` (the grid's unit), `x, y` from the
//! pupil centre, x along columns and y along rows (up), as in the rest of the crate.
//!
//! ```
//! use optics_core::{Grid, Operator, Passage, Wavefront};
//! use pupil::{keck, SegmentPose, SegmentedAperture, SegmentedMirror, SegmentedPupil};
//! let grid = Grid::pupil_across(128).unwrap();
//! let ap = keck::aperture();
//! let pupil = SegmentedPupil::sample(&grid, &ap, 4).unwrap();
//! assert_eq!(pupil.segments_present(), 36);
//! // 50 nm of piston on segment 3, met in reflection (100 nm of path).
//! let mut mirror = SegmentedMirror::new(&pupil, &ap, Passage::Reflected).unwrap();
//! mirror.set_pose(3, SegmentPose::piston_only(50e-9).unwrap()).unwrap();
//! let out = mirror.forward(&Wavefront::flat(grid, 1.6e-6).unwrap()).unwrap();
//! let (r, c) = pupil.segment_map().indexed_iter().find(|(_, &id)| id == 3).unwrap().0;
//! let phase = out.field()[[r, c]].arg();
//! assert!((phase - 2.0 * std::f64::consts::PI * 100e-9 / 1.6e-6).abs() < 1e-12);
//! ```

mod geometry;
pub mod gmt;
pub mod hex;
pub mod hex_lyot;
pub mod layout;
pub mod mirror;
pub mod telescopes;

pub use gmt::{GmtAperture, GMT_SEGMENT_COUNT};
pub use hex::{HexLayout, HexOrientation, HexSegmentedAperture, OuterClip};
pub use hex_lyot::HexLyotStop;
pub use mirror::{SegmentPose, SegmentedMirror};
pub use telescopes::HexTelescope;
pub use telescopes::{elt, keck, tmt};

use crate::error::Result;
use crate::grey::{check_supersampling, Aperture};
use ndarray::{Array2, Axis};
use optics_core::error::{check, ParamError};
use optics_core::{AmplitudeMask, Grid};
use rayon::prelude::*;

/// An aperture made of numbered segments (ids `1..=segment_count()`).
pub trait SegmentedAperture: Aperture {
    /// Number of segments.
    fn segment_count(&self) -> usize;

    /// The id of the segment that transmits at `(x, y)` (D), 0 where nothing transmits (a
    /// gap, the obscuration, a spider, outside).
    fn segment_at(&self, x: f64, y: f64) -> u32;

    /// Centre of segment `id` (D); `None` for an id outside `1..=segment_count()`.
    fn segment_centre(&self, id: u32) -> Option<(f64, f64)>;

    /// The length (D) over which the mirror's tip and tilt are defined for segment `id`: the
    /// flat-to-flat size of a hexagon, the diameter of a circular segment.
    fn segment_size(&self, id: u32) -> Option<f64>;

    /// Largest distance (D) from the centre of any open point: the aperture fits a grid whose
    /// half-extent is at least this.
    fn extent_radius(&self) -> f64;

    /// The exact open area in D^2 (segments minus gaps, obscuration and spiders).
    fn analytic_area(&self) -> f64;
}

/// Margins (in D) of a Lyot stop built from a segmented pupil's own geometry: the outer edge
/// moves inwards by `outer`, the central obscuration (circular or the hole of removed segments)
/// grows by `inner` (its radius), each spider widens by `spider` on each side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LyotMargins {
    outer: f64,
    inner: f64,
    spider: f64,
}

impl LyotMargins {
    /// The three margins in D, each finite and in `[0, 0.25]`.
    pub fn new(outer: f64, inner: f64, spider: f64) -> Result<Self> {
        for (name, v) in [
            ("lyot outer margin", outer),
            ("lyot inner margin", inner),
            ("lyot spider margin", spider),
        ] {
            check(
                name,
                v,
                (0.0..=0.25).contains(&v),
                "finite, in [0, 0.25] pupil diameters",
            )?;
        }
        Ok(Self {
            outer,
            inner,
            spider,
        })
    }

    /// Inward shift of the outer edge, D.
    pub fn outer(&self) -> f64 {
        self.outer
    }

    /// Outward shift of the central obscuration's edge, D.
    pub fn inner(&self) -> f64 {
        self.inner
    }

    /// Extra half-width of each spider, D.
    pub fn spider(&self) -> f64 {
        self.spider
    }
}

/// A segmented pupil sampled on a grid: the grey transmission and the segment index map.
#[derive(Debug, Clone)]
pub struct SegmentedPupil {
    grid: Grid,
    transmission: Array2<f64>,
    segments: Array2<u32>,
    segment_count: usize,
}

impl SegmentedPupil {
    /// Samples `aperture` on `grid` by supersampled mean binning (`supersampling` in `[1, 64]`),
    /// building the index map by majority (module docs). Errors if the aperture does not fit the
    /// grid.
    pub fn sample(
        grid: &Grid,
        aperture: &impl SegmentedAperture,
        supersampling: usize,
    ) -> Result<Self> {
        let s = check_supersampling(supersampling)?;
        check_fits(grid, aperture.extent_radius())?;
        let n = grid.n();
        let offsets = crate::grey::subpixel_offsets(grid, s);
        let inv = 1.0 / (s * s) as f64;
        let mut transmission = Array2::zeros((n, n));
        let mut segments = Array2::zeros((n, n));
        transmission
            .axis_iter_mut(Axis(0))
            .into_par_iter()
            .zip(segments.axis_iter_mut(Axis(0)))
            .enumerate()
            .for_each(|(r, (mut t_row, mut id_row))| {
                let y = grid.coord(r);
                // (id, open sub-pixel count) of the segments met in the current pixel.
                let mut tally: Vec<(u32, usize)> = Vec::with_capacity(4);
                for c in 0..n {
                    let x = grid.coord(c);
                    tally.clear();
                    for oy in &offsets {
                        for ox in &offsets {
                            let id = aperture.segment_at(x + ox, y + oy);
                            if id == 0 {
                                continue;
                            }
                            match tally.iter_mut().find(|(k, _)| *k == id) {
                                Some(entry) => entry.1 += 1,
                                None => tally.push((id, 1)),
                            }
                        }
                    }
                    let open: usize = tally.iter().map(|(_, k)| k).sum();
                    t_row[c] = open as f64 * inv;
                    id_row[c] = tally
                        .iter()
                        .fold((0u32, 0usize), |best, &(id, k)| {
                            if k > best.1 || (k == best.1 && id < best.0) {
                                (id, k)
                            } else {
                                best
                            }
                        })
                        .0;
                }
            });
        Ok(Self {
            grid: *grid,
            transmission,
            segments,
            segment_count: aperture.segment_count(),
        })
    }

    /// The grid sampled.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Grey transmission per pixel, `[row (y), col (x)]`, in `[0, 1]`.
    pub fn transmission(&self) -> &Array2<f64> {
        &self.transmission
    }

    /// Segment id per pixel (1..=N, the majority of the open sub-pixels), 0 where nothing is
    /// open.
    pub fn segment_map(&self) -> &Array2<u32> {
        &self.segments
    }

    /// Number of segments of the aperture sampled.
    pub fn segment_count(&self) -> usize {
        self.segment_count
    }

    /// Number of distinct segment ids present in the map (a segment smaller than a pixel may
    /// lose every pixel to its neighbours).
    pub fn segments_present(&self) -> usize {
        let mut seen = vec![false; self.segment_count + 1];
        self.segments
            .iter()
            .for_each(|&id| seen[id as usize] = true);
        seen.iter().skip(1).filter(|&&b| b).count()
    }

    /// Open area of the grey transmission, D^2.
    pub fn open_area(&self) -> f64 {
        crate::grey::open_area(&self.grid, &self.transmission)
    }

    /// The transmission as an amplitude element (self-adjoint).
    pub fn element(&self) -> Result<AmplitudeMask> {
        crate::grey::as_element(&self.grid, self.transmission.clone())
    }
}

/// The grey transmission of a Lyot stop (or any aperture) after checking it fits the grid.
pub(crate) fn stop_mask(
    grid: &Grid,
    stop: &impl Aperture,
    extent_radius: f64,
    supersampling: usize,
) -> Result<Array2<f64>> {
    check_fits(grid, extent_radius)?;
    crate::grey::grey_mask(grid, stop, supersampling)
}

/// Errors unless an aperture of `extent_radius` (D) fits `grid`.
fn check_fits(grid: &Grid, extent_radius: f64) -> Result<()> {
    let half = 0.5 * grid.extent();
    if extent_radius > half + 1e-12 {
        return Err(ParamError::new(
            "grid extent",
            (grid.extent() * 1e9).round() / 1e9,
            format!(
                "at least the aperture's diameter {} D (the aperture must fit the grid)",
                (2.0 * extent_radius * 1e9).round() / 1e9
            ),
        )
        .into());
    }
    Ok(())
}
