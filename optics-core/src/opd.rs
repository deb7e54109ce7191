//! Phase elements defined by an optical path difference:
//! the map is a length in metres and the phase it gives is read at the wavefront's wavelength,
//!
//! `phi = 2 pi m OPD / lambda`,
//!
//! with `m = 1` for a transmitted OPD (a phase plate, an aberration screen) and `m = 2` for a
//! reflective surface `s` (a DM: the path changes by `2 s`, so `phi = 4 pi s / lambda`, the
//! crate-level convention). A broadband run applies the same element at every wavelength; the
//! phase scales as `1 / lambda` (tested: doubling the wavelength halves it).

use crate::error::{check_positive, Result};
use crate::grid::Grid;
use crate::wavefront::Wavefront;
use ndarray::Array2;
use std::f64::consts::PI;

/// How the light meets an [`OpdElement`]'s map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Passage {
    /// The map is the optical path difference itself (`phi = 2 pi OPD / lambda`).
    Transmitted,
    /// The map is a reflective surface `s`; the path changes by `2 s` (`phi = 4 pi s / lambda`).
    Reflected,
}

impl Passage {
    /// Optical path per unit of map: 1 (transmitted) or 2 (reflected).
    pub fn path_factor(self) -> f64 {
        match self {
            Passage::Transmitted => 1.0,
            Passage::Reflected => 2.0,
        }
    }
}

/// What the numbers of an [`OpdElement`]'s map are.
#[derive(Debug, Clone, Copy, PartialEq)]
enum MapUnit {
    /// Metres of path (or of surface), met as the passage says.
    Metres(Passage),
    /// Radians at a reference wavelength (metres): the OPD `phase lambda_ref / (2 pi)`, kept in
    /// radians so that at `lambda_ref` the phase is the given one bit for bit.
    RadiansAt(f64),
}

/// A phase element defined by an optical path: `E <- exp(i 2 pi m OPD / lambda) E` at the
/// wavefront's wavelength `lambda` (module docs); the adjoint multiplies by the conjugate.
#[derive(Debug, Clone)]
pub struct OpdElement {
    grid: Grid,
    map: Array2<f64>,
    unit: MapUnit,
}

impl OpdElement {
    /// A transmitted optical path difference map (metres) on `grid`; every value finite.
    pub fn new(grid: Grid, opd: Array2<f64>) -> Result<Self> {
        Self::with_passage(grid, opd, Passage::Transmitted)
    }

    /// A reflective surface map (metres) on `grid`: `phi = 4 pi s / lambda`.
    pub fn reflective(grid: Grid, surface: Array2<f64>) -> Result<Self> {
        Self::with_passage(grid, surface, Passage::Reflected)
    }

    /// A map (metres) met as `passage` says; its shape must be the grid's, every value finite.
    pub fn with_passage(grid: Grid, map: Array2<f64>, passage: Passage) -> Result<Self> {
        Self::checked(grid, map, MapUnit::Metres(passage))
    }

    /// The transmitted OPD that gives `phase` (radians) at `reference_wavelength` (metres),
    /// `OPD = phase lambda_ref / (2 pi)`: optics specified in radians at a design wavelength
    /// (eq. 5's sine waves, a DM mode set). At `lambda` the phase is `phase lambda_ref /
    /// lambda`; at `lambda_ref` it is `phase` bit for bit (a [`crate::PhaseScreen`]'s numbers).
    pub fn from_phase(grid: Grid, phase: Array2<f64>, reference_wavelength: f64) -> Result<Self> {
        check_positive("reference wavelength", reference_wavelength)?;
        Self::checked(grid, phase, MapUnit::RadiansAt(reference_wavelength))
    }

    fn checked(grid: Grid, map: Array2<f64>, unit: MapUnit) -> Result<Self> {
        crate::element::check_map("OpdElement::new", &grid, &map)?;
        crate::health::ensure_finite("OPD map", &map)?;
        Ok(Self { grid, map, unit })
    }

    /// The grid of the element.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The map as given: metres (the OPD, or the surface for [`Passage::Reflected`]), or
    /// radians at the reference wavelength for [`OpdElement::from_phase`].
    pub fn map(&self) -> &Array2<f64> {
        &self.map
    }

    /// How the light meets the map ([`Passage::Transmitted`] for [`OpdElement::from_phase`]).
    pub fn passage(&self) -> Passage {
        match self.unit {
            MapUnit::Metres(p) => p,
            MapUnit::RadiansAt(_) => Passage::Transmitted,
        }
    }

    /// The reference wavelength of an element made by [`OpdElement::from_phase`].
    pub fn reference_wavelength(&self) -> Option<f64> {
        match self.unit {
            MapUnit::Metres(_) => None,
            MapUnit::RadiansAt(l) => Some(l),
        }
    }

    /// The optical path difference in metres (allocating): the map times 2 for a reflective
    /// surface, `phase lambda_ref / (2 pi)` for [`OpdElement::from_phase`].
    pub fn opd(&self) -> Array2<f64> {
        match self.unit {
            MapUnit::Metres(p) => self.map.mapv(|s| p.path_factor() * s),
            MapUnit::RadiansAt(l) => self.map.mapv(|v| v * l / (2.0 * PI)),
        }
    }

    /// Replaces the map by `map` (same unit and shape, finite) without allocating: a DM's new
    /// surface each iteration.
    pub fn assign_map(&mut self, map: &Array2<f64>) -> Result<()> {
        crate::element::check_map("OpdElement::assign_map", &self.grid, map)?;
        crate::health::ensure_finite("OPD map", map)?;
        self.map.assign(map);
        Ok(())
    }

    /// The phase of one map value at `lambda`, as `(numerator factor, divisor)`: `value k /
    /// lambda` for metres (`k = 2 pi m`; for a reflective map `4 pi s / lambda` exactly as it
    /// is written elsewhere, the factor 2 being exact), `value (lambda_ref / lambda) / 1` for
    /// radians (the ratio is exactly 1 at `lambda_ref`).
    fn phase_factors(&self, lambda: f64) -> (f64, f64) {
        match self.unit {
            MapUnit::Metres(p) => (2.0 * PI * p.path_factor(), lambda),
            MapUnit::RadiansAt(reference) if reference == lambda => (1.0, 1.0),
            MapUnit::RadiansAt(reference) => (reference / lambda, 1.0),
        }
    }

    /// The phase (radians) the element gives at `wavelength` (metres), allocating.
    pub fn phase_at(&self, wavelength: f64) -> Result<Array2<f64>> {
        check_positive("wavelength", wavelength)?;
        let (k, d) = self.phase_factors(wavelength);
        Ok(self.map.mapv(|s| k * s / d))
    }

    fn apply(&self, wf: &mut Wavefront, sign: f64) -> Result<()> {
        self.grid.check_same(wf.grid(), "OpdElement")?;
        let lambda = wf.wavelength();
        check_positive("wavefront wavelength", lambda)?;
        let (k, d) = self.phase_factors(lambda);
        crate::element::multiply_by_phase(wf, &self.map, |s| sign * (k * s / d));
        Ok(())
    }
}

crate::phase_element!(OpdElement);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operator::Operator;
    use crate::testkit::{assert_adjoint, random_wavefront};

    fn ramp(n: usize) -> Array2<f64> {
        Array2::from_shape_fn((n, n), |(r, c)| {
            1e-7 * (0.3 * r as f64 - 0.7 * c as f64 + 0.1)
        })
    }

    #[test]
    fn physics_phase_halves_when_the_wavelength_doubles() {
        // Measured on the field, not recomputed: the phase a unit wave picks up, read with arg.
        let g = Grid::pupil_across(8).unwrap();
        let el = OpdElement::new(g, ramp(8)).unwrap();
        let lambda = 1.6e-6;
        let at = |l: f64| el.forward(&Wavefront::flat(g, l).unwrap()).unwrap();
        let (short, long) = (at(lambda), at(2.0 * lambda));
        for ((e1, e2), s) in short.field().iter().zip(long.field()).zip(el.map()) {
            assert!((e1.arg() - 2.0 * PI * s / lambda).abs() < 1e-12);
            assert!((e2.arg() - 0.5 * e1.arg()).abs() < 1e-12);
        }
        // A reflective surface counts twice: the same map reflected at 2 lambda gives the
        // transmitted phase at lambda.
        let mirror = OpdElement::reflective(g, ramp(8)).unwrap();
        let reflected = mirror
            .forward(&Wavefront::flat(g, 2.0 * lambda).unwrap())
            .unwrap();
        for (e1, e2) in short.field().iter().zip(reflected.field()) {
            assert!((e1 - e2).norm() < 1e-14);
        }
    }

    #[test]
    fn from_phase_gives_the_phase_back_at_the_reference_wavelength_and_is_unitary() {
        let g = Grid::pupil_across(6).unwrap();
        let phase = Array2::from_shape_fn((6, 6), |(r, c)| 0.4 * r as f64 - 0.25 * c as f64);
        let el = OpdElement::from_phase(g, phase.clone(), 1.65e-6).unwrap();
        assert_eq!(el.phase_at(1.65e-6).unwrap(), phase);
        // Bit for bit the phase screen of the same radians at the reference wavelength.
        let x = random_wavefront(g, 1.65e-6, 4);
        let screen = crate::PhaseScreen::new(g, phase.clone()).unwrap();
        assert_eq!(
            el.forward(&x).unwrap().field(),
            screen.forward(&x).unwrap().field()
        );
        assert_eq!(
            el.backward(&x).unwrap().field(),
            screen.backward(&x).unwrap().field()
        );
        // At twice the wavelength, half the phase; the OPD is phase lambda_ref / (2 pi).
        for (a, b) in el.phase_at(3.3e-6).unwrap().iter().zip(&phase) {
            assert!((a - 0.5 * b).abs() < 1e-15);
        }
        let opd = el.opd();
        assert!((opd[[3, 1]] - phase[[3, 1]] * 1.65e-6 / (2.0 * PI)).abs() < 1e-22);
        assert_adjoint(&el, 1.65e-6, 11, 1e-12);
        assert_adjoint(
            &OpdElement::reflective(g, ramp(6)).unwrap(),
            0.8e-6,
            12,
            1e-12,
        );
        let x = random_wavefront(g, 1e-6, 3);
        let y = el.backward(&el.forward(&x).unwrap()).unwrap();
        crate::testkit::assert_field_close(y.field(), x.field(), 1e-15);
    }

    #[test]
    fn bad_maps_are_rejected() {
        let g = Grid::pupil_across(4).unwrap();
        let mut m = Array2::zeros((4, 4));
        assert!(OpdElement::new(g, Array2::zeros((3, 4))).is_err());
        assert!(OpdElement::from_phase(g, m.clone(), 0.0).is_err());
        let mut el = OpdElement::new(g, m.clone()).unwrap();
        m[[2, 1]] = f64::INFINITY;
        assert!(el.assign_map(&m).is_err());
        assert!(OpdElement::reflective(g, m).is_err());
    }
}
