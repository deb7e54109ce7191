//! The vortex coronagraph (Mawet et al. 2005; Foo, Palacios & Swartzlander 2005): a focal-plane
//! phase ramp `exp(i l theta)` of even topological charge `l`, then a Lyot stop. For a clear
//! circular pupil the ideal vortex of even charge moves all of an on-axis star's light outside
//! the geometric pupil in the Lyot plane, so a stop equal to the pupil rejects it exactly; an
//! off-axis source passes, with a throughput that starts as `alpha^l` near the axis (the
//! vortex removes the pupil's modes up to radial order `l/2 - 1`: piston for `l = 2`, piston,
//! tip-tilt... for `l = 4`). The paper's conclusion lists "using different coronagraphs" as the
//! next step; this is the second one behind the same abstraction as the APLC ([`crate::Aplc`]).
//!
//! - [`VortexMask`]: entrance field -> Lyot-plane field before the stop, by the multi-scale
//!   Fourier method (a coarse FFT plus MFT refinements of the singularity; `mask` module docs);
//!   an [`Operator`] with its adjoint;
//! - [`Vortex`]: entrance pupil, vortex, Lyot stop and the image FFT; an [`Operator`] entrance
//!   field -> complex focal field, with its adjoint, and the `*_with_scratch` calls of
//!   [`crate::Aplc`] (no allocation).
//!
//! Conventions as the crate's: lengths in D, focal in lambda/D; contrast is normalised to
//! [`Vortex::reference_peak`], the peak of the image with the vortex removed (pupil and Lyot
//! stop in place).

mod mask;

pub(crate) use mask::AzimuthalMask;
pub use mask::{VortexMask, VortexMaskScratch, VortexSampling};

use crate::error::Result;
use crate::interface::Coronagraph;
use crate::kernel::OpResult;
use crate::lyot::LyotStop;
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::{AmplitudeMask, FftPropagator, FftScratch, Grid, Operator, Scratch, Wavefront};

impl Operator for VortexMask {
    fn grids(&self) -> (&Grid, &Grid) {
        (self.grid(), self.grid())
    }

    fn scratch_bytes(&self) -> usize {
        VortexMask::scratch_bytes(self)
    }

    fn make_scratch(&self) -> Scratch {
        Scratch::new(
            self.make_mask_scratch(1.0)
                .expect("a positive wavelength is valid"),
        )
    }

    fn forward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        let s = s.get_mut::<VortexMaskScratch>("VortexMask")?;
        Ok(self.apply_into(input, out, false, s)?)
    }

    fn backward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        let s = s.get_mut::<VortexMaskScratch>("VortexMask")?;
        Ok(self.apply_into(input, out, true, s)?)
    }
}

/// A vortex coronagraph: entrance pupil, vortex mask, Lyot stop (on the entrance grid), image.
pub struct Vortex {
    pupil: AmplitudeMask,
    mask: VortexMask,
    lyot_stop: LyotStop,
    fft: FftPropagator,
}

/// Reusable buffers of [`Vortex`]; the `*_with_scratch` calls do not allocate.
pub struct VortexScratch {
    mask: VortexMaskScratch,
    lyot: Wavefront,
    fft: FftScratch,
}

impl Vortex {
    /// The coronagraph of `charge` (2, 4 or 6) behind `pupil`, with `lyot_stop` on the pupil's
    /// grid and an `image_size` square image (at least the grid's side).
    pub fn new(
        pupil: AmplitudeMask,
        charge: u32,
        sampling: VortexSampling,
        lyot_stop: LyotStop,
        image_size: usize,
    ) -> Result<Self> {
        let grid = *pupil.grid();
        grid.check_same(lyot_stop.grid(), "Vortex Lyot stop")?;
        let mask = VortexMask::new(grid, charge, sampling)?;
        Self::from_mask(pupil, mask, lyot_stop, image_size)
    }

    /// What a vortex's (or an FQPM's) [`Operator::scratch_bytes`] is on the entrance `grid`
    /// with `sampling` and an `image_size` square image, from the geometry alone: the mask's
    /// ([`VortexMask::scratch_bytes_for`]), the Lyot field (`p^2` c64) and the image FFT's (its
    /// plan made, nothing else built). For memory estimates made before the coronagraph is;
    /// the same errors as [`Vortex::new`]'s for the grid, the sampling and the image size.
    pub fn scratch_bytes_for(
        grid: &Grid,
        sampling: &VortexSampling,
        image_size: usize,
    ) -> Result<usize> {
        let p = grid.n();
        let fft = FftPropagator::new(grid, image_size)?;
        Ok(VortexMask::scratch_bytes_for(grid, sampling)?
            + p * p * std::mem::size_of::<Complex64>()
            + fft.scratch_bytes())
    }

    /// The coronagraph of any multi-scale azimuthal `mask` on the pupil's grid (the FQPM's
    /// constructor, [`crate::Fqpm`], shares the vortex's machinery through it).
    pub(crate) fn from_mask(
        pupil: AmplitudeMask,
        mask: VortexMask,
        lyot_stop: LyotStop,
        image_size: usize,
    ) -> Result<Self> {
        let grid = *pupil.grid();
        grid.check_same(lyot_stop.grid(), "Vortex Lyot stop")?;
        grid.check_same(mask.grid(), "Vortex mask")?;
        let fft = FftPropagator::new(&grid, image_size)?;
        Ok(Self {
            pupil,
            mask,
            lyot_stop,
            fft,
        })
    }

    /// The entrance (and Lyot) grid.
    pub fn pupil_grid(&self) -> &Grid {
        self.pupil.grid()
    }

    /// The image grid (`N x N`, lambda/D, axis at `N / 2`).
    pub fn image_grid(&self) -> &Grid {
        self.fft.output_grid_ref()
    }

    /// The entrance pupil.
    pub fn pupil(&self) -> &AmplitudeMask {
        &self.pupil
    }

    /// The vortex mask (entrance -> Lyot plane before the stop).
    pub fn mask(&self) -> &VortexMask {
        &self.mask
    }

    /// The Lyot stop.
    pub fn lyot_stop(&self) -> &LyotStop {
        &self.lyot_stop
    }

    /// The image propagator (Lyot plane -> image).
    pub fn image_propagator(&self) -> &FftPropagator {
        &self.fft
    }

    /// The pupil, the vortex mask and the stop (the broadband coronagraph's parts).
    pub(crate) fn into_parts(self) -> (AmplitudeMask, VortexMask, LyotStop) {
        (self.pupil, self.mask, self.lyot_stop)
    }

    /// The unaberrated entrance field: the pupil amplitude at `wavelength` (m).
    pub fn entrance(&self, wavelength: f64) -> Result<Wavefront> {
        crate::aplc::pupil_field(&self.pupil, wavelength)
    }

    /// Buffers for the `*_with_scratch` calls.
    pub fn make_scratch(&self, wavelength: f64) -> Result<VortexScratch> {
        Ok(VortexScratch {
            mask: self.mask.make_mask_scratch(wavelength)?,
            lyot: Wavefront::zeros(*self.pupil.grid(), wavelength)?,
            fft: self.fft.make_scratch(),
        })
    }

    /// The Lyot-plane field before the stop into `s` (then times the stop when `stop`).
    fn lyot_core(&self, entrance: &Wavefront, s: &mut VortexScratch, stop: bool) -> Result<()> {
        self.mask
            .apply_into(entrance, &mut s.lyot, false, &mut s.mask)?;
        if stop {
            Zip::from(s.lyot.field_mut())
                .and(self.lyot_stop.transmission())
                .for_each(|e, &t| *e *= t);
        }
        Ok(())
    }

    /// The Lyot-plane field before the stop, for any entrance field, into `lyot` (re-targeted
    /// to the entrance grid, which is the Lyot grid). Does not allocate.
    pub fn lyot_field_with_scratch(
        &self,
        entrance: &Wavefront,
        lyot: &mut Wavefront,
        s: &mut VortexScratch,
    ) -> Result<()> {
        self.mask.apply_into(entrance, lyot, false, &mut s.mask)
    }

    /// The adjoint of [`Vortex::lyot_field_with_scratch`]: a Lyot-plane field (before the
    /// stop) back to the entrance grid, into `entrance`. Does not allocate.
    pub fn lyot_field_adjoint_with_scratch(
        &self,
        lyot: &Wavefront,
        entrance: &mut Wavefront,
        s: &mut VortexScratch,
    ) -> Result<()> {
        self.mask.apply_into(lyot, entrance, true, &mut s.mask)
    }

    /// The Lyot-plane field before the stop (allocating convenience).
    pub fn lyot_field(&self, entrance: &Wavefront) -> Result<Wavefront> {
        let mut s = self.make_scratch(entrance.wavelength())?;
        self.lyot_core(entrance, &mut s, false)?;
        Ok(s.lyot)
    }

    /// The coronagraphic image intensity into `out` (`N x N`). Does not allocate.
    pub fn image_with_scratch(
        &self,
        entrance: &Wavefront,
        out: &mut Array2<f64>,
        s: &mut VortexScratch,
    ) -> Result<()> {
        self.lyot_core(entrance, s, true)?;
        Ok(self.fft.intensity_with_scratch(&s.lyot, out, &mut s.fft)?)
    }

    /// The complex coronagraphic focal field into `out` (on [`Vortex::image_grid`]).
    pub fn focal_field_with_scratch(
        &self,
        entrance: &Wavefront,
        out: &mut Wavefront,
        s: &mut VortexScratch,
    ) -> Result<()> {
        self.lyot_core(entrance, s, true)?;
        out.retarget(*self.image_grid(), entrance.wavelength());
        Ok(self.fft.forward_with_scratch(&s.lyot, out, &mut s.fft)?)
    }

    /// The adjoint of [`Vortex::focal_field_with_scratch`]: an image-plane field back to the
    /// entrance grid, into `out`. Does not allocate.
    pub fn adjoint_with_scratch(
        &self,
        focal: &Wavefront,
        out: &mut Wavefront,
        s: &mut VortexScratch,
    ) -> Result<()> {
        let wl = focal.wavelength();
        s.lyot.retarget(*self.pupil.grid(), wl);
        self.fft
            .backward_with_scratch(focal, &mut s.lyot, &mut s.fft)?;
        Zip::from(s.lyot.field_mut())
            .and(self.lyot_stop.transmission())
            .for_each(|e, &t| *e *= t);
        self.mask.apply_into(&s.lyot, out, true, &mut s.mask)
    }

    /// The coronagraphic image (allocating convenience).
    pub fn image(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        let mut s = self.make_scratch(entrance.wavelength())?;
        let n = self.image_grid().n();
        let mut out = Array2::zeros((n, n));
        self.image_with_scratch(entrance, &mut out, &mut s)?;
        Ok(out)
    }

    /// The image with the vortex removed (pupil and Lyot stop in place).
    pub fn image_without_mask(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        self.pupil
            .grid()
            .check_same(entrance.grid(), "Vortex entrance field")?;
        let mut stopped = entrance.clone();
        Zip::from(stopped.field_mut())
            .and(self.lyot_stop.transmission())
            .for_each(|e, &t| *e *= t);
        Ok(self.fft.intensity(&stopped)?)
    }

    /// The contrast normalisation: the peak of the unaberrated star's image with the vortex
    /// removed (the off-axis PSF a planet far from the axis would give).
    pub fn reference_peak(&self, wavelength: f64) -> Result<f64> {
        let img = self.image_without_mask(&self.entrance(wavelength)?)?;
        Ok(img.iter().fold(0.0, |a: f64, v| a.max(*v)))
    }
}

/// The vortex coronagraph as an operator: entrance field -> complex focal field on the image
/// grid; the adjoint is [`Vortex::adjoint_with_scratch`].
impl Operator for Vortex {
    fn grids(&self) -> (&Grid, &Grid) {
        (self.pupil.grid(), self.image_grid())
    }

    fn scratch_bytes(&self) -> usize {
        let p = self.pupil.grid().n();
        self.mask.scratch_bytes()
            + p * p * std::mem::size_of::<Complex64>()
            + self.fft.scratch_bytes()
    }

    fn make_scratch(&self) -> Scratch {
        Scratch::new(Vortex::make_scratch(self, 1.0).expect("a positive wavelength is valid"))
    }

    fn forward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        let s = s.get_mut::<VortexScratch>("Vortex")?;
        Ok(self.focal_field_with_scratch(input, out, s)?)
    }

    fn backward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        self.image_grid()
            .check_same(input.grid(), "Vortex::backward input")?;
        out.retarget(*self.pupil.grid(), input.wavelength());
        let s = s.get_mut::<VortexScratch>("Vortex")?;
        Ok(self.adjoint_with_scratch(input, out, s)?)
    }
}

/// The vortex as a [`Coronagraph`] (kind `"vortex"`). Its Lyot grid is the entrance grid
/// ([`Vortex::pupil_grid`]), where the stop lives; the Lyot-plane access is the
/// [`VortexMask`] and its adjoint ([`Vortex::lyot_field_with_scratch`],
/// [`Vortex::lyot_field_adjoint_with_scratch`]).
impl Coronagraph for Vortex {
    fn kind(&self) -> &'static str {
        "vortex"
    }

    fn pupil(&self) -> &AmplitudeMask {
        &self.pupil
    }

    fn lyot_grid(&self) -> &Grid {
        self.pupil.grid()
    }

    fn lyot_stop(&self) -> Option<&LyotStop> {
        Some(&self.lyot_stop)
    }

    fn reference_peak(&self, wavelength: f64) -> Result<f64> {
        Vortex::reference_peak(self, wavelength)
    }

    fn image(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        Vortex::image(self, entrance)
    }

    fn image_without_mask(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        Vortex::image_without_mask(self, entrance)
    }

    fn lyot_field_into(
        &self,
        entrance: &Wavefront,
        lyot: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()> {
        let s = scratch.get_mut::<VortexScratch>("Vortex")?;
        self.lyot_field_with_scratch(entrance, lyot, s)
    }

    fn lyot_field_adjoint_into(
        &self,
        lyot: &Wavefront,
        entrance: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()> {
        let s = scratch.get_mut::<VortexScratch>("Vortex")?;
        self.lyot_field_adjoint_with_scratch(lyot, entrance, s)
    }
}
