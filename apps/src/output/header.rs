//! The one FITS header builder of every image the CLI writes (FITS standard 4.0, WCS papers I
//! and II): the plane's world coordinates, the data unit and its normalisation, and the
//! provenance cards.
//!
//! - Focal planes (images of the star, paper eq. 1 and Fig. 2): a linear WCS whose reference
//!   pixel `CRPIXi` is the optical axis of the [`Grid`] the optics computed the image on
//!   (`origin + 1`: FITS pixels are 1-based), in arcseconds (`CUNITi = 'arcsec'`) when the
//!   wavelength and the pupil diameter are known, else in lambda/D; and always the alternate
//!   WCS `L` in lambda/D (`CTYPE1L`, `CDELT1L`, `CNAME1L`, ...). POPPY's cards where they apply:
//!   `WAVELEN`, `DIAM`, `DIFFLMT` (lambda/D, arcsec), `PIXELSCL` (arcsec per pixel) and
//!   `OVERSAMP` (pixels per lambda/D).
//! - Pupil planes (pupil, apodizer, Lyot stop, phase maps): the same in metres when the
//!   diameter is known (`PIXELSCL` in metres per pixel, POPPY's pupil convention), with the
//!   alternate WCS `D` in pupil diameters.
//! - `BUNIT` is a FITS unit (`rad`) or empty for a dimensionless quantity, and `BNORM` says
//!   what the values are relative to (contrast is a normalisation, not a unit).
//! - [`Provenance`]: `DATE` (UTC; `SOURCE_DATE_EPOCH` when set, for byte-identical
//!   reruns), `CREATOR` with the version, `CONFHASH` (BLAKE3 of the config as parsed).
//!   `CHECKSUM` / `DATASUM` are stamped last, by [`super::fits::fits_bytes`].

use anyhow::Result;
use optics_core::Grid;
use serde::Serialize;

/// Arcseconds per radian.
const ARCSEC_PER_RAD: f64 = 180.0 * 3600.0 / std::f64::consts::PI;

/// A FITS header card value.
#[derive(Debug, Clone, PartialEq)]
pub enum HeaderValue {
    /// A real number.
    Float(f64),
    /// An integer.
    Int(i64),
    /// A string.
    Text(String),
    /// A logical.
    Bool(bool),
}

/// One header card.
#[derive(Debug, Clone, PartialEq)]
pub struct HeaderCard {
    /// Keyword, 1-8 characters of `A-Z0-9_-`.
    pub keyword: String,
    /// Value.
    pub value: HeaderValue,
    /// Comment shown after the value.
    pub comment: String,
}

impl HeaderCard {
    fn new(keyword: impl Into<String>, value: HeaderValue, comment: impl Into<String>) -> Self {
        Self {
            keyword: keyword.into(),
            value,
            comment: comment.into(),
        }
    }
    /// A real-valued card.
    pub fn float(keyword: impl Into<String>, value: f64, comment: impl Into<String>) -> Self {
        Self::new(keyword, HeaderValue::Float(value), comment)
    }
    /// A string card.
    pub fn text(keyword: impl Into<String>, value: impl Into<String>, comment: &str) -> Self {
        Self::new(keyword, HeaderValue::Text(value.into()), comment)
    }
    /// A logical card.
    pub fn logical(keyword: impl Into<String>, value: bool, comment: &str) -> Self {
        Self::new(keyword, HeaderValue::Bool(value), comment)
    }
    /// An integer card.
    pub fn int(keyword: impl Into<String>, value: i64, comment: &str) -> Self {
        Self::new(keyword, HeaderValue::Int(value), comment)
    }
}

/// What the pixel values are: `BUNIT` and `BNORM`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Quantity<'a> {
    /// Dimensionless (`BUNIT = ''`), relative to what `BNORM` says (e.g. "intensity / peak").
    Dimensionless(&'a str),
    /// A FITS unit (`BUNIT`, e.g. `rad`) and a description (`BNORM`).
    Unit(&'a str, &'a str),
}

/// The cards of one FITS image: world coordinates, unit, experiment cards; [`Provenance`] and
/// the checksums are added when the file is written.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Header {
    cards: Vec<HeaderCard>,
}

impl Header {
    /// No coordinates (a table-like image such as a mask of subapertures).
    pub fn new() -> Self {
        Self::default()
    }

    /// A focal-plane image sampled on `grid` (pixels of `grid.pixel_scale()` lambda/D, the
    /// star at index `grid.origin()` along both axes) at `wavelength_m` (the grid's reference
    /// wavelength instead when it is fixed in angle), behind a pupil of `diameter_m` metres
    /// when known (module docs).
    pub fn focal(grid: &Grid, wavelength_m: f64, diameter_m: Option<f64>) -> Self {
        let s = grid.pixel_scale();
        let mut h = Self::new();
        h.push(HeaderCard::float("WAVELEN", wavelength_m, "wavelength (m)"));
        h.push(HeaderCard::float(
            "OVERSAMP",
            1.0 / s,
            "pixels per lambda/D (POPPY oversampling)",
        ));
        h.push(HeaderCard::float("BEAMRAT", 1.0 / s, "pixels per lambda/D"));
        let axis = grid.origin() + 1.0;
        match diameter_m {
            Some(d) => {
                // A grid fixed in angle counts its pixels in lambda_ref/D.
                let lambda = grid.reference_wavelength().unwrap_or(wavelength_m);
                let lambda_d = lambda / d * ARCSEC_PER_RAD;
                h.push(HeaderCard::float("DIAM", d, "pupil diameter (m)"));
                h.push(HeaderCard::float("DIFFLMT", lambda_d, "lambda/D (arcsec)"));
                h.push(HeaderCard::float(
                    "PIXELSCL",
                    s * lambda_d,
                    "arcsec per pixel",
                ));
                h.linear_wcs("", "star offset", axis, s * lambda_d, Some("arcsec"));
            }
            None => h.linear_wcs("", "star offset", axis, s, None),
        }
        h.wcs_name(
            "",
            if diameter_m.is_some() {
                "sky offset"
            } else {
                "lambda/D"
            },
        );
        h.linear_wcs("L", "star offset (lambda/D)", axis, s, None);
        h.wcs_name("L", "lambda/D");
        h
    }

    /// A pupil-plane map sampled on `grid` (pixels of `grid.pixel_scale()` D, the pupil centre
    /// at index `grid.origin()`), for a pupil of `diameter_m` metres when known.
    pub fn pupil(grid: &Grid, diameter_m: Option<f64>) -> Self {
        let s = grid.pixel_scale();
        let axis = grid.origin() + 1.0;
        let mut h = Self::new();
        match diameter_m {
            Some(d) => {
                h.push(HeaderCard::float("DIAM", d, "pupil diameter (m)"));
                h.push(HeaderCard::float("PIXELSCL", s * d, "m per pixel"));
                h.linear_wcs("", "pupil position", axis, s * d, Some("m"));
                h.wcs_name("", "metres");
            }
            None => {
                h.linear_wcs("", "pupil position (D)", axis, s, None);
                h.wcs_name("", "pupil diameters");
            }
        }
        h.linear_wcs("D", "pupil position (D)", axis, s, None);
        h.wcs_name("D", "pupil diameters");
        h
    }

    /// Sets `BUNIT` and `BNORM`.
    pub fn quantity(mut self, q: Quantity) -> Self {
        let (unit, what) = match q {
            Quantity::Dimensionless(what) => ("", what),
            Quantity::Unit(unit, what) => (unit, what),
        };
        self.push(HeaderCard::text(
            "BUNIT",
            unit,
            "FITS unit ('' = dimensionless)",
        ));
        self.push(HeaderCard::text("BNORM", what, "what the values are"));
        self
    }

    /// Adds `cards` (experiment cards).
    pub fn with(mut self, cards: impl IntoIterator<Item = HeaderCard>) -> Self {
        for c in cards {
            self.push(c);
        }
        self
    }

    /// The cards, in order.
    pub fn cards(&self) -> &[HeaderCard] {
        &self.cards
    }

    /// The value of `keyword`, if set.
    #[cfg(test)]
    pub fn get(&self, keyword: &str) -> Option<&HeaderValue> {
        self.cards
            .iter()
            .find(|c| c.keyword == keyword)
            .map(|c| &c.value)
    }

    /// The third axis of a cube of per-wavelength images: a linear spectral WCS (`CTYPE3 =
    /// 'WAVE'`, `CUNIT3 = 'm'`, plane 1 at `start`, `step` per plane, for the primary and the
    /// `L` WCS) when the wavelengths are uniformly spaced (`Some((start, step))`); for an
    /// explicit list, one `WAVEnnn` card per plane instead (no spectral WCS). Either way, one
    /// `WGHTnnn` card per plane gives the normalised weight.
    pub fn wavelength_axis(mut self, uniform: Option<(f64, f64)>, samples: &[(f64, f64)]) -> Self {
        if let Some((start, step)) = uniform {
            for alt in ["", "L"] {
                self.push(HeaderCard::text(
                    format!("CTYPE3{alt}"),
                    "WAVE",
                    "wavelength",
                ));
                self.push(HeaderCard::text(format!("CUNIT3{alt}"), "m", ""));
                self.push(HeaderCard::float(
                    format!("CRPIX3{alt}"),
                    1.0,
                    "first plane",
                ));
                self.push(HeaderCard::float(
                    format!("CRVAL3{alt}"),
                    start,
                    "wavelength (m)",
                ));
                self.push(HeaderCard::float(
                    format!("CDELT3{alt}"),
                    step,
                    "m per plane",
                ));
            }
        }
        for (k, &(lambda, weight)) in samples.iter().enumerate() {
            if uniform.is_none() {
                self.push(HeaderCard::float(
                    format!("WAVE{:03}", k + 1),
                    lambda,
                    "plane's wavelength (m)",
                ));
            }
            self.push(HeaderCard::float(
                format!("WGHT{:03}", k + 1),
                weight,
                "plane's normalised weight",
            ));
        }
        self
    }

    /// Adds a card, replacing an earlier one of the same keyword.
    fn push(&mut self, card: HeaderCard) {
        match self.cards.iter_mut().find(|c| c.keyword == card.keyword) {
            Some(c) => *c = card,
            None => self.cards.push(card),
        }
    }

    /// A linear WCS `alt` ('' = primary) on both axes: reference pixel `crpix` (1-based) at
    /// world 0, `cdelt` per pixel, unit `cunit` (none: dimensionless).
    fn linear_wcs(&mut self, alt: &str, name: &str, crpix: f64, cdelt: f64, cunit: Option<&str>) {
        for (i, axis) in [(1, "x"), (2, "y")] {
            let ctype = if i == 1 { "XOFFSET" } else { "YOFFSET" };
            self.push(HeaderCard::text(format!("CTYPE{i}{alt}"), ctype, "linear"));
            self.push(HeaderCard::text(
                format!("CNAME{i}{alt}"),
                format!("{axis} {name}"),
                "",
            ));
            self.push(HeaderCard::float(
                format!("CRPIX{i}{alt}"),
                crpix,
                "reference pixel (1-based): the optical axis",
            ));
            self.push(HeaderCard::float(format!("CRVAL{i}{alt}"), 0.0, ""));
            self.push(HeaderCard::float(
                format!("CDELT{i}{alt}"),
                cdelt,
                "per pixel",
            ));
            if let Some(u) = cunit {
                self.push(HeaderCard::text(format!("CUNIT{i}{alt}"), u, ""));
            }
        }
    }

    fn wcs_name(&mut self, alt: &str, name: &str) {
        self.push(HeaderCard::text(format!("WCSNAME{alt}"), name, ""));
    }
}

/// The provenance cards of every FITS file of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance {
    /// `DATE`: `YYYY-MM-DDThh:mm:ss`, UTC.
    pub date: String,
    /// `CONFHASH`: BLAKE3 (hex) of the config as parsed, in its JSON form.
    pub config_hash: String,
}

impl Provenance {
    /// The provenance of a run of `config`, now (or at `SOURCE_DATE_EPOCH`, seconds since
    /// 1970, when that variable is set: reproducible outputs).
    pub fn new<C: Serialize>(config: &C) -> Result<Self> {
        let json = serde_json::to_vec(config)?;
        let seconds = match std::env::var("SOURCE_DATE_EPOCH") {
            Ok(s) => s.trim().parse::<u64>().map_err(|_| {
                crate::failure::BadInput(format!(
                    "SOURCE_DATE_EPOCH = {s:?} is out of range: allowed an integer number of seconds >= 0"
                ))
            })?,
            Err(_) => std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
        };
        Ok(Self {
            date: utc_date(seconds),
            config_hash: blake3::hash(&json).to_hex().to_string(),
        })
    }

    /// The cards: `DATE`, `CREATOR`, `CONFHASH`.
    pub fn cards(&self) -> Vec<HeaderCard> {
        vec![
            HeaderCard::text("DATE", self.date.clone(), "file creation date (UTC)"),
            HeaderCard::text(
                "CREATOR",
                concat!("snwfc ", env!("CARGO_PKG_VERSION")),
                "program that wrote the file",
            ),
            HeaderCard::text("CONFHASH", self.config_hash.clone(), "BLAKE3 of the config"),
        ]
    }
}

/// `YYYY-MM-DDThh:mm:ss` of `seconds` after 1970-01-01T00:00:00 UTC (the proleptic Gregorian
/// calendar; days to civil date after H. Hinnant's `civil_from_days`).
fn utc_date(seconds: u64) -> String {
    let days = (seconds / 86_400) as i64;
    let rem = seconds % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_of_known_instants() {
        assert_eq!(utc_date(0), "1970-01-01T00:00:00");
        // 2000-02-29T12:34:56Z: a leap day of a century leap year.
        assert_eq!(utc_date(951_827_696), "2000-02-29T12:34:56");
        // 2026-12-18T00:00:00Z = 20805 days.
        assert_eq!(utc_date(20_805 * 86_400), "2026-12-18T00:00:00");
    }

    #[test]
    fn focal_wcs_puts_the_star_on_the_grid_axis() {
        for n in [63, 64] {
            let g = Grid::focal(n, 0.25).unwrap();
            let h = Header::focal(&g, 1.65e-6, Some(7.77));
            assert_eq!(
                h.get("CRPIX1L"),
                Some(&HeaderValue::Float(g.origin() + 1.0))
            );
            let Some(HeaderValue::Float(cdelt)) = h.get("CDELT1") else {
                panic!("CDELT1")
            };
            // One lambda/D at 1.65 um on 7.77 m is 43.80 mas (1.65e-6 / 7.77 rad).
            assert!((cdelt / 0.25 - 0.043_801).abs() < 1e-6, "{cdelt}");
            assert_eq!(h.get("CUNIT1"), Some(&HeaderValue::Text("arcsec".into())));
        }
    }
}
