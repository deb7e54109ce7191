//! The instrument as typed data, resolved once from a config, and the one band path every
//! experiment images through (design section 3, "`Instrument`: entrance, DMs, coronagraph,
//! camera; `at(lambda)` builds the `System` once"):
//!
//! - the **entrance**: the pupil amplitude ([`optics_core::AmplitudeMask`]), an optional
//!   segmented mirror ([`pupil::SegmentedMirror`], piston/tip/tilt as OPD), and aberrations
//!   ([`EntranceAberration`]: an OPD, optionally with an amplitude map; read from `.npy` files
//!   by [`files`]);
//! - the **deformable mirrors**: OPD elements ([`optics_core::OpdElement`]: a surface counts
//!   twice, a mode set given in radians at the reference wavelength is its OPD there), in
//!   order; [`Instrument::set_dm`] replaces one DM's map (a command as OPD);
//! - fixed **phase plates** after the DMs (OPD elements: section 3's super-Nyquist plate); the
//!   phase-only parts of the pupil plane (aberrations without an amplitude map, DMs, plates)
//!   are applied as one exponential ([`pupil_phase`]);
//! - an optional **coronagraph**: any [`coronagraph::Coronagraph`] (monochromatic: it works in
//!   `lambda/D` of the wavefront's own wavelength, so it is imaged at the camera's reference
//!   wavelength only) or a [`coronagraph::BroadbandCoronagraph`] (one channel per wavelength
//!   of its band, the focal mask fixed in angle);
//! - the **camera**: the focal grid fixed in angle at the reference wavelength ([`Camera`]),
//!   with an optional detector the experiments apply to the noiseless images.
//!
//! [`Instrument::at`] builds the [`optics_core::System`] of one wavelength: entrance elements,
//! then DM elements, then the coronagraph or, without one, the Fraunhofer propagator onto the
//! camera's grid ([`optics_core::FraunhoferPropagator::snapped_within`], the plan
//! [`optics_core::Polychromatic`] makes). A [`Band`] holds those systems for every wavelength of
//! a [`optics_core::Bandpass`], made once, and images the band as `I = sum_k w_k |F_k|^2`
//! ([`band`]).
//!
//! Off-axis sources (planets) are tilted entrances summed in intensity: every band image takes
//! an [`EntranceTilt`] (`None`: the on-axis star), the one seam a planet model plugs into.

pub mod aberration;
pub mod band;
pub mod files;
pub mod pupil_phase;
mod shared;

pub use aberration::{EntranceAberration, PathUnit};
pub use band::{Band, BandScratch, EntranceTilt};
pub use shared::{BandChannel, Shared};

pub use pupil_phase::{PhasePart, PupilPhase};

use crate::error::{Error, Result};
use coronagraph::{BroadbandCoronagraph, Coronagraph};
use ndarray::Array2;
use optics_core::{
    AmplitudeMask, Bandpass, Detector, FraunhoferPropagator, Grid, OpdElement, Operator, Plane,
    System,
};
use pupil::SegmentedMirror;
use std::sync::Arc;

/// The camera: the focal grid fixed in angle and an optional detector (module docs).
#[derive(Debug, Clone)]
pub struct Camera {
    focal: Grid,
    detector: Option<Detector>,
    fft_size_tolerance: f64,
}

impl Camera {
    /// A camera on `focal` (a focal grid in `lambda/D` of `reference_wavelength`, metres),
    /// fixed in angle there; no detector; each wavelength imaged at its nearest integer FFT
    /// padding ([`Camera::with_fft_size_tolerance`] 0).
    pub fn new(focal: Grid, reference_wavelength: f64) -> Result<Self> {
        if focal.plane() != Plane::Focal {
            return Err(Error::Core(optics_core::Error::GridMismatch {
                context: "Camera::new",
                expected: "a focal grid".into(),
                found: format!("{focal:?}"),
            }));
        }
        let focal = match focal.reference_wavelength() {
            Some(_) => focal,
            None => focal.with_reference_wavelength(reference_wavelength)?,
        };
        Ok(Self {
            focal,
            detector: None,
            fft_size_tolerance: 0.0,
        })
    }

    /// With a detector (noise model) the experiments apply to the images.
    pub fn with_detector(mut self, detector: Detector) -> Self {
        self.detector = Some(detector);
        self
    }

    /// Each wavelength free to move by up to `tolerance` (relative, in `[0, 0.05]`) to a
    /// cheaper FFT size ([`optics_core::FraunhoferPropagator::snapped_within`]).
    pub fn with_fft_size_tolerance(mut self, tolerance: f64) -> Result<Self> {
        optics_core::error::check_range("fft size tolerance", tolerance, 0.0, 0.05)?;
        self.fft_size_tolerance = tolerance;
        Ok(self)
    }

    /// The focal grid, fixed in angle (it carries its reference wavelength).
    pub fn focal_grid(&self) -> &Grid {
        &self.focal
    }

    /// The reference wavelength (metres) of the focal grid.
    pub fn reference_wavelength(&self) -> f64 {
        self.focal
            .reference_wavelength()
            .expect("a camera's grid has a reference wavelength")
    }

    /// The detector, if any.
    pub fn detector(&self) -> Option<&Detector> {
        self.detector.as_ref()
    }
}

/// The coronagraph of an [`Instrument`] (module docs).
#[derive(Clone)]
pub enum CoronagraphOptics {
    /// One coronagraph in `lambda/D` of the wavefront's wavelength (imaged at the reference).
    Monochromatic(Arc<dyn Coronagraph>),
    /// A coronagraph over a band, one channel per wavelength.
    Band(Arc<BroadbandCoronagraph>),
}

/// The optics from the entrance to the camera, as typed data (module docs). Cloning shares
/// every map and plan (reference counts).
#[derive(Clone)]
pub struct Instrument {
    pupil: Arc<AmplitudeMask>,
    segmented_mirror: Option<Arc<SegmentedMirror>>,
    aberrations: Vec<Arc<EntranceAberration>>,
    dms: Vec<Arc<OpdElement>>,
    plates: Vec<Arc<OpdElement>>,
    coronagraph: Option<CoronagraphOptics>,
    camera: Camera,
}

/// The last stage of one wavelength's optics.
pub(crate) enum ImageStage {
    /// No coronagraph: the propagator onto the camera's grid.
    Fraunhofer(Box<FraunhoferPropagator>),
    /// A coronagraph's operator (entrance field -> focal field).
    Coronagraph(Box<dyn Operator>),
    /// One wavelength of a band coronagraph (its image fused into the propagator's last pass).
    BandCoronagraph(BandChannel),
}

fn grid_error(context: &'static str, expected: &Grid, found: &Grid) -> Error {
    Error::Core(optics_core::Error::GridMismatch {
        context,
        expected: format!("{expected:?}"),
        found: format!("{found:?}"),
    })
}

impl Instrument {
    /// The entrance pupil `pupil` imaged by `camera`: no aberration, DM or coronagraph yet.
    pub fn new(pupil: AmplitudeMask, camera: Camera) -> Self {
        Self {
            pupil: Arc::new(pupil),
            segmented_mirror: None,
            aberrations: Vec::new(),
            dms: Vec::new(),
            plates: Vec::new(),
            coronagraph: None,
            camera,
        }
    }

    /// The entrance grid.
    pub fn grid(&self) -> &Grid {
        self.pupil.grid()
    }

    fn check_entrance(&self, grid: &Grid, context: &'static str) -> Result<()> {
        if grid == self.grid() {
            Ok(())
        } else {
            Err(grid_error(context, self.grid(), grid))
        }
    }

    /// With a segmented mirror on the entrance grid (after the pupil, before the aberrations).
    pub fn with_segmented_mirror(mut self, mirror: SegmentedMirror) -> Result<Self> {
        self.check_entrance(optics_core::Element::grid(&mirror), "segmented mirror")?;
        self.segmented_mirror = Some(Arc::new(mirror));
        Ok(self)
    }

    /// With one more entrance aberration (applied after the previous ones).
    pub fn with_aberration(mut self, aberration: EntranceAberration) -> Result<Self> {
        self.check_entrance(
            optics_core::Element::grid(&aberration),
            "entrance aberration",
        )?;
        self.aberrations.push(Arc::new(aberration));
        Ok(self)
    }

    /// The same instrument without its entrance aberrations (the unaberrated reference).
    pub fn without_aberrations(&self) -> Self {
        Self {
            aberrations: Vec::new(),
            ..self.clone()
        }
    }

    /// With one more deformable mirror (after the entrance and the previous DMs).
    pub fn with_dm(mut self, dm: OpdElement) -> Result<Self> {
        self.check_entrance(dm.grid(), "deformable mirror")?;
        self.dms.push(Arc::new(dm));
        Ok(self)
    }

    /// With one more fixed phase plate in the pupil plane, after the DMs (the super-Nyquist
    /// sine-wave plate of paper section 3).
    pub fn with_plate(mut self, plate: OpdElement) -> Result<Self> {
        self.check_entrance(plate.grid(), "phase plate")?;
        self.plates.push(Arc::new(plate));
        Ok(self)
    }

    /// The same instrument without its phase plates.
    pub fn without_plates(&self) -> Self {
        Self {
            plates: Vec::new(),
            ..self.clone()
        }
    }

    /// Replaces DM `index`'s map by `map` (its unit: a surface in metres for a reflective
    /// DM): a new command as OPD. Systems already built keep the map they were built with.
    pub fn set_dm(&mut self, index: usize, map: &Array2<f64>) -> Result<()> {
        let count = self.dms.len();
        let dm = self.dms.get_mut(index).ok_or_else(|| {
            crate::error::config_error("dm index", index, format!("below {count} (the DMs)"))
        })?;
        Arc::make_mut(dm).assign_map(map)?;
        Ok(())
    }

    /// With a coronagraph before the camera; its entrance grid must be the instrument's and
    /// its image grid the camera's (side, pixel scale and origin, in `lambda_ref/D`).
    pub fn with_coronagraph(mut self, coronagraph: Box<dyn Coronagraph>) -> Result<Self> {
        self.check_entrance(coronagraph.input_grid(), "coronagraph entrance")?;
        let reference = self.camera.reference_wavelength();
        let image = coronagraph
            .image_grid()
            .with_reference_wavelength(reference)?;
        if &image != self.camera.focal_grid() {
            return Err(grid_error(
                "coronagraph image grid",
                self.camera.focal_grid(),
                &image,
            ));
        }
        self.coronagraph = Some(CoronagraphOptics::Monochromatic(Arc::from(coronagraph)));
        Ok(self)
    }

    /// With a coronagraph over a band (its focal grid must be the camera's).
    pub fn with_band_coronagraph(mut self, coronagraph: BroadbandCoronagraph) -> Result<Self> {
        self.check_entrance(coronagraph.pupil_grid(), "coronagraph entrance")?;
        if coronagraph.focal_grid() != self.camera.focal_grid() {
            return Err(grid_error(
                "coronagraph focal grid",
                self.camera.focal_grid(),
                coronagraph.focal_grid(),
            ));
        }
        self.coronagraph = Some(CoronagraphOptics::Band(Arc::new(coronagraph)));
        Ok(self)
    }

    /// The entrance pupil.
    pub fn pupil(&self) -> &AmplitudeMask {
        &self.pupil
    }

    /// The entrance aberrations, in order.
    pub fn aberrations(&self) -> impl Iterator<Item = &EntranceAberration> {
        self.aberrations.iter().map(|a| a.as_ref())
    }

    /// The deformable mirrors, in order.
    pub fn dms(&self) -> impl Iterator<Item = &OpdElement> {
        self.dms.iter().map(|d| d.as_ref())
    }

    /// The fixed phase plates, in order.
    pub fn plates(&self) -> impl Iterator<Item = &OpdElement> {
        self.plates.iter().map(|p| p.as_ref())
    }

    /// The coronagraph, if any.
    pub fn coronagraph(&self) -> Option<&CoronagraphOptics> {
        self.coronagraph.as_ref()
    }

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The pupil-plane optics as a system on the entrance grid, wavelength-free (each element
    /// reads the wavefront's wavelength): the pupil, the segmented mirror, the aberrations that
    /// carry an amplitude map (in order, each with its own phase), then the pupil plane's phase:
    /// the phase-only aberrations, the DMs and the plates, in that order, as one exponential
    /// ([`pupil_phase`]; a part alone is its own element).
    pub fn pupil_optics(&self) -> Result<System> {
        let grid = *self.grid();
        let mut system = System::new(grid);
        system.push(Shared(Arc::clone(&self.pupil)))?;
        if let Some(m) = &self.segmented_mirror {
            system.push(Shared(Arc::clone(m)))?;
        }
        let mut phase = Vec::new();
        for a in &self.aberrations {
            if a.is_phase_only() {
                phase.push(PhasePart::Aberration(Arc::clone(a)));
            } else {
                system.push(Shared(Arc::clone(a)))?;
            }
        }
        let optics = self.dms.iter().chain(&self.plates);
        phase.extend(optics.map(|o| PhasePart::Optic(Arc::clone(o))));
        match phase.as_slice() {
            [] => {}
            [PhasePart::Aberration(a)] => system.push(Shared(Arc::clone(a)))?,
            [PhasePart::Optic(o)] => system.push(Shared(Arc::clone(o)))?,
            _ => system.push(PupilPhase::new(grid, phase)?)?,
        }
        Ok(system)
    }

    /// The image stage at `wavelength` and the wavelength it is planned at (the camera's FFT
    /// padding may move it, [`optics_core::FraunhoferPropagator::snapped_within`]; a band
    /// coronagraph's channel is found by its wavelength).
    pub(crate) fn image_stage(&self, wavelength: f64) -> Result<(ImageStage, f64)> {
        let camera = &self.camera;
        Ok(match &self.coronagraph {
            None => {
                let prop = FraunhoferPropagator::snapped_within(
                    self.grid(),
                    camera.focal_grid(),
                    wavelength,
                    camera.fft_size_tolerance,
                )?;
                let planned = prop.wavelength();
                (ImageStage::Fraunhofer(Box::new(prop)), planned)
            }
            Some(CoronagraphOptics::Monochromatic(c)) => {
                let reference = camera.reference_wavelength();
                if wavelength != reference {
                    return Err(crate::error::config_error(
                        "instrument wavelength (m)",
                        wavelength,
                        format!(
                            "{reference} m: a monochromatic coronagraph images at the camera's \
                             reference wavelength (a band takes a broadband coronagraph)"
                        ),
                    ));
                }
                let stage = Shared(Arc::clone(c));
                (ImageStage::Coronagraph(Box::new(stage)), wavelength)
            }
            Some(CoronagraphOptics::Band(b)) => {
                let index = b
                    .bandpass()
                    .wavelengths()
                    .iter()
                    .position(|&l| l == wavelength)
                    .ok_or_else(|| {
                        crate::error::config_error(
                            "instrument wavelength (m)",
                            wavelength,
                            "one of the broadband coronagraph's band",
                        )
                    })?;
                let channel = BandChannel::new(Arc::clone(b), index)?;
                let planned = channel.wavelength();
                (ImageStage::BandCoronagraph(channel), planned)
            }
        })
    }

    /// The system of one wavelength (metres), built once to be reused: entrance elements, DM
    /// elements, then the coronagraph or the Fraunhofer propagator onto the camera's grid. Its
    /// input is a wavefront on the entrance grid at the planned wavelength (the camera's
    /// padding may move `wavelength` by at most `1/(2M)`; [`Band::wavelengths`]).
    pub fn at(&self, wavelength: f64) -> Result<System> {
        let mut system = self.pupil_optics()?;
        match self.image_stage(wavelength)?.0 {
            ImageStage::Fraunhofer(p) => system.push(*p)?,
            ImageStage::Coronagraph(c) => system.push(Shared(Arc::<dyn Operator>::from(c)))?,
            ImageStage::BandCoronagraph(c) => system.push(c)?,
        }
        Ok(system)
    }

    /// The per-wavelength systems of `bandpass`, made once ([`Band`]).
    pub fn band(&self, bandpass: &Bandpass) -> Result<Band> {
        Band::new(self, bandpass)
    }

    /// The band image `sum_k w_k |F_k|^2` of the source `tilt` (`None`: on axis) over
    /// `bandpass` (allocating convenience: [`Band::image_into`] reuses its scratch).
    pub fn band_image(
        &self,
        bandpass: &Bandpass,
        tilt: Option<EntranceTilt>,
    ) -> Result<Array2<f64>> {
        let band = self.band(bandpass)?;
        let mut scratch = band.make_scratch()?;
        let n = band.focal_grid().n();
        let mut out = Array2::zeros((n, n));
        band.image_into(tilt, &mut out, &mut scratch)?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests;
