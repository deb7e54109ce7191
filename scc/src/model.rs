//! The coronagraph with the SCC Lyot stop, as a linear map from the entrance field to two
//! small Lyot-plane windows, and the SCC image (paper section 3).
//!
//! The coronagraph is a (apodized) Lyot coronagraph computed semi-analytically (Soummer et al.
//! 2007): with `a` the apodizer and `b` the blocked fraction of the focal-plane mask,
//!
//! `E_Lyot = a E - MFT^H[ b MFT[a E] ]`.
//!
//! Only two parts of the Lyot plane pass the SCC stop: the stop's opening inside the pupil
//! window (`P x P`, the entrance grid) and the reference hole, outside the geometric pupil,
//! where the field is the back-propagated light of the mask alone, `-MFT^H[b MFT[a E]]`. So an
//! [`SccModel`] keeps the field on these two windows only ([`SccModel::lyot_windows`]): the
//! hole's window is about 16 x 16 pixels, and the light outside both is never computed.
//!
//! The image is `|A|^2` with `A` the zero-padded FFT of both windows on an `N x N` grid (the
//! same pixel scale, so `N / P` pixels per lambda/D, axis at `N / 2`), normalised like
//! optics-core's unitary propagator: `A = (1/N) sum_n E_n exp(2 pi i h n / N) exp(-2 pi i k n / N)`
//! with `h = N / 2`. Only the rows that hold the windows are transformed in the first pass.
//!
//! The coronagraph is the `coronagraph` crate's [`Aplc`] and its one Lyot kernel
//! ([`coronagraph::LyotKernel`]): a clear apodizer and an occulting disk give a classical Lyot
//! coronagraph ([`classical_lyot`], used by the fast tests on a clear pupil), the numerically
//! designed apodizer the paper's APLC. The camera adds the hole window and the row-pruned
//! image FFT; it is an [`optics_core::Operator`] (entrance field -> image-plane field, hole
//! open) with its adjoint ([`crate::operator`]).

use crate::error::{Error, Result};
use crate::geometry::{ReferenceHole, SidebandReport};
use coronagraph::{Aplc, Apodizer, FocalPlaneMask, LyotKernelScratch, LyotStop};
use ndarray::linalg::general_mat_mul;
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::error::{check, ParamError};
use optics_core::{AmplitudeMask, Grid};
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

mod accessors;
mod image;

pub use image::ImageScratch;

/// The coronagraph of an SCC: an APLC (or, with a clear apodizer, a classical Lyot
/// coronagraph) from the `coronagraph` crate whose Lyot stop lives on the entrance grid; the
/// model adds the reference hole.
pub type SccCoronagraph = Aplc<FocalPlaneMask>;

/// A classical Lyot coronagraph for the SCC: `pupil` (entrance grid), no apodizer, a hard
/// occulting disk of `fpm_diameter` lambda/D sampled at `samples_per_lambda_d` with
/// `edge_supersampling` sub-samples per axis on its edge (the crate's small models use 8, the
/// paper's runs the APLC's 16), the Lyot stop `lyot_stop` (entrance grid) and an `image_size`
/// image.
// Maintainer note: the crate's test models and benches were pinned with 8.
pub fn classical_lyot(
    pupil: AmplitudeMask,
    lyot_stop: Array2<f64>,
    fpm_diameter: f64,
    samples_per_lambda_d: f64,
    edge_supersampling: usize,
    image_size: usize,
) -> Result<SccCoronagraph> {
    let grid = *pupil.grid();
    let fpm = FocalPlaneMask::occulting_disk_supersampled(
        fpm_diameter,
        samples_per_lambda_d,
        edge_supersampling,
    )?;
    let stop = LyotStop::new(grid, lyot_stop)?;
    Ok(Aplc::new(
        pupil,
        Apodizer::clear(grid),
        fpm,
        stop,
        image_size,
    )?)
}

/// Supersampling of the grey reference hole's edge pixels.
const HOLE_SUPERSAMPLING: usize = 8;

/// One transformed row of the padded image array: its index and its sources.
#[derive(Debug, Clone, Copy)]
struct RowSource {
    row: usize,
    pupil_row: Option<usize>,
    hole_row: Option<usize>,
}

/// The SCC coronagraph (module docs).
pub struct SccModel {
    pub(crate) grid: Grid,
    pub(crate) wavelength: f64,
    pub(crate) coronagraph: SccCoronagraph,
    hole: ReferenceHole,
    pub(crate) hole_origin: (isize, isize),
    pub(crate) hole_side: usize,
    pub(crate) hole_stop: Array2<f64>,
    /// `hs x M`: `sqrt(dx du) exp(+2 pi i v_l y_r)`.
    pub(crate) hole_by: Array2<Complex64>,
    /// `M x hs`: `sqrt(dx du) exp(+2 pi i u_k x_c)`.
    pub(crate) hole_bx_t: Array2<Complex64>,
    pub(crate) n: usize,
    pub(crate) image_grid: Grid,
    pub(crate) offset: usize,
    rows: Vec<RowSource>,
    pub(crate) shift: Vec<Complex64>,
    fft: Arc<dyn Fft<f64>>,
    pub(crate) ifft: Arc<dyn Fft<f64>>,
    stop_radius_px: f64,
    hole_radius_px: f64,
    sideband: SidebandReport,
    mask: Vec<(usize, usize, f64)>,
}

/// Buffers of [`SccModel::lyot_windows`]; after a call `pupil` and `hole` hold the stopped
/// Lyot-plane fields of the two windows.
pub struct LyotScratch {
    pub(crate) kernel: LyotKernelScratch,
    hole_tmp: Array2<Complex64>,
    /// Stopped field on the pupil window (`P x P`).
    pub pupil: Array2<Complex64>,
    /// Stopped field on the hole window (`hs x hs`).
    pub hole: Array2<Complex64>,
}

impl SccModel {
    /// Builds the camera: `coronagraph` (its Lyot stop on the entrance grid; its image size
    /// `N` is the SCC image's, and the hole must fit the `N x N` pupil-plane extent) plus the
    /// reference `hole`. `sideband_radius_d` is the radius of the mask cut around the MTF side
    /// lobe (default: the lobe's radius, capped so that the mask stays clear of the central
    /// peak). Errors name the parameter: a hole overlapping the stop, a hole outside the
    /// sampled extent, a mask overlapping the central peak.
    pub fn new(
        coronagraph: SccCoronagraph,
        hole: ReferenceHole,
        wavelength: f64,
        sideband_radius_d: Option<f64>,
    ) -> Result<Self> {
        let grid = *coronagraph.pupil_grid();
        let p = grid.n();
        if coronagraph.lyot_grid() != &grid {
            return Err(Error::Geometry {
                context: "SCC model",
                reason: "the coronagraph's Lyot stop must live on the entrance grid (the model \
                         adds the hole)"
                    .into(),
            });
        }
        check(
            "wavelength",
            wavelength,
            wavelength.is_finite() && wavelength > 0.0,
            "> 0 m",
        )?;
        let n = coronagraph.image_size();
        if n < p || n > optics_core::grid::MAX_GRID_SIZE {
            return Err(ParamError::new(
                "image_size",
                n,
                format!("[{p}, {}] pixels", optics_core::grid::MAX_GRID_SIZE),
            )
            .into());
        }
        let lyot_stop = coronagraph.lyot_stop().transmission();
        let dx = grid.pixel_scale();
        let origin = grid.origin();
        // Stop extent from the sampled map (pixel centres with non-zero transmission).
        let mut stop_radius_px: f64 = 0.0;
        for ((r, c), v) in lyot_stop.indexed_iter() {
            if *v != 0.0 {
                stop_radius_px = stop_radius_px.max((r as f64 - origin).hypot(c as f64 - origin));
            }
        }
        if stop_radius_px == 0.0 {
            return Err(Error::Geometry {
                context: "SCC model",
                reason: "the Lyot stop is closed everywhere".into(),
            });
        }
        hole.check_clear_of_stop(stop_radius_px * dx, dx)?;
        // Hole window.
        let (hx, hy) = hole.centre();
        let (cx, cy) = (origin + hx / dx, origin + hy / dx);
        let rad = 0.5 * hole.diameter_d() / dx;
        let c0 = (cx - rad).floor() as isize - 1;
        let r0 = (cy - rad).floor() as isize - 1;
        let hs = ((2.0 * rad).ceil() as usize) + 4;
        let pi = p as isize;
        let overlaps = |a0: isize| a0 < pi && a0 + hs as isize > 0;
        if overlaps(c0) && overlaps(r0) {
            return Err(Error::Geometry {
                context: "reference hole",
                reason: format!(
                    "the hole at ({hx:.3}, {hy:.3}) D lies inside the entrance grid (+-{:.3} D); \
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
        // Back-propagation matrices onto the hole window.
        let fg = *coronagraph.focal_mask().grid();
        let m = fg.n();
        let scale = (dx * fg.pixel_scale()).sqrt();
        let hole_by = Array2::from_shape_fn((hs, m), |(r, l)| {
            let y = ((r0 + r as isize) as f64 - origin) * dx;
            Complex64::from_polar(scale, 2.0 * PI * fg.coord(l) * y)
        });
        let hole_bx_t = Array2::from_shape_fn((m, hs), |(k, c)| {
            let x = ((c0 + c as isize) as f64 - origin) * dx;
            Complex64::from_polar(scale, 2.0 * PI * fg.coord(k) * x)
        });
        // Rows of the padded array that hold data.
        let mut rows: Vec<RowSource> = Vec::new();
        let hole_rows = (offset as isize + r0) as usize..(offset as isize + r0) as usize + hs;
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
        let h = (n / 2) as f64;
        let shift = (0..n)
            .map(|i| Complex64::from_polar(1.0, 2.0 * PI * h * i as f64 / n as f64))
            .collect();
        let mut planner = FftPlanner::new();
        let fft = planner.plan_fft_forward(n);
        let ifft = planner.plan_fft_inverse(n);
        // Side lobe and its extraction mask.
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
        let image_grid = Grid::focal(n, 1.0 / (n as f64 * dx))?;
        Ok(Self {
            grid,
            wavelength,
            coronagraph,
            hole,
            hole_origin: (r0, c0),
            hole_side: hs,
            hole_stop,
            hole_by,
            hole_bx_t,
            n,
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

    /// Buffers for [`SccModel::lyot_windows`].
    pub fn make_scratch(&self) -> LyotScratch {
        let p = self.grid.n();
        let m = self.fpm_grid().n();
        LyotScratch {
            kernel: self
                .coronagraph
                .kernel()
                .make_kernel_scratch(self.wavelength)
                .expect("validated wavelength"),
            hole_tmp: Array2::zeros((self.hole_side, m)),
            pupil: Array2::zeros((p, p)),
            hole: Array2::zeros((self.hole_side, self.hole_side)),
        }
    }

    /// The stopped Lyot-plane fields of `entrance` (on the entrance grid, pupil amplitude
    /// included) on the pupil window and the hole window, into `s.pupil` and `s.hole`, through
    /// the coronagraph's Lyot kernel. Linear in `entrance`. `with_fpm = false` removes the
    /// focal-plane mask (no light reaches the hole then). Does not allocate.
    pub fn lyot_windows(
        &self,
        entrance: &Array2<Complex64>,
        with_fpm: bool,
        s: &mut LyotScratch,
    ) -> Result<()> {
        let p = self.grid.n();
        if entrance.dim() != (p, p) {
            return Err(Error::Geometry {
                context: "SCC entrance field",
                reason: format!("expected {p}x{p}, found {:?}", entrance.dim()),
            });
        }
        let kernel = self.coronagraph.kernel();
        kernel.propagate_mask(entrance.view(), self.wavelength, with_fpm, &mut s.kernel)?;
        kernel.lyot_field_into(
            &s.kernel,
            with_fpm,
            Some(self.lyot_stop()),
            s.pupil.view_mut(),
        )?;
        if !with_fpm {
            s.hole.fill(Complex64::default());
            return Ok(());
        }
        let one = Complex64::new(1.0, 0.0);
        let zero = Complex64::default();
        let focal = s.kernel.masked_focal().field();
        general_mat_mul(one, &self.hole_by, focal, zero, &mut s.hole_tmp);
        general_mat_mul(-one, &s.hole_tmp, &self.hole_bx_t, zero, &mut s.hole);
        Zip::from(&mut s.hole)
            .and(&self.hole_stop)
            .for_each(|h, &t| *h *= t);
        Ok(())
    }
}
