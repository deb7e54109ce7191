//! The four-quadrant phase mask coronagraph (FQPM; Rouan et al. 2000, PASP 112, 1479): a
//! focal-plane mask `M(u, v) = sign(u) sign(v)`, +1 in quadrants 1 and 3 and -1 in 2 and 4 (a
//! pi phase shift between neighbouring quadrants), then a Lyot stop. For a clear circular pupil
//! the ideal FQPM sends all of an on-axis star's light outside the geometric pupil in the Lyot
//! plane (Rouan et al. 2000 numerically; Abe et al. 2003, A&A 400, 385, analytically), so a
//! stop equal to the pupil rejects it exactly; an off-axis source passes, except along the
//! quadrant boundaries, where half its light meets each sign.
//!
//! ## The multi-scale method, shared with the vortex
//! Like the vortex's `exp(i l theta)`, `M` depends on the azimuth only, so the Lyot-plane
//! field `F^H[M F[E]]` is computed by the vortex's multi-scale Fourier method ([`VortexMask`],
//! its module docs): a coarse FFT plus MFT levels on finer grids, split by a smooth radial
//! partition of unity, with [`VortexSampling`] for its parameters. Only the mask value at each
//! focal sample differs; the propagation, its adjoint and the scratch are the vortex's, and
//! [`Fqpm`] wraps a [`Vortex`] built on that mask.
//!
//! ## What limits the accuracy
//! The vortex is smooth everywhere but at one point, the axis, which the finest level resolves.
//! The FQPM's two phase steps run along the `u` and `v` axes out to the edge of the focal field,
//! through every level's annulus, so no level's integrand is smooth and the refinement near the
//! axis does not remove the step error further out. Each level's sum over its focal samples is
//! a quadrature of a product with a jump across the axes: the fine levels' samples sit half a
//! sample either side of each step (an even number of samples, none on the axes; the midpoint
//! rule on each side), and the coarse FFT has a row and a column of samples on the axes, where
//! `M = 0`, the mean of the two sides (the trapezoidal rule on each side). Either way the error
//! is second order in the level's sample spacing `delta` (Euler-Maclaurin: `~ delta^2 / 12`
//! times the derivative of the focal field across the step), not spectral as for the vortex.
//! It is largest on the coarse level (4 samples per lambda/D by default), where the steps meet
//! the focal field beyond the first window (`window_radius / 2` lambda/D). Raising
//! `coarse_sampling` divides it by the square of the factor. Measured against the exact
//! discrete answer (`coronagraph/tests/fqpm.rs`: over the periodic focal plane of the sampled
//! field, `sign(u) sign(v)` is the separable kernel `-4 / (pi^2 k l)`, `k`, `l` odd, of the
//! discrete Hilbert transform along each axis), the largest Lyot-field error on a 64-px clear
//! circular pupil is 5.4e-3, 1.35e-3 and 3.4e-4 of the pupil amplitude at 4, 8 and 16 samples
//! per lambda/D (1.3e-3 relative in L2 at the default); HCIPy 0.7.1's `FQPMCoronagraph`, whose
//! coarse level has 2 samples per lambda/D, is off by about 4e-3.
//!
//! For the on-axis rejection this is not the limit: behind a clear circular pupil the analytic
//! residual is 0, and what passes a stop equal to the pupil (1.5e-3 of the power at 128 px,
//! falling as the pixel; 2.0e-4 with a stop of the pixels inside 0.99 D) is the pixelated
//! pupil edge's, which the exact discrete field passes too, to 1%.
//!
//! Conventions as the crate's: lengths in D, focal in lambda/D; contrast is normalised to
//! [`Fqpm::reference_peak`], the peak of the image with the mask removed (pupil and Lyot stop in
//! place).

use crate::error::Result;
use crate::interface::Coronagraph;
use crate::kernel::OpResult;
use crate::lyot::LyotStop;
use crate::vortex::{AzimuthalMask, Vortex, VortexMask, VortexSampling, VortexScratch};
use ndarray::Array2;
use optics_core::{AmplitudeMask, FftPropagator, Grid, Operator, Scratch, Wavefront};

/// A four-quadrant phase mask coronagraph: entrance pupil, the FQPM, a Lyot stop on the
/// entrance grid, image.
pub struct Fqpm {
    /// The vortex machinery on the four-quadrant mask.
    multi_scale: Vortex,
}

/// Reusable buffers of [`Fqpm`]; the `*_with_scratch` calls do not allocate.
pub struct FqpmScratch(VortexScratch);

impl Fqpm {
    /// The coronagraph behind `pupil`, sampled as `sampling` says (module docs), with
    /// `lyot_stop` on the pupil's grid and an `image_size` square image (at least the grid's
    /// side).
    pub fn new(
        pupil: AmplitudeMask,
        sampling: VortexSampling,
        lyot_stop: LyotStop,
        image_size: usize,
    ) -> Result<Self> {
        let grid = *pupil.grid();
        grid.check_same(lyot_stop.grid(), "Fqpm Lyot stop")?;
        let mask = VortexMask::multi_scale(grid, AzimuthalMask::FourQuadrant, 0, sampling)?;
        Ok(Self {
            multi_scale: Vortex::from_mask(pupil, mask, lyot_stop, image_size)?,
        })
    }

    /// The entrance (and Lyot) grid.
    pub fn pupil_grid(&self) -> &Grid {
        self.multi_scale.pupil_grid()
    }

    /// The image grid (`N x N`, lambda/D, axis at `N / 2`).
    pub fn image_grid(&self) -> &Grid {
        self.multi_scale.image_grid()
    }

    /// The entrance pupil.
    pub fn pupil(&self) -> &AmplitudeMask {
        self.multi_scale.pupil()
    }

    /// The Lyot stop.
    pub fn lyot_stop(&self) -> &LyotStop {
        self.multi_scale.lyot_stop()
    }

    /// The sampling of the multi-scale method.
    pub fn sampling(&self) -> &VortexSampling {
        self.multi_scale.mask().sampling()
    }

    /// The side of each level's focal grid (level 0, the FFT, first).
    pub fn level_sides(&self) -> Vec<usize> {
        self.multi_scale.mask().level_sides()
    }

    /// The image propagator (Lyot plane -> image).
    pub fn image_propagator(&self) -> &FftPropagator {
        self.multi_scale.image_propagator()
    }

    /// The unaberrated entrance field: the pupil amplitude at `wavelength` (m).
    pub fn entrance(&self, wavelength: f64) -> Result<Wavefront> {
        self.multi_scale.entrance(wavelength)
    }

    /// Buffers for the `*_with_scratch` calls.
    pub fn make_scratch(&self, wavelength: f64) -> Result<FqpmScratch> {
        Ok(FqpmScratch(self.multi_scale.make_scratch(wavelength)?))
    }

    /// The Lyot-plane field before the stop, for any entrance field, into `lyot` (re-targeted
    /// to the entrance grid, which is the Lyot grid). Does not allocate.
    pub fn lyot_field_with_scratch(
        &self,
        entrance: &Wavefront,
        lyot: &mut Wavefront,
        s: &mut FqpmScratch,
    ) -> Result<()> {
        self.multi_scale
            .lyot_field_with_scratch(entrance, lyot, &mut s.0)
    }

    /// The adjoint of [`Fqpm::lyot_field_with_scratch`]. Does not allocate.
    pub fn lyot_field_adjoint_with_scratch(
        &self,
        lyot: &Wavefront,
        entrance: &mut Wavefront,
        s: &mut FqpmScratch,
    ) -> Result<()> {
        self.multi_scale
            .lyot_field_adjoint_with_scratch(lyot, entrance, &mut s.0)
    }

    /// The Lyot-plane field before the stop (allocating convenience).
    pub fn lyot_field(&self, entrance: &Wavefront) -> Result<Wavefront> {
        self.multi_scale.lyot_field(entrance)
    }

    /// The coronagraphic image intensity into `out` (`N x N`). Does not allocate.
    pub fn image_with_scratch(
        &self,
        entrance: &Wavefront,
        out: &mut Array2<f64>,
        s: &mut FqpmScratch,
    ) -> Result<()> {
        self.multi_scale.image_with_scratch(entrance, out, &mut s.0)
    }

    /// The complex coronagraphic focal field into `out` (on [`Fqpm::image_grid`]).
    pub fn focal_field_with_scratch(
        &self,
        entrance: &Wavefront,
        out: &mut Wavefront,
        s: &mut FqpmScratch,
    ) -> Result<()> {
        self.multi_scale
            .focal_field_with_scratch(entrance, out, &mut s.0)
    }

    /// The adjoint of [`Fqpm::focal_field_with_scratch`]: an image-plane field back to the
    /// entrance grid, into `out`. Does not allocate.
    pub fn adjoint_with_scratch(
        &self,
        focal: &Wavefront,
        out: &mut Wavefront,
        s: &mut FqpmScratch,
    ) -> Result<()> {
        self.multi_scale.adjoint_with_scratch(focal, out, &mut s.0)
    }

    /// The coronagraphic image (allocating convenience).
    pub fn image(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        self.multi_scale.image(entrance)
    }

    /// The image with the mask removed (pupil and Lyot stop in place).
    pub fn image_without_mask(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        self.multi_scale.image_without_mask(entrance)
    }

    /// The contrast normalisation: the peak of the unaberrated star's image with the mask
    /// removed (the off-axis PSF a planet far from the quadrant boundaries would give).
    pub fn reference_peak(&self, wavelength: f64) -> Result<f64> {
        self.multi_scale.reference_peak(wavelength)
    }
}

/// The FQPM as an operator: entrance field -> complex focal field on the image grid; the
/// adjoint is [`Fqpm::adjoint_with_scratch`].
impl Operator for Fqpm {
    fn grids(&self) -> (&Grid, &Grid) {
        self.multi_scale.grids()
    }

    fn scratch_bytes(&self) -> usize {
        Operator::scratch_bytes(&self.multi_scale)
    }

    fn make_scratch(&self) -> Scratch {
        Scratch::new(Fqpm::make_scratch(self, 1.0).expect("a positive wavelength is valid"))
    }

    fn forward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        let s = s.get_mut::<FqpmScratch>("Fqpm")?;
        Ok(self.focal_field_with_scratch(input, out, s)?)
    }

    fn backward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        self.image_grid()
            .check_same(input.grid(), "Fqpm::backward input")?;
        out.retarget(*self.pupil_grid(), input.wavelength());
        let s = s.get_mut::<FqpmScratch>("Fqpm")?;
        Ok(self.adjoint_with_scratch(input, out, s)?)
    }
}

/// The FQPM as a [`Coronagraph`] (kind `"fqpm"`). Its Lyot grid is the entrance grid
/// ([`Fqpm::pupil_grid`]), where the stop lives.
impl Coronagraph for Fqpm {
    fn kind(&self) -> &'static str {
        "fqpm"
    }

    fn pupil(&self) -> &AmplitudeMask {
        Fqpm::pupil(self)
    }

    fn lyot_grid(&self) -> &Grid {
        self.pupil_grid()
    }

    fn lyot_stop(&self) -> Option<&LyotStop> {
        Some(Fqpm::lyot_stop(self))
    }

    fn reference_peak(&self, wavelength: f64) -> Result<f64> {
        Fqpm::reference_peak(self, wavelength)
    }

    fn image(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        Fqpm::image(self, entrance)
    }

    fn image_without_mask(&self, entrance: &Wavefront) -> Result<Array2<f64>> {
        Fqpm::image_without_mask(self, entrance)
    }

    fn lyot_field_into(
        &self,
        entrance: &Wavefront,
        lyot: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()> {
        let s = scratch.get_mut::<FqpmScratch>("Fqpm")?;
        self.lyot_field_with_scratch(entrance, lyot, s)
    }

    fn lyot_field_adjoint_into(
        &self,
        lyot: &Wavefront,
        entrance: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()> {
        let s = scratch.get_mut::<FqpmScratch>("Fqpm")?;
        self.lyot_field_adjoint_with_scratch(lyot, entrance, s)
    }
}
