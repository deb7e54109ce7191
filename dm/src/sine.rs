//! Sine waves on the DM (paper eq. 5):
//!
//! `Phi(x, y) = a sin(2 pi cpa (x cos(alpha) - y sin(alpha)) - phi)`
//!
//! with `a` the semi-amplitude of the wavefront phase in radians (not the `0.5 a sin` of some
//! of the first author's lab scripts), `alpha` the position angle, `cpa` cycles per aperture
//! and `phi` the phase; `x, y` in units of the pupil diameter.
//!
//! **The origin is physics, not bookkeeping.** The paper's footnote to eq. 4 puts the origin at
//! the lower-left corner of the pupil with y up ([`Origin::Corner`]); the pupil centre
//! ([`Origin::Centre`]) is the other choice. Moving the origin by `(0.5, 0.5)` D shifts each
//! sine's phase by `2 pi cpa (cos a - sin a) / 2`, which changes the speckle's phase against the
//! star's Airy ring at the point of interest, hence the achievable null.
//!
//! **Where the copies land.** With the Fourier sign of `optics-core` and y up, the copies of
//! eq. 5 sit at `+-cpa (cos alpha, -sin alpha)` lambda/D: the `+1` copy (coefficient
//! `J_1(a) e^{-i phi}`) at position angle `-alpha`. See [`SineWave::copy_position`].

use crate::error::{Error, Result};
use ndarray::{Array2, Axis, Zip};
use num_complex::Complex64;
use optics_core::error::check;
use optics_core::{Grid, PhaseScreen};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Where `x = y = 0` is for eq. 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// Lower-left corner of the pupil's bounding square, y up (the paper's footnote to eq. 4).
    Corner,
    /// The pupil centre.
    Centre,
}

impl Origin {
    /// Name used in configs and reports (`corner` or `centre`).
    pub fn name(self) -> &'static str {
        match self {
            Origin::Corner => "corner",
            Origin::Centre => "centre",
        }
    }

    /// Offset added to centre-based grid coordinates to get this origin's coordinates.
    pub fn offset(self) -> f64 {
        match self {
            Origin::Corner => 0.5,
            Origin::Centre => 0.0,
        }
    }
}

/// One sine wave of eq. 5. Its fields are validated by [`SineWave::new`] and read through
/// accessors; [`SineWave::with_amplitude`] and [`SineWave::with_phase`] give a validated copy
/// with one parameter changed (the nulling scans).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineWave {
    amplitude: f64,
    angle: f64,
    cpa: f64,
    phase: f64,
}

impl SineWave {
    /// A validated sine wave; `angle_deg` in degrees, the others as in the fields.
    pub fn new(amplitude: f64, angle_deg: f64, cpa: f64, phase: f64) -> Result<Self> {
        check_amplitude(amplitude)?;
        check(
            "angle",
            angle_deg,
            angle_deg.is_finite(),
            "finite (degrees)",
        )?;
        check("cpa", cpa, cpa.is_finite() && cpa >= 0.0, "finite and >= 0")?;
        check_phase(phase)?;
        Ok(Self {
            amplitude,
            angle: angle_deg.to_radians(),
            cpa,
            phase,
        })
    }

    /// Semi-amplitude `a` of the wavefront phase, radians (>= 0).
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }

    /// Position angle `alpha`, radians, counter-clockwise from +x.
    pub fn angle(&self) -> f64 {
        self.angle
    }

    /// Cycles per aperture (>= 0).
    pub fn cpa(&self) -> f64 {
        self.cpa
    }

    /// Phase `phi`, radians.
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// The same wave with semi-amplitude `amplitude` (radians, finite and >= 0).
    pub fn with_amplitude(self, amplitude: f64) -> Result<Self> {
        check_amplitude(amplitude)?;
        Ok(Self { amplitude, ..self })
    }

    /// The same wave with phase `phase` (radians, finite).
    pub fn with_phase(self, phase: f64) -> Result<Self> {
        check_phase(phase)?;
        Ok(Self { phase, ..self })
    }

    /// Wave vector `(kx, ky)` in cycles per D: `cpa (cos alpha, -sin alpha)`.
    pub fn wave_vector(&self) -> (f64, f64) {
        (self.cpa * self.angle.cos(), -self.cpa * self.angle.sin())
    }

    /// Position of the `+1` copy in the focal plane, lambda/D (the `-1` copy is opposite).
    pub fn copy_position(&self) -> (f64, f64) {
        self.wave_vector()
    }

    /// The argument `2 pi cpa (x cos a - y sin a) - phi` at origin-based coordinates.
    #[inline]
    pub fn argument(&self, x: f64, y: f64) -> f64 {
        let (kx, ky) = self.wave_vector();
        2.0 * PI * (kx * x + ky * y) - self.phase
    }

    /// `Phi(x, y)` at origin-based coordinates (units of D).
    #[inline]
    pub fn value(&self, x: f64, y: f64) -> f64 {
        self.amplitude * self.argument(x, y).sin()
    }

    /// `(dPhi/dx, dPhi/dy)` at origin-based coordinates, radians per D.
    pub fn gradient(&self, x: f64, y: f64) -> (f64, f64) {
        let (kx, ky) = self.wave_vector();
        let c = self.amplitude * self.argument(x, y).cos() * 2.0 * PI;
        (c * kx, c * ky)
    }

    /// Errors if `cpa` is at or beyond `nyquist` (set by `what`).
    pub fn check_nyquist(&self, nyquist: f64, what: &str) -> Result<()> {
        if self.cpa >= nyquist {
            Err(Error::AboveNyquist {
                cpa: self.cpa,
                nyquist,
                what: what.to_string(),
            })
        } else {
            Ok(())
        }
    }
}

fn check_amplitude(amplitude: f64) -> Result<()> {
    check(
        "amplitude",
        amplitude,
        amplitude.is_finite() && amplitude >= 0.0,
        "finite and >= 0 (radians)",
    )?;
    Ok(())
}

fn check_phase(phase: f64) -> Result<()> {
    check("phase", phase, phase.is_finite(), "finite (radians)")?;
    Ok(())
}

/// A set of sine waves summed into one phase map, with the origin of eq. 5 (every wave
/// validated by [`SineWave::new`]; read through [`SineWaveSet::waves`] and
/// [`SineWaveSet::origin`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SineWaveSet {
    waves: Vec<SineWave>,
    origin: Origin,
}

impl SineWaveSet {
    /// A set with the given origin.
    pub fn new(waves: Vec<SineWave>, origin: Origin) -> Self {
        Self { waves, origin }
    }

    /// The waves.
    pub fn waves(&self) -> &[SineWave] {
        &self.waves
    }

    /// The origin of x, y.
    pub fn origin(&self) -> Origin {
        self.origin
    }

    /// Checks every wave against the Nyquist limit of a grid sampling one pupil diameter with
    /// `1 / pixel_scale` pixels (`cpa < pixels / 2`; the copy must fit in the image).
    pub fn check_grid(&self, grid: &Grid) -> Result<()> {
        let nyquist = 0.5 / grid.pixel_scale();
        for w in &self.waves {
            w.check_nyquist(
                nyquist,
                &format!("a pupil sampled with {} pixels", 1.0 / grid.pixel_scale()),
            )?;
        }
        Ok(())
    }

    /// The summed phase map on `grid` (radians), `[row (y), col (x)]`.
    pub fn phase_map(&self, grid: &Grid) -> Result<Array2<f64>> {
        self.check_grid(grid)?;
        let n = grid.n();
        let off = self.origin.offset();
        let mut out = Array2::zeros((n, n));
        out.axis_iter_mut(Axis(0))
            .into_par_iter()
            .enumerate()
            .for_each(|(r, mut row)| {
                let y = grid.coord(r) + off;
                for (c, v) in row.iter_mut().enumerate() {
                    let x = grid.coord(c) + off;
                    *v = self.waves.iter().map(|w| w.value(x, y)).sum();
                }
            });
        Ok(out)
    }

    /// The phase map as an optical element.
    pub fn element(&self, grid: &Grid) -> Result<PhaseScreen> {
        Ok(PhaseScreen::new(*grid, self.phase_map(grid)?)?)
    }

    /// `amplitude * exp(i Phi)` on `grid`: the pupil field of a grey pupil times this set.
    pub fn pupil_field(&self, grid: &Grid, amplitude: &Array2<f64>) -> Result<Array2<Complex64>> {
        let phase = self.phase_map(grid)?;
        let mut out = Array2::zeros(phase.dim());
        Zip::from(&mut out)
            .and(amplitude)
            .and(&phase)
            .par_for_each(|o, &a, &p| *o = Complex64::from_polar(a, p));
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Physics check of the module docs' claim: moving the origin from the centre to the corner
    /// shifts a sine's phase by `pi cpa (cos a - sin a)`. Measured, not recomputed: the phase of
    /// each origin's phase map is read off its Fourier projection `sum map e^{-2 pi i k.x}`
    /// over the square grid (x the centre-based pixel coordinates). The wave vector
    /// `k = (3, -0.5)` cycles per D puts the conjugate order at `2k = (6, -1)`, an integer
    /// number of cycles across the grid, so the projection sees one order only (no leakage),
    /// and its shift `pi (kx + ky) = 2.5 pi` is not a multiple of pi.
    #[test]
    fn physics_origin_shift_of_the_phase_measured_from_the_maps() {
        let (kx, ky) = (3.0f64, -0.5f64);
        let cpa = kx.hypot(ky);
        let angle_deg = (-ky).atan2(kx).to_degrees();
        let w = SineWave::new(0.7, angle_deg, cpa, 0.4).unwrap();
        let g = Grid::pupil_across(32).unwrap();
        let phase_of = |origin| {
            let map = SineWaveSet::new(vec![w], origin).phase_map(&g).unwrap();
            let mut p = Complex64::new(0.0, 0.0);
            for ((r, c), v) in map.indexed_iter() {
                let (x, y) = (g.coord(c), g.coord(r));
                p += v * Complex64::from_polar(1.0, -2.0 * PI * (kx * x + ky * y));
            }
            // a sin(theta + d) projects onto a N^2 e^{i d} / (2i).
            assert!((p.norm() / (0.7 * 32.0 * 32.0 / 2.0) - 1.0).abs() < 1e-9);
            p.arg()
        };
        let measured = phase_of(Origin::Corner) - phase_of(Origin::Centre);
        let documented = PI * w.cpa * (w.angle.cos() - w.angle.sin());
        let d = (measured - documented).rem_euclid(2.0 * PI);
        assert!(
            d.min(2.0 * PI - d) < 1e-9,
            "measured {measured}, documented {documented}"
        );
        // paper-notes.md quotes about 3.7 rad for the Airy-ring speckle (28.7 deg, 2.95 cpa).
        let speckle = SineWave::new(1.0, 28.7, 2.95, 0.0).unwrap();
        let airy = PI * speckle.cpa * (speckle.angle.cos() - speckle.angle.sin());
        assert!(
            (airy - 3.70).abs() < 0.05,
            "paper-notes: about 3.7 rad, got {airy}"
        );
    }

    #[test]
    fn invalid_waves_are_rejected() {
        assert!(SineWave::new(-0.1, 0.0, 1.0, 0.0).is_err());
        assert!(SineWave::new(0.1, f64::NAN, 1.0, 0.0).is_err());
        assert!(SineWave::new(0.1, 0.0, -1.0, 0.0).is_err());
        assert!(SineWave::new(0.1, 0.0, 1.0, f64::INFINITY).is_err());
        let g = Grid::pupil_across(16).unwrap();
        let set = SineWaveSet::new(
            vec![SineWave::new(0.1, 0.0, 8.0, 0.0).unwrap()],
            Origin::Centre,
        );
        assert!(matches!(set.phase_map(&g), Err(Error::AboveNyquist { .. })));
    }
}
