//! The geometry both Lyot-plane paths of an [`super::SccModel`] share (paper section 3): the
//! pupil window (the entrance grid for the APLC's Babinet path, the centred square that holds
//! the Lyot stop for the general path) and its stop, the reference hole's window and its grey
//! stop, the rows of the row-pruned image FFT, and the MTF side lobe with its extraction mask.

use super::{RowSource, HOLE_SUPERSAMPLING};
use crate::error::{Error, Result};
use crate::geometry::{ReferenceHole, SidebandReport};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::error::ParamError;
use optics_core::Grid;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

/// The shared geometry of an SCC model (module docs).
pub(super) struct Frame {
    pub(super) hole_origin: (isize, isize),
    pub(super) hole_side: usize,
    pub(super) hole_stop: Array2<f64>,
    pub(super) image_grid: Grid,
    pub(super) offset: usize,
    pub(super) rows: Vec<RowSource>,
    pub(super) shift: Vec<Complex64>,
    pub(super) fft: Arc<dyn Fft<f64>>,
    pub(super) ifft: Arc<dyn Fft<f64>>,
    pub(super) stop_radius_px: f64,
    pub(super) hole_radius_px: f64,
    pub(super) sideband: SidebandReport,
    pub(super) mask: SidebandMask,
}

/// The reference hole's window relative to a centred window of origin `origin` (pixels) and
/// pixel `dx` (D): first pixel `(r0, c0)`, side, and the hole's centre and radius in pixels.
pub(super) struct HoleWindow {
    pub(super) r0: isize,
    pub(super) c0: isize,
    pub(super) side: usize,
    pub(super) centre: (f64, f64),
    pub(super) radius: f64,
}

impl HoleWindow {
    pub(super) fn new(hole: &ReferenceHole, origin: f64, dx: f64) -> Self {
        let (hx, hy) = hole.centre();
        let (cx, cy) = (origin + hx / dx, origin + hy / dx);
        let rad = 0.5 * hole.diameter_d() / dx;
        Self {
            c0: (cx - rad).floor() as isize - 1,
            r0: (cy - rad).floor() as isize - 1,
            side: ((2.0 * rad).ceil() as usize) + 4,
            centre: (cx, cy),
            radius: rad,
        }
    }
}

/// The outer radius (pixels from `origin`) of the non-zero samples of `stop`.
pub(super) fn stop_radius_px(stop: &Array2<f64>, origin: f64) -> f64 {
    let mut radius: f64 = 0.0;
    for ((r, c), v) in stop.indexed_iter() {
        if *v != 0.0 {
            radius = radius.max((r as f64 - origin).hypot(c as f64 - origin));
        }
    }
    radius
}

impl Frame {
    /// The geometry of the pupil window `window` (its stop `stop`), the `n x n` image and
    /// `hole`; `window_name` names the window in the errors.
    pub(super) fn new(
        window: &Grid,
        stop: &Array2<f64>,
        n: usize,
        hole: &ReferenceHole,
        sideband_radius_d: Option<f64>,
        window_name: &str,
    ) -> Result<Self> {
        let p = window.n();
        let dx = window.pixel_scale();
        let origin = window.origin();
        // Stop extent from the sampled map (pixel centres with non-zero transmission).
        let stop_radius_px = stop_radius_px(stop, origin);
        if stop_radius_px == 0.0 {
            return Err(Error::Geometry {
                context: "SCC model",
                reason: "the Lyot stop is closed everywhere".into(),
            });
        }
        hole.check_clear_of_stop(stop_radius_px * dx, dx)?;
        // Hole window.
        let (hx, hy) = hole.centre();
        let HoleWindow {
            r0,
            c0,
            side: hs,
            centre: (cx, cy),
            radius: rad,
        } = HoleWindow::new(hole, origin, dx);
        let pi = p as isize;
        let overlaps = |a0: isize| a0 < pi && a0 + hs as isize > 0;
        if overlaps(c0) && overlaps(r0) {
            return Err(Error::Geometry {
                context: "reference hole",
                reason: format!(
                    "the hole at ({hx:.3}, {hy:.3}) D lies inside the {window_name} (+-{:.3} D); \
                     move it farther out",
                    0.5 * p as f64 * dx
                ),
            });
        }
        let offset = (n - p) / 2;
        let fits = |a0: isize| {
            let s = offset as isize + a0;
            s >= 0 && s + hs as isize <= n as isize
        };
        if !(fits(c0) && fits(r0)) {
            return Err(Error::Geometry {
                context: "reference hole",
                reason: format!(
                    "the hole at {:.3} D lies outside the pupil-plane extent of a {n}-pixel image \
                     (+-{:.3} D); raise image_size (the sampling)",
                    hole.separation_d(),
                    0.5 * n as f64 * dx
                ),
            });
        }
        let (hole_stop, hole_radius_px) = grey_hole_stop(r0, c0, hs, (cx, cy), rad);
        let rows = row_sources(n, offset, p, offset as isize + r0, hs);
        let h = (n / 2) as f64;
        let shift = (0..n)
            .map(|i| Complex64::from_polar(1.0, 2.0 * PI * h * i as f64 / n as f64))
            .collect();
        let mut planner = FftPlanner::new();
        let fft = planner.plan_fft_forward(n);
        let ifft = planner.plan_fft_inverse(n);
        let lobe = Lobe {
            hole,
            n,
            dx,
            stop_radius_px,
            hole_radius_px,
        };
        let (sideband, mask) = lobe.mask(sideband_radius_d)?;
        let image_grid = Grid::focal(n, 1.0 / (n as f64 * dx))?;
        Ok(Self {
            hole_origin: (r0, c0),
            hole_side: hs,
            hole_stop,
            image_grid,
            offset,
            rows,
            shift,
            fft,
            ifft,
            stop_radius_px,
            hole_radius_px,
            sideband,
            mask,
        })
    }
}

/// The grey stop of the hole (centre `centre`, radius `rad`, pixels) on its `hs x hs` window at
/// `(r0, c0)` (each edge pixel's covered fraction of its sub-samples), and the radius of its
/// non-zero samples (pixels).
fn grey_hole_stop(
    r0: isize,
    c0: isize,
    hs: usize,
    centre: (f64, f64),
    rad: f64,
) -> (Array2<f64>, f64) {
    let (cx, cy) = centre;
    let s = HOLE_SUPERSAMPLING;
    let mut hole_radius_px: f64 = 0.0;
    let hole_stop = Array2::from_shape_fn((hs, hs), |(r, c)| {
        let (px, py) = ((c0 + c as isize) as f64, (r0 + r as isize) as f64);
        let mut inside = 0;
        for i in 0..s {
            for j in 0..s {
                let ox = px - 0.5 + (j as f64 + 0.5) / s as f64;
                let oy = py - 0.5 + (i as f64 + 0.5) / s as f64;
                if (ox - cx).hypot(oy - cy) < rad {
                    inside += 1;
                }
            }
        }
        inside as f64 / (s * s) as f64
    });
    for ((r, c), v) in hole_stop.indexed_iter() {
        if *v > 0.0 {
            let (px, py) = ((c0 + c as isize) as f64, (r0 + r as isize) as f64);
            hole_radius_px = hole_radius_px.max((px - cx).hypot(py - cy));
        }
    }
    (hole_stop, hole_radius_px)
}

/// The rows of the padded `n x n` array that hold the pupil window (`p` rows from `offset`)
/// or the hole window (`hs` rows from `hole_start`).
fn row_sources(n: usize, offset: usize, p: usize, hole_start: isize, hs: usize) -> Vec<RowSource> {
    let mut rows: Vec<RowSource> = Vec::new();
    let hole_rows = hole_start as usize..hole_start as usize + hs;
    for row in 0..n {
        let pupil_row = (offset..offset + p).contains(&row).then(|| row - offset);
        let hole_row = hole_rows.contains(&row).then(|| row - hole_rows.start);
        if pupil_row.is_some() || hole_row.is_some() {
            rows.push(RowSource {
                row,
                pupil_row,
                hole_row,
            });
        }
    }
    rows
}

/// The extraction mask: `(row, col, weight)` FFT indices of the side lobe, by column.
type SidebandMask = Vec<(usize, usize, f64)>;

/// The MTF side lobe of a stop and a hole on an `n`-pixel image of pupil pixel `dx`.
struct Lobe<'a> {
    hole: &'a ReferenceHole,
    n: usize,
    dx: f64,
    stop_radius_px: f64,
    hole_radius_px: f64,
}

impl Lobe<'_> {
    /// The side lobe's report and its extraction mask of radius `sideband_radius_d` (default:
    /// the lobe's radius, capped clear of the central peak).
    fn mask(&self, sideband_radius_d: Option<f64>) -> Result<(SidebandReport, SidebandMask)> {
        let (hole, n, dx) = (self.hole, self.n, self.dx);
        let (stop_radius_px, hole_radius_px) = (self.stop_radius_px, self.hole_radius_px);
        let (hx, hy) = hole.centre();
        let centre_px = (hx / dx, hy / dx);
        let lobe_px = stop_radius_px + hole_radius_px + 1.0;
        let central_px = 2.0 * stop_radius_px;
        let clearance_px = hole.separation_d() / dx - central_px - 1.0;
        let mask_px = match sideband_radius_d {
            None => lobe_px.min(clearance_px),
            Some(r) => {
                if !(r.is_finite() && r > 0.0 && r / dx <= clearance_px && r / dx < 0.5 * n as f64)
                {
                    return Err(ParamError::new(
                        "sideband_radius_d",
                        r,
                        format!(
                            "(0, {:.4}] D: the mask must stay clear of the central MTF peak \
                             (radius {:.4} D) and of its own wrap",
                            (clearance_px * dx).min(0.5 * n as f64 * dx),
                            central_px * dx
                        ),
                    )
                    .into());
                }
                r / dx
            }
        };
        if mask_px <= 1.0 {
            return Err(Error::Geometry {
                context: "reference hole",
                reason: format!(
                    "the MTF side lobe at {:.4} D overlaps the central peak (radius {:.4} D): \
                     reference_hole.separation_d must exceed about {:.4} D",
                    hole.separation_d(),
                    central_px * dx,
                    (central_px + lobe_px) * dx
                ),
            });
        }
        let sideband = SidebandReport::new(
            (hx, hy),
            stop_radius_px * dx,
            hole_radius_px * dx,
            mask_px * dx,
            0.5 * n as f64 * dx,
        );
        let mut mask = Vec::new();
        let reach = mask_px.ceil() as isize + 1;
        let (ic, jc) = (centre_px.1.round() as isize, centre_px.0.round() as isize);
        for dy in -reach..=reach {
            for dxp in -reach..=reach {
                let (jy, jx) = (ic + dy, jc + dxp);
                if (jy as f64 - centre_px.1).hypot(jx as f64 - centre_px.0) <= mask_px {
                    let wrap = |j: isize| j.rem_euclid(n as isize) as usize;
                    mask.push((wrap(jy), wrap(jx), 1.0));
                }
            }
        }
        mask.sort_by_key(|(jy, jx, _)| (*jx, *jy));
        Ok((sideband, mask))
    }
}
