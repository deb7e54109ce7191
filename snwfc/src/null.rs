//! Deterministic three-sine-wave speckle nulling (paper section 2.1-2.2, Table 1, Fig. 2, 5a).
//!
//! Three sine waves of eq. 5 sit on the DM: the **spot** (standing in for a super-Nyquist phase
//! plate), the **speckle** (standing in for the speckle that hides a planet at the **point of
//! interest**) and the **anti-speckle**, whose copy around the spot must land on the point of
//! interest with the opposite field. Its frequency and angle follow from geometry
//! ([`anti_speckle_geometry`]: `k_anti = k_speckle - k_spot` exactly); its amplitude starts from
//! eq. 1 or from the exact first-order cancellation of the Jacobi-Anger expansion
//! ([`bessel_amplitude`]); its phase and a fudge factor on the amplitude are then scanned coarse
//! to fine, and beyond the paper's single pass the two scans alternate until the figure of merit
//! stops improving.
//!
//! ## Exact and fast evaluation
//! With the spot and speckle fixed, the pupil field is `base(x) exp(i a sin(theta(x) - phi))`
//! with `theta = 2 pi k_anti . x`. By Jacobi-Anger, `exp(i a sin t) = sum_n J_n(a) e^{i n t}`,
//! so the focal field at any point `u` is
//! `F(u) = sum_n J_n(a) e^{-i n phi} e^{2 pi i n k_anti . o} B(u - n k_anti)`
//! with `B` the DFT of `base` and `o` the origin offset. [`NullEngine`] computes the `B` values
//! once (a direct DFT at a few hundred points, [`optics_core::FocalPoints`]); each scan step then
//! costs a few microseconds, exact to the truncation `|n| <= n_max` (`J_n(a) < 1e-18` there).
//!
//! ## Conventions (reported in every summary)
//! - `origin`: `corner` (the paper's footnote to eq. 4) or `centre`; it changes the physics.
//! - `side`: eq. 5 with y up puts the `+1` copy of a wave at `cpa (cos a, -sin a)`; the point of
//!   interest is the speckle's `+1` copy (`plus`) or its `-1` copy (`minus`). Only one side can
//!   be nulled: on the other the anti-speckle's cross term adds to the speckle.
//! - Contrast: intensity over the peak of the *same* image (paper section 2.1), the peak being
//!   the on-axis intensity `I(0, 0)` (a pixel centre of the FFT image).

use crate::error::{config_error, Error, Result};
use dm::{Origin, SineWave, SineWaveSet};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::bessel::{bessel_j, bessel_j_all, j0, j1};
use optics_core::{disc_points, ensure_finite, FftPropagator, FocalPoints, Grid, Wavefront};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A sine wave as written in a config (eq. 5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineSpec {
    /// Semi-amplitude of the wavefront phase, radians.
    pub amplitude_rad: f64,
    /// Position angle, degrees counter-clockwise from +x.
    pub angle_deg: f64,
    /// Cycles per aperture.
    pub cpa: f64,
    /// Phase, radians.
    #[serde(default)]
    pub phase_rad: f64,
}

impl SineSpec {
    /// The validated [`SineWave`]; errors name `field.amplitude_rad` etc.
    pub fn wave(&self, field: &str) -> Result<SineWave> {
        SineWave::new(self.amplitude_rad, self.angle_deg, self.cpa, self.phase_rad).map_err(|e| {
            match e {
                dm::Error::Param(p) => {
                    let name = format!("{field}.{}", spec_field(p.name()));
                    Error::Param(p.renamed(name))
                }
                other => Error::Dm(other),
            }
        })
    }
}

fn spec_field(name: &str) -> &str {
    match name {
        "amplitude" => "amplitude_rad",
        "angle" => "angle_deg",
        "phase" => "phase_rad",
        other => other,
    }
}

/// The figure of merit minimised by the scans.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FigureOfMerit {
    /// Contrast at the exact point of interest (degenerate: two real parameters can zero it).
    Point,
    /// Contrast at the image pixel nearest the point of interest (what a camera reads).
    Pixel,
    /// Mean contrast over a disc of `disc_radius_lambda_d` around the point (a planet's view).
    Disc,
}

/// Where `x = y = 0` is for eq. 5 (see [`dm::Origin`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OriginChoice {
    /// Lower-left corner of the pupil, y up (the paper's footnote to eq. 4).
    Corner,
    /// The pupil centre.
    Centre,
}

impl OriginChoice {
    /// As a [`dm::Origin`].
    pub fn origin(self) -> Origin {
        match self {
            OriginChoice::Corner => Origin::Corner,
            OriginChoice::Centre => Origin::Centre,
        }
    }
}

/// Which copy of the speckle is the point of interest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// The `+1` copy, at `cpa (cos a, -sin a)` lambda/D.
    Plus,
    /// The `-1` copy, opposite.
    Minus,
}

impl Side {
    fn sign(self) -> f64 {
        match self {
            Side::Plus => 1.0,
            Side::Minus => -1.0,
        }
    }
}

/// Where the anti-speckle amplitude scan starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InitialAmplitude {
    /// Exact first-order Jacobi-Anger cancellation ([`bessel_amplitude`]).
    Bessel,
    /// Eq. 1 as printed, `a_speckle sqrt(im_spot / im_speckle)` ([`eq1_amplitude`]).
    Eq1,
}

/// Scan settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScanConfig {
    /// Phase samples per level over [-pi, pi) (level 0) or around the best (finer levels).
    pub phase_points: usize,
    /// Coarse-to-fine levels of the phase scan.
    pub phase_levels: usize,
    /// Smallest fudge factor f (paper: 0.5).
    pub fudge_min: f64,
    /// Largest fudge factor f (paper: 2).
    pub fudge_max: f64,
    /// Fudge samples per level.
    pub fudge_points: usize,
    /// Coarse-to-fine levels of the fudge scan.
    pub fudge_levels: usize,
    /// Most phase+fudge alternations after the first pass (0 = the paper's single pass).
    pub max_alternations: usize,
    /// Stop alternating when the figure of merit improves by less than this fraction.
    pub tolerance: f64,
    /// Samples of the dense phase curve written for Fig. 5a.
    pub curve_points: usize,
}

impl Default for ScanConfig {
    fn default() -> Self {
        Self {
            phase_points: 24,
            phase_levels: 6,
            fudge_min: 0.5,
            fudge_max: 2.0,
            fudge_points: 16,
            fudge_levels: 6,
            max_alternations: 100,
            tolerance: 1e-7,
            curve_points: 361,
        }
    }
}

/// Configuration of one nulling run (`snwfc null`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NullConfig {
    /// Name of the case (reported).
    #[serde(default = "default_case")]
    pub case: String,
    /// Image side in pixels (paper: 2048).
    #[serde(default = "default_image_size")]
    pub image_size: usize,
    /// Pixels per lambda/D (paper: 4); the pupil is `image_size / beam_ratio` pixels across.
    #[serde(default = "default_beam_ratio")]
    pub beam_ratio: f64,
    /// Supersampling of the grey pupil (paper: 10).
    #[serde(default = "default_supersampling")]
    pub supersampling: usize,
    /// Origin of eq. 5.
    #[serde(default = "default_origin")]
    pub origin: OriginChoice,
    /// Which speckle copy is the point of interest.
    #[serde(default = "default_side")]
    pub side: Side,
    /// Figure of merit of the scans.
    #[serde(default = "default_fom")]
    pub figure_of_merit: FigureOfMerit,
    /// Radius of the disc figure of merit, lambda/D.
    #[serde(default = "default_disc_radius")]
    pub disc_radius_lambda_d: f64,
    /// Start of the amplitude scan.
    #[serde(default = "default_initial")]
    pub initial_amplitude: InitialAmplitude,
    /// Wavelength, metres (only recorded in the FITS headers; the experiment is in radians).
    #[serde(default = "default_wavelength")]
    pub wavelength_m: f64,
    /// The spot (user-defined).
    pub spot: SineSpec,
    /// The speckle (user-defined).
    pub speckle: SineSpec,
    /// Scan settings.
    #[serde(default)]
    pub scan: ScanConfig,
}

fn default_case() -> String {
    "custom".into()
}
fn default_image_size() -> usize {
    2048
}
fn default_beam_ratio() -> f64 {
    4.0
}
fn default_supersampling() -> usize {
    10
}
fn default_origin() -> OriginChoice {
    OriginChoice::Corner
}
fn default_side() -> Side {
    Side::Plus
}
fn default_fom() -> FigureOfMerit {
    FigureOfMerit::Pixel
}
fn default_disc_radius() -> f64 {
    0.5
}
fn default_initial() -> InitialAmplitude {
    InitialAmplitude::Bessel
}
fn default_wavelength() -> f64 {
    655e-9
}

impl NullConfig {
    /// Table 1, Airy-ring case: spot 1 deg / 4 cpa / 0.13 rad, speckle 28.7 deg / 2.95 cpa /
    /// 0.064 rad, at the paper's full size.
    pub fn airy_ring() -> Self {
        Self::table1("airy-ring", 28.7, 2.95)
    }

    /// Table 1, dark-ring case: speckle 35 deg / 2.57 cpa / 0.064 rad, with the point of
    /// interest at the speckle's `-1` copy ([`Side::Minus`]): the reading that reproduces the
    /// paper (the disc scan lands on f = 0.998 and 0.881 rad against its f = 1.004 and 0.85 rad,
    /// and the pixel is nulled). On the plus side the star's bright ring at 2.68 lambda/D is
    /// more than the anti-speckle can cancel: the amplitude runs to the fudge bound and the
    /// pixel stops near 2e-4 (set `side = Side::Plus` to see it).
    pub fn dark_ring() -> Self {
        Self {
            side: Side::Minus,
            ..Self::table1("dark-ring", 35.0, 2.57)
        }
    }

    fn table1(case: &str, angle: f64, cpa: f64) -> Self {
        Self {
            case: case.into(),
            image_size: 2048,
            beam_ratio: 4.0,
            supersampling: 10,
            origin: OriginChoice::Corner,
            side: Side::Plus,
            figure_of_merit: FigureOfMerit::Pixel,
            disc_radius_lambda_d: 0.5,
            initial_amplitude: InitialAmplitude::Bessel,
            wavelength_m: 655e-9,
            spot: SineSpec {
                amplitude_rad: 0.13,
                angle_deg: 1.0,
                cpa: 4.0,
                phase_rad: 0.0,
            },
            speckle: SineSpec {
                amplitude_rad: 0.064,
                angle_deg: angle,
                cpa,
                phase_rad: 0.0,
            },
            scan: ScanConfig::default(),
        }
    }

    /// Pupil pixels across (`image_size / beam_ratio`, validated to be an integer).
    pub fn pupil_pixels(&self) -> Result<usize> {
        pupil_pixels(self.image_size, self.beam_ratio)
    }

    /// Validates every field; called by [`run`] before any work.
    pub fn validate(&self) -> Result<()> {
        let p = self.pupil_pixels()?;
        pupil::grey::check_supersampling(self.supersampling).map_err(|_| {
            config_error("supersampling", self.supersampling, "an integer in [1, 64]")
        })?;
        let nyquist = p as f64 / 2.0;
        for (name, spec) in [("spot", &self.spot), ("speckle", &self.speckle)] {
            let w = spec.wave(name)?;
            // The copies (and the anti-speckle and the points around them) must stay well
            // inside the image: cpa below half the pupil sampling's Nyquist limit.
            if w.cpa >= nyquist / 2.0 {
                return Err(config_error(
                    format!("{name}.cpa"),
                    w.cpa,
                    format!(
                        "< {} (half the Nyquist limit {nyquist} of a {p}-pixel pupil)",
                        nyquist / 2.0
                    ),
                ));
            }
            if w.amplitude > 3.0 {
                return Err(config_error(
                    format!("{name}.amplitude_rad"),
                    w.amplitude,
                    "in [0, 3] radians",
                ));
            }
        }
        if !(self.disc_radius_lambda_d.is_finite()
            && self.disc_radius_lambda_d > 0.0
            && self.disc_radius_lambda_d <= 5.0)
        {
            return Err(config_error(
                "disc_radius_lambda_d",
                self.disc_radius_lambda_d,
                "finite, in (0, 5]",
            ));
        }
        if !(self.wavelength_m.is_finite() && self.wavelength_m > 0.0) {
            return Err(config_error(
                "wavelength_m",
                self.wavelength_m,
                "finite and > 0",
            ));
        }
        let s = &self.scan;
        if !(s.fudge_min.is_finite()
            && s.fudge_max.is_finite()
            && 0.0 < s.fudge_min
            && s.fudge_min < s.fudge_max
            && s.fudge_max <= 10.0)
        {
            return Err(config_error(
                "scan.fudge_min/fudge_max",
                format!("{}/{}", s.fudge_min, s.fudge_max),
                "0 < fudge_min < fudge_max <= 10",
            ));
        }
        for (name, v) in [
            ("scan.phase_points", s.phase_points),
            ("scan.fudge_points", s.fudge_points),
        ] {
            if !(3..=10_000).contains(&v) {
                return Err(config_error(name, v, "an integer in [3, 10000]"));
            }
        }
        for (name, v) in [
            ("scan.phase_levels", s.phase_levels),
            ("scan.fudge_levels", s.fudge_levels),
        ] {
            if !(1..=30).contains(&v) {
                return Err(config_error(name, v, "an integer in [1, 30]"));
            }
        }
        if s.max_alternations > 1000 {
            return Err(config_error(
                "scan.max_alternations",
                s.max_alternations,
                "an integer in [0, 1000]",
            ));
        }
        if !(s.tolerance.is_finite() && (0.0..1.0).contains(&s.tolerance)) {
            return Err(config_error(
                "scan.tolerance",
                s.tolerance,
                "finite, in [0, 1)",
            ));
        }
        if !(2..=100_000).contains(&s.curve_points) {
            return Err(config_error(
                "scan.curve_points",
                s.curve_points,
                "an integer in [2, 100000]",
            ));
        }
        Ok(())
    }
}

/// Pupil pixels across for an `image_size` image at `beam_ratio` pixels per lambda/D,
/// validated: beam ratio finite in [2, 64], image size in [16, 8192], and an integer ratio.
pub fn pupil_pixels(image_size: usize, beam_ratio: f64) -> Result<usize> {
    if !(beam_ratio.is_finite() && (2.0..=64.0).contains(&beam_ratio)) {
        return Err(config_error("beam_ratio", beam_ratio, "finite, in [2, 64]"));
    }
    if !(16..=8192).contains(&image_size) {
        return Err(config_error(
            "image_size",
            image_size,
            "an integer in [16, 8192]",
        ));
    }
    let p = image_size as f64 / beam_ratio;
    if (p - p.round()).abs() > 1e-9 {
        return Err(config_error(
            "beam_ratio",
            beam_ratio,
            format!("a divisor of image_size {image_size} giving an integer pupil size"),
        ));
    }
    Ok(p.round() as usize)
}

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

/// The outcome of a one-dimensional coarse-to-fine scan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scan {
    /// The best parameter found.
    pub best: f64,
    /// The figure of merit there.
    pub value: f64,
    /// Every `(parameter, value)` evaluated, in order.
    pub curve: Vec<(f64, f64)>,
    /// Number of evaluations.
    pub evaluations: usize,
}

/// Minimises `f` over `[lo, hi]`: `points` evenly spaced samples, then `levels - 1` times the
/// same number of samples over one coarse step either side of the best (clamped to the range).
pub fn scan_coarse_to_fine(
    f: impl FnMut(f64) -> f64,
    lo: f64,
    hi: f64,
    points: usize,
    levels: usize,
) -> Scan {
    scan_impl(f, lo, hi, points.max(2), levels.max(1), false)
}

/// Minimises a `2 pi`-periodic `f` over `[-pi, pi)`, coarse to fine; refinements wrap around.
pub fn scan_phase(f: impl FnMut(f64) -> f64, points: usize, levels: usize) -> Scan {
    scan_impl(f, -PI, PI, points.max(3), levels.max(1), true)
}

fn wrap_phase(x: f64) -> f64 {
    let y = (x + PI).rem_euclid(2.0 * PI) - PI;
    if y >= PI {
        -PI
    } else {
        y
    }
}

fn scan_impl(
    mut f: impl FnMut(f64) -> f64,
    lo: f64,
    hi: f64,
    points: usize,
    levels: usize,
    periodic: bool,
) -> Scan {
    let mut curve = Vec::new();
    let mut best = (lo, f64::INFINITY);
    let mut eval = |x: f64, curve: &mut Vec<(f64, f64)>, best: &mut (f64, f64)| {
        let v = f(x);
        curve.push((x, v));
        if v < best.1 {
            *best = (x, v);
        }
    };
    // Level 0.
    let mut step = if periodic {
        (hi - lo) / points as f64
    } else {
        (hi - lo) / (points - 1) as f64
    };
    for i in 0..points {
        eval(lo + i as f64 * step, &mut curve, &mut best);
    }
    for _ in 1..levels {
        let centre = best.0;
        let (a, b) = if periodic {
            (centre - step, centre + step)
        } else {
            ((centre - step).max(lo), (centre + step).min(hi))
        };
        let fine = (b - a) / (points - 1) as f64;
        for i in 0..points {
            let x = a + i as f64 * fine;
            let x = if periodic { wrap_phase(x) } else { x };
            eval(x, &mut curve, &mut best);
        }
        step = fine;
    }
    let evaluations = curve.len();
    Scan {
        best: best.0,
        value: best.1,
        curve,
        evaluations,
    }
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
    /// The value of one figure of merit.
    pub fn get(&self, fom: FigureOfMerit) -> f64 {
        match fom {
            FigureOfMerit::Point => self.point,
            FigureOfMerit::Pixel => self.pixel,
            FigureOfMerit::Disc => self.disc,
        }
    }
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

/// Where the point of interest sits relative to the star's own Airy pattern.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointGeometry {
    /// Distance from the star, lambda/D.
    pub r_star_lambda_d: f64,
    /// Distance from the spot's copy, lambda/D.
    pub r_spot_lambda_d: f64,
    /// The nearest dark ring of a clear circular pupil (zero of J1(pi r)), lambda/D.
    pub nearest_dark_ring_lambda_d: f64,
    /// The nearest bright ring (zero of J2(pi r)), lambda/D.
    pub nearest_bright_ring_lambda_d: f64,
    /// The star's own contrast there, from the grey pupil without sine waves.
    pub star_contrast: f64,
}

/// The anti-speckle found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AntiSpeckle {
    /// Exact cycles per aperture.
    pub cpa: f64,
    /// Exact position angle, degrees.
    pub angle_deg: f64,
    /// Final phase, radians.
    pub phase_rad: f64,
    /// Final amplitude (`fudge_factor x initial`), radians.
    pub amplitude_rad: f64,
    /// Table 1's rounded cpa, when the case is a Table 1 case.
    pub paper_cpa: Option<f64>,
    /// Table 1's rounded angle.
    pub paper_angle_deg: Option<f64>,
    /// Table 1's phase.
    pub paper_phase_rad: Option<f64>,
    /// Table 1's amplitude.
    pub paper_amplitude_rad: Option<f64>,
}

/// One phase + fudge pass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pass {
    /// Pass number (1 = the paper's single pass).
    pub pass: usize,
    /// Phase after the pass.
    pub phase_rad: f64,
    /// Fudge factor after the pass.
    pub fudge_factor: f64,
    /// The three contrasts after the pass.
    pub contrast: Contrasts,
}

/// `summary.json` of `snwfc null` (stable keys of issue 2, plus more).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NullSummary {
    /// Case name.
    pub case: String,
    /// Point of interest, lambda/D, `[x, y]` (y up).
    pub point_of_interest_lambda_d: [f64; 2],
    /// The nearest pixel's centre, lambda/D.
    pub nearest_pixel_lambda_d: [f64; 2],
    /// Where the point sits on the star's Airy pattern.
    pub point_geometry: PointGeometry,
    /// The anti-speckle.
    pub anti_speckle: AntiSpeckle,
    /// Final fudge factor `f` (amplitude / initial amplitude).
    pub fudge_factor: f64,
    /// The initial amplitude of eq. 1 as printed.
    pub initial_amplitude_eq1_rad: f64,
    /// The initial amplitude of the exact first-order cancellation.
    pub initial_amplitude_bessel_rad: f64,
    /// Which one the scan started from.
    pub initial_amplitude: InitialAmplitude,
    /// Contrasts with spot and speckle only.
    pub initial_contrast: Contrasts,
    /// Contrasts after the scans.
    pub final_contrast: Contrasts,
    /// The paper's single pass (phase scan then fudge scan once).
    pub single_pass: Pass,
    /// Every pass, the first being the single pass.
    pub passes: Vec<Pass>,
    /// The figure of merit minimised.
    pub figure_of_merit: FigureOfMerit,
    /// Origin of eq. 5.
    pub origin: OriginChoice,
    /// Which copy of the speckle is the point of interest.
    pub side: Side,
    /// Radius of the disc figure of merit, lambda/D.
    pub disc_radius_lambda_d: f64,
    /// Image size, beam ratio, pupil pixels and supersampling.
    pub image_size: usize,
    /// Pixels per lambda/D.
    pub beam_ratio: f64,
    /// Pupil pixels across.
    pub pupil_pixels: usize,
    /// Grey-pupil supersampling.
    pub supersampling: usize,
    /// Figure-of-merit evaluations in the scans.
    pub evaluations: usize,
    /// Peak memory estimated from the config before the run (bytes; [`crate::memory`]).
    pub peak_memory_estimate_bytes: u64,
    /// Wall time of the run (seconds).
    pub runtime_s: f64,
    /// Wall time per stage: `setup` (pupil, engine), `scans`, `images` (seconds).
    pub stage_times_s: StageTimes,
}

/// Wall time per stage of a nulling run, seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StageTimes {
    /// Grey pupil, waves and the engine's precomputed DFTs.
    pub setup: f64,
    /// Initial amplitudes, phase curve and every scan.
    pub scans: f64,
    /// The two full-size images.
    pub images: f64,
}

/// Everything a run produces.
pub struct NullResult {
    /// The summary.
    pub summary: NullSummary,
    /// Contrast image with spot and speckle only (`image_size` square, row 0 at the bottom).
    pub before: Array2<f64>,
    /// Contrast image with the final anti-speckle.
    pub after: Array2<f64>,
    /// Dense noiseless phase curve at the initial amplitude: `(phase, contrasts)` (Fig. 5a).
    pub phase_curve: Vec<(f64, Contrasts)>,
}

/// Table 1's anti-speckle `(cpa, angle, phase, amplitude)` for the two paper cases.
pub fn paper_anti_speckle(case: &str) -> Option<(f64, f64, f64, f64)> {
    match case {
        "airy-ring" => Some((2.0, 135.0, -2.57, 0.94)),
        "dark-ring" => Some((2.4, 142.0, 0.84, 0.85)),
        _ => None,
    }
}

/// The first `count` zeros of `J_n(pi r)` for `r > 0.3` (n = 1: dark rings; n = 2: bright-ring
/// maxima of the Airy pattern), by bracketing on a 0.01 grid and bisection.
fn bessel_zeros(bessel_order: i32, count: usize) -> Vec<f64> {
    let f = |r: f64| bessel_j(bessel_order, PI * r);
    let mut zeros = Vec::with_capacity(count);
    let step = 0.01;
    let mut r = 0.3;
    let mut fr = f(r);
    while zeros.len() < count && r < 1000.0 {
        let fnext = f(r + step);
        if fr * fnext < 0.0 {
            let (mut lo, mut hi) = (r, r + step);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if f(lo) * f(mid) <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            zeros.push(0.5 * (lo + hi));
        }
        r += step;
        fr = fnext;
    }
    zeros
}

fn nearest_ring(r: f64, bessel_order: i32) -> f64 {
    bessel_zeros(bessel_order, r.ceil() as usize + 3)
        .into_iter()
        .min_by(|a, b| (a - r).abs().total_cmp(&(b - r).abs()))
        .unwrap_or(f64::NAN)
}

/// The dark rings (zeros of `J1(pi r)`) of a clear circular pupil, lambda/D.
pub fn dark_rings(count: usize) -> Vec<f64> {
    bessel_zeros(1, count)
}

/// The bright rings (maxima, zeros of `J2(pi r)`) of a clear circular pupil, lambda/D.
pub fn bright_rings(count: usize) -> Vec<f64> {
    bessel_zeros(2, count)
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
        let amplitude = pupil::circular_pupil(&grid, config.supersampling)?;
        let spot = config.spot.wave("spot")?;
        let speckle = config.speckle.wave("speckle")?;
        let (cpa, angle) = anti_speckle_geometry(&spot, &speckle);
        let anti = SineWave::new(0.0, angle, cpa, 0.0)?;
        let sign = config.side.sign();
        let (kx, ky) = point_of_interest(&spot, &speckle);
        let poi = (sign * kx, sign * ky);
        let origin = config.origin.origin();
        let base = SineWaveSet::new(vec![spot, speckle], origin).pupil_field(&grid, &amplitude)?;
        let q = config.beam_ratio;
        let pixel = ((poi.0 * q).round() / q, (poi.1 * q).round() / q);
        let mut points = vec![(0.0, 0.0), poi, pixel];
        points.extend(disc_points(poi, config.disc_radius_lambda_d, 1.0 / q));

        // Initial amplitudes: exact cancellation, and eq. 1 from the spot+speckle image.
        let a_bessel = bessel_amplitude(spot.amplitude, speckle.amplitude).ok_or_else(|| {
            config_error(
                "spot.amplitude_rad/speckle.amplitude_rad",
                format!("{}/{}", spot.amplitude, speckle.amplitude),
                "amplitudes for which J1(a_spot) J1(a) = J1(a_speckle) J0(a_spot) J0(a) has a solution a < 2.4 (a_speckle small against a_spot)",
            )
        })?;
        let (sx, sy) = spot.copy_position();
        let spot_copy = (sign * sx, sign * sy);
        let two = FocalPoints::new(&grid, &[(0.0, 0.0), spot_copy, poi])?.field_of(&base);
        let im_spot = two[1].norm_sqr() / two[0].norm_sqr();
        let im_speckle = two[2].norm_sqr() / two[0].norm_sqr();
        ensure_finite("spot and speckle contrasts (eq. 1)", &[im_spot, im_speckle])?;
        let a_eq1 = eq1_amplitude(speckle.amplitude, im_spot, im_speckle);
        let a0 = match config.initial_amplitude {
            InitialAmplitude::Bessel => a_bessel,
            InitialAmplitude::Eq1 => a_eq1,
        };
        if !(a0.is_finite() && a0 * config.scan.fudge_max <= 20.0) {
            return Err(config_error(
                "scan.fudge_max",
                config.scan.fudge_max,
                format!("fudge_max x initial amplitude {a0} <= 20 rad"),
            ));
        }
        // Truncate Jacobi-Anger where |J_n(a_max)| < 1e-17 (two more orders for margin).
        let a_max = a0 * config.scan.fudge_max;
        let mut n_max = a_max.ceil() as i32 + 1;
        while bessel_j(n_max, a_max).abs() > 1e-17 {
            n_max += 1;
        }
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

    /// The contrast image (own on-axis peak = 1) for a given anti-speckle (`None`: without it).
    pub fn image(&self, fft: &FftPropagator, anti: Option<(f64, f64)>) -> Result<Array2<f64>> {
        let mut waves = vec![self.spot, self.speckle];
        if let Some((a, phi)) = anti {
            let mut w = self.anti;
            w.amplitude = a;
            w.phase = phi;
            waves.push(w);
        }
        let field = SineWaveSet::new(waves, self.config.origin.origin())
            .pupil_field(&self.grid, &self.amplitude)?;
        let wf = Wavefront::from_field(field, self.grid, self.config.wavelength_m)?;
        let mut img = fft.intensity(&wf)?;
        let c = self.config.image_size / 2;
        let peak = img[[c, c]];
        img.mapv_inplace(|v| v / peak);
        optics_core::ensure_finite("nulling image", &img)?;
        Ok(img)
    }
}

/// Runs the whole procedure of section 2.1 (plus the alternation) and the before/after images.
pub fn run(config: &NullConfig) -> Result<NullResult> {
    run_with_progress(config, &mut |_| {})
}

/// [`run`], reporting each finished stage name to `progress`.
pub fn run_with_progress(
    config: &NullConfig,
    progress: &mut dyn FnMut(&str),
) -> Result<NullResult> {
    let start = std::time::Instant::now();
    let setup = NullSetup::new(config)?;
    let t_setup = start.elapsed().as_secs_f64();
    progress("setup");
    let sc = config.scan;
    let fom = config.figure_of_merit;

    let (bessel, eq1, a0, spot_copy) = (setup.a_bessel, setup.a_eq1, setup.a0, setup.spot_copy);
    let initial = setup.engine.contrasts(0.0, 0.0);

    // Dense noiseless phase curve at the initial amplitude (Fig. 5a).
    let phase_curve: Vec<(f64, Contrasts)> = (0..sc.curve_points)
        .map(|i| {
            let phi = -PI + 2.0 * PI * i as f64 / (sc.curve_points - 1) as f64;
            (phi, setup.engine.contrasts(a0, phi))
        })
        .collect();

    // Pass 1 = the paper: phase scan at f = 1, then fudge scan at that phase.
    let mut evaluations = 0;
    let mut passes = Vec::new();
    let mut f = 1.0;
    let mut phi;
    let mut best = f64::INFINITY;
    for pass in 1..=(1 + sc.max_alternations) {
        let ps = scan_phase(|p| setup.merit(f * a0, p), sc.phase_points, sc.phase_levels);
        phi = ps.best;
        let fs = scan_coarse_to_fine(
            |x| setup.merit(x * a0, phi),
            sc.fudge_min,
            sc.fudge_max,
            sc.fudge_points,
            sc.fudge_levels,
        );
        evaluations += ps.evaluations + fs.evaluations;
        // Keep the previous fudge factor if the scan found nothing better (it samples a grid).
        let current = setup.merit(f * a0, phi);
        if fs.value < current {
            f = fs.best;
        }
        let c = setup.engine.contrasts(f * a0, phi);
        ensure_finite(
            "phase and fudge scans (contrast of the pass)",
            &[phi, f, c.point, c.pixel, c.disc],
        )?;
        passes.push(Pass {
            pass,
            phase_rad: phi,
            fudge_factor: f,
            contrast: c,
        });
        progress("pass");
        let v = c.get(fom);
        let improved = v < best * (1.0 - sc.tolerance);
        best = best.min(v);
        if pass > 1 && !improved {
            break;
        }
    }
    // The best pass (the last one never worsens much, but keep the minimum honestly).
    let chosen = passes
        .iter()
        .min_by(|a, b| a.contrast.get(fom).total_cmp(&b.contrast.get(fom)))
        .cloned()
        .expect("at least one pass");
    let single_pass = passes[0].clone();

    let t_scans = start.elapsed().as_secs_f64();
    let fft = FftPropagator::new(&setup.grid, config.image_size)?;
    let before = setup.image(&fft, None)?;
    let after = setup.image(&fft, Some((chosen.fudge_factor * a0, chosen.phase_rad)))?;
    progress("images");
    let t_images = start.elapsed().as_secs_f64();

    let q = config.beam_ratio;
    let pixel = setup.engine.points()[2];
    let r_star = (setup.poi.0.powi(2) + setup.poi.1.powi(2)).sqrt();
    let r_spot = ((setup.poi.0 - spot_copy.0).powi(2) + (setup.poi.1 - spot_copy.1).powi(2)).sqrt();
    let star = FocalPoints::new(&setup.grid, &[(0.0, 0.0), setup.poi])?;
    let star_field: Array2<Complex64> = setup.amplitude.mapv(|a| Complex64::new(a, 0.0));
    let sf = star.field_of(&star_field);
    let paper = paper_anti_speckle(&config.case);
    let summary = NullSummary {
        case: config.case.clone(),
        point_of_interest_lambda_d: [setup.poi.0, setup.poi.1],
        nearest_pixel_lambda_d: [pixel.0, pixel.1],
        point_geometry: PointGeometry {
            r_star_lambda_d: r_star,
            r_spot_lambda_d: r_spot,
            nearest_dark_ring_lambda_d: nearest_ring(r_star, 1),
            nearest_bright_ring_lambda_d: nearest_ring(r_star, 2),
            star_contrast: sf[1].norm_sqr() / sf[0].norm_sqr(),
        },
        anti_speckle: AntiSpeckle {
            cpa: setup.anti.cpa,
            angle_deg: setup.anti.angle.to_degrees(),
            phase_rad: chosen.phase_rad,
            amplitude_rad: chosen.fudge_factor * a0,
            paper_cpa: paper.map(|p| p.0),
            paper_angle_deg: paper.map(|p| p.1),
            paper_phase_rad: paper.map(|p| p.2),
            paper_amplitude_rad: paper.map(|p| p.3),
        },
        fudge_factor: chosen.fudge_factor,
        initial_amplitude_eq1_rad: eq1,
        initial_amplitude_bessel_rad: bessel,
        initial_amplitude: config.initial_amplitude,
        initial_contrast: initial,
        final_contrast: chosen.contrast,
        single_pass,
        passes,
        figure_of_merit: fom,
        origin: config.origin,
        side: config.side,
        disc_radius_lambda_d: config.disc_radius_lambda_d,
        image_size: config.image_size,
        beam_ratio: q,
        pupil_pixels: setup.grid.n(),
        supersampling: config.supersampling,
        evaluations,
        peak_memory_estimate_bytes: config.peak_memory_bytes(),
        runtime_s: start.elapsed().as_secs_f64(),
        stage_times_s: StageTimes {
            setup: t_setup,
            scans: t_scans - t_setup,
            images: t_images - t_scans,
        },
    };
    Ok(NullResult {
        summary,
        before,
        after,
        phase_curve,
    })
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
        let c = NullConfig::airy_ring();
        let (cpa, ang) = anti_speckle_geometry(
            &c.spot.wave("spot").unwrap(),
            &c.speckle.wave("speckle").unwrap(),
        );
        assert!(
            (cpa - 1.951).abs() < 1e-3 && (ang - 136.35).abs() < 0.01,
            "{cpa} {ang}"
        );
        let c = NullConfig::dark_ring();
        let (cpa, ang) = anti_speckle_geometry(
            &c.spot.wave("spot").unwrap(),
            &c.speckle.wave("speckle").unwrap(),
        );
        assert!(
            (cpa - 2.358).abs() < 1e-3 && (ang - 143.45).abs() < 0.01,
            "{cpa} {ang}"
        );
    }

    #[test]
    fn bessel_amplitude_matches_the_notes() {
        let a = bessel_amplitude(0.13, 0.064).unwrap();
        assert!((a - 0.883).abs() < 1e-3, "{a}");
        // Small-amplitude limit 2 a_speckle / a_spot.
        let a = bessel_amplitude(0.013, 0.0001).unwrap();
        assert!((a - 2.0 * 0.0001 / 0.013).abs() < 1e-4, "{a}");
    }

    #[test]
    fn rings_of_a_clear_pupil() {
        let d = dark_rings(3);
        let b = bright_rings(3);
        for (x, y) in d.iter().zip([1.2197, 2.2331, 3.2383]) {
            assert!((x - y).abs() < 1e-4);
        }
        for (x, y) in b.iter().zip([1.6347, 2.6793, 3.6987]) {
            assert!((x - y).abs() < 1e-4);
        }
    }

    #[test]
    fn scans_find_the_minimum_of_smooth_functions() {
        let s = scan_coarse_to_fine(|x| (x - 1.2345).powi(2), 0.5, 2.0, 16, 6);
        assert!((s.best - 1.2345).abs() < 1e-5);
        let s = scan_phase(|p| 1.0 - (p - 3.1).cos(), 24, 6);
        assert!((s.best - 3.1).abs() < 1e-5, "{}", s.best);
        let s = scan_phase(|p| 1.0 - (p + 3.13).cos(), 24, 6);
        assert!((s.best + 3.13).abs() < 1e-5, "{}", s.best);
    }
}
