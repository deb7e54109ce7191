//! Invariants of the eq. 4 slopes (issue 3): closed form against the exact numeric slopes of a
//! finely sampled sine, linearity, piston and tilt.

use dm::{Origin, SineWave, SineWaveSet};
use ndarray::Array2;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use wfs::{EdgeLattice, EdgeRule, ShackHartmann, Slopes, UsedCriterion};

fn max_abs_diff(a: &Slopes, b: &Slopes) -> f64 {
    a.to_vector()
        .iter()
        .zip(b.to_vector())
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

fn max_abs(a: &Slopes) -> f64 {
    a.to_vector().iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

fn random_lattice_map(len: usize, seed: u64) -> Array2<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    Array2::from_shape_fn((len, len), |_| rng.gen_range(-1.0..1.0))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Closed form (gradient at the centre times two sincs) equals the numeric edge-integral
    /// slopes of the finely sampled sine (Simpson, 40 intervals per subaperture) to 1e-6 of the
    /// largest slope, for any amplitude, angle, phase, either origin, and cpa below the
    /// subaperture Nyquist limit (14.5 for 29 across).
    #[test]
    fn closed_form_equals_numeric(
        a in 0.01..2.0f64, angle in -180.0..180.0f64, cpa in 0.05..14.45f64,
        phase in -std::f64::consts::PI..std::f64::consts::PI, corner in any::<bool>(),
    ) {
        let s = ShackHartmann::lab();
        let origin = if corner { Origin::Corner } else { Origin::Centre };
        let set = SineWaveSet::new(vec![SineWave::new(a, angle, cpa, phase).unwrap()], origin);
        let lattice = EdgeLattice::new(40, EdgeRule::Simpson).unwrap();
        let closed = s.closed_form_slopes(&set);
        let numeric = s.numeric_slopes(&lattice, &s.sample_sine_set(&lattice, &set)).unwrap();
        let rel = max_abs_diff(&closed, &numeric) / max_abs(&closed);
        prop_assert!(rel < 1e-6, "relative difference {rel:e} at cpa {cpa}");
    }

    /// Numeric slopes are linear in the phase map (both rules), to rounding.
    #[test]
    fn numeric_slopes_are_linear(seed in any::<u64>(), alpha in -3.0..3.0f64, beta in -3.0..3.0f64,
                                 m in 1usize..=4, simpson in any::<bool>()) {
        let s = ShackHartmann::new(11, UsedCriterion::CentreInside).unwrap();
        let (m, rule) = if simpson { (2 * m, EdgeRule::Simpson) } else { (m, EdgeRule::Trapezoid) };
        let lattice = EdgeLattice::new(m, rule).unwrap();
        let len = 11 * m + 1;
        let p = random_lattice_map(len, seed);
        let q = random_lattice_map(len, seed ^ 0x5eed);
        let combo = &p * alpha + &q * beta;
        let sp = s.numeric_slopes(&lattice, &p).unwrap();
        let sq = s.numeric_slopes(&lattice, &q).unwrap();
        let sc = s.numeric_slopes(&lattice, &combo).unwrap();
        let expect = Slopes::from_vector(
            &sp.to_vector().iter().zip(sq.to_vector()).map(|(x, y)| alpha * x + beta * y).collect::<Vec<_>>(),
        );
        prop_assert!(max_abs_diff(&sc, &expect) < 1e-11 * (1.0 + max_abs(&expect)));
    }

    /// Closed-form slopes of a sum of waves are the sum of the slopes, and scale with amplitude.
    #[test]
    fn closed_form_is_linear(w1 in optics_core::testkit::sine_wave_params(1.0, 0.0, 14.0),
                             w2 in optics_core::testkit::sine_wave_params(1.0, 0.0, 14.0)) {
        let s = ShackHartmann::lab();
        let a = SineWave::new(w1.0, w1.1, w1.2, w1.3).unwrap();
        let b = SineWave::new(w2.0, w2.1, w2.2, w2.3).unwrap();
        let both = s.closed_form_slopes(&SineWaveSet::new(vec![a, b], Origin::Corner));
        let sa = s.closed_form_slopes(&SineWaveSet::new(vec![a], Origin::Corner));
        let sb = s.closed_form_slopes(&SineWaveSet::new(vec![b], Origin::Corner));
        let sum = Slopes::from_vector(&sa.to_vector().iter().zip(sb.to_vector()).map(|(x, y)| x + y).collect::<Vec<_>>());
        prop_assert!(max_abs_diff(&both, &sum) < 1e-12 * (1.0 + max_abs(&sum)));
    }

    /// A piston gives exactly zero slope (to rounding), with either rule.
    #[test]
    fn piston_gives_zero(piston in -100.0..100.0f64, m in 1usize..=6, simpson in any::<bool>()) {
        let s = ShackHartmann::lab();
        let (m, rule) = if simpson { (2 * m, EdgeRule::Simpson) } else { (m, EdgeRule::Trapezoid) };
        let lattice = EdgeLattice::new(m, rule).unwrap();
        let p = s.sample_lattice(&lattice, |_, _| piston);
        let sl = s.numeric_slopes(&lattice, &p).unwrap();
        prop_assert!(max_abs(&sl) <= 1e-12 * piston.abs() * 29.0 * m as f64);
    }

    /// A tilt `gx x + gy y (+ piston)` gives the same slope `(gx, gy)` in every subaperture.
    #[test]
    fn tilt_gives_uniform_slope(gx in -50.0..50.0f64, gy in -50.0..50.0f64, c in -5.0..5.0f64,
                                m in 1usize..=5, simpson in any::<bool>()) {
        let s = ShackHartmann::lab();
        let (m, rule) = if simpson { (2 * m, EdgeRule::Simpson) } else { (m, EdgeRule::Trapezoid) };
        let lattice = EdgeLattice::new(m, rule).unwrap();
        let p = s.sample_lattice(&lattice, |x, y| gx * x + gy * y + c);
        let sl = s.numeric_slopes(&lattice, &p).unwrap();
        let tol = 1e-9 * (gx.abs() + gy.abs() + c.abs() + 1.0);
        for i in 0..sl.len() {
            prop_assert!((sl.x[i] - gx).abs() < tol && (sl.y[i] - gy).abs() < tol,
                "subaperture {i}: ({}, {}) vs ({gx}, {gy})", sl.x[i], sl.y[i]);
        }
    }
}

/// The sinc factors matter: a sine at 10 cpa averaged over a 1/29 D subaperture is attenuated
/// by sinc(pi 10 / 29) against the bare centre gradient, and the closed form follows it.
#[test]
fn closed_form_includes_the_subaperture_average() {
    let s = ShackHartmann::lab();
    let w = SineWave::new(0.5, 0.0, 10.0, 0.3).unwrap();
    let set = SineWaveSet::new(vec![w], Origin::Corner);
    let cl = s.closed_form_slopes(&set);
    let expected = wfs::sinc(std::f64::consts::PI * 10.0 / 29.0);
    for i in 0..s.n_used() {
        let (x, y) = s.centre(i);
        let (gx, _) = w.gradient(x, y);
        if gx.abs() > 0.1 {
            assert!((cl.x[i] / gx - expected).abs() < 1e-12);
        }
    }
    assert!(expected < 0.83, "the attenuation is physical: {expected}");
}
