//! The [`Coronagraph`] trait: what every coronagraph kind (APLC, classical Lyot, vortex,
//! four-quadrant phase mask, perfect) offers above [`optics_core::Operator`], so that the
//! coronagraph experiment, the SCC camera (crate `scc`), the instrument (crate `snwfc`) and the
//! correction loop take any kind without knowing which ("a coronagraph is just an element").
//!
//! A coronagraph's [`Operator`] maps the entrance field (on the entrance pupil grid, the pupil
//! amplitude already applied: [`Coronagraph::entrance`] is the unaberrated one) to the complex
//! field on the image grid, with the Lyot stop in place; `backward` is its adjoint. The trait
//! adds
//! - the contrast normalisation ([`Coronagraph::reference_peak`]: the peak of the unaberrated
//!   image with the focal-plane mask removed, the off-axis PSF a planet far from the mask sees);
//! - the planes: entrance pupil, Lyot grid (centred, the entrance pixel scale, at least the
//!   entrance side, so an SCC reference hole outside the pupil fits), image grid;
//! - Lyot-plane access: the field just before the stop, and its adjoint, so a camera (the SCC)
//!   can put its own stop there and image it.
//!
//! Every method that works on fields takes the scratch made by [`Operator::make_scratch`] of
//! the same coronagraph (one scratch per coronagraph and thread; a scratch of another type is an
//! error, not undefined behaviour).

use crate::error::Result;
use crate::lyot::LyotStop;
use ndarray::Array2;
use optics_core::{AmplitudeMask, Grid, Operator, Scratch, Wavefront};

/// A coronagraph: an [`Operator`] entrance field -> image-plane field with its reference peak,
/// its planes and Lyot-plane access (module docs).
pub trait Coronagraph: Operator {
    /// The kind's name as configs spell it (`"aplc"`, `"lyot"`, `"vortex"`, `"fqpm"`,
    /// `"perfect"`).
    fn kind(&self) -> &'static str;

    /// The entrance pupil (its amplitude on the entrance grid, [`Operator::input_grid`]).
    fn pupil(&self) -> &AmplitudeMask;

    /// The Lyot-plane grid: centred, with the entrance pixel scale and at least the entrance
    /// side.
    fn lyot_grid(&self) -> &Grid;

    /// The Lyot stop on [`Coronagraph::lyot_grid`]; `None` when the kind has none (the
    /// perfect coronagraph).
    fn lyot_stop(&self) -> Option<&LyotStop>;

    /// The image grid ([`Operator::output_grid`]).
    fn image_grid(&self) -> &Grid {
        self.output_grid()
    }

    /// The unaberrated entrance field at `wavelength` (m): the pupil amplitude.
    fn entrance(&self, wavelength: f64) -> Result<Wavefront> {
        crate::aplc::pupil_field(self.pupil(), wavelength)
    }

    /// The contrast normalisation at `wavelength` (m): the peak of the image of the
    /// unaberrated entrance field with the focal-plane mask removed (Lyot stop in place).
    fn reference_peak(&self, wavelength: f64) -> Result<f64>;

    /// The coronagraphic image `|F|^2` of `entrance` on the image grid (allocating
    /// convenience; the squared modulus of the operator's field).
    fn image(&self, entrance: &Wavefront) -> Result<Array2<f64>>;

    /// The image of `entrance` with the focal-plane mask removed and the rest in place (what
    /// [`Coronagraph::reference_peak`] takes the peak of, for any entrance field; allocating).
    fn image_without_mask(&self, entrance: &Wavefront) -> Result<Array2<f64>>;

    /// The Lyot-plane field just before the stop, for any entrance field, into `lyot` (re-targeted
    /// to [`Coronagraph::lyot_grid`] and the entrance's wavelength). `scratch` is this
    /// coronagraph's [`Operator::make_scratch`]. Does not allocate once `lyot` has its size.
    fn lyot_field_into(
        &self,
        entrance: &Wavefront,
        lyot: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()>;

    /// The adjoint of [`Coronagraph::lyot_field_into`]: a Lyot-plane field (before the stop)
    /// back to the entrance grid, into `entrance`.
    fn lyot_field_adjoint_into(
        &self,
        lyot: &Wavefront,
        entrance: &mut Wavefront,
        scratch: &mut Scratch,
    ) -> Result<()>;
}
