//! The coronagraph with the SCC Lyot stop, as a linear map from the entrance field to two
//! small Lyot-plane windows, and the SCC image (paper section 3).
//!
//! Only two parts of the Lyot plane pass the SCC stop: the stop's opening inside the pupil
//! window and the reference hole, outside the geometric pupil. So an [`SccModel`] keeps the
//! field on these two windows only ([`SccModel::lyot_windows`]): the hole's window is about
//! 16 x 16 pixels. Two paths compute them.
//!
//! **Babinet path** ([`SccModel::new`], the APLC): the coronagraph is a (apodized) Lyot
//! coronagraph computed semi-analytically (Soummer et al. 2007): with `a` the apodizer and `b`
//! the blocked fraction of the focal-plane mask,
//!
//! `E_Lyot = a E - MFT^H[ b MFT[a E] ]`.
//!
//! The pupil window is the entrance grid (`P x P`), through the coronagraph's one Lyot kernel
//! ([`coronagraph::LyotKernel`]); on the hole window the field is the back-propagated light of
//! the mask alone, `-MFT^H[b MFT[a E]]`, by the model's own MFT matrices; the light outside
//! both is never computed. A clear apodizer and an occulting disk give a classical Lyot
//! coronagraph ([`classical_lyot`], used by the fast tests on a clear pupil), the numerically
//! designed apodizer the paper's APLC.
//!
//! **General path** ([`SccModel::with_coronagraph`], any [`coronagraph::Coronagraph`]: vortex,
//! FQPM, perfect, an APLC too): the coronagraph's full Lyot-plane field on its Lyot grid, cut
//! to the pupil window (the smallest centred square holding its Lyot stop) and the hole window
//! (`general` module).
//!
//! The image is `|A|^2` with `A` the zero-padded FFT of both windows on an `N x N` grid (the
//! same pixel scale, so `N / P` pixels per lambda/D, axis at `N / 2`), normalised like
//! optics-core's unitary propagator: `A = (1/N) sum_n E_n exp(2 pi i h n / N) exp(-2 pi i k n / N)`
//! with `h = N / 2`. Only the rows that hold the windows are transformed in the first pass.
//! The camera is an [`optics_core::Operator`] (entrance field -> image-plane field, hole open)
//! with its adjoint ([`crate::operator`]), on either path.

use crate::error::{Error, Result};
use crate::geometry::{ReferenceHole, SidebandReport};
use coronagraph::{Aplc, Apodizer, FocalPlaneMask, LyotKernelScratch, LyotStop};
use ndarray::linalg::general_mat_mul;
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::error::{check, ParamError};
use optics_core::{AmplitudeMask, Grid};
use rustfft::Fft;
use std::f64::consts::PI;
use std::sync::Arc;

mod accessors;
mod frame;
mod general;
mod image;

use frame::{Frame, HoleWindow};
pub use general::{lyot_side_for_hole, pad_to_side, padded_for_hole};
pub(crate) use general::{General, GeneralScratch};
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

/// The SCC camera (module docs).
pub struct SccModel {
    pub(crate) grid: Grid,
    /// The pupil window (`P x P`, centred on the entrance grid; the entrance grid itself on
    /// the Babinet path).
    pub(crate) window: Grid,
    pub(crate) wavelength: f64,
    pub(crate) path: LyotPath,
    hole: ReferenceHole,
    pub(crate) hole_origin: (isize, isize),
    pub(crate) hole_side: usize,
    pub(crate) hole_stop: Array2<f64>,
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

/// How the Lyot-plane windows are computed (module docs).
// One per model, held in place: the Babinet variant's inline size is paid once.
#[allow(clippy::large_enum_variant)]
pub(crate) enum LyotPath {
    /// The APLC's Lyot kernel on the pupil window, the hole's own MFTs on the hole window.
    Babinet(Babinet),
    /// Any coronagraph's full Lyot-plane field, cut to the two windows.
    General(General),
}

/// The Babinet path: the APLC and the back-propagation of its masked focal field onto the
/// hole window.
pub(crate) struct Babinet {
    pub(crate) coronagraph: SccCoronagraph,
    /// `hs x M`: `sqrt(dx du) exp(+2 pi i v_l y_r)`.
    pub(crate) hole_by: Array2<Complex64>,
    /// `M x hs`: `sqrt(dx du) exp(+2 pi i u_k x_c)`.
    pub(crate) hole_bx_t: Array2<Complex64>,
}

/// Buffers of [`SccModel::lyot_windows`]; after a call `pupil` and `hole` hold the stopped
/// Lyot-plane fields of the two windows.
pub struct LyotScratch {
    pub(crate) path: PathScratch,
    /// Stopped field on the pupil window (`P x P`).
    pub pupil: Array2<Complex64>,
    /// Stopped field on the hole window (`hs x hs`).
    pub hole: Array2<Complex64>,
}

/// The path's own buffers in a [`LyotScratch`].
// One per scratch, made once and reused: the Babinet variant's inline size is paid once.
#[allow(clippy::large_enum_variant)]
pub(crate) enum PathScratch {
    /// The Lyot kernel's buffers and the hole's intermediate product (`hs x M`).
    Babinet {
        kernel: LyotKernelScratch,
        hole_tmp: Array2<Complex64>,
    },
    /// The coronagraph's scratch and its entrance and Lyot-plane fields.
    General(GeneralScratch),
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
        if coronagraph.lyot_grid() != &grid {
            return Err(Error::Geometry {
                context: "SCC model",
                reason: "the coronagraph's Lyot stop must live on the entrance grid (the model \
                         adds the hole); for a larger Lyot grid use SccModel::with_coronagraph"
                    .into(),
            });
        }
        check_wavelength(wavelength)?;
        let n = coronagraph.image_size();
        check_image_size(n, grid.n())?;
        let stop = coronagraph.lyot_stop().transmission();
        let frame = Frame::new(&grid, stop, n, &hole, sideband_radius_d, "entrance grid")?;
        // Back-propagation matrices onto the hole window.
        let (r0, c0) = frame.hole_origin;
        let hs = frame.hole_side;
        let (dx, origin) = (grid.pixel_scale(), grid.origin());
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
        let path = LyotPath::Babinet(Babinet {
            coronagraph,
            hole_by,
            hole_bx_t,
        });
        Ok(Self::assemble(grid, grid, wavelength, path, hole, n, frame))
    }

    /// The model of its parts.
    fn assemble(
        grid: Grid,
        window: Grid,
        wavelength: f64,
        path: LyotPath,
        hole: ReferenceHole,
        n: usize,
        frame: Frame,
    ) -> Self {
        Self {
            grid,
            window,
            wavelength,
            path,
            hole,
            hole_origin: frame.hole_origin,
            hole_side: frame.hole_side,
            hole_stop: frame.hole_stop,
            n,
            image_grid: frame.image_grid,
            offset: frame.offset,
            rows: frame.rows,
            shift: frame.shift,
            fft: frame.fft,
            ifft: frame.ifft,
            stop_radius_px: frame.stop_radius_px,
            hole_radius_px: frame.hole_radius_px,
            sideband: frame.sideband,
            mask: frame.mask,
        }
    }

    /// Buffers for [`SccModel::lyot_windows`].
    pub fn make_scratch(&self) -> LyotScratch {
        let p = self.window.n();
        let path = match &self.path {
            LyotPath::Babinet(b) => PathScratch::Babinet {
                kernel: b
                    .coronagraph
                    .kernel()
                    .make_kernel_scratch(self.wavelength)
                    .expect("validated wavelength"),
                hole_tmp: Array2::zeros((self.hole_side, b.coronagraph.focal_mask().grid().n())),
            },
            LyotPath::General(g) => PathScratch::General(g.make_scratch()),
        };
        LyotScratch {
            path,
            pupil: Array2::zeros((p, p)),
            hole: Array2::zeros((self.hole_side, self.hole_side)),
        }
    }

    /// The stopped Lyot-plane fields of `entrance` (on the entrance grid, pupil amplitude
    /// included) on the pupil window and the hole window, into `s.pupil` and `s.hole`, through
    /// the coronagraph's Lyot kernel (Babinet path) or its full Lyot-plane field (general
    /// path). Linear in `entrance`. `with_fpm = false` removes the focal-plane mask (no light
    /// reaches the hole then; on the general path the mask-removed Lyot field is the entrance
    /// field itself, [`SccModel::with_coronagraph`]). Does not allocate.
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
        let windows = (&mut s.pupil, &mut s.hole);
        match (&self.path, &mut s.path) {
            (LyotPath::Babinet(b), PathScratch::Babinet { kernel, hole_tmp }) => {
                b.lyot_windows(self, entrance, with_fpm, (kernel, hole_tmp), windows)
            }
            (LyotPath::General(g), PathScratch::General(gs)) => {
                g.lyot_windows(self, entrance, with_fpm, gs, windows)
            }
            _ => Err(scratch_mismatch()),
        }
    }
}

impl Babinet {
    /// [`SccModel::lyot_windows`] on the Babinet path: the Lyot kernel on the pupil window,
    /// `-(by F bx) t_h` on the hole window (`F` the masked focal field).
    fn lyot_windows(
        &self,
        model: &SccModel,
        entrance: &Array2<Complex64>,
        with_fpm: bool,
        (ks, hole_tmp): (&mut LyotKernelScratch, &mut Array2<Complex64>),
        (pupil, hole): (&mut Array2<Complex64>, &mut Array2<Complex64>),
    ) -> Result<()> {
        let kernel = self.coronagraph.kernel();
        kernel.propagate_mask(entrance.view(), model.wavelength, with_fpm, ks)?;
        kernel.lyot_field_into(ks, with_fpm, Some(model.lyot_stop()), pupil.view_mut())?;
        if !with_fpm {
            hole.fill(Complex64::default());
            return Ok(());
        }
        let one = Complex64::new(1.0, 0.0);
        let zero = Complex64::default();
        let focal = ks.masked_focal().field();
        general_mat_mul(one, &self.hole_by, focal, zero, hole_tmp);
        general_mat_mul(-one, hole_tmp, &self.hole_bx_t, zero, hole);
        Zip::from(hole)
            .and(&model.hole_stop)
            .for_each(|h, &t| *h *= t);
        Ok(())
    }
}

/// A scratch made by a model of the other path.
pub(crate) fn scratch_mismatch() -> Error {
    Error::Geometry {
        context: "SCC LyotScratch",
        reason: "made for another model: make it with this model".into(),
    }
}

/// The wavelength check of the constructors.
fn check_wavelength(wavelength: f64) -> Result<()> {
    check(
        "wavelength",
        wavelength,
        wavelength.is_finite() && wavelength > 0.0,
        "> 0 m",
    )?;
    Ok(())
}

/// The image side `n` of a model whose pupil window has `p` pixels.
fn check_image_size(n: usize, p: usize) -> Result<()> {
    if n < p || n > optics_core::grid::MAX_GRID_SIZE {
        return Err(ParamError::new(
            "image_size",
            n,
            format!("[{p}, {}] pixels", optics_core::grid::MAX_GRID_SIZE),
        )
        .into());
    }
    Ok(())
}
