//! An entrance aberration: an optical path difference and, optionally, a fractional amplitude
//! error, applied together as one pointwise [`optics_core::Element`] (paper section 3: "phase screen ... 1%
//! amplitude errors"),
//!
//! `E <- (1 + a) exp(i phi(lambda)) E`,
//!
//! where the phase is read at each wavefront's wavelength ([`optics_core::units`]): an OPD map
//! in metres gives `phi = 2 pi OPD / lambda`; a map given in radians at a reference wavelength
//! (a screen generated with its rms in radians there) gives `phi lambda_ref / lambda`, the same
//! bits at the reference. The amplitude error is achromatic; given alone
//! ([`EntranceAberration::amplitude_only`]) it is a real multiply and the phase can be given
//! apart. Applying the two as one factor
//! `from_polar(1 + a, phi)` keeps the numbers of the experiments that wrote it so. The adjoint
//! multiplies by the conjugate factor.

use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::units::{opd_to_phase, phase_at_wavelength};
use optics_core::{Grid, Wavefront};

/// What the numbers of an [`EntranceAberration`]'s path map are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathUnit {
    /// Metres of optical path difference.
    Metres,
    /// Radians at a reference wavelength (metres).
    RadiansAt(f64),
}

/// An OPD (with an optional fractional amplitude error) on the entrance grid (module docs).
#[derive(Debug, Clone)]
pub struct EntranceAberration {
    grid: Grid,
    path: Array2<f64>,
    unit: PathUnit,
    amplitude: Option<Array2<f64>>,
    /// An amplitude error alone ([`EntranceAberration::amplitude_only`]): no phase is applied.
    phase_free: bool,
}

impl EntranceAberration {
    /// An optical path difference map `opd` (metres) on `grid`.
    pub fn from_opd(grid: Grid, opd: Array2<f64>) -> crate::Result<Self> {
        Self::checked(grid, opd, PathUnit::Metres, None)
    }

    /// A phase map (radians at `reference_wavelength`, metres) on `grid`: the OPD
    /// `phase lambda_ref / (2 pi)`, kept in radians so the phase at the reference is `phase`
    /// bit for bit.
    pub fn from_phase(
        grid: Grid,
        phase: Array2<f64>,
        reference_wavelength: f64,
    ) -> crate::Result<Self> {
        optics_core::error::check_positive("reference wavelength (m)", reference_wavelength)?;
        Self::checked(grid, phase, PathUnit::RadiansAt(reference_wavelength), None)
    }

    /// Adds a fractional amplitude error `a` (the field is multiplied by `1 + a`; same shape,
    /// finite).
    pub fn with_amplitude(self, amplitude: Array2<f64>) -> crate::Result<Self> {
        let phase_free = self.phase_free;
        let mut with = Self::checked(self.grid, self.path, self.unit, Some(amplitude))?;
        with.phase_free = phase_free;
        Ok(with)
    }

    /// A fractional amplitude error `a` alone on `grid` (the field is multiplied by the real
    /// `1 + a`, as an [`optics_core::AmplitudeMask`] of `1 + a` does, bit for bit): the amplitude
    /// half of an aberration whose phase is given apart, so that the phase joins the pupil
    /// plane's one exponential ([`super::Instrument::pupil_optics`]). Its path map is zero.
    pub fn amplitude_only(grid: Grid, amplitude: Array2<f64>) -> crate::Result<Self> {
        let zero = Array2::zeros((grid.n(), grid.n()));
        let mut only = Self::checked(grid, zero, PathUnit::Metres, Some(amplitude))?;
        only.phase_free = true;
        Ok(only)
    }

    /// Whether the aberration is a phase alone (no amplitude map): such a phase joins the
    /// pupil plane's one exponential.
    pub fn is_phase_only(&self) -> bool {
        self.amplitude.is_none()
    }

    fn checked(
        grid: Grid,
        path: Array2<f64>,
        unit: PathUnit,
        amplitude: Option<Array2<f64>>,
    ) -> crate::Result<Self> {
        let n = grid.n();
        for (what, map) in [
            ("aberration path map", Some(&path)),
            ("aberration amplitude map", amplitude.as_ref()),
        ] {
            let Some(map) = map else { continue };
            if map.dim() != (n, n) {
                return Err(optics_core::Error::GridMismatch {
                    context: "EntranceAberration",
                    expected: format!("{n}x{n} ({what} on the entrance grid)"),
                    found: format!("{}x{}", map.nrows(), map.ncols()),
                }
                .into());
            }
            optics_core::ensure_finite(what, map)?;
        }
        Ok(Self {
            grid,
            path,
            unit,
            amplitude,
            phase_free: false,
        })
    }

    /// The path map as given (metres, or radians at the reference: [`EntranceAberration::unit`]).
    pub fn path(&self) -> &Array2<f64> {
        &self.path
    }

    /// The unit of [`EntranceAberration::path`].
    pub fn unit(&self) -> PathUnit {
        self.unit
    }

    /// The fractional amplitude error, if any.
    pub fn amplitude(&self) -> Option<&Array2<f64>> {
        self.amplitude.as_ref()
    }

    /// The optical path difference in metres (allocating).
    pub fn opd(&self) -> Array2<f64> {
        match self.unit {
            PathUnit::Metres => self.path.clone(),
            PathUnit::RadiansAt(reference) => self
                .path
                .mapv(|p| optics_core::units::phase_to_opd(p, reference)),
        }
    }

    /// The phase of one path value at `wavelength`.
    fn phase(unit: PathUnit, value: f64, wavelength: f64) -> f64 {
        match unit {
            PathUnit::Metres => opd_to_phase(value, wavelength),
            PathUnit::RadiansAt(reference) => phase_at_wavelength(value, reference, wavelength),
        }
    }

    fn apply(&self, wf: &mut Wavefront, sign: f64) -> optics_core::Result<()> {
        self.grid.check_same(wf.grid(), "EntranceAberration")?;
        let lambda = wf.wavelength();
        let unit = self.unit;
        match &self.amplitude {
            Some(amplitude) if self.phase_free => Zip::from(wf.field_mut())
                .and(amplitude)
                .par_for_each(|e, &a| *e *= 1.0 + a),
            Some(amplitude) => Zip::from(wf.field_mut())
                .and(&self.path)
                .and(amplitude)
                .par_for_each(|e, &p, &a| {
                    *e *= Complex64::from_polar(1.0 + a, sign * Self::phase(unit, p, lambda))
                }),
            None => Zip::from(wf.field_mut())
                .and(&self.path)
                .par_for_each(|e, &p| {
                    *e *= Complex64::from_polar(1.0, sign * Self::phase(unit, p, lambda))
                }),
        }
        Ok(())
    }
}

optics_core::phase_element!(EntranceAberration);

#[cfg(test)]
mod tests {
    use super::*;
    use optics_core::testkit::{assert_adjoint, random_wavefront};
    use optics_core::{OpdElement, Operator};

    fn ramp(n: usize, scale: f64) -> Array2<f64> {
        Array2::from_shape_fn((n, n), |(r, c)| {
            scale * (0.3 * r as f64 - 0.7 * c as f64 + 0.1)
        })
    }

    #[test]
    fn adjoint_dot_test() {
        // Physics check: <A x, y> = <x, A* y> with and without the amplitude error, both units.
        let g = Grid::pupil_across(12).unwrap();
        let opd = EntranceAberration::from_opd(g, ramp(12, 3e-8)).unwrap();
        assert_adjoint(&opd, 1.1e-6, 3, 1e-12);
        let phase = EntranceAberration::from_phase(g, ramp(12, 0.2), 1.6e-6)
            .unwrap()
            .with_amplitude(ramp(12, 0.01))
            .unwrap();
        assert_adjoint(&phase, 1.6e-6, 4, 1e-12);
        assert_adjoint(&phase, 1.9e-6, 5, 1e-12);
    }

    #[test]
    fn without_amplitude_it_is_the_opd_element_bit_for_bit() {
        // Regression guard: the same numbers as optics-core's OpdElement in both units.
        let g = Grid::pupil_across(8).unwrap();
        let x = random_wavefront(g, 1.3e-6, 7);
        let ours = EntranceAberration::from_opd(g, ramp(8, 2e-8)).unwrap();
        let theirs = OpdElement::new(g, ramp(8, 2e-8)).unwrap();
        assert_eq!(
            ours.forward(&x).unwrap().field(),
            theirs.forward(&x).unwrap().field()
        );
        for lambda in [1.3e-6, 1.6e-6] {
            let x = random_wavefront(g, lambda, 8);
            let ours = EntranceAberration::from_phase(g, ramp(8, 0.3), 1.6e-6).unwrap();
            let theirs = OpdElement::from_phase(g, ramp(8, 0.3), 1.6e-6).unwrap();
            assert_eq!(
                ours.forward(&x).unwrap().field(),
                theirs.forward(&x).unwrap().field()
            );
        }
    }

    #[test]
    fn an_amplitude_alone_is_the_amplitude_mask_of_one_plus_it_bit_for_bit() {
        // Regression guard: the real multiply of an AmplitudeMask, no phase, at any wavelength.
        let g = Grid::pupil_across(8).unwrap();
        let amplitude = ramp(8, 0.01);
        let ours = EntranceAberration::amplitude_only(g, amplitude.clone()).unwrap();
        let theirs = optics_core::AmplitudeMask::new(g, amplitude.mapv(|a| 1.0 + a)).unwrap();
        assert!(!ours.is_phase_only());
        for lambda in [1.3e-6, 1.6e-6] {
            let x = random_wavefront(g, lambda, 9);
            assert_eq!(
                ours.forward(&x).unwrap().field(),
                theirs.forward(&x).unwrap().field()
            );
        }
        assert_adjoint(&ours, 1.6e-6, 10, 1e-12);
    }

    #[test]
    fn physics_phase_scales_as_one_over_lambda_and_amplitude_is_achromatic() {
        let g = Grid::pupil_across(6).unwrap();
        let ab = EntranceAberration::from_phase(g, ramp(6, 0.1), 1e-6)
            .unwrap()
            .with_amplitude(ramp(6, 0.02))
            .unwrap();
        let at = |l: f64| ab.forward(&Wavefront::flat(g, l).unwrap()).unwrap();
        let (short, long) = (at(1e-6), at(2e-6));
        for (((e1, e2), p), a) in short
            .field()
            .iter()
            .zip(long.field())
            .zip(ab.path())
            .zip(ab.amplitude().unwrap())
        {
            assert!((e1.arg() - p).abs() < 1e-12);
            assert!((e2.arg() - 0.5 * p).abs() < 1e-12);
            assert!((e1.norm() - (1.0 + a)).abs() < 1e-14 && (e2.norm() - e1.norm()).abs() < 1e-14);
        }
        assert!(EntranceAberration::from_opd(g, Array2::zeros((5, 6))).is_err());
        let mut bad = Array2::zeros((6, 6));
        bad[[1, 2]] = f64::NAN;
        assert!(EntranceAberration::from_opd(g, Array2::zeros((6, 6)))
            .unwrap()
            .with_amplitude(bad)
            .is_err());
    }
}
