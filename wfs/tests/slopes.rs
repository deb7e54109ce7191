//! Invariants of the eq. 4 slopes: closed form against the exact numeric slopes of a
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
    #![proptest_config(optics_core::testkit::fixed_seed_config(24, 0x5eed0501, "proptest-regressions/slopes.txt"))]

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

/// Physics check of eq. 4's closed form by brute force: the slope of a subaperture is the mean
/// phase gradient over it, here averaged on a 100 x 100 midpoint lattice across each 1/29 D
/// subaperture (relative quadrature error `(k h)^2 / 24` ~ 2e-5 at 10 cpa, so 1e-4 allowed),
/// for a 10 cpa sine at 30 deg. The average attenuates the centre gradient (the sinc factors):
/// the test also checks that the attenuation is real (the bare centre gradient is off by more
/// than 10% somewhere).
#[test]
fn physics_closed_form_equals_the_brute_force_subaperture_average() {
    let s = ShackHartmann::lab();
    let w = SineWave::new(0.5, 30.0, 10.0, 0.3).unwrap();
    let set = SineWaveSet::new(vec![w], Origin::Corner);
    let cl = s.closed_form_slopes(&set);
    let h = 1.0 / 29.0;
    let m = 100;
    let scale = max_abs(&cl);
    let mut worst = 0.0f64;
    let mut attenuation = 1.0f64;
    for i in 0..s.n_used() {
        let (xc, yc) = s.centre(i);
        let (mut gx, mut gy) = (0.0, 0.0);
        for a in 0..m {
            for b in 0..m {
                let x = xc - 0.5 * h + (a as f64 + 0.5) * h / m as f64;
                let y = yc - 0.5 * h + (b as f64 + 0.5) * h / m as f64;
                let g = w.gradient(x, y);
                gx += g.0;
                gy += g.1;
            }
        }
        let (gx, gy) = (gx / (m * m) as f64, gy / (m * m) as f64);
        worst = worst.max((cl.x[i] - gx).abs()).max((cl.y[i] - gy).abs());
        let centre = w.gradient(xc, yc).0;
        if centre.abs() > 0.5 * scale {
            attenuation = attenuation.min(gx / centre);
        }
    }
    assert!(
        worst < 1e-4 * scale,
        "closed form vs brute force: {worst:e} of {scale:e}"
    );
    assert!(
        attenuation < 0.9,
        "the subaperture average attenuates: {attenuation}"
    );
}
