//! Unit conversions between the lengths the configs speak (nm), the lengths the optics use (m)
//! and the phase a wavefront picks up (rad): the one place the factors `2 pi / lambda`, `4 pi /
//! lambda` and `1e-9` are written (the crate's conventions; design section 3, "phase-type
//! optics are OPD in metres; the phase at the wavefront's wavelength is `2 pi OPD / lambda`, a
//! reflective surface counts twice").
//!
//! - an optical path difference `OPD` (m) gives the phase `phi = 2 pi OPD / lambda`
//!   ([`opd_to_phase`], [`phase_to_opd`]);
//! - a reflective surface `s` (m) changes the path by `2 s`: `phi = 4 pi s / lambda`
//!   ([`surface_to_phase`], [`phase_to_surface`]);
//! - a phase given in radians at a reference wavelength (eq. 5's amplitudes, a screen's rms)
//!   is `phi lambda_ref / lambda` at `lambda` ([`phase_at_wavelength`], its factor
//!   [`phase_scale`]);
//! - `1 nm = 1e-9 m` ([`nm_to_m`], [`m_to_nm`]).
//!
//! Each function is written in one fixed floating-point order (given in its docs), so code that
//! replaces a hand-written conversion by it keeps every number's bits when the order matches.

use std::f64::consts::PI;

/// Metres per nanometre.
pub const METRES_PER_NM: f64 = 1e-9;

/// Nanometres per metre.
pub const NM_PER_METRE: f64 = 1e9;

/// Nanometres to metres: `nm * 1e-9`.
pub fn nm_to_m(nm: f64) -> f64 {
    nm * METRES_PER_NM
}

/// Metres to nanometres: `m * 1e9`.
pub fn m_to_nm(m: f64) -> f64 {
    m * NM_PER_METRE
}

/// The phase (rad) of an optical path difference `opd` (m) at `wavelength` (m):
/// `2 pi opd / wavelength`, evaluated as `(2 pi opd) / wavelength`.
pub fn opd_to_phase(opd: f64, wavelength: f64) -> f64 {
    2.0 * PI * opd / wavelength
}

/// The optical path difference (m) that gives `phase` (rad) at `wavelength` (m):
/// `phase wavelength / (2 pi)`, evaluated as `(phase wavelength) / (2 pi)`.
pub fn phase_to_opd(phase: f64, wavelength: f64) -> f64 {
    phase * wavelength / (2.0 * PI)
}

/// The phase (rad) of an optical path difference given in nanometres, `opd_nm`, at
/// `wavelength` (m): `2 pi opd_nm 1e-9 / wavelength`, evaluated left to right (a config's
/// "nm of wavefront" read as radians).
pub fn nm_opd_to_phase(opd_nm: f64, wavelength: f64) -> f64 {
    2.0 * PI * opd_nm * METRES_PER_NM / wavelength
}

/// The optical path difference in nanometres that gives `phase` (rad) at `wavelength` (m):
/// [`m_to_nm`] of [`phase_to_opd`].
pub fn phase_to_nm_opd(phase: f64, wavelength: f64) -> f64 {
    m_to_nm(phase_to_opd(phase, wavelength))
}

/// The phase (rad) of a reflective surface `surface` (m) at `wavelength` (m): the path
/// changes by twice the surface, `4 pi surface / wavelength`, evaluated as
/// `(4 pi surface) / wavelength`.
pub fn surface_to_phase(surface: f64, wavelength: f64) -> f64 {
    4.0 * PI * surface / wavelength
}

/// The reflective surface (m) that gives `phase` (rad) at `wavelength` (m): half the OPD,
/// `phase wavelength / (4 pi)`.
pub fn phase_to_surface(phase: f64, wavelength: f64) -> f64 {
    phase * wavelength / (4.0 * PI)
}

/// The factor a phase given in radians at `reference` (m) takes at `wavelength` (m):
/// `reference / wavelength` (exactly 1 at the reference).
pub fn phase_scale(reference: f64, wavelength: f64) -> f64 {
    reference / wavelength
}

/// A phase `phase` (rad) given at `reference` (m), read at `wavelength` (m): the same OPD,
/// so `phase (reference / wavelength)`; `phase` itself, bit for bit, at the reference.
pub fn phase_at_wavelength(phase: f64, reference: f64, wavelength: f64) -> f64 {
    phase * phase_scale(reference, wavelength)
}

/// The wavenumber `2 pi / wavelength` (rad/m): the phase (rad) per metre of optical path.
pub fn wavenumber(wavelength: f64) -> f64 {
    2.0 * PI / wavelength
}

/// Nanometres of optical path difference per radian of phase at `wavelength` (m):
/// `wavelength 1e9 / (2 pi)`, evaluated as `(wavelength 1e9) / (2 pi)` (a phase rms times it
/// is that rms in "nm of wavefront").
pub fn nm_opd_per_radian(wavelength: f64) -> f64 {
    wavelength * NM_PER_METRE / (2.0 * PI)
}

/// Nanometres of reflective surface per radian of phase at `wavelength` (m): half
/// [`nm_opd_per_radian`], `(wavelength 1e9) / (4 pi)`.
pub fn nm_surface_per_radian(wavelength: f64) -> f64 {
    wavelength * NM_PER_METRE / (4.0 * PI)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn analytic_values() {
        // Physics check: a quarter wave of OPD is pi/2; a quarter-wave surface reflects into
        // half a wave, pi.
        let lambda = 1.6e-6;
        assert!((opd_to_phase(lambda / 4.0, lambda) - PI / 2.0).abs() < 1e-15);
        assert!((surface_to_phase(lambda / 4.0, lambda) - PI).abs() < 1e-15);
        assert!((phase_to_opd(2.0 * PI, lambda) - lambda).abs() < 1e-21);
        assert!((phase_to_surface(2.0 * PI, lambda) - lambda / 2.0).abs() < 1e-21);
        // 40 nm of wavefront at 1.65 um: 2 pi 40 / 1650 rad.
        let rad = nm_opd_to_phase(40.0, 1.65e-6);
        assert!((rad - 2.0 * PI * 40.0 / 1650.0).abs() < 1e-15);
        assert!((phase_to_nm_opd(rad, 1.65e-6) - 40.0).abs() < 1e-12);
        assert_eq!(nm_to_m(655.0), 655.0 * 1e-9);
        assert_eq!(m_to_nm(1e-9), 1.0);
        // Radians at the reference are the same bits there and half at twice the wavelength.
        assert_eq!(phase_at_wavelength(0.37, 1.6e-6, 1.6e-6), 0.37);
        assert_eq!(phase_at_wavelength(0.37, 1.6e-6, 3.2e-6), 0.185);
        // One wave of path is 2 pi rad; a radian is lambda / (2 pi) of path, half that of
        // surface.
        assert!((wavenumber(lambda) * lambda - 2.0 * PI).abs() < 1e-15);
        assert!((nm_opd_per_radian(1.65e-6) * 2.0 * PI - 1650.0).abs() < 1e-9);
        assert!((nm_surface_per_radian(1.65e-6) * 4.0 * PI - 1650.0).abs() < 1e-9);
    }

    #[test]
    fn same_bits_as_the_crate_opd_element() {
        // Regression guard: the OPD element's phase is these functions' numbers bit for bit.
        use crate::{Grid, OpdElement};
        use ndarray::Array2;
        let g = Grid::pupil_across(4).unwrap();
        let map = Array2::from_shape_fn((4, 4), |(r, c)| 1e-8 * (r as f64 - 0.3 * c as f64));
        let lambda = 1.37e-6;
        let t = OpdElement::new(g, map.clone())
            .unwrap()
            .phase_at(lambda)
            .unwrap();
        let s = OpdElement::reflective(g, map.clone())
            .unwrap()
            .phase_at(lambda)
            .unwrap();
        for ((a, b), m) in t.iter().zip(&s).zip(&map) {
            assert_eq!(*a, opd_to_phase(*m, lambda));
            assert_eq!(*b, surface_to_phase(*m, lambda));
        }
    }

    proptest! {
        #![proptest_config(crate::testkit::fixed_seed_config(64, 0x0417_5eed, "proptest-regressions/units.txt"))]

        #[test]
        fn round_trips(value in -1e3f64..1e3, wavelength in 1e-7f64..1e-4) {
            let rel = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1e-300);
            prop_assert!(rel(phase_to_opd(opd_to_phase(value * 1e-9, wavelength), wavelength), value * 1e-9));
            prop_assert!(rel(phase_to_surface(surface_to_phase(value * 1e-9, wavelength), wavelength), value * 1e-9));
            prop_assert!(rel(opd_to_phase(phase_to_opd(value, wavelength), wavelength), value));
            prop_assert!(rel(m_to_nm(nm_to_m(value)), value));
            prop_assert!(rel(phase_to_nm_opd(nm_opd_to_phase(value, wavelength), wavelength), value));
            // A reflective surface counts twice.
            prop_assert!(rel(surface_to_phase(value * 1e-9, wavelength), 2.0 * opd_to_phase(value * 1e-9, wavelength)));
            // Radians at a reference keep their OPD at every wavelength.
            let reference = 1.6e-6;
            prop_assert!(rel(
                phase_to_opd(phase_at_wavelength(value, reference, wavelength), wavelength),
                phase_to_opd(value, reference)
            ));
        }
    }
}
