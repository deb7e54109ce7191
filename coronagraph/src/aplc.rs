//! The apodized pupil Lyot coronagraph by the semi-analytic method (Soummer et al. 2007):
//! since the occulting disk `b` is small, the field after it is `(1 - b) F`, and back in the
//! Lyot plane
//!
//! `E_Lyot = E_apodized - MFT^H[ b MFT[E_apodized] ]`,
//!
//! two small MFTs onto the mask's samples instead of two full-size FFTs. The final image through
//! the Lyot stop is one zero-padded [`FftPropagator`] at the image size (paper section 3: pupil
//! 253 px, image 1012 x 1012, 4 px per lambda/D).
//!
//! ## Planes and grids
//! - entrance grid: the pupil-plane grid of the entrance pupil and the apodizer (`P x P`);
//! - Lyot grid: same pixel scale, `L >= P` pixels, centred on the entrance grid (`L - P` even),
//!   so a stop may extend beyond the geometric pupil (the SCC reference hole); outside
//!   the entrance grid the Lyot field is the back-propagated masked part alone;
//! - image grid: `N x N`, `N >= L`, focal pixel `1 / (N dx)` lambda/D, axis at index `N / 2`.
//!
//! ## Fields
//! The *entrance field* passed to every method is the field on the entrance grid before the
//! apodizer, pupil amplitude included: `P` for a perfect star ([`Aplc::entrance`]), or
//! `P (1 + a) exp(i phi)` with aberrations. The apodizer multiplies it.
//!
//! ## Precision
//! The final image FFT (the pass over the big image array) can run in f32
//! ([`Aplc::with_precision`], [`Precision::F32`]); the apodizer, the mask MFTs and the Lyot
//! subtraction stay f64, since the Lyot field is a small difference of large ones. f64 is the
//! default. Measured at the paper's size without aberrations (`snwfc/tests/aplc_precision.rs`,
//! GPI pupil 253 px, 5.6 lambda/D mask, 1012 x 1012 image): the reference peak changes by
//! 1.9e-7 relative, the mean contrast in the 5-15 lambda/D annulus (1.0e-8) and in the 19-51
//! lambda/D dark hole (1.2e-10) by 1.4e-7 and 1.5e-7 relative, far below 1%. Per pixel, the
//! largest change in the dark hole is 0.34% relative (4.5e-15 in contrast; its faintest pixels
//! are 3e-17), and up to 3e-11 in contrast near the mask edge, where the image is brightest.
//! So f32 is good enough for annulus contrasts at 1e-8 and 1e-10 and for single pixels to 1%,
//! and is *not* good enough for per-pixel work tighter than about 0.5%, nor for differences of
//! two images smaller than about 1e-6 of the images themselves (finite-difference responses to
//! small pokes, interaction matrices, an SCC I- from nearly equal images): keep f64 there.
//!
//! Contrast is normalised to [`Aplc::reference_peak`]: the peak of the image of the unaberrated
//! star with the focal-plane mask removed (apodizer and Lyot stop in place), i.e. the off-axis
//! PSF a planet far from the mask would give.

use crate::apodizer::Apodizer;
use crate::error::{Error, Result};
use crate::fpm::FocalPlaneMask;
use crate::interface::Coronagraph;
use crate::kernel::{FocalMask, LyotKernel, LyotKernelScratch, OpResult};
use crate::lyot::LyotStop;
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::ParamError;
use optics_core::{
    AmplitudeMask, FftPropagator, FftScratch, Grid, Operator, Plane, Precision, Scratch, Wavefront,
};

/// An APLC: entrance pupil, apodizer, focal-plane mask (an occulting disk unless another
/// [`FocalMask`] is named), Lyot stop, image size.
pub struct Aplc<M: FocalMask = FocalPlaneMask> {
    pupil: AmplitudeMask,
    /// Apodizer, focal mask and the Babinet propagation onto the Lyot grid.
    kernel: LyotKernel<M>,
    lyot_stop: LyotStop,
    lyot_grid: Grid,
    image_size: usize,
    fft: FftPropagator,
    /// The image FFT in f32, when [`Aplc::with_precision`] asked for it.
    fft32: Option<FftPropagator<f32>>,
}

/// The image FFT's buffers, in the propagator's precision.
enum ImageScratch {
    F64(FftScratch<f64>),
    F32(FftScratch<f32>),
}

/// Reusable buffers of [`Aplc`]; the `*_with_scratch` calls do not allocate.
pub struct AplcScratch {
    kernel: LyotKernelScratch,
    lyot: Wavefront,
    stopped: Wavefront,
    fft: ImageScratch,
    /// The f64 image FFT's buffers for the adjoint (always f64).
    adjoint_fft: Option<FftScratch<f64>>,
}

impl<M: FocalMask> Aplc<M> {
    /// Builds the coronagraph. The apodizer lives on the pupil's grid; the Lyot stop's grid is
    /// the Lyot grid (see the module docs); `image_size` is the side of the final image (at
    /// least the Lyot grid's side). The mask must fit the image's field of view.
    pub fn new(
        pupil: AmplitudeMask,
        apodizer: Apodizer,
        fpm: M,
        lyot_stop: LyotStop,
        image_size: usize,
    ) -> Result<Self> {
        let grid = *pupil.grid();
        grid.check_same(apodizer.grid(), "Aplc apodizer")?;
        let lyot_grid = *lyot_stop.grid();
        check_lyot_grid(&grid, &lyot_grid)?;
        let fft = FftPropagator::new(&lyot_grid, image_size)?;
        let field = image_size as f64 * fft.output_grid_ref().pixel_scale();
        if fpm.diameter() > field {
            return Err(ParamError::new(
                "focal mask diameter",
                fpm.diameter(),
                format!("at most the image field of view, {field} lambda/D"),
            )
            .into());
        }
        let kernel = LyotKernel::new(grid, apodizer, fpm, lyot_grid)?;
        Ok(Self {
            pupil,
            kernel,
            lyot_stop,
            lyot_grid,
            image_size,
            fft,
            fft32: None,
        })
    }

    /// The same coronagraph with its image FFT in `precision` (the module docs say where f32
    /// is good enough). Scratch made before this call no longer fits; make a new one.
    pub fn with_precision(mut self, precision: Precision) -> Result<Self> {
        self.fft32 = match precision {
            Precision::F64 => None,
            Precision::F32 => Some(FftPropagator::<f32>::in_precision(
                &self.lyot_grid,
                self.image_size,
            )?),
        };
        Ok(self)
    }

    /// The precision of the image FFT.
    pub fn precision(&self) -> Precision {
        if self.fft32.is_some() {
            Precision::F32
        } else {
            Precision::F64
        }
    }

    /// Intensity of a Lyot-plane field (after the stop) in the image, in the chosen precision.
    fn image_intensity(
        &self,
        stopped: &Wavefront,
        out: &mut Array2<f64>,
        s: &mut ImageScratch,
    ) -> Result<()> {
        match (&self.fft32, s) {
            (None, ImageScratch::F64(s)) => self.fft.intensity_with_scratch(stopped, out, s)?,
            (Some(f), ImageScratch::F32(s)) => f.intensity_with_scratch(stopped, out, s)?,
            _ => return Err(scratch_mismatch()),
        }
        Ok(())
    }

    /// The same coronagraph with another Lyot stop (e.g. the SCC's stop with its reference
    /// hole); the stop may live on a larger Lyot grid. Rebuilds the propagators.
    pub fn with_lyot_stop(self, lyot_stop: LyotStop) -> Result<Self> {
        let precision = self.precision();
        let (apodizer, fpm) = self.kernel.into_parts();
        Self::new(self.pupil, apodizer, fpm, lyot_stop, self.image_size)?.with_precision(precision)
    }

    /// The entrance-pupil grid.
    pub fn pupil_grid(&self) -> &Grid {
        self.pupil.grid()
    }

    /// The Lyot-plane grid.
    pub fn lyot_grid(&self) -> &Grid {
        &self.lyot_grid
    }

    /// The image grid (`N x N`, lambda/D, axis at `N / 2`).
    pub fn image_grid(&self) -> &Grid {
        self.fft.output_grid_ref()
    }

    /// The entrance pupil.
    pub fn pupil(&self) -> &AmplitudeMask {
        &self.pupil
    }

    /// The apodizer.
    pub fn apodizer(&self) -> &Apodizer {
        self.kernel.apodizer()
    }

    /// The focal-plane mask.
    pub fn focal_mask(&self) -> &M {
        self.kernel.mask()
    }

    /// The Lyot kernel (entrance pupil -> Lyot plane before the stop), an [`Operator`].
    pub fn kernel(&self) -> &LyotKernel<M> {
        &self.kernel
    }

    /// The image side `N`.
    pub fn image_size(&self) -> usize {
        self.image_size
    }

    /// The Lyot stop.
    pub fn lyot_stop(&self) -> &LyotStop {
        &self.lyot_stop
    }

    /// The image propagator (Lyot grid -> image grid), e.g. to image another Lyot-plane field
    /// (always the f64 one, whatever [`Aplc::precision`] says).
    pub fn image_propagator(&self) -> &FftPropagator {
        &self.fft
    }

    /// The pupil, the Lyot kernel and the stop (the broadband coronagraph's parts).
    pub(crate) fn into_parts(self) -> (AmplitudeMask, LyotKernel<M>, LyotStop) {
        (self.pupil, self.kernel, self.lyot_stop)
    }

    /// The unaberrated entrance field: the pupil amplitude `P` at `wavelength` (m).
    pub fn entrance(&self, wavelength: f64) -> Result<Wavefront> {
        pupil_field(&self.pupil, wavelength)
    }

    /// Buffers for the `*_with_scratch` calls.
    pub fn make_scratch(&self, wavelength: f64) -> Result<AplcScratch> {
        Ok(AplcScratch {
            kernel: self.kernel.make_kernel_scratch(wavelength)?,
            lyot: Wavefront::zeros(self.lyot_grid, wavelength)?,
            stopped: Wavefront::zeros(self.lyot_grid, wavelength)?,
            fft: match &self.fft32 {
                None => ImageScratch::F64(self.fft.make_scratch()),
                Some(f) => ImageScratch::F32(f.make_scratch()),
            },
            adjoint_fft: self.fft32.as_ref().map(|_| self.fft.make_scratch()),
        })
    }

    fn check_entrance(&self, entrance: &Wavefront) -> Result<()> {
        Ok(self
            .pupil
            .grid()
            .check_same(entrance.grid(), "Aplc entrance field")?)
    }

    /// Writes the Lyot-plane field (before the stop) into `s.lyot`, through the one Lyot
    /// kernel.
    fn lyot_core(&self, entrance: &Wavefront, s: &mut AplcScratch, with_mask: bool) -> Result<()> {
        self.check_entrance(entrance)?;
        let wl = entrance.wavelength();
        retag(&mut s.lyot, wl)?;
        self.kernel
            .propagate_mask(entrance.field().view(), wl, with_mask, &mut s.kernel)?;
        self.kernel
            .lyot_field_into(&s.kernel, with_mask, None, s.lyot.field_mut())
    }

    /// The Lyot-plane field before the stop, for any entrance field, into `lyot` (which must be
    /// on [`Aplc::lyot_grid`]). Does not allocate.
    pub fn lyot_field_with_scratch(
        &self,
        entrance: &Wavefront,
        lyot: &mut Wavefront,
        s: &mut AplcScratch,
    ) -> Result<()> {
        self.lyot_grid.check_same(lyot.grid(), "Aplc Lyot field")?;
        self.lyot_core(entrance, s, true)?;
        lyot.field_mut().assign(s.lyot.field());
        retag(lyot, entrance.wavelength())
    }

    /// The Lyot-plane field before the stop (allocating convenience).
    pub fn lyot_field(&self, entrance: &Wavefront) -> Result<Wavefront> {
        let mut s = self.make_scratch(entrance.wavelength())?;
        self.lyot_core(entrance, &mut s, true)?;
        Ok(s.lyot)
    }

    fn apply_stop(&self, s: &mut AplcScratch) -> Result<()> {
        retag(&mut s.stopped, s.lyot.wavelength())?;
        Zip::from(s.stopped.field_mut())
            .and(s.lyot.field())
            .and(self.lyot_stop.transmission())
            .for_each(|o, &e, &t| *o = e * t);
        Ok(())
    }

    /// The coronagraphic image intensity into `out` (`N x N`). Does not allocate.
    pub fn image_with_scratch(
        &self,
        entrance: &Wavefront,
        out: &mut Array2<f64>,
        s: &mut AplcScratch,
    ) -> Result<()> {
        self.lyot_core(entrance, s, true)?;
        self.apply_stop(s)?;
        self.image_intensity(&s.stopped, out, &mut s.fft)
    }

    /// The complex coronagraphic focal field into `out` (on [`Aplc::image_grid`]).
    pub fn focal_field_with_scratch(
        &self,
        entrance: &Wavefront,
        out: &mut Wavefront,
        s: &mut AplcScratch,
    ) -> Result<()> {
        self.lyot_core(entrance, s, true)?;
        self.apply_stop(s)?;
        retag(out, entrance.wavelength())?;
        match (&self.fft32, &mut s.fft) {
            (None, ImageScratch::F64(fs)) => self.fft.forward_with_scratch(&s.stopped, out, fs)?,
            (Some(f), ImageScratch::F32(fs)) => f.forward_with_scratch(&s.stopped, out, fs)?,
            _ => return Err(scratch_mismatch()),
        }
        Ok(())
    }

    /// The coronagraphic image (allocating convenience).
    pub fn image(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        let mut s = self.make_scratch(entrance.wavelength())?;
        let mut out = Array2::zeros((self.image_size, self.image_size));
        self.image_with_scratch(entrance, &mut out, &mut s)?;
        Ok(out)
    }

    /// The image with the focal-plane mask removed (apodizer and Lyot stop in place).
    pub fn image_without_mask(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        let mut s = self.make_scratch(entrance.wavelength())?;
        self.lyot_core(entrance, &mut s, false)?;
        self.apply_stop(&mut s)?;
        let mut out = Array2::zeros((self.image_size, self.image_size));
        self.image_intensity(&s.stopped, &mut out, &mut s.fft)?;
        Ok(out)
    }

    /// The contrast normalisation: the peak of [`Aplc::image_without_mask`] for the
    /// unaberrated entrance field.
    pub fn reference_peak(&self, wavelength: f64) -> Result<f64> {
        let img = self.image_without_mask(&self.entrance(wavelength)?)?;
        Ok(img.iter().fold(0.0, |a: f64, v| a.max(*v)))
    }
}

impl<M: FocalMask> Aplc<M> {
    /// The adjoint of [`Aplc::focal_field_with_scratch`]: an image-plane field (on
    /// [`Aplc::image_grid`]) back to the entrance grid, into `out`. Always through the f64
    /// image FFT. Does not allocate.
    pub fn adjoint_with_scratch(
        &self,
        focal: &Wavefront,
        out: &mut Wavefront,
        s: &mut AplcScratch,
    ) -> Result<()> {
        self.check_entrance(out)?;
        let wl = focal.wavelength();
        retag(&mut s.stopped, wl)?;
        retag(out, wl)?;
        match (&mut s.adjoint_fft, &mut s.fft) {
            (Some(fs), _) | (None, ImageScratch::F64(fs)) => {
                self.fft.backward_with_scratch(focal, &mut s.stopped, fs)?
            }
            _ => return Err(scratch_mismatch()),
        }
        Zip::from(s.stopped.field_mut())
            .and(self.lyot_stop.transmission())
            .for_each(|e, &t| *e *= t);
        self.kernel.adjoint_into(
            s.stopped.field().view(),
            wl,
            None,
            out.field_mut(),
            &mut s.kernel,
        )
    }
}

/// The APLC as an operator: entrance field (entrance grid, before the apodizer) -> the complex
/// focal field on the image grid; the adjoint is [`Aplc::adjoint_with_scratch`].
impl<M: FocalMask> Operator for Aplc<M> {
    fn grids(&self) -> (&Grid, &Grid) {
        (self.pupil.grid(), self.image_grid())
    }

    fn scratch_bytes(&self) -> usize {
        let l = self.lyot_grid.n();
        self.kernel.scratch_bytes()
            + 2 * l * l * std::mem::size_of::<Complex64>()
            + self.fft.scratch_bytes()
    }

    fn make_scratch(&self) -> Scratch {
        Scratch::new(Aplc::make_scratch(self, 1.0).expect("a positive wavelength is valid"))
    }

    fn forward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        out.retarget(*self.image_grid(), input.wavelength());
        let s = s.get_mut::<AplcScratch>("Aplc")?;
        Ok(self.focal_field_with_scratch(input, out, s)?)
    }

    fn backward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        self.image_grid()
            .check_same(input.grid(), "Aplc::backward input")?;
        out.retarget(*self.pupil.grid(), input.wavelength());
        let s = s.get_mut::<AplcScratch>("Aplc")?;
        Ok(self.adjoint_with_scratch(input, out, s)?)
    }
}

/// The APLC as a [`Coronagraph`]: kind `"lyot"` when the apodizer is clear (every sample
/// exactly 1, [`Apodizer::clear`]: a classical Lyot coronagraph, as crate `scc`'s
/// `classical_lyot` builds), `"aplc"` otherwise. Its Lyot grid is [`Aplc::lyot_grid`], the stop's
/// grid (centred, the entrance pixel scale, possibly larger than the entrance grid: the SCC
/// hole). Every method delegates to the inherent one of the same name (same numbers).
impl<M: FocalMask> Coronagraph for Aplc<M> {
    fn kind(&self) -> &'static str {
        if self.apodizer().transmission().iter().all(|&a| a == 1.0) {
            "lyot"
        } else {
            "aplc"
        }
    }

    fn pupil(&self) -> &AmplitudeMask {
        &self.pupil
    }

    fn lyot_grid(&self) -> &Grid {
        &self.lyot_grid
    }

    fn lyot_stop(&self) -> Option<&LyotStop> {
        Some(&self.lyot_stop)
    }

    fn reference_peak(&self, wavelength: f64) -> Result<f64> {
        Aplc::reference_peak(self, wavelength)
    }

    fn image(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        Aplc::image(self, entrance)
    }

    fn image_without_mask(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        Aplc::image_without_mask(self, entrance)
    }

    fn lyot_field_into(
        &self,
        entrance: &Wavefront,
        lyot: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()> {
        lyot.retarget(self.lyot_grid, entrance.wavelength());
        let s = scratch.get_mut::<AplcScratch>("Aplc")?;
        self.lyot_field_with_scratch(entrance, lyot, s)
    }

    fn lyot_field_adjoint_into(
        &self,
        lyot: &Wavefront,
        entrance: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()> {
        self.lyot_grid
            .check_same(lyot.grid(), "Aplc Lyot field adjoint input")?;
        entrance.retarget(*self.pupil.grid(), lyot.wavelength());
        let s = scratch.get_mut::<AplcScratch>("Aplc")?;
        let wl = lyot.wavelength();
        self.kernel.adjoint_into(
            lyot.field().view(),
            wl,
            None,
            entrance.field_mut(),
            &mut s.kernel,
        )
    }
}

fn scratch_mismatch() -> Error {
    Error::Geometry {
        context: "AplcScratch",
        reason: "made for another image precision: make it again after Aplc::with_precision".into(),
    }
}

/// Re-labels a buffer's wavelength without touching its samples (grids already match).
fn retag(wf: &mut Wavefront, wavelength: f64) -> Result<()> {
    optics_core::error::check_positive("wavelength", wavelength)?;
    let grid = *wf.grid();
    wf.retarget(grid, wavelength);
    Ok(())
}

/// The unaberrated entrance field of a pupil: its amplitude at `wavelength` (m).
pub(crate) fn pupil_field(pupil: &AmplitudeMask, wavelength: f64) -> Result<Wavefront> {
    Ok(Wavefront::from_field(
        pupil.transmission().mapv(|t| Complex64::new(t, 0.0)),
        *pupil.grid(),
        wavelength,
    )?)
}

/// A Lyot grid for an entrance grid: same pixel scale, `lyot_pixels` (>= the entrance side,
/// same parity) pixels, centred on it.
pub fn lyot_grid_for(pupil: &Grid, lyot_pixels: usize) -> Result<Grid> {
    let g = Grid::pupil(lyot_pixels, pupil.pixel_scale())?;
    check_lyot_grid(pupil, &g)?;
    Ok(g)
}

pub(crate) fn check_lyot_grid(pupil: &Grid, lyot: &Grid) -> Result<()> {
    let ok = lyot.plane() == Plane::Pupil
        && pupil.plane() == Plane::Pupil
        && lyot.n() >= pupil.n()
        && (lyot.n() - pupil.n()) % 2 == 0
        && (lyot.pixel_scale() - pupil.pixel_scale()).abs() <= 1e-12 * pupil.pixel_scale()
        && (lyot.origin() - (lyot.n() as f64 - 1.0) / 2.0).abs() < 1e-9
        && (pupil.origin() - (pupil.n() as f64 - 1.0) / 2.0).abs() < 1e-9;
    if ok {
        Ok(())
    } else {
        Err(Error::Geometry {
            context: "Lyot grid",
            reason: format!(
                "must be a centred pupil grid with the entrance pixel scale and at least as many \
                 pixels, of the same parity (entrance {} px of {} D, Lyot {} px of {} D)",
                pupil.n(),
                pupil.pixel_scale(),
                lyot.n(),
                lyot.pixel_scale()
            ),
        })
    }
}
