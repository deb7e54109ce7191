//! The pupil plane's phase as one exponential: every phase-only part of an instrument's pupil
//! plane (phase-only entrance aberrations, the DMs, the fixed plates) adds its phase at the
//! wavefront's wavelength, and the field is multiplied once,
//!
//! `E <- exp(i sum_k phi_k(lambda)) E`,
//!
//! which is the paper's `exp(i (phi + dm + plate))` (section 3) and one `sin`/`cos` per pixel
//! instead of one per part. Consecutive parts whose maps share a unit (metres met the same way,
//! or radians at the same reference wavelength) are summed as given and converted once, so a
//! stack of maps in radians at `lambda_ref` is `(lambda_ref / lambda) (phi + dm + plate)`, and
//! at `lambda_ref` the sum itself, bit for bit; a part alone gives its own element's numbers
//! ([`optics_core::OpdElement`], [`super::EntranceAberration`]). The adjoint multiplies by the
//! conjugate.

use super::aberration::{EntranceAberration, PathUnit};
use ndarray::{Array2, Zip};
use num_complex::Complex64;
use optics_core::{Element, Grid, OpdElement, Wavefront};
use std::f64::consts::PI;
use std::ops::Range;
use std::sync::Arc;

/// One phase-only part of the pupil plane, held by reference count.
#[derive(Clone)]
pub enum PhasePart {
    /// A phase-only entrance aberration.
    Aberration(Arc<EntranceAberration>),
    /// A DM or a fixed plate.
    Optic(Arc<OpdElement>),
}

/// How a map's numbers become radians (`phase = factor map / divisor`).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Conversion {
    /// Radians at a reference wavelength (metres).
    RadiansAt(f64),
    /// Metres, times `2 pi` and the path factor (2 for a reflective surface).
    Metres(f64),
}

impl Conversion {
    /// `(factor, divisor)` at `lambda`, written as the parts' own elements write them.
    fn factors(self, lambda: f64) -> (f64, f64) {
        match self {
            Conversion::RadiansAt(reference) if reference == lambda => (1.0, 1.0),
            Conversion::RadiansAt(reference) => (reference / lambda, 1.0),
            Conversion::Metres(factor) => (factor, lambda),
        }
    }
}

impl PhasePart {
    fn map(&self) -> &Array2<f64> {
        match self {
            PhasePart::Aberration(a) => a.path(),
            PhasePart::Optic(o) => o.map(),
        }
    }

    fn conversion(&self) -> Conversion {
        match self {
            PhasePart::Aberration(a) => match a.unit() {
                PathUnit::RadiansAt(reference) => Conversion::RadiansAt(reference),
                PathUnit::Metres => Conversion::Metres(2.0 * PI),
            },
            PhasePart::Optic(o) => match o.reference_wavelength() {
                Some(reference) => Conversion::RadiansAt(reference),
                None => Conversion::Metres(2.0 * PI * o.passage().path_factor()),
            },
        }
    }

    fn grid(&self) -> &Grid {
        match self {
            PhasePart::Aberration(a) => Element::grid(a.as_ref()),
            PhasePart::Optic(o) => o.grid(),
        }
    }
}

/// The summed phase of several parts, applied as one exponential (module docs).
pub struct PupilPhase {
    grid: Grid,
    parts: Vec<PhasePart>,
    /// Runs of consecutive parts sharing a conversion.
    groups: Vec<(Conversion, Range<usize>)>,
}

impl PupilPhase {
    /// The parts in order (each on `grid`, which the instrument checked when they were added).
    pub fn new(grid: Grid, parts: Vec<PhasePart>) -> optics_core::Result<Self> {
        let mut groups: Vec<(Conversion, Range<usize>)> = Vec::new();
        for (index, part) in parts.iter().enumerate() {
            part.grid().check_same(&grid, "PupilPhase")?;
            let conversion = part.conversion();
            match groups.last_mut() {
                Some((last, range)) if *last == conversion => range.end = index + 1,
                _ => groups.push((conversion, index..index + 1)),
            }
        }
        Ok(Self {
            grid,
            parts,
            groups,
        })
    }

    fn apply(&self, wf: &mut Wavefront, sign: f64) -> optics_core::Result<()> {
        self.grid.check_same(wf.grid(), "PupilPhase")?;
        let lambda = wf.wavelength();
        optics_core::error::check_positive("wavefront wavelength", lambda)?;
        let maps: Vec<&Array2<f64>> = self.parts.iter().map(PhasePart::map).collect();
        let groups: Vec<((f64, f64), Range<usize>)> = self
            .groups
            .iter()
            .map(|(conversion, range)| (conversion.factors(lambda), range.clone()))
            .collect();
        Zip::indexed(wf.field_mut()).par_for_each(|index, e| {
            let mut total: Option<f64> = None;
            for ((factor, divisor), range) in &groups {
                let mut sum = maps[range.start][index];
                for map in &maps[range.start + 1..range.end] {
                    sum += map[index];
                }
                let phase = factor * sum / divisor;
                total = Some(total.map_or(phase, |t| t + phase));
            }
            *e *= Complex64::from_polar(1.0, sign * total.unwrap_or(0.0));
        });
        Ok(())
    }
}

optics_core::phase_element!(PupilPhase);

#[cfg(test)]
mod tests {
    use super::*;
    use optics_core::testkit::{assert_adjoint, random_wavefront};
    use optics_core::{Operator, PhaseScreen};

    fn ramp(n: usize, scale: f64, tilt: f64) -> Array2<f64> {
        Array2::from_shape_fn((n, n), |(r, c)| {
            scale * (0.3 * r as f64 - tilt * c as f64 + 0.1)
        })
    }

    fn parts(g: Grid, reference: f64) -> Vec<PhasePart> {
        vec![
            PhasePart::Aberration(Arc::new(
                EntranceAberration::from_phase(g, ramp(10, 0.2, 0.7), reference).unwrap(),
            )),
            PhasePart::Optic(Arc::new(
                OpdElement::from_phase(g, ramp(10, -0.1, 0.2), reference).unwrap(),
            )),
            PhasePart::Optic(Arc::new(
                OpdElement::reflective(g, ramp(10, 2e-8, -0.4)).unwrap(),
            )),
            PhasePart::Optic(Arc::new(
                OpdElement::from_phase(g, ramp(10, 0.05, 1.1), reference).unwrap(),
            )),
        ]
    }

    #[test]
    fn adjoint_dot_test() {
        // Physics check: <A x, y> = <x, A* y> at the reference and away from it.
        let g = Grid::pupil_across(10).unwrap();
        let fused = PupilPhase::new(g, parts(g, 1.6e-6)).unwrap();
        assert_adjoint(&fused, 1.6e-6, 3, 1e-12);
        assert_adjoint(&fused, 1.9e-6, 4, 1e-12);
    }

    #[test]
    fn physics_one_exponential_is_the_parts_in_a_row() {
        // exp(i (a + b)) = exp(i a) exp(i b): the fused element against the parts applied one
        // after the other as their own elements, to rounding (a few ulps of a unit phasor).
        let g = Grid::pupil_across(10).unwrap();
        let list = parts(g, 1.6e-6);
        let fused = PupilPhase::new(g, list.clone()).unwrap();
        assert_eq!(fused.groups.len(), 3, "radians, metres, radians");
        for lambda in [1.6e-6, 1.3e-6, 2.2e-6] {
            let x = random_wavefront(g, lambda, 11);
            let mut row = x.clone();
            for part in &list {
                match part {
                    PhasePart::Aberration(a) => a.forward_in_place(&mut row).unwrap(),
                    PhasePart::Optic(o) => o.forward_in_place(&mut row).unwrap(),
                }
            }
            let one = fused.forward(&x).unwrap();
            for (a, b) in one.field().iter().zip(row.field()) {
                assert!((a - b).norm() < 1e-14 * b.norm().max(1.0), "{a} {b}");
            }
        }
    }

    #[test]
    fn maps_in_one_unit_are_summed_first_and_a_part_alone_is_its_element() {
        // Regression guard of the bits: radians at the reference sum as given (the phase screen
        // of the sum, bit for bit), and away from it the sum is scaled once.
        let g = Grid::pupil_across(10).unwrap();
        let reference = 1.6e-6;
        let (a, b) = (ramp(10, 0.2, 0.7), ramp(10, -0.1, 0.2));
        let fused = PupilPhase::new(
            g,
            vec![
                PhasePart::Aberration(Arc::new(
                    EntranceAberration::from_phase(g, a.clone(), reference).unwrap(),
                )),
                PhasePart::Optic(Arc::new(
                    OpdElement::from_phase(g, b.clone(), reference).unwrap(),
                )),
            ],
        )
        .unwrap();
        let x = random_wavefront(g, reference, 5);
        let screen = PhaseScreen::new(g, &a + &b).unwrap();
        assert_eq!(
            fused.forward(&x).unwrap().field(),
            screen.forward(&x).unwrap().field()
        );
        let lambda = 1.9e-6;
        let x = random_wavefront(g, lambda, 6);
        let scale = reference / lambda;
        let screen = PhaseScreen::new(g, (&a + &b).mapv(|v| scale * v)).unwrap();
        assert_eq!(
            fused.forward(&x).unwrap().field(),
            screen.forward(&x).unwrap().field()
        );
        let alone = OpdElement::reflective(g, ramp(10, 2e-8, -0.4)).unwrap();
        let single = PupilPhase::new(g, vec![PhasePart::Optic(Arc::new(alone.clone()))]).unwrap();
        assert_eq!(
            single.forward(&x).unwrap().field(),
            alone.forward(&x).unwrap().field()
        );
    }
}
