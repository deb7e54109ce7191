//! The validation of the `snwfc coronagraph` configuration (paper section 3): the declared
//! bounds of every numeric field ([`BOUNDS`], the README's "Validated parameters"), checked by
//! [`CoronagraphConfig::validate`] before anything is built; each error names the field by its
//! TOML key path (`aberrations.amplitude_rms`) and the allowed range.

use super::aplc::{lyot_outer_bound, APLC_MASK_BOUNDS, APLC_STOP_BOUNDS, SEGMENTED_STOP_BOUNDS};
use super::config::{
    AberrationConfig, ContrastConfig, CoronagraphConfig, CoronagraphKind, VortexConfig,
};
use crate::bounds::{check, declare_bounds, Bound, End};
use crate::error::{config_error, Result};
use optics_core::PowerLawScreen;

pub use crate::quantities::Wavelength;

declare_bounds! {
    /// The bounds of the experiment's own fields (the `[coronagraph]` table's are
    /// [`APLC_MASK_BOUNDS`] and [`APLC_STOP_BOUNDS`]; [`BOUNDS`] lists them all).
    pub TOP_BOUNDS {
        WAVELENGTH = crate::quantities::WAVELENGTH;
        PUPIL_PIXELS = Bound::int(
            "pupil_pixels",
            Closed(8.0),
            ClosedCoupled(2048.0),
            "px (the aberration screens are drawn on 4 × pupil_pixels ≤ 8192 samples)"
        );
        IMAGE_SIZE = Bound::int("image_size", Depends("pupil_pixels", true), Closed(16384.0), "px");
        SUPERSAMPLING: Supersampling = Bound::int("supersampling", Closed(1.0), Closed(64.0), "sub-pixels per pixel side");
        LYOT_PIXELS = Bound::int(
            "lyot_pixels",
            Depends("pupil_pixels", true),
            Depends("image_size", true),
            "px (parity of pupil_pixels)"
        );
    }
}

declare_bounds! {
    /// The bounds of `[aberrations]` and `[contrast]`.
    pub ABERRATION_BOUNDS {
        PHASE_RMS = crate::quantities::PHASE_RMS;
        AMPLITUDE_RMS = crate::quantities::AMPLITUDE_RMS;
        EXPONENT = crate::quantities::EXPONENT;
        ACTUATORS = Bound::int("aberrations.n_actuators", Closed(1.0), Closed(256.0), "actuators");
        ZERNIKES = crate::quantities::ZERNIKES;
        BIN_WIDTH = Bound::real(
            "contrast.bin_width_lambda_d",
            Closed(0.01),
            Depends("max_radius_lambda_d", true),
            "λ/D"
        );
        MAX_RADIUS = Bound::real(
            "contrast.max_radius_lambda_d",
            Depends("bin_width_lambda_d", true),
            Closed(10000.0),
            "λ/D"
        );
    }
}

declare_bounds! {
    /// The bounds of the `[vortex]` table (`kind = "vortex"`).
    pub VORTEX_BOUNDS {
        CHARGE = Bound::int("vortex.charge", Closed(2.0), Closed(6.0), "even topological charge (2, 4, 6)");
    }
}

/// The smallest pupil the vortex takes: its first window (8 lambda/D) must fit half the
/// focal field's half-width, `pupil_pixels / 4` lambda/D.
pub const VORTEX_MIN_PUPIL_PIXELS: usize = 32;

/// The Lyot stop's outer diameter in `snwfc coronagraph`: at most the Lyot grid,
/// `lyot_pixels/pupil_pixels` D across.
const LYOT_OUTER: Bound = lyot_outer_bound(End::Depends("lyot_pixels/pupil_pixels", true));

/// Every bound of `snwfc coronagraph`, in the README's order: the experiment's own, the
/// `[coronagraph]` table's, the aberrations' and the contrast curve's.
pub const BOUNDS: &[&[Bound]] = &[
    TOP_BOUNDS,
    APLC_MASK_BOUNDS,
    &[LYOT_OUTER],
    APLC_STOP_BOUNDS,
    SEGMENTED_STOP_BOUNDS,
    VORTEX_BOUNDS,
    ABERRATION_BOUNDS,
];

impl CoronagraphConfig {
    /// Checks every field (the library constructors check the rest when building); the error
    /// names the field by its TOML key path.
    pub fn validate(&self) -> Result<()> {
        let w = self.wavelength_m.get();
        crate::null::optional_bandpass(&self.bandpass, w)?;
        PUPIL_PIXELS.check_int(self.pupil_pixels)?;
        let lyot = self.lyot_pixels.unwrap_or(self.pupil_pixels);
        if let Some(l) = self.lyot_pixels {
            if !(l >= self.pupil_pixels && l <= self.image_size && (l - self.pupil_pixels) % 2 == 0)
            {
                return Err(config_error(
                    LYOT_PIXELS.key,
                    l,
                    format!(
                        "an integer in [pupil_pixels = {}, image_size = {}] of the parity of \
                         pupil_pixels",
                        self.pupil_pixels, self.image_size
                    ),
                ));
            }
        }
        let lo = self.pupil_pixels.max(lyot);
        IMAGE_SIZE.check_int(self.image_size)?;
        check(
            self.image_size >= lo,
            IMAGE_SIZE.key,
            self.image_size,
            &format!("an integer in [pupil_pixels (or lyot_pixels) = {lo}, 16384]"),
        )?;
        // The image field of view is 1 / dx = pupil_pixels lambda/D wide.
        self.coronagraph
            .validate_with_segmented(self.pupil_pixels, lyot as f64 / self.pupil_pixels as f64)?;
        self.validate_vortex(lyot)?;
        self.aberrations.validate()?;
        let rad = self.phase_rms_rad();
        check(
            rad.is_finite(),
            PHASE_RMS.key,
            self.aberrations.phase_rms_nm,
            &format!("finite and >= 0, and finite in radians at wavelength_m = {w}"),
        )?;
        self.contrast.validate()
    }
}

impl CoronagraphConfig {
    /// Checks `[vortex]` (the charge) and, for `kind = "vortex"`, the Lyot grid (the vortex's
    /// stop is on the entrance grid) and the smallest pupil.
    fn validate_vortex(&self, lyot: usize) -> Result<()> {
        if !super::registry::entry(self.kind).uses_apodizer {
            let name = self.kind.name();
            check(
                lyot == self.pupil_pixels,
                LYOT_PIXELS.key,
                lyot,
                &format!(
                    "pupil_pixels = {} with kind = \"{name}\" (its stop is on the entrance grid)",
                    self.pupil_pixels
                ),
            )?;
        }
        validate_kind(self.kind, self.vortex.as_ref(), self.pupil_pixels)
    }
}

/// The checks of a coronagraph `kind` every experiment that holds one shares: a `[vortex]`
/// table's charge wherever it is (it is read only with `kind = "vortex"`) and, for the kinds
/// without the APLC's apodizer (vortex, FQPM: the multi-scale focal mask, whose refinement
/// window needs the field), the smallest pupil.
pub fn validate_kind(
    kind: CoronagraphKind,
    vortex: Option<&VortexConfig>,
    pupil_pixels: usize,
) -> Result<()> {
    let charge = vortex.cloned().unwrap_or_default().charge;
    CHARGE.check_int(charge as usize)?;
    check(
        charge % 2 == 0,
        CHARGE.key,
        charge as usize,
        "2, 4 or 6 (an even charge: only those reject an on-axis star)",
    )?;
    if super::registry::entry(kind).uses_apodizer {
        return Ok(());
    }
    check(
        pupil_pixels >= VORTEX_MIN_PUPIL_PIXELS,
        PUPIL_PIXELS.key,
        pupil_pixels,
        &format!(
            "at least {VORTEX_MIN_PUPIL_PIXELS} with kind = \"{}\"",
            kind.name()
        ),
    )
}

impl AberrationConfig {
    /// Checks `aberrations.*`.
    pub fn validate(&self) -> Result<()> {
        PHASE_RMS.check(self.phase_rms_nm)?;
        AMPLITUDE_RMS.check(self.amplitude_rms)?;
        EXPONENT.check(self.exponent)?;
        ACTUATORS.check_int(self.n_actuators)?;
        ZERNIKES.check_int(self.zernikes_removed)
    }

    /// The power-law screen of `rms` (radians or fractional amplitude) over the configured band.
    pub fn screen(&self, rms: f64) -> Result<PowerLawScreen> {
        self.validate()?;
        let band = self.rms_band.band(self.n_actuators);
        Ok(PowerLawScreen::new(self.exponent, rms)?.with_band(band)?)
    }
}

impl ContrastConfig {
    /// Checks `contrast.*`.
    pub fn validate(&self) -> Result<()> {
        let (w, r) = (self.bin_width_lambda_d, self.max_radius_lambda_d);
        BIN_WIDTH.check(w)?;
        check(
            !r.is_finite() || w <= r,
            BIN_WIDTH.key,
            w,
            "finite, in [0.01, max_radius_lambda_d] lambda/D",
        )?;
        MAX_RADIUS.check(r)?;
        check(
            r >= w,
            MAX_RADIUS.key,
            r,
            "finite, in [bin_width_lambda_d, 10000] lambda/D",
        )
    }
}
