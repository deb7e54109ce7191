//! The aberrations of section 3 (power-law screens, Zernike removal) against physics.

use ndarray::Array2;
use optics_core::{weighted_rms, Grid, PowerLawScreen, RmsBand, ZernikeBasis};
use proptest::prelude::*;

/// The 128-px grid and the GPI pupil on it (4x supersampled).
fn gpi_pupil_128() -> (Grid, Array2<f64>) {
    let g = Grid::pupil_across(128).unwrap();
    let pupil = pupil::gpi::pupil(&g, 4).unwrap();
    (g, pupil)
}

/// Log-log slope of the azimuthally averaged power spectrum of a periodic `m x m` screen between
/// `k_lo` and `k_hi` cycles per array.
fn psd_slope(screen: &Array2<f64>, k_lo: usize, k_hi: usize) -> f64 {
    let m = screen.nrows();
    let mut planner = spectrum::Planner::new(m);
    let spec = planner.power_spectrum(screen);
    let mut sums = vec![0.0; k_hi + 1];
    let mut counts = vec![0usize; k_hi + 1];
    for r in 0..m {
        for c in 0..m {
            let fr = if r <= m / 2 {
                r as f64
            } else {
                r as f64 - m as f64
            };
            let fc = if c <= m / 2 {
                c as f64
            } else {
                c as f64 - m as f64
            };
            let k = fr.hypot(fc).round() as usize;
            if (k_lo..=k_hi).contains(&k) {
                sums[k] += spec[[r, c]];
                counts[k] += 1;
            }
        }
    }
    let pts: Vec<(f64, f64)> = (k_lo..=k_hi)
        .map(|k| ((k as f64).ln(), (sums[k] / counts[k] as f64).ln()))
        .collect();
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let num: f64 = pts.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let den: f64 = pts.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    num / den
}

/// A power spectrum through optics-core's unitary FFT propagator (a pupil grid of
/// `m` pixels onto an `m`-pixel focal grid is a plain 2-D DFT up to phase factors, which the
/// modulus drops).
mod spectrum {
    use ndarray::Array2;
    use num_complex::Complex64;
    use optics_core::{FftPropagator, Grid, Wavefront};

    pub struct Planner {
        fft: FftPropagator,
        grid: Grid,
    }

    impl Planner {
        pub fn new(m: usize) -> Self {
            let grid = Grid::pupil_across(m).unwrap();
            Self {
                fft: FftPropagator::new(&grid, m).unwrap(),
                grid,
            }
        }

        /// `|DFT|^2`, indexed by frequency with 0 at index 0 (unshifted).
        pub fn power_spectrum(&mut self, s: &Array2<f64>) -> Array2<f64> {
            let m = s.nrows();
            let wf =
                Wavefront::from_field(s.mapv(|v| Complex64::new(v, 0.0)), self.grid, 1.0).unwrap();
            let img = self.fft.intensity(&wf).unwrap();
            // The focal axis is at index m / 2: unshift.
            Array2::from_shape_fn((m, m), |(r, c)| img[[(r + m / 2) % m, (c + m / 2) % m]])
        }
    }
}

#[test]
fn screen_psd_slope_fits_the_exponent() {
    for (exponent, seed) in [(-2.0, 1u64), (-3.0, 2), (-1.5, 3)] {
        let s = PowerLawScreen::new(exponent, 1.0).unwrap();
        let (screen, _) = s.periodic(256, 1.0 / 256.0, None, seed).unwrap();
        let slope = psd_slope(&screen, 3, 100);
        assert!(
            (slope - exponent).abs() < 0.1,
            "PSD slope {slope} for exponent {exponent}"
        );
    }
}

#[test]
fn screen_rms_equals_its_target_in_either_band() {
    let (g, pupil) = gpi_pupil_128();
    // All frequencies.
    let s = PowerLawScreen::new(-2.0, 0.37)
        .unwrap()
        .with_band(RmsBand::All)
        .unwrap();
    let map = s.generate(&g, &pupil, 9).unwrap();
    assert!((weighted_rms(&map, &pupil) - 0.37).abs() < 1e-6 * 0.37);
    // The control band below 16 cycles per aperture (the default): the band-limited part has
    // the target rms, and the whole screen has more (the -2 power law puts power above 16).
    let s = PowerLawScreen::new(-2.0, 0.37).unwrap();
    assert_eq!(s.band(), RmsBand::dm_band(32));
    let parts = s.generate_parts(&g, &pupil, 9).unwrap();
    let low = weighted_rms(&parts.band_limited, &pupil);
    assert!((low - 0.37).abs() < 1e-6 * 0.37, "band-limited rms {low}");
    let full = weighted_rms(&parts.map, &pupil);
    assert!(full > 1.01 * low, "full {full} vs band {low}");
    // The band-limited part has no power above the cut-off: its residual from the full screen
    // is the high-frequency part, nearly orthogonal to it.
    let hi = &parts.map - &parts.band_limited;
    let dot: f64 = hi
        .iter()
        .zip(parts.band_limited.iter())
        .zip(pupil.iter())
        .map(|((a, b), w)| a * b * w)
        .sum::<f64>()
        / pupil.sum();
    assert!(dot.abs() < 0.1 * low * weighted_rms(&hi, &pupil));
}

#[test]
fn zernikes_are_orthonormal_on_the_grey_pupil() {
    // At 512 px (the paper's section 2 pupil) the edge quadrature error of n = 5 modes is a few
    // 1e-4; at 256 px it reaches 1.1e-3 for Z16.
    let g = Grid::pupil_across(512).unwrap();
    let pupil = pupil::circular_pupil(&g, 8).unwrap();
    let z = ZernikeBasis::new(&g, 21, 0.5).unwrap();
    let gram = z.gram(&pupil).unwrap();
    for i in 0..21 {
        for j in 0..21 {
            let expected = if i == j { 1.0 } else { 0.0 };
            assert!(
                (gram[[i, j]] - expected).abs() < 1e-3,
                "<Z{}, Z{}> = {}",
                i + 1,
                j + 1,
                gram[[i, j]]
            );
        }
    }
    // On the obscured GPI pupil they are not orthonormal (the test can fail): defocus and
    // piston overlap.
    let gpi = pupil::gpi::pupil(&g, 4).unwrap();
    let gram = z.gram(&gpi).unwrap();
    assert!(gram[[0, 3]].abs() > 0.05);
}

#[test]
fn removing_21_zernikes_leaves_no_projection_on_them() {
    let (g, pupil) = gpi_pupil_128();
    let screen = PowerLawScreen::new(-2.0, 1.0)
        .unwrap()
        .generate(&g, &pupil, 3)
        .unwrap();
    let z = ZernikeBasis::new(&g, 30, 0.5).unwrap();
    let (residual, coeffs) = z.remove(&screen, &pupil, 21).unwrap();
    assert_eq!(coeffs.len(), 21);
    let ws = pupil.sum();
    let proj = |map: &Array2<f64>, j: usize| {
        let zj = z.mode(j).unwrap();
        map.iter()
            .zip(zj.iter())
            .zip(pupil.iter())
            .map(|((a, b), w)| a * b * w)
            .sum::<f64>()
            / ws
    };
    for j in 1..=21 {
        assert!(
            proj(&residual, j).abs() < 1e-10,
            "residual on Z{j}: {}",
            proj(&residual, j)
        );
    }
    // A -2 phase PSD holds equal power per octave of frequency; the 21 modes (n <= 5, up to
    // about 3 cycles per aperture) hold the octaves from 0.25 to 3 of the ~8 octaves up to the
    // grid's Nyquist limit, so a clear but partial part of the variance; the higher modes keep
    // their projections.
    let before = weighted_rms(&screen, &pupil);
    let after = weighted_rms(&residual, &pupil);
    assert!(
        after < 0.9 * before && after > 0.3 * before,
        "rms {before} -> {after}"
    );
    assert!((22..=30).any(|j| proj(&residual, j).abs() > 1e-3));
}

proptest! {
    #![proptest_config(optics_core::testkit::fixed_seed_config(8, 0x5eed0301, "proptest-regressions/coronagraph_aberrations.txt"))]
    /// For any seed, exponent and target, the rms is exact and the PSD slope fits.
    #[test]
    fn screens_hit_their_rms_and_slope(seed in any::<u64>(), exponent in -3.0f64..-1.0, rms in 1e-3f64..10.0) {
        let g = Grid::pupil_across(48).unwrap();
        let pupil = pupil::circular_pupil(&g, 4).unwrap();
        let s = PowerLawScreen::new(exponent, rms).unwrap().with_band(RmsBand::All).unwrap();
        let map = s.generate(&g, &pupil, seed).unwrap();
        prop_assert!((weighted_rms(&map, &pupil) - rms).abs() < 1e-6 * rms);
        let (periodic, _) = s.periodic(256, 1.0 / 256.0, None, seed).unwrap();
        let slope = psd_slope(&periodic, 3, 100);
        prop_assert!((slope - exponent).abs() < 0.1, "slope {} for {}", slope, exponent);
    }
}
