//! The band path of an [`Instrument`]: one system per wavelength of a [`Bandpass`], made once
//! ([`Instrument::at`]'s pupil optics and image stage), and the broadband image
//!
//! `I(u) = sum_k w_k |F_k(u)|^2`
//!
//! on the camera's grid fixed in angle (optics-core's [`optics_core::Polychromatic`]
//! convention: each wavelength's image is its energy per fixed detector pixel).
//!
//! [`Band::image_into`] accumulates `w_k |F_k|^2` in the band's order into one output (the
//! FFT's last pass fuses the modulus and the weight when there is no coronagraph), with no
//! allocation once its [`BandScratch`] exists (but for a band coronagraph's Lyot-plane field,
//! allocated per wavelength and call: `coronagraph::Channel` has no scratch variant of it). [`Band::cube_into`] images the wavelengths in
//! parallel (rayon; each into its own plane) and then sums them in the band's order, so both
//! give the same bits: the sum is `((0 + w_0 I_0) + w_1 I_1) + ...` either way.
//!
//! The source is a plane wave at the entrance: on axis, or tilted by an [`EntranceTilt`] (an
//! off-axis source, a planet, is a tilted entrance summed in intensity with the star).

use super::{ImageStage, Instrument};
use crate::error::{config_error, Result};
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::{Bandpass, Grid, Operator, Scratch, System, Wavefront};
use rayon::prelude::*;

/// The direction of a plane-wave source, in `lambda_ref/D` on the sky (the camera's reference
/// wavelength): the entrance field `exp(2 pi i (x u + y v) lambda_ref / lambda)`, `x, y` in D.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EntranceTilt {
    /// Offset along +x, `lambda_ref/D`.
    pub x: f64,
    /// Offset along +y, `lambda_ref/D`.
    pub y: f64,
}

/// One wavelength: its weight, the pupil optics and the image stage.
struct Channel {
    wavelength: f64,
    weight: f64,
    optics: System,
    image: ImageStage,
}

/// The per-wavelength systems of an instrument over a band (module docs).
pub struct Band {
    bandpass: Bandpass,
    reference: f64,
    focal: Grid,
    channels: Vec<Channel>,
}

/// The buffers of one wavelength.
struct ChannelScratch {
    entrance: Wavefront,
    pupil: Wavefront,
    /// The coronagraph's focal field (none for the Fraunhofer stage, which fuses the modulus).
    focal: Option<Wavefront>,
    optics: Scratch,
    image: Scratch,
}

/// Working memory of a [`Band`] (one set of buffers per wavelength), made once by
/// [`Band::make_scratch`]; [`Band::image_into`] and [`Band::cube_into`] do not allocate with it
/// (module docs: but for a band coronagraph's Lyot field).
pub struct BandScratch {
    /// One set per wavelength; `None` where each is made when its wavelength is imaged and
    /// dropped after ([`Band::make_transient_scratch`]).
    channels: Vec<Option<ChannelScratch>>,
}

impl Band {
    /// The systems of `instrument` at every wavelength of `bandpass` (centred on the camera's
    /// reference wavelength).
    pub fn new(instrument: &Instrument, bandpass: &Bandpass) -> Result<Self> {
        let reference = instrument.camera().reference_wavelength();
        if bandpass.centre() != reference {
            return Err(config_error(
                "bandpass centre (m)",
                bandpass.centre(),
                format!("{reference} m, the camera's reference wavelength"),
            ));
        }
        let channels = bandpass
            .samples()
            .map(|(wavelength, weight)| {
                let (image, planned) = instrument.image_stage(wavelength)?;
                Ok(Channel {
                    wavelength: planned,
                    weight,
                    optics: instrument.pupil_optics()?,
                    image,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let focal = match &channels[0].image {
            ImageStage::Fraunhofer(p) => *p.output_grid(),
            ImageStage::Coronagraph(c) => *c.output_grid(),
            ImageStage::BandCoronagraph(c) => *c.output_grid(),
        };
        Ok(Self {
            bandpass: bandpass.clone(),
            reference,
            focal,
            channels,
        })
    }

    /// The band as requested.
    pub fn bandpass(&self) -> &Bandpass {
        &self.bandpass
    }

    /// The wavelengths (metres) each image is propagated at, in the band's order: the band's
    /// own, each moved to its plan's integer FFT padding (at most `1/(2M)` relative).
    pub fn wavelengths(&self) -> Vec<f64> {
        self.channels.iter().map(|c| c.wavelength).collect()
    }

    /// The image grid (the camera's without a coronagraph, the coronagraph's otherwise).
    pub fn focal_grid(&self) -> &Grid {
        &self.focal
    }

    /// The number of wavelengths.
    pub fn len(&self) -> usize {
        self.channels.len()
    }

    /// Never true (a band has at least one wavelength).
    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }

    /// Allocates the buffers of every wavelength (once; reuse them).
    pub fn make_scratch(&self) -> Result<BandScratch> {
        self.scratch_with_focal(true)
    }

    /// Working memory for [`Band::field_into`] alone: without the coronagraph channels' focal
    /// fields, which only the images use (an image through it makes its focal field the first
    /// time, then reuses it).
    pub fn make_field_scratch(&self) -> Result<BandScratch> {
        self.scratch_with_focal(false)
    }

    /// Working memory that holds one wavelength's buffers at a time: each is made when its
    /// wavelength is imaged and dropped after, and [`Band::cube_into`] then images the
    /// wavelengths one after the other (one-off images of a wide band, where the held
    /// per-wavelength buffers would be the run's peak; [`Band::make_scratch`] for loops).
    pub fn make_transient_scratch(&self) -> BandScratch {
        BandScratch {
            channels: self.channels.iter().map(|_| None).collect(),
        }
    }

    fn scratch_with_focal(&self, with_focal: bool) -> Result<BandScratch> {
        let channels = self
            .channels
            .iter()
            .map(|c| Self::channel_scratch(c, with_focal).map(Some))
            .collect::<Result<Vec<_>>>()?;
        Ok(BandScratch { channels })
    }

    fn channel_scratch(c: &Channel, with_focal: bool) -> Result<ChannelScratch> {
        let grid = *c.optics.input_grid();
        let (image, focal) = match &c.image {
            ImageStage::Fraunhofer(p) => (p.make_intensity_scratch(), None),
            ImageStage::BandCoronagraph(c) => (c.make_intensity_scratch(), None),
            ImageStage::Coronagraph(op) => (
                op.make_scratch(),
                with_focal
                    .then(|| Wavefront::zeros(*op.output_grid(), c.wavelength))
                    .transpose()?,
            ),
        };
        Ok(ChannelScratch {
            entrance: Wavefront::flat(grid, c.wavelength)?,
            pupil: Wavefront::zeros(grid, c.wavelength)?,
            focal,
            optics: c.optics.make_scratch(),
            image,
        })
    }

    /// Runs `work` on channel `c`'s buffers in `slot`, made for the call (and dropped after)
    /// where the scratch is transient.
    fn with_channel<R>(
        c: &Channel,
        slot: &mut Option<ChannelScratch>,
        work: impl FnOnce(&mut ChannelScratch) -> Result<R>,
    ) -> Result<R> {
        match slot {
            Some(s) => work(s),
            None => work(&mut Self::channel_scratch(c, true)?),
        }
    }

    fn check_output(&self, out: &Array2<f64>, context: &'static str) -> Result<()> {
        let n = self.focal.n();
        if out.dim() == (n, n) {
            Ok(())
        } else {
            Err(optics_core::Error::GridMismatch {
                context,
                expected: format!("{n}x{n}"),
                found: format!("{}x{}", out.nrows(), out.ncols()),
            }
            .into())
        }
    }

    /// The band image `sum_k w_k |F_k|^2` of the source `tilt` (`None`: on axis) into `out`
    /// (the image grid's side squared; overwritten). No allocation (module docs).
    pub fn image_into(
        &self,
        tilt: Option<EntranceTilt>,
        out: &mut Array2<f64>,
        scratch: &mut BandScratch,
    ) -> Result<()> {
        self.check_output(out, "Band::image_into output")?;
        out.fill(0.0);
        for (c, slot) in self.channels.iter().zip(&mut scratch.channels) {
            Self::with_channel(c, slot, |s| {
                self.channel_intensity(c, s, tilt, c.weight, out)
            })?;
        }
        Ok(())
    }

    /// Every wavelength's image `|F_k|^2` (unweighted, the band's order) into `cube` (one
    /// plane per wavelength, each the image grid's side squared), the wavelengths in parallel,
    /// and their weighted sum into `out` in the band's order: [`Band::image_into`]'s bits.
    pub fn cube_into(
        &self,
        tilt: Option<EntranceTilt>,
        cube: &mut [Array2<f64>],
        out: &mut Array2<f64>,
        scratch: &mut BandScratch,
    ) -> Result<()> {
        self.check_output(out, "Band::cube_into output")?;
        if cube.len() != self.len() {
            return Err(config_error(
                "band cube planes",
                cube.len(),
                format!("{} (one per wavelength)", self.len()),
            ));
        }
        for plane in cube.iter() {
            self.check_output(plane, "Band::cube_into plane")?;
        }
        let plane_of = |c: &Channel, slot: &mut Option<ChannelScratch>, plane: &mut Array2<f64>| {
            plane.fill(0.0);
            Self::with_channel(c, slot, |s| self.channel_intensity(c, s, tilt, 1.0, plane))
        };
        if scratch.channels.iter().any(Option::is_none) {
            // Transient buffers: one wavelength's at a time.
            let channels = self.channels.iter().zip(scratch.channels.iter_mut());
            for ((c, slot), plane) in channels.zip(cube.iter_mut()) {
                plane_of(c, slot, plane)?;
            }
        } else {
            self.channels
                .par_iter()
                .zip(scratch.channels.par_iter_mut())
                .zip(cube.par_iter_mut())
                .try_for_each(|((c, slot), plane)| plane_of(c, slot, plane))?;
        }
        out.fill(0.0);
        for (c, plane) in self.channels.iter().zip(cube.iter()) {
            let w = c.weight;
            out.zip_mut_with(plane, |o, &i| *o += w * i);
        }
        Ok(())
    }

    /// The complex focal field `F_k` of wavelength `index` (the band's order) for the source
    /// `tilt`, into `out` (re-targeted to the image grid). Through a monochromatic coronagraph
    /// no allocation once `out` has the image grid's size; the Fraunhofer and band-coronagraph
    /// stages (whose band scratch is their fused intensity's) make their field scratch here.
    pub fn field_into(
        &self,
        index: usize,
        tilt: Option<EntranceTilt>,
        out: &mut Wavefront,
        scratch: &mut BandScratch,
    ) -> Result<()> {
        let count = self.len();
        let (c, slot) = self
            .channels
            .get(index)
            .zip(scratch.channels.get_mut(index))
            .ok_or_else(|| {
                config_error("band wavelength index", index, format!("below {count}"))
            })?;
        Self::with_channel(c, slot, |s| self.channel_field(c, s, tilt, out))
    }

    fn channel_field(
        &self,
        c: &Channel,
        s: &mut ChannelScratch,
        tilt: Option<EntranceTilt>,
        out: &mut Wavefront,
    ) -> Result<()> {
        if let Some(t) = tilt {
            self.fill_tilted(&mut s.entrance, t);
        }
        c.optics
            .forward_into(&s.entrance, &mut s.pupil, &mut s.optics)?;
        match &c.image {
            ImageStage::Fraunhofer(p) => {
                let mut own = p.make_scratch();
                p.forward_into(&s.pupil, out, &mut own)?
            }
            ImageStage::Coronagraph(op) => op.forward_into(&s.pupil, out, &mut s.image)?,
            ImageStage::BandCoronagraph(op) => {
                let mut own = op.make_scratch();
                op.forward_into(&s.pupil, out, &mut own)?
            }
        }
        if tilt.is_some() {
            s.entrance.field_mut().fill(Complex64::new(1.0, 0.0));
        }
        Ok(())
    }

    /// `out += weight |F|^2` of one wavelength.
    fn channel_intensity(
        &self,
        c: &Channel,
        s: &mut ChannelScratch,
        tilt: Option<EntranceTilt>,
        weight: f64,
        out: &mut Array2<f64>,
    ) -> Result<()> {
        if let Some(t) = tilt {
            self.fill_tilted(&mut s.entrance, t);
        }
        c.optics
            .forward_into(&s.entrance, &mut s.pupil, &mut s.optics)?;
        match &c.image {
            ImageStage::Fraunhofer(p) => {
                p.add_intensity_with_scratch(&s.pupil, weight, out, &mut s.image)?
            }
            ImageStage::BandCoronagraph(c) => {
                c.add_intensity(&s.pupil, weight, out, &mut s.image)?
            }
            ImageStage::Coronagraph(op) => {
                let focal = match &mut s.focal {
                    Some(focal) => focal,
                    empty => empty.insert(Wavefront::zeros(*op.output_grid(), c.wavelength)?),
                };
                op.forward_into(&s.pupil, focal, &mut s.image)?;
                Zip::from(out)
                    .and(focal.field())
                    .par_for_each(|o, e| *o += weight * e.norm_sqr());
            }
        }
        if tilt.is_some() {
            // The next on-axis call finds the flat entrance it expects.
            s.entrance.field_mut().fill(Complex64::new(1.0, 0.0));
        }
        Ok(())
    }

    /// The tilted plane wave `exp(2 pi i (x u + y v) lambda_ref / lambda)` on the entrance.
    fn fill_tilted(&self, entrance: &mut Wavefront, tilt: EntranceTilt) {
        let grid = *entrance.grid();
        let scale = optics_core::units::phase_scale(self.reference, entrance.wavelength());
        let (u, v) = (tilt.x * scale, tilt.y * scale);
        entrance
            .field_mut()
            .indexed_iter_mut()
            .for_each(|((r, c), e)| {
                let phase = 2.0 * std::f64::consts::PI * (u * grid.coord(c) + v * grid.coord(r));
                *e = Complex64::from_polar(1.0, phase);
            });
    }
}
