//! The physics of a nulling run (paper section 2.1-2.2): the anti-speckle's geometry
//! (`k_anti = k_speckle - k_spot`), its initial amplitude (eq. 1, or the exact first-order
//! Jacobi-Anger cancellation), the rings of the Airy pattern, and the measurement: the exact,
//! fast focal field of [`NullEngine`] and the full-size images of [`NullSetup`].

use super::bandpass::BandpassConfig;
use super::config::{FigureOfMerit, InitialAmplitude, NullConfig};
use crate::error::{config_error, Result};
use crate::instrument::{Camera, Instrument};
use dm::{Origin, SineWave, SineWaveSet};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::bessel::{bessel_j_all, j0, j1};
use optics_core::{
    disc_points, ensure_finite, AmplitudeMask, Bandpass, FocalPoints, Grid, Operator, System,
    Wavefront,
};
use serde::Serialize;
use std::f64::consts::PI;

/// The anti-speckle's `(cpa, angle_deg)`: `k_anti = k_speckle - k_spot` exactly, so its copy
/// around the spot lands on the speckle (Table 1 rounds this to 2.0 / 135 and 2.4 / 142).
pub fn anti_speckle_geometry(spot: &SineWave, speckle: &SineWave) -> (f64, f64) {
    let (sx, sy) = spot.wave_vector();
    let (kx, ky) = speckle.wave_vector();
    let (ax, ay) = (kx - sx, ky - sy);
    // wave_vector = cpa (cos a, -sin a)
    ((ax * ax + ay * ay).sqrt(), (-ay).atan2(ax).to_degrees())
}

/// The point of interest (lambda/D): where the speckle's `+1` copy lands.
pub fn point_of_interest(_spot: &SineWave, speckle: &SineWave) -> (f64, f64) {
    speckle.copy_position()
}

/// The anti-speckle amplitude that cancels the speckle to first order in the cross terms of
/// the Jacobi-Anger expansion: `J1(a_spot) J1(a) = J1(a_speckle) J0(a_spot) J0(a)`, solved for
/// `a` by bisection on `J1(a)/J0(a)` over `(0, 2.4)` (below the first zero of `J0`). Returns
/// `None` when no solution exists there.
pub fn bessel_amplitude(a_spot: f64, a_speckle: f64) -> Option<f64> {
    let target = j1(a_speckle) * j0(a_spot) / j1(a_spot);
    if !(target.is_finite() && target > 0.0) {
        return None;
    }
    let g = |a: f64| j1(a) / j0(a) - target;
    let (mut lo, mut hi) = (0.0, 2.4);
    if g(hi) < 0.0 {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Eq. 1 as printed, with `f = 1`: `a_speckle sqrt(im_spot / im_speckle)`, `im` the intensities
/// of the spot's copy and of the point of interest in the spot+speckle image.
pub fn eq1_amplitude(a_speckle: f64, im_spot: f64, im_speckle: f64) -> f64 {
    a_speckle * (im_spot / im_speckle).sqrt()
}
/// Contrast at the point of interest under the three figures of merit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Contrasts {
    /// At the exact point.
    pub point: f64,
    /// At the nearest image pixel.
    pub pixel: f64,
    /// Mean over the disc.
    pub disc: f64,
}

impl Contrasts {
    /// The contrasts from the intensities at [`NullEngine`]'s evaluation points (0 = axis,
    /// 1 = exact point, 2 = nearest pixel, 3.. = disc), each over the on-axis one.
    pub fn of_intensities(i: &[f64]) -> Self {
        let peak = i[0];
        let disc = i[3..].iter().sum::<f64>() / (i.len() - 3) as f64;
        Contrasts {
            point: i[1] / peak,
            pixel: i[2] / peak,
            disc: disc / peak,
        }
    }

    /// The value of one figure of merit.
    pub fn get(&self, fom: FigureOfMerit) -> f64 {
        match fom {
            FigureOfMerit::Point => self.point,
            FigureOfMerit::Pixel => self.pixel,
            FigureOfMerit::Disc => self.disc,
        }
    }
}

/// The largest Jacobi-Anger order [`jacobi_anger_order`] returns (its search's cap).
pub const MAX_JACOBI_ANGER_ORDER: i32 = 10_000;

/// The largest anti-speckle amplitude, radians at the wavelength it is propagated at, that a
/// nulling run expands: `scan.fudge_max` times the initial amplitude at `wavelength_m`
/// ([`NullSetup::new`]), and that amplitude times `wavelength_m / lambda` at every wavelength
/// `lambda` of a `[bandpass]` ([`check_band_amplitude`]). The engines' work and memory grow
/// with the expansion's order ([`jacobi_anger_order`]: 19 at Table 1's 1.77 rad, 0.883 times
/// the paper's largest fudge factor 2; 54 at 20 rad).
pub const MAX_ANTI_SPECKLE_RAD: f64 = 20.0;

/// The order where the Jacobi-Anger expansion of an anti-speckle of amplitude up to `a_max`
/// radians is truncated: the first `n > a_max` whose bound `|J_n(a)| <= (a / 2)^n / n!`
/// (DLMF 10.14.4, real `a`, `n >= 0`) is at most 1e-17, so every dropped order is below it
/// (the bound falls with `n` there); the engines take two more orders for margin. One function
/// for the engines and for the memory estimates that count their kernels ([`crate::memory`]).
///
/// The bound, not [`optics_core::bessel::bessel_j`] itself: the trapezoid rule's rounding leaves `|J_n|` at about
/// 1e-17 for every `n >> a`, so a loop on `|bessel_j(n, a)| > 1e-17` stopped at a random
/// order (15 at the lab's `a0 = 0.883`, but 66 to 1102 at `a0 lambda_ref / lambda_k` for the
/// wavelengths of a 10% band, 93 at `2 a0` where the bound stops at 19), so the engines'
/// kernels were up to 70 times larger than the expansion needs and their memory was not
/// monotonic in the band's sampling.
///
/// The order is at most [`MAX_JACOBI_ANGER_ORDER`], which the search reaches from about 7000
/// rad on; an amplitude of that many radians or more, NaN or an infinity gets the cap at once
/// (a count the memory estimates can still add up; it once wrapped `i32` to a negative order).
/// The bound does not hold at the cap, but no engine expands such an amplitude: every run keeps
/// the anti-speckle within [`MAX_ANTI_SPECKLE_RAD`] at each wavelength it propagates (order 54).
pub fn jacobi_anger_order(a_max: f64) -> i32 {
    let a = a_max.abs();
    if a.is_nan() || a >= f64::from(MAX_JACOBI_ANGER_ORDER - 1) {
        return MAX_JACOBI_ANGER_ORDER;
    }
    let mut n_max = a.ceil() as i32 + 1;
    // log10 of (a / 2)^n / n! at n = n_max, then one factor a / (2 (n + 1)) per order.
    let mut log_bound = (1..=n_max)
        .map(|k| (0.5 * a).log10() - (k as f64).log10())
        .sum::<f64>();
    while log_bound > -17.0 && n_max < MAX_JACOBI_ANGER_ORDER {
        n_max += 1;
        log_bound += (0.5 * a).log10() - (n_max as f64).log10();
    }
    n_max
}

/// Refuses a `[bandpass]` (`table`, giving `band`) at whose shortest wavelength the
/// anti-speckle, `a_max` radians at the band's centre (the caller holds it within the bound
/// there), would pass [`MAX_ANTI_SPECKLE_RAD`]: its phase at `lambda` is
/// `a_max lambda_ref / lambda`. The error names the field that sets that wavelength (the
/// explicit list's shortest element, or a uniform band's fractional width) and its allowed
/// range.
pub fn check_band_amplitude(table: &BandpassConfig, band: &Bandpass, a_max: f64) -> Result<()> {
    let centre = band.centre();
    let (index, shortest) =
        band.wavelengths()
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |best, (i, l)| if l < best.1 { (i, l) } else { best },
            );
    // `shortest >= centre a_max / MAX` written as a product, so no quotient overflows.
    if shortest * MAX_ANTI_SPECKLE_RAD >= centre * a_max {
        return Ok(());
    }
    let why = format!(
        "the anti-speckle's {a_max:.4} rad at wavelength_m, times wavelength_m / lambda, at most \
         {MAX_ANTI_SPECKLE_RAD} rad"
    );
    let lowest = centre * a_max / MAX_ANTI_SPECKLE_RAD;
    if table.wavelengths_m.is_some() {
        return Err(config_error(
            format!("bandpass.wavelengths_m[{index}]"),
            format!("{shortest:e}"),
            format!(">= {lowest:.4e} m ({why})"),
        ));
    }
    // A uniform band's shortest midpoint is `lambda_ref (1 - w (n - 1) / (2 n))` (the centre
    // itself for one sample: no width helps an amplitude already past the bound there).
    let n = band.len() as f64;
    let widest = if band.len() > 1 {
        ((1.0 - a_max / MAX_ANTI_SPECKLE_RAD) * 2.0 * n / (n - 1.0)).max(0.0)
    } else {
        0.0
    };
    Err(config_error(
        "bandpass.fractional_width",
        table.fractional_width,
        format!("<= {widest:.4} with {} samples ({why})", band.len()),
    ))
}

/// Exact, fast focal-field evaluation for a scanned anti-speckle (see the module docs).
pub struct NullEngine {
    /// Evaluation points: 0 = axis, 1 = exact point, 2 = nearest pixel, 3.. = disc.
    points: Vec<(f64, f64)>,
    n_max: i32,
    /// `coeff[k][n + n_max] = e^{2 pi i n k_anti . o} B(u_k - n k_anti)`.
    coeff: Array2<Complex64>,
}

impl NullEngine {
    /// Precomputes the DFT of `base` (the pupil field with spot and speckle) at every point
    /// shifted by `n k_anti`, for `|n| <= n_max`.
    pub fn new(
        grid: &Grid,
        base: &Array2<Complex64>,
        anti: &SineWave,
        origin: Origin,
        points: Vec<(f64, f64)>,
        n_max: i32,
    ) -> Result<Self> {
        let (kx, ky) = anti.wave_vector();
        let off = origin.offset();
        let width = (2 * n_max + 1) as usize;
        let mut shifted = Vec::with_capacity(points.len() * width);
        for &(u, v) in &points {
            for n in -n_max..=n_max {
                shifted.push((u - n as f64 * kx, v - n as f64 * ky));
            }
        }
        ensure_finite("pupil field with the spot and speckle", base)?;
        let fp = FocalPoints::new(grid, &shifted)?;
        let values = fp.field_of(base);
        ensure_finite("focal field at the evaluation points", &values[..])?;
        let coeff = Array2::from_shape_fn((points.len(), width), |(k, i)| {
            let n = i as f64 - n_max as f64;
            values[k * width + i] * Complex64::from_polar(1.0, 2.0 * PI * n * (kx + ky) * off)
        });
        Ok(Self {
            points,
            n_max,
            coeff,
        })
    }

    /// The evaluation points.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// The focal field at every point for anti-speckle amplitude `a` and phase `phi`.
    pub fn fields(&self, a: f64, phi: f64) -> Vec<Complex64> {
        let width = (2 * self.n_max + 1) as usize;
        let j = bessel_j_all(self.n_max as usize, a);
        let step = Complex64::from_polar(1.0, -phi);
        let mut weights = vec![Complex64::default(); width];
        let mut z = Complex64::new(1.0, 0.0); // e^{-i n phi}
        let mid = self.n_max as usize;
        for n in 0..=mid {
            let sign = if n % 2 == 0 { 1.0 } else { -1.0 }; // J_{-n} = (-1)^n J_n
            weights[mid + n] = z * j[n];
            weights[mid - n] = z.conj() * (sign * j[n]);
            z *= step;
        }
        self.coeff
            .outer_iter()
            .map(|row| row.iter().zip(&weights).map(|(c, w)| c * w).sum())
            .collect()
    }

    /// The three contrasts (normalised to the on-axis intensity of the same image).
    pub fn contrasts(&self, a: f64, phi: f64) -> Contrasts {
        let f = self.fields(a, phi);
        let peak = f[0].norm_sqr();
        let disc: f64 = f[3..].iter().map(|c| c.norm_sqr()).sum::<f64>() / (f.len() - 3) as f64;
        Contrasts {
            point: f[1].norm_sqr() / peak,
            pixel: f[2].norm_sqr() / peak,
            disc: disc / peak,
        }
    }
}
/// The pupil-plane optics of the nulling experiment as an [`optics_core::System`]: the grey
/// pupil `amplitude` ([`AmplitudeMask`]), then `waves` (eq. 5, about `origin`) on the DM. The
/// focal plane is reached by a unitary [`optics_core::FftPropagator`] (full images) or by a direct DFT at a
/// few points ([`NullEngine`]).
pub fn pupil_optics(
    grid: &Grid,
    amplitude: &Array2<f64>,
    waves: Vec<SineWave>,
    origin: Origin,
) -> Result<System> {
    let waves = SineWaveSet::new(waves, origin).element(grid)?;
    Ok(System::new(*grid)
        .then(AmplitudeMask::new(*grid, amplitude.clone())?)?
        .then(waves)?)
}

/// The prepared experiment: grid, pupil, waves and the evaluation engine.
pub struct NullSetup {
    /// The validated config.
    pub config: NullConfig,
    /// Pupil grid (pupil pixels across).
    pub grid: Grid,
    /// Grey pupil amplitude.
    pub amplitude: Array2<f64>,
    /// The spot.
    pub spot: SineWave,
    /// The speckle.
    pub speckle: SineWave,
    /// The anti-speckle template (amplitude 0, phase 0).
    pub anti: SineWave,
    /// The point of interest.
    pub poi: (f64, f64),
    /// Spot + speckle pupil field.
    pub base: Array2<Complex64>,
    /// The spot's copy on the point of interest's side, lambda/D.
    pub spot_copy: (f64, f64),
    /// Initial amplitude of the exact first-order cancellation ([`bessel_amplitude`]).
    pub a_bessel: f64,
    /// Initial amplitude of eq. 1 as printed ([`eq1_amplitude`]).
    pub a_eq1: f64,
    /// The initial amplitude the scans start from (per `initial_amplitude`).
    pub a0: f64,
    /// The evaluation engine.
    pub engine: NullEngine,
}

impl NullSetup {
    /// Validates `config` and precomputes everything the scans need.
    pub fn new(config: &NullConfig) -> Result<Self> {
        config.validate()?;
        let p = config.pupil_pixels()?;
        let grid = Grid::pupil_across(p)?;
        let amplitude = pupil::circular_pupil(&grid, config.supersampling.get())?;
        let spot = config.spot.wave("spot")?;
        let speckle = config.speckle.wave("speckle")?;
        let (cpa, angle) = anti_speckle_geometry(&spot, &speckle);
        let anti = SineWave::new(0.0, angle, cpa, 0.0)?;
        let sign = config.side.sign();
        let (kx, ky) = point_of_interest(&spot, &speckle);
        let poi = (sign * kx, sign * ky);
        let origin = config.origin.origin();
        let base = pupil_optics(&grid, &amplitude, vec![spot, speckle], origin)?
            .forward(&Wavefront::flat(grid, config.wavelength_m.get())?)?
            .into_field();
        let q = config.beam_ratio;
        let pixel = ((poi.0 * q).round() / q, (poi.1 * q).round() / q);
        let mut points = vec![(0.0, 0.0), poi, pixel];
        points.extend(disc_points(poi, config.disc_radius_lambda_d, 1.0 / q));

        // Initial amplitudes: exact cancellation, and eq. 1 from the spot+speckle image.
        let a_bessel = bessel_amplitude(spot.amplitude(), speckle.amplitude()).ok_or_else(|| {
            config_error(
                "spot.amplitude_rad/speckle.amplitude_rad",
                format!("{}/{}", spot.amplitude(), speckle.amplitude()),
                "amplitudes for which J1(a_spot) J1(a) = J1(a_speckle) J0(a_spot) J0(a) has a solution a < 2.4 (a_speckle small against a_spot)",
            )
        })?;
        let (sx, sy) = spot.copy_position();
        let spot_copy = (sign * sx, sign * sy);
        let two = FocalPoints::new(&grid, &[(0.0, 0.0), spot_copy, poi])?.field_of(&base);
        let im_spot = two[1].norm_sqr() / two[0].norm_sqr();
        let im_speckle = two[2].norm_sqr() / two[0].norm_sqr();
        ensure_finite("spot and speckle contrasts (eq. 1)", &[im_spot, im_speckle])?;
        let a_eq1 = eq1_amplitude(speckle.amplitude(), im_spot, im_speckle);
        let a0 = match config.initial_amplitude {
            InitialAmplitude::Bessel => a_bessel,
            InitialAmplitude::Eq1 => a_eq1,
        };
        if !(a0.is_finite() && a0 * config.scan.fudge_max <= MAX_ANTI_SPECKLE_RAD) {
            return Err(config_error(
                "scan.fudge_max",
                config.scan.fudge_max,
                format!("fudge_max x initial amplitude {a0} <= {MAX_ANTI_SPECKLE_RAD} rad"),
            ));
        }
        let a_max = a0 * config.scan.fudge_max;
        if let Some(table) = &config.bandpass {
            let band = table.bandpass(config.wavelength_m.get())?;
            check_band_amplitude(table, &band, a_max)?;
        }
        let n_max = jacobi_anger_order(a_max);
        let engine = NullEngine::new(&grid, &base, &anti, origin, points, n_max + 2)?;
        Ok(Self {
            config: config.clone(),
            grid,
            amplitude,
            spot,
            speckle,
            anti,
            poi,
            base,
            spot_copy,
            a_bessel,
            a_eq1,
            a0,
            engine,
        })
    }

    /// The figure of merit for amplitude `a` and phase `phi`.
    pub fn merit(&self, a: f64, phi: f64) -> f64 {
        self.engine
            .contrasts(a, phi)
            .get(self.config.figure_of_merit)
    }

    /// The instrument of the experiment imaged onto `focal` (fixed in angle at the config's
    /// wavelength): the grey pupil, the spot, the speckle and, with `anti = Some((amplitude,
    /// phase))`, the anti-speckle as one DM's OPD (their radians at the wavelength,
    /// [`dm::SineWaveSet::opd_element`]).
    pub fn instrument(&self, focal: &Grid, anti: Option<(f64, f64)>) -> Result<Instrument> {
        let mut waves = vec![self.spot, self.speckle];
        if let Some((a, phi)) = anti {
            waves.push(self.anti.with_amplitude(a)?.with_phase(phi)?);
        }
        let lambda = self.config.wavelength_m.get();
        let dm =
            SineWaveSet::new(waves, self.config.origin.origin()).opd_element(&self.grid, lambda)?;
        let camera = Camera::new(*focal, lambda)?;
        Instrument::new(
            AmplitudeMask::new(self.grid, self.amplitude.clone())?,
            camera,
        )
        .with_dm(dm)
    }

    /// The contrast image (its own on-axis pixel = 1) with the anti-speckle `anti`
    /// (`(amplitude, phase)` at the wavelength; `None`: without it) over `band` (centred on the
    /// config's wavelength; one sample: the monochromatic image) on `focal`, through the
    /// instrument's band path ([`crate::instrument::Band`]: each wavelength's image on the grid
    /// fixed in angle, summed with the weights).
    pub fn band_image(
        &self,
        focal: &Grid,
        band: &Bandpass,
        anti: Option<(f64, f64)>,
    ) -> Result<Array2<f64>> {
        let mut img = self.instrument(focal, anti)?.band_image(band, None)?;
        let c = focal.n() / 2;
        let peak = img[[c, c]];
        img.mapv_inplace(|v| v / peak);
        optics_core::ensure_finite("nulling image", &img)?;
        Ok(img)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (fuzz `constructors`, artifact timeout-0e22c416): infinite or huge amplitudes
    /// used to hang in `J_1(inf)`; they have no anti-speckle.
    #[test]
    fn bessel_amplitude_of_non_finite_amplitudes_is_none_at_once() {
        assert_eq!(bessel_amplitude(f64::INFINITY, 0.064), None);
        assert_eq!(bessel_amplitude(0.13, f64::INFINITY), None);
        assert_eq!(bessel_amplitude(1e300, -1e300), None);
        assert_eq!(bessel_amplitude(f64::NAN, 0.064), None);
    }

    /// Regression (fuzz `null_run`, crash-cf64aa08): a band sample at 2.2e-308 m about 655 nm
    /// took the anti-speckle to 4e300 rad, where `a.ceil() as i32 + 1` wrapped to a negative
    /// order and the engine indexed an empty vector.
    #[test]
    fn jacobi_anger_order_is_capped_for_any_amplitude() {
        for a in [4e300, f64::MAX, f64::INFINITY, f64::NAN, -1e12, 9999.0] {
            assert_eq!(jacobi_anger_order(a), MAX_JACOBI_ANGER_ORDER, "{a}");
        }
        // Below the cap, the tail bound's order (the doc's figures).
        assert_eq!(jacobi_anger_order(0.883), 15);
        assert_eq!(jacobi_anger_order(2.0 * 0.883), 19);
        assert_eq!(jacobi_anger_order(MAX_ANTI_SPECKLE_RAD), 54);
    }

    /// The band's shortest wavelength holds the anti-speckle within the bound: an explicit
    /// list names its shortest element and the smallest wavelength allowed, a uniform band its
    /// fractional width and the widest allowed; just inside the edge the band is accepted.
    #[test]
    fn a_band_that_takes_the_anti_speckle_past_the_bound_names_its_field() {
        let centre = 655e-9;
        let a_max = 2.0;
        let check = |table: BandpassConfig| {
            let band = table.bandpass(centre).unwrap();
            check_band_amplitude(&table, &band, a_max).map_err(|e| e.to_string())
        };
        let mut listed = BandpassConfig::uniform(0.0, 1);
        listed.wavelengths_m = Some(vec![centre, 2.2250738585072014e-308, 1.3e-321]);
        let e = check(listed.clone()).unwrap_err();
        assert!(
            e.contains("bandpass.wavelengths_m[2]") && e.contains(">= 6.5500e-8 m"),
            "{e}"
        );
        listed.wavelengths_m = Some(vec![
            centre,
            centre * a_max / MAX_ANTI_SPECKLE_RAD * (1.0 + 1e-12),
        ]);
        check(listed).unwrap();
        // 21 midpoints of a 1.99 band: the shortest at 0.0524 lambda_ref, 38 rad.
        let e = check(BandpassConfig::uniform(1.99, 21)).unwrap_err();
        assert!(
            e.contains("bandpass.fractional_width") && e.contains("<= 1.8900"),
            "{e}"
        );
        check(BandpassConfig::uniform(1.88, 21)).unwrap();
        check(BandpassConfig::uniform(1.99, 1)).unwrap();
    }

    #[test]
    fn a_nan_in_the_pupil_field_stops_the_engine_and_names_the_stage() {
        let setup = NullSetup::new(&NullConfig::airy_ring()).unwrap();
        let mut base = setup.base.clone();
        base[[3, 5]] = Complex64::new(f64::NAN, 0.0);
        let e = NullEngine::new(
            &setup.grid,
            &base,
            &setup.anti,
            Origin::Centre,
            vec![(0.0, 0.0), setup.poi],
            4,
        )
        .err()
        .expect("a NaN field is rejected")
        .to_string();
        assert!(e.contains("pupil field with the spot and speckle"), "{e}");
    }

    #[test]
    fn anti_speckle_geometry_is_exact() {
        for (c, want_cpa, want_angle) in [
            (NullConfig::airy_ring(), 1.951, 136.35),
            (NullConfig::dark_ring(), 2.358, 143.45),
        ] {
            let (cpa, ang) = anti_speckle_geometry(
                &c.spot.wave("spot").unwrap(),
                &c.speckle.wave("speckle").unwrap(),
            );
            assert!(
                (cpa - want_cpa).abs() < 1e-3 && (ang - want_angle).abs() < 0.01,
                "{cpa} {ang}"
            );
        }
    }

    #[test]
    fn bessel_amplitude_matches_the_notes() {
        let a = bessel_amplitude(0.13, 0.064).unwrap();
        assert!((a - 0.883).abs() < 1e-3, "{a}");
        // Small-amplitude limit 2 a_speckle / a_spot.
        let a = bessel_amplitude(0.013, 0.0001).unwrap();
        assert!((a - 2.0 * 0.0001 / 0.013).abs() < 1e-4, "{a}");
    }
}
