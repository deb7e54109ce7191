//! The coronagraph kinds and the one table from a kind's config spelling to its constructor
//! (design section 3: "one registry maps a config `kind` to a constructor"): each entry builds
//! a [`coronagraph::Coronagraph`] (as `Box<dyn Coronagraph>`) from the config's
//! [`CoronagraphParts`] (the entrance pupil, the apodizer designed once, the Lyot stop), and,
//! for the kinds that have one, its [`coronagraph::BroadbandCoronagraph`] over a band.
//!
//! `aplc`, `vortex` and `fqpm` are config kinds ([`CoronagraphKind`]); `perfect` is in the
//! table for the library (an [`crate::instrument::Instrument`] takes any of them) and becomes a
//! config kind with a [`CoronagraphKind`] variant.

use super::config::{AplcConfig, CoronagraphConfig, CoronagraphKind, FloatPrecision, VortexConfig};
use crate::error::{config_error, Result};
use coronagraph::{
    lyot_grid_for, Aplc, Apodizer, ApodizerDesign, BroadbandCoronagraph, Coronagraph,
    FocalPlaneMask, Fqpm, LyotStop, PerfectCoronagraph, Vortex, VortexSampling,
};
use ndarray::Array2;
use optics_core::{AmplitudeMask, Bandpass, Grid};
use pupil::ObstructedAperture;
use std::time::Instant;

/// What every kind is built from: the config's entrance pupil, its Lyot stop(s), and the APLC's
/// focal mask and apodizer (designed here once, for the kinds that use it).
pub struct CoronagraphParts {
    /// The entrance-pupil grid (one pupil across).
    pub grid: Grid,
    /// The grey entrance pupil.
    pub pupil: Array2<f64>,
    /// The GPI aperture behind it (`None` for the other pupils).
    pub aperture: Option<ObstructedAperture>,
    /// The apodizer design (`None` for `design = "none"` and for the kinds without one).
    pub design: Option<ApodizerDesign>,
    /// Wall time of the apodizer design, s.
    pub design_seconds: f64,
    /// The apodizer (clear for the kinds without one).
    pub apodizer: Apodizer,
    /// The occulting disk (the APLC's).
    pub focal_mask: FocalPlaneMask,
    /// The Lyot stop on the kind's Lyot grid (the APLC's `lyot_pixels` grid, the entrance grid
    /// for the other kinds).
    pub lyot_stop: LyotStop,
}

/// What a kind's constructor reads besides its [`CoronagraphParts`]: the few settings of the
/// experiment's config that shape the coronagraph itself (every experiment that holds a
/// coronagraph fills it from its own config: [`CoronagraphConfig::kind_options`], the SCC's).
#[derive(Debug, Clone, PartialEq)]
pub struct KindOptions {
    /// Side of the image, pixels.
    pub image_size: usize,
    /// The vortex (`kind = "vortex"`; its charge).
    pub vortex: VortexConfig,
    /// Precision of the APLC's final image FFT.
    pub precision: FloatPrecision,
}

/// A kind's constructor of its monochromatic coronagraph.
pub type Constructor = fn(&KindOptions, &CoronagraphParts) -> Result<Box<dyn Coronagraph>>;

/// A kind's constructor of its coronagraph over a band.
pub type BandConstructor =
    fn(&KindOptions, &CoronagraphParts, Bandpass) -> Result<BroadbandCoronagraph>;

/// One entry of the registry.
pub struct KindEntry {
    /// The config's spelling (`kind = "..."`), the coronagraph's [`Coronagraph::kind`].
    pub name: &'static str,
    /// Whether the kind designs the APLC's apodizer and uses its focal mask.
    pub uses_apodizer: bool,
    /// The monochromatic constructor.
    pub build: Constructor,
    /// The band constructor, for the kinds that have one.
    pub build_band: Option<BandConstructor>,
}

/// The registry: every coronagraph kind, its spelling and constructors (the one list).
pub const KINDS: &[KindEntry] = &[
    KindEntry {
        name: "aplc",
        uses_apodizer: true,
        build: |c, p| Ok(Box::new(aplc(c, p)?)),
        build_band: Some(|c, p, b| Ok(BroadbandCoronagraph::aplc(aplc(c, p)?, b)?)),
    },
    KindEntry {
        name: "vortex",
        uses_apodizer: false,
        build: |c, p| Ok(Box::new(vortex(c, p)?)),
        build_band: Some(|c, p, b| Ok(BroadbandCoronagraph::vortex(vortex(c, p)?, b)?)),
    },
    KindEntry {
        name: "perfect",
        uses_apodizer: false,
        build: |c, p| {
            Ok(Box::new(PerfectCoronagraph::new(
                pupil_mask(p)?,
                c.image_size,
            )?))
        },
        build_band: None,
    },
    KindEntry {
        name: "fqpm",
        uses_apodizer: false,
        build: |c, p| Ok(Box::new(fqpm(c, p)?)),
        build_band: None,
    },
];

/// The registry entry spelled `name`; an error lists the spellings.
pub fn kind_entry(name: &str) -> Result<&'static KindEntry> {
    KINDS.iter().find(|k| k.name == name).ok_or_else(|| {
        let names: Vec<&str> = KINDS.iter().map(|k| k.name).collect();
        config_error("kind", name, format!("one of {}", names.join(", ")))
    })
}

/// The registry entry of a config kind.
pub fn entry(kind: CoronagraphKind) -> &'static KindEntry {
    kind_entry(kind.name()).expect("every config kind is in the registry")
}

fn pupil_mask(parts: &CoronagraphParts) -> Result<AmplitudeMask> {
    Ok(AmplitudeMask::new(parts.grid, parts.pupil.clone())?)
}

fn aplc(c: &KindOptions, p: &CoronagraphParts) -> Result<Aplc> {
    let aplc = Aplc::new(
        pupil_mask(p)?,
        p.apodizer.clone(),
        p.focal_mask.clone(),
        p.lyot_stop.clone(),
        c.image_size,
    )?;
    Ok(aplc.with_precision(c.precision.into())?)
}

fn vortex(c: &KindOptions, p: &CoronagraphParts) -> Result<Vortex> {
    let charge = c.vortex.charge;
    let sampling = VortexSampling::default();
    let stop = p.lyot_stop.clone();
    Ok(Vortex::new(
        pupil_mask(p)?,
        charge,
        sampling,
        stop,
        c.image_size,
    )?)
}

/// The four-quadrant phase mask of a config (`kind = "fqpm"`): the pupil and the Lyot stop of
/// `parts` (entrance grid), the vortex's default multi-scale sampling.
pub fn fqpm(c: &KindOptions, p: &CoronagraphParts) -> Result<Fqpm> {
    Ok(Fqpm::new(
        pupil_mask(p)?,
        VortexSampling::default(),
        p.lyot_stop.clone(),
        c.image_size,
    )?)
}

impl AplcConfig {
    /// The parts of coronagraph `kind` (registry name) from this `[coronagraph]` table on a
    /// pupil of `pupil_pixels` (grey at `supersampling`): the pupil, the Lyot stop (the APLC's
    /// on a `lyot_pixels` grid, default the pupil's; the others' on the entrance grid) and, for
    /// the kinds that use it, the designed apodizer (module docs). The caller validates.
    pub fn parts(
        &self,
        kind: &str,
        pupil_pixels: usize,
        supersampling: usize,
        lyot_pixels: Option<usize>,
    ) -> Result<CoronagraphParts> {
        let entry = kind_entry(kind)?;
        let grid = Grid::pupil_across(pupil_pixels)?;
        let (pupil, aperture) = self.pupil.build(&grid, supersampling)?;
        let lyot_grid = if entry.uses_apodizer {
            lyot_grid_for(&grid, lyot_pixels.unwrap_or(pupil_pixels))?
        } else {
            grid
        };
        let lyot_stop = self.build_lyot_stop(&lyot_grid, aperture.as_ref(), supersampling)?;
        let focal_mask = self.focal_mask.build()?;
        let t0 = Instant::now();
        let (apodizer, design) = if entry.uses_apodizer {
            let pupil_mask = AmplitudeMask::new(grid, pupil.clone())?;
            self.apodizer.build(&pupil_mask, &focal_mask)?
        } else {
            (Apodizer::clear(grid), None)
        };
        Ok(CoronagraphParts {
            grid,
            pupil,
            aperture,
            design,
            design_seconds: if entry.uses_apodizer {
                t0.elapsed().as_secs_f64()
            } else {
                0.0
            },
            apodizer,
            focal_mask,
            lyot_stop,
        })
    }
}

impl CoronagraphConfig {
    /// The parts of the config's coronagraph `kind` (registry name), validated first
    /// ([`AplcConfig::parts`] of its `[coronagraph]` table).
    pub fn parts(&self, kind: &str) -> Result<CoronagraphParts> {
        self.validate()?;
        self.coronagraph.parts(
            kind,
            self.pupil_pixels,
            self.supersampling.get(),
            self.lyot_pixels,
        )
    }

    /// The settings of this config a kind's constructor reads.
    pub fn kind_options(&self) -> KindOptions {
        KindOptions {
            image_size: self.image_size,
            vortex: self.vortex.clone().unwrap_or_default(),
            precision: self.precision,
        }
    }

    /// The config's coronagraph through the registry (its `kind`), with the parts it was
    /// built from.
    pub fn coronagraph(&self) -> Result<(Box<dyn Coronagraph>, CoronagraphParts)> {
        let entry = entry(self.kind);
        let parts = self.parts(entry.name)?;
        Ok(((entry.build)(&self.kind_options(), &parts)?, parts))
    }
}
