//! The Fourier modes as a 32 x 32 actuator DM samples them: a sine at `k` cycles per D has its
//! main copy at `k` and replicas at `32 - k` and `32 + k` with the amplitudes and signs that
//! Poisson's sum and the Gaussian influence function's transform predict
//! (`dm::actuator_modes` module docs), and the synthesis is linear in the coefficients.

use dm::{ActuatorModes, FourierModeSet, Quadrature};
use ndarray::Array2;
use optics_core::Grid;
use std::f64::consts::PI;

/// The sine and cosine coefficients at `f` cycles per D of the rows' mean of `map` over the
/// 256 central columns and rows of a 512-px grid (half a pupil: every frequency used here is
/// an integer number of cycles over it, so they are orthogonal to rounding).
fn projection(grid: &Grid, map: &Array2<f64>, f: f64) -> (f64, f64) {
    let (mut s, mut c) = (0.0, 0.0);
    for r in 128..384 {
        for col in 128..384 {
            let t = 2.0 * PI * f * grid.coord(col);
            s += map[[r, col]] * t.sin();
            c += map[[r, col]] * t.cos();
        }
    }
    let norm = 2.0 / (256.0 * 256.0);
    (s * norm, c * norm)
}

#[test]
fn a_sampled_sine_has_its_replicas_where_the_influence_transform_puts_them() {
    let grid = Grid::pupil_across(512).unwrap();
    // Offset 0: integer frequencies; the sine at (4, 0) cycles per D.
    let modes = FourierModeSet::half_nyquist(32, 0.0, 0.0).unwrap();
    let k = 4.0;
    let m = modes
        .modes()
        .iter()
        .position(|m| m.fx == k && m.fy == 0.0 && m.quadrature == Quadrature::Sin)
        .unwrap();
    for coupling in [0.3, 0.15] {
        let dm = ActuatorModes::new(&modes, &grid, 1.0, coupling).unwrap();
        let mut map = Array2::zeros((512, 512));
        dm.mode_phase_into(m, &mut map);
        // The Gaussian's normalised transform, computed here from its definition:
        // h(t) = exp(ln(c) t^2 / p^2), p = 1/32, so H(f)/H(0) = exp(-pi^2 f^2 p^2 / -ln c).
        let g = |f: f64| (-PI * PI * f * f / (1024.0 * -coupling.ln())).exp();
        // Main copy +G(k); replicas +G(32 - k) (as a sine at 32 - k) and -G(32 + k): the
        // actuators sit at half pitches from the centre, so the first replicas change sign.
        for (f, expected) in [(k, g(k)), (32.0 - k, g(32.0 - k)), (32.0 + k, -g(32.0 + k))] {
            let (s, c) = projection(&grid, &map, f);
            assert!(
                (s - expected).abs() < 1e-12,
                "c {coupling}, f {f}: {s} vs {expected}"
            );
            assert!(c.abs() < 1e-12, "c {coupling}, f {f}: cosine {c}");
            assert!((dm.transfer(f) - expected.abs()).abs() < 1e-15);
        }
        // The replica at 36 cycles per D (what lands in the super-Nyquist hole) is weaker than
        // the one at 28, and a softer coupling (0.15: narrower Gaussian) lets more through.
        assert!(g(36.0) < g(28.0));
        assert_eq!(coupling < 0.2, g(36.0) > 1e-3, "{}", g(36.0));
    }
}

#[test]
fn the_synthesis_is_the_sum_of_the_sampled_modes() {
    let grid = Grid::pupil_across(48).unwrap();
    let modes = FourierModeSet::half_nyquist(8, 0.0, 0.5).unwrap();
    let amplitude = 0.08;
    let dm = ActuatorModes::new(&modes, &grid, amplitude, 0.3).unwrap();
    let coefficients: Vec<f64> = (0..modes.len()).map(|i| (i as f64 * 0.77).sin()).collect();
    let mut sum = Array2::zeros((48, 48));
    dm.phase_into(&coefficients, &mut sum).unwrap();
    let mut direct = Array2::<f64>::zeros((48, 48));
    let mut one = Array2::zeros((48, 48));
    for (m, c) in coefficients.iter().enumerate() {
        dm.mode_phase_into(m, &mut one);
        direct.scaled_add(c * amplitude, &one);
    }
    let err = (&sum - &direct).iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(err < 1e-12, "{err}");
    // Bad coefficients are errors, not NaN.
    assert!(dm.phase_into(&[1.0], &mut sum).is_err());
    let mut bad = coefficients.clone();
    bad[0] = f64::NAN;
    assert!(dm.phase_into(&bad, &mut sum).is_err());
}
