//! Broadband coronagraphs: the APLC ([`crate::Aplc`]) and the vortex ([`crate::Vortex`]) over a
//! [`Bandpass`], one operator per wavelength made once (the paper's conclusion: "performance
//! in polychromatic light").
//!
//! What changes with the wavelength `lambda` (`lambda_ref` = the band's centre):
//! - the **occulting disk** has a fixed angular size: `d` `lambda_ref/D` is `d lambda_ref /
//!   lambda` `lambda/D` at `lambda`, smaller at the red end ([`FocalPlaneMask::scaled`], the
//!   same samples at the same angles), so each wavelength has its own Lyot kernel (its MFTs
//!   planned once);
//! - the **image** lands on one focal grid fixed in angle (`lambda_ref/D`): optics-core's
//!   [`Polychromatic`] convention, a [`optics_core::FraunhoferPropagator`] per wavelength from
//!   the Lyot grid (the zero-padded FFT at `lambda_ref`, the MFT elsewhere), each
//!   wavelength's image its energy per fixed detector pixel;
//! - **OPD aberrations** scale their phase as `1 / lambda`: the caller's entrance field at each
//!   wavelength carries them ([`BroadbandCoronagraph::intensity`] takes a closure, as
//!   [`Polychromatic::intensity`] does; [`optics_core::OpdElement`]).
//!
//! What does not: the apodizer and the Lyot stop are pupil-plane amplitudes (achromatic), and
//! the **ideal vortex** `exp(i l theta)` depends on the azimuth alone, so it is achromatic and
//! scale-free: the same [`VortexMask`] (its multi-scale windows are a numerical partition of
//! the focal plane in `lambda/D`, not a physical size) serves every wavelength, and a clear
//! circular pupil is rejected at every wavelength of the band (tested at 20 %).
//!
//! The broadband image is `I = sum_k w_k I_k` ([`Polychromatic::weighted_sum`]) and its
//! contrast normalisation is the peak of the same sum with the focal mask removed
//! ([`BroadbandCoronagraph::reference_peak`]). At one sample equal to `lambda_ref` everything
//! is the monochromatic operator (f64: the broadband operator ignores [`crate::Aplc`]'s f32
//! image precision).

use crate::aplc::Aplc;
use crate::error::{Error, Result};
use crate::fpm::FocalPlaneMask;
use crate::kernel::{LyotKernel, LyotKernelScratch, OpResult};
use crate::lyot::LyotStop;
use crate::vortex::{Vortex, VortexMask, VortexMaskScratch};
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::{
    AmplitudeMask, Bandpass, BroadbandImage, FraunhoferPropagator, Grid, Operator, Polychromatic,
    Scratch, Wavefront,
};

/// The focal-plane optics: entrance pupil -> Lyot plane before the stop.
enum LyotOptics {
    /// One Lyot kernel per wavelength (the disk scaled as `lambda_ref / lambda`).
    Aplc(Vec<LyotKernel<FocalPlaneMask>>),
    /// The one scale-free vortex.
    Vortex(Box<VortexMask>),
}

/// A coronagraph over a band: per wavelength, entrance field -> complex focal field on one
/// focal grid fixed in angle (module docs).
pub struct BroadbandCoronagraph {
    pupil: AmplitudeMask,
    lyot_stop: LyotStop,
    optics: LyotOptics,
    images: Polychromatic,
}

/// One wavelength of a [`BroadbandCoronagraph`] as an [`Operator`] (entrance grid -> the fixed
/// focal grid), with its adjoint.
pub struct Channel<'a> {
    coronagraph: &'a BroadbandCoronagraph,
    index: usize,
}

/// The Lyot-optics buffers of one wavelength.
enum OpticsScratch {
    Aplc(Box<LyotKernelScratch>),
    Vortex(Box<VortexMaskScratch>),
}

/// Buffers of a [`Channel`]; its operator calls do not allocate.
pub struct ChannelScratch {
    optics: OpticsScratch,
    lyot: Wavefront,
    image: Scratch,
}

impl BroadbandCoronagraph {
    /// The APLC `aplc` (designed at `lambda_ref`) over `bandpass`, centred on `lambda_ref`:
    /// its pupil, apodizer and Lyot stop, its occulting disk fixed in angle, its image grid
    /// taken in `lambda_ref/D`.
    pub fn aplc(aplc: Aplc, bandpass: Bandpass) -> Result<Self> {
        let focal = *aplc.image_grid();
        let lyot_grid = *aplc.lyot_grid();
        let (pupil, kernel, lyot_stop) = aplc.into_parts();
        let entrance = *kernel.entrance_grid();
        let (apodizer, fpm) = kernel.into_parts();
        let centre = bandpass.centre();
        let images = Polychromatic::new(&lyot_grid, &focal, bandpass)?;
        // The disk is scaled at the wavelengths the images are propagated at (the nearest ones
        // the fixed focal grid makes exactly, `Polychromatic::wavelengths`), so each channel is
        // one wavelength throughout.
        let kernels = images
            .wavelengths()
            .iter()
            .map(|&l| {
                let mask = fpm.scaled(centre / l)?;
                LyotKernel::new(entrance, apodizer.clone(), mask, lyot_grid)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            pupil,
            lyot_stop,
            optics: LyotOptics::Aplc(kernels),
            images,
        })
    }

    /// The vortex `vortex` over `bandpass`: the same (achromatic) vortex at every wavelength,
    /// its image grid taken in `lambda_ref/D`.
    pub fn vortex(vortex: Vortex, bandpass: Bandpass) -> Result<Self> {
        let focal = *vortex.image_grid();
        let grid = *vortex.pupil_grid();
        let (pupil, mask, lyot_stop) = vortex.into_parts();
        let images = Polychromatic::new(&grid, &focal, bandpass)?;
        Ok(Self {
            pupil,
            lyot_stop,
            optics: LyotOptics::Vortex(Box::new(mask)),
            images,
        })
    }

    /// The band.
    pub fn bandpass(&self) -> &Bandpass {
        self.images.bandpass()
    }

    /// The number of wavelengths.
    pub fn len(&self) -> usize {
        self.bandpass().len()
    }

    /// True for an empty band (never: a [`Bandpass`] has at least one sample).
    pub fn is_empty(&self) -> bool {
        self.bandpass().is_empty()
    }

    /// The entrance-pupil grid.
    pub fn pupil_grid(&self) -> &Grid {
        self.pupil.grid()
    }

    /// The Lyot-plane grid (the stop's).
    pub fn lyot_grid(&self) -> &Grid {
        self.lyot_stop.grid()
    }

    /// The image grid, fixed in angle (`lambda_ref/D`, with its reference wavelength).
    pub fn focal_grid(&self) -> &Grid {
        self.images.focal_grid()
    }

    /// The entrance pupil.
    pub fn pupil(&self) -> &AmplitudeMask {
        &self.pupil
    }

    /// The Lyot stop.
    pub fn lyot_stop(&self) -> &LyotStop {
        &self.lyot_stop
    }

    /// The image propagators, one per wavelength (Lyot grid -> fixed focal grid).
    pub fn image_propagators(&self) -> &[FraunhoferPropagator] {
        self.images.propagators()
    }

    /// The APLC's occulting disk at wavelength `k`, in `lambda_k/D` (`None` for the vortex).
    pub fn focal_mask(&self, k: usize) -> Option<&FocalPlaneMask> {
        match &self.optics {
            LyotOptics::Aplc(kernels) => kernels.get(k).map(|kernel| kernel.mask()),
            LyotOptics::Vortex(_) => None,
        }
    }

    /// The vortex mask (`None` for the APLC).
    pub fn vortex_mask(&self) -> Option<&VortexMask> {
        match &self.optics {
            LyotOptics::Vortex(m) => Some(m),
            LyotOptics::Aplc(_) => None,
        }
    }

    /// Wavelength `k` (metres) as propagated: the band's sample moved to the nearest one the
    /// fixed focal grid makes exactly ([`Polychromatic::wavelengths`]; at most `1/(2M)`
    /// relative, the centre never).
    pub fn wavelength(&self, k: usize) -> Result<f64> {
        self.images
            .propagators()
            .get(k)
            .map(FraunhoferPropagator::wavelength)
            .ok_or_else(|| Error::Geometry {
                context: "broadband wavelength index",
                reason: format!("{k} is not below the band's {} samples", self.len()),
            })
    }

    /// Wavelength `k` as an operator (entrance field at that wavelength -> focal field).
    pub fn channel(&self, k: usize) -> Result<Channel<'_>> {
        self.wavelength(k)?;
        Ok(Channel {
            coronagraph: self,
            index: k,
        })
    }

    /// The unaberrated entrance field at wavelength `k`: the pupil amplitude.
    pub fn entrance(&self, k: usize) -> Result<Wavefront> {
        crate::aplc::pupil_field(&self.pupil, self.wavelength(k)?)
    }

    /// The coronagraphic intensity of `entrance` (at wavelength `k`) on the fixed focal grid.
    pub fn image(&self, k: usize, entrance: &Wavefront) -> Result<Array2<f64>> {
        self.channel(k)?.intensity(entrance, true)
    }

    /// The intensity of `entrance` with the focal mask removed (pupil, apodizer, stop).
    pub fn image_without_mask(&self, k: usize, entrance: &Wavefront) -> Result<Array2<f64>> {
        self.channel(k)?.intensity(entrance, false)
    }

    /// The broadband coronagraphic image of the entrance fields `entrance(k, lambda_k)` (each
    /// on the entrance grid at `lambda_k`), with every monochromatic image.
    pub fn intensity(
        &self,
        entrance: impl FnMut(usize, f64) -> Result<Wavefront>,
    ) -> Result<BroadbandImage> {
        self.cube(entrance, true)
    }

    /// [`BroadbandCoronagraph::intensity`] with the focal mask removed.
    pub fn intensity_without_mask(
        &self,
        entrance: impl FnMut(usize, f64) -> Result<Wavefront>,
    ) -> Result<BroadbandImage> {
        self.cube(entrance, false)
    }

    fn cube(
        &self,
        mut entrance: impl FnMut(usize, f64) -> Result<Wavefront>,
        with_mask: bool,
    ) -> Result<BroadbandImage> {
        let per_wavelength = (0..self.len())
            .map(|k| {
                let e = entrance(k, self.wavelength(k)?)?;
                self.channel(k)?.intensity(&e, with_mask)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(BroadbandImage {
            image: self.images.weighted_sum(&per_wavelength),
            per_wavelength,
        })
    }

    /// The unaberrated star with the focal mask removed, per wavelength and summed: the
    /// normalisation of every contrast.
    pub fn reference(&self) -> Result<BroadbandImage> {
        self.intensity_without_mask(|k, _| self.entrance(k))
    }

    /// The contrast normalisation: the peak of the broadband [`BroadbandCoronagraph::reference`]
    /// image (the off-axis PSF of a planet far from the mask, over the band).
    pub fn reference_peak(&self) -> Result<f64> {
        let r = self.reference()?;
        Ok(r.image.iter().fold(0.0, |a: f64, v| a.max(*v)))
    }
}

impl Channel<'_> {
    /// The wavelength (metres).
    pub fn wavelength(&self) -> f64 {
        self.coronagraph.images.propagators()[self.index].wavelength()
    }

    /// The image propagator of this wavelength.
    fn propagator(&self) -> &FraunhoferPropagator {
        &self.coronagraph.image_propagators()[self.index]
    }

    /// Buffers for the operator calls.
    pub fn make_channel_scratch(&self) -> Result<ChannelScratch> {
        self.channel_scratch(true)
    }

    /// The buffers, with the image propagator's only when `image` (the Lyot field alone does
    /// not image: [`Channel::lyot_field`]).
    fn channel_scratch(&self, image: bool) -> Result<ChannelScratch> {
        let wl = self.wavelength();
        let optics = match &self.coronagraph.optics {
            LyotOptics::Aplc(k) => {
                OpticsScratch::Aplc(Box::new(k[self.index].make_kernel_scratch(wl)?))
            }
            LyotOptics::Vortex(m) => OpticsScratch::Vortex(Box::new(m.make_mask_scratch(wl)?)),
        };
        Ok(ChannelScratch {
            optics,
            lyot: Wavefront::zeros(*self.coronagraph.lyot_grid(), wl)?,
            image: if image {
                self.propagator().make_scratch()
            } else {
                Scratch::none()
            },
        })
    }

    fn check_input(&self, wf: &Wavefront, grid: &Grid, context: &'static str) -> Result<()> {
        grid.check_same(wf.grid(), context)?;
        let l = self.wavelength();
        if (wf.wavelength() - l).abs() > 1e-12 * l {
            return Err(optics_core::ParamError::new(
                "entrance wavelength (m)",
                wf.wavelength(),
                format!("{l} m, the band's sample {}", self.index),
            )
            .into());
        }
        Ok(())
    }

    /// The Lyot-plane field (the mask removed when `!with_mask`), times the stop when `stop`,
    /// into `s.lyot`.
    fn lyot_core(
        &self,
        entrance: &Wavefront,
        with_mask: bool,
        stop: bool,
        s: &mut ChannelScratch,
    ) -> Result<()> {
        let c = self.coronagraph;
        self.check_input(entrance, c.pupil_grid(), "broadband entrance field")?;
        let wl = self.wavelength();
        let lyot_grid = *c.lyot_grid();
        s.lyot.retarget(lyot_grid, wl);
        match (&c.optics, &mut s.optics) {
            (LyotOptics::Aplc(kernels), OpticsScratch::Aplc(ks)) => {
                let kernel = &kernels[self.index];
                kernel.propagate_mask(entrance.field().view(), wl, with_mask, ks)?;
                kernel.lyot_field_into(ks, with_mask, None, s.lyot.field_mut())?;
            }
            (LyotOptics::Vortex(m), OpticsScratch::Vortex(ms)) if with_mask => {
                m.apply_into(entrance, &mut s.lyot, false, ms)?
            }
            (LyotOptics::Vortex(_), OpticsScratch::Vortex(_)) => {
                s.lyot.field_mut().assign(entrance.field())
            }
            _ => return Err(scratch_mismatch()),
        }
        if stop {
            Zip::from(s.lyot.field_mut())
                .and(c.lyot_stop.transmission())
                .for_each(|e, &t| *e *= t);
        }
        Ok(())
    }

    /// The Lyot-plane field of `entrance` before the stop (on the Lyot grid; allocating).
    pub fn lyot_field(&self, entrance: &Wavefront) -> Result<Wavefront> {
        let mut s = self.channel_scratch(false)?;
        self.lyot_core(entrance, true, false, &mut s)?;
        Ok(s.lyot)
    }

    /// The intensity on the fixed focal grid (allocating convenience).
    pub fn intensity(&self, entrance: &Wavefront, with_mask: bool) -> Result<Array2<f64>> {
        let mut s = self.make_channel_scratch()?;
        self.lyot_core(entrance, with_mask, true, &mut s)?;
        Ok(self.propagator().intensity(&s.lyot)?)
    }

    /// The complex focal field of `entrance` into `out` (fixed focal grid). No allocation.
    pub fn focal_field_with_scratch(
        &self,
        entrance: &Wavefront,
        out: &mut Wavefront,
        s: &mut ChannelScratch,
    ) -> Result<()> {
        self.lyot_core(entrance, true, true, s)?;
        Ok(self.propagator().forward_into(&s.lyot, out, &mut s.image)?)
    }

    /// The adjoint of [`Channel::focal_field_with_scratch`]: a focal field (fixed grid, this
    /// wavelength) back to the entrance grid, into `out`. No allocation.
    pub fn adjoint_with_scratch(
        &self,
        focal: &Wavefront,
        out: &mut Wavefront,
        s: &mut ChannelScratch,
    ) -> Result<()> {
        let c = self.coronagraph;
        self.check_input(focal, c.focal_grid(), "broadband focal field")?;
        let wl = self.wavelength();
        s.lyot.retarget(*c.lyot_grid(), wl);
        self.propagator()
            .backward_into(focal, &mut s.lyot, &mut s.image)?;
        Zip::from(s.lyot.field_mut())
            .and(c.lyot_stop.transmission())
            .for_each(|e, &t| *e *= t);
        out.retarget(*c.pupil_grid(), wl);
        match (&c.optics, &mut s.optics) {
            (LyotOptics::Aplc(kernels), OpticsScratch::Aplc(ks)) => kernels[self.index]
                .adjoint_into(s.lyot.field().view(), wl, None, out.field_mut(), ks),
            (LyotOptics::Vortex(m), OpticsScratch::Vortex(ms)) => {
                m.apply_into(&s.lyot, out, true, ms)
            }
            _ => Err(scratch_mismatch()),
        }
    }
}

/// One wavelength of the broadband coronagraph: entrance field -> complex focal field on the
/// fixed grid; the adjoint is [`Channel::adjoint_with_scratch`].
impl Operator for Channel<'_> {
    fn grids(&self) -> (&Grid, &Grid) {
        (self.coronagraph.pupil_grid(), self.coronagraph.focal_grid())
    }

    fn scratch_bytes(&self) -> usize {
        let c = self.coronagraph;
        let optics = match &c.optics {
            LyotOptics::Aplc(k) => k[self.index].scratch_bytes(),
            LyotOptics::Vortex(m) => m.scratch_bytes(),
        };
        let l = c.lyot_grid().n();
        optics + l * l * std::mem::size_of::<Complex64>() + self.propagator().scratch_bytes()
    }

    fn make_scratch(&self) -> Scratch {
        Scratch::new(
            self.make_channel_scratch()
                .expect("the band's wavelengths are positive"),
        )
    }

    fn forward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        let s = s.get_mut::<ChannelScratch>("broadband Channel")?;
        Ok(self.focal_field_with_scratch(input, out, s)?)
    }

    fn backward_into(&self, input: &Wavefront, out: &mut Wavefront, s: &mut Scratch) -> OpResult {
        let s = s.get_mut::<ChannelScratch>("broadband Channel")?;
        Ok(self.adjoint_with_scratch(input, out, s)?)
    }
}

fn scratch_mismatch() -> Error {
    Error::Geometry {
        context: "ChannelScratch",
        reason: "made for another coronagraph: make it with this channel".into(),
    }
}
