//! Optics shared between the per-wavelength [`optics_core::System`]s of one instrument: an
//! element or a coronagraph is built once and every wavelength's system holds a reference to
//! it (an [`Arc`]), not a copy of its maps.

use coronagraph::BroadbandCoronagraph;
use optics_core::{Element, Grid, Operator, Scratch, Wavefront};
use std::sync::Arc;

/// An operator held by reference count; it is the operator it holds (same grids, scratch,
/// numbers, and element when the held one is).
pub struct Shared<T: ?Sized>(pub Arc<T>);

impl<T: ?Sized> Clone for Shared<T> {
    fn clone(&self) -> Self {
        Self(Arc::clone(&self.0))
    }
}

impl<T: Operator + ?Sized> Operator for Shared<T> {
    fn grids(&self) -> (&Grid, &Grid) {
        self.0.grids()
    }
    fn scratch_bytes(&self) -> usize {
        self.0.scratch_bytes()
    }
    fn make_scratch(&self) -> Scratch {
        self.0.make_scratch()
    }
    fn forward_into(
        &self,
        input: &Wavefront,
        output: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> optics_core::Result<()> {
        self.0.forward_into(input, output, scratch)
    }
    fn backward_into(
        &self,
        input: &Wavefront,
        output: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> optics_core::Result<()> {
        self.0.backward_into(input, output, scratch)
    }
    fn as_element(&self) -> Option<&dyn Element> {
        self.0.as_element()
    }
}

/// One wavelength of a shared [`BroadbandCoronagraph`] as an owned [`Operator`] (entrance
/// field at that wavelength -> the complex field on the focal grid fixed in angle).
#[derive(Clone)]
pub struct BandChannel {
    coronagraph: Arc<BroadbandCoronagraph>,
    index: usize,
}

impl BandChannel {
    /// Wavelength `index` of `coronagraph` (checked below its band's length).
    pub fn new(coronagraph: Arc<BroadbandCoronagraph>, index: usize) -> crate::Result<Self> {
        coronagraph.wavelength(index)?;
        Ok(Self { coronagraph, index })
    }

    /// The wavelength (metres) this channel is planned at.
    pub fn wavelength(&self) -> f64 {
        self.coronagraph.image_propagators()[self.index].wavelength()
    }

    /// Buffers for [`BandChannel::add_intensity`] (the image propagator's).
    pub fn make_intensity_scratch(&self) -> Scratch {
        self.coronagraph.image_propagators()[self.index].make_intensity_scratch()
    }

    /// `out += weight |F|^2` of `entrance` on the fixed focal grid: the Lyot-plane field
    /// ([`coronagraph::Channel::lyot_field`], allocated per call: the channel has no scratch
    /// variant of it), times the stop, imaged with the modulus and the weight fused into the
    /// propagator's last pass (the broadband coronagraph's own image, bit for bit).
    pub fn add_intensity(
        &self,
        entrance: &Wavefront,
        weight: f64,
        out: &mut ndarray::Array2<f64>,
        scratch: &mut Scratch,
    ) -> crate::Result<()> {
        let mut lyot = self.coronagraph.channel(self.index)?.lyot_field(entrance)?;
        ndarray::Zip::from(lyot.field_mut())
            .and(self.coronagraph.lyot_stop().transmission())
            .for_each(|e, &t| *e *= t);
        self.coronagraph.image_propagators()[self.index]
            .add_intensity_with_scratch(&lyot, weight, out, scratch)?;
        Ok(())
    }

    fn channel(&self) -> optics_core::Result<coronagraph::Channel<'_>> {
        self.coronagraph
            .channel(self.index)
            .map_err(|e| optics_core::Error::GridMismatch {
                context: "BandChannel",
                expected: "a wavelength index of the band".into(),
                found: e.to_string(),
            })
    }
}

impl Operator for BandChannel {
    fn grids(&self) -> (&Grid, &Grid) {
        (self.coronagraph.pupil_grid(), self.coronagraph.focal_grid())
    }
    fn scratch_bytes(&self) -> usize {
        self.channel().map_or(0, |c| c.scratch_bytes())
    }
    fn make_scratch(&self) -> Scratch {
        self.channel()
            .map_or_else(|_| Scratch::none(), |c| c.make_scratch())
    }
    fn forward_into(
        &self,
        input: &Wavefront,
        output: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> optics_core::Result<()> {
        self.channel()?.forward_into(input, output, scratch)
    }
    fn backward_into(
        &self,
        input: &Wavefront,
        output: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> optics_core::Result<()> {
        self.channel()?.backward_into(input, output, scratch)
    }
}
