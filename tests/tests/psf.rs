//! PSF physics: the Airy pattern of the grey circular pupil, and the copies of a sine
//! wave.

use dm::{Origin, SineWave, SineWaveSet};
use optics_core::bessel::{j0, j1};
use optics_core::{FocalPoints, Grid, Wavefront};
use proptest::prelude::*;

fn grey_pupil_field(p: usize) -> (Grid, ndarray::Array2<f64>) {
    let g = Grid::pupil_across(p).unwrap();
    let a = pupil::circular_pupil(&g, 10).unwrap();
    (g, a)
}

/// First dark ring at 1.2197 lambda/D and first bright ring 0.0175 of the core at 1.635
/// lambda/D, each to 1% (paper section 2.2's grey pupil, 512 px across).
#[test]
fn airy_rings_of_the_grey_pupil() {
    let (g, a) = grey_pupil_field(512);
    let wf =
        Wavefront::from_field(a.mapv(|v| num_complex::Complex64::new(v, 0.0)), g, 1e-6).unwrap();
    let radii: Vec<f64> = (0..=2000).map(|i| 1.0 + i as f64 * 0.0005).collect();
    let mut pts: Vec<(f64, f64)> = vec![(0.0, 0.0)];
    // Along a direction away from the axes (no special symmetry).
    let (c, s) = (0.3f64.cos(), 0.3f64.sin());
    pts.extend(radii.iter().map(|r| (r * c, r * s)));
    let i = FocalPoints::new(&g, &pts).unwrap().intensity(&wf).unwrap();
    let peak = i[0];
    let prof: Vec<f64> = i[1..].iter().map(|v| v / peak).collect();
    let (k_dark, _) =
        prof[..900].iter().enumerate().fold(
            (0, f64::MAX),
            |acc, (k, v)| if *v < acc.1 { (k, *v) } else { acc },
        );
    let dark = radii[k_dark];
    assert!((dark - 1.2197).abs() / 1.2197 < 0.01, "dark ring at {dark}");
    let (k_bright, v_bright) =
        prof[900..].iter().enumerate().fold(
            (0, 0.0),
            |acc, (k, v)| if *v > acc.1 { (k + 900, *v) } else { acc },
        );
    let bright = radii[k_bright];
    assert!(
        (bright - 1.635).abs() / 1.635 < 0.01,
        "bright ring at {bright}"
    );
    assert!(
        (v_bright - 0.0175).abs() / 0.0175 < 0.01,
        "bright ring peak {v_bright}"
    );
}

proptest! {
    #![proptest_config(optics_core::testkit::fixed_seed_config(12, 0x5eed0303, "proptest-regressions/psf.txt"))]

    /// A sine wave's copies land at `cpa` lambda/D along its wave vector, with intensity ratio
    /// `(J1(a)/J0(a))^2` to 1%. The cpa is put on a dark ring of the star (the 10th to 19th,
    /// and a = 0.2..0.6: below 0.2 rad the copy's field is under 10x the star's halo field
    /// beside the ring, and the halo can move the copy's local maximum by a pixel) so the star's own field at `+-k` is zero and the `-1` order's wing at
    /// `2k` is below 0.3% of the core field: at small cpa the star's halo and the wings change
    /// the ratio by several percent (5% at the 2nd dark ring), which is physics, not error.
    #[test]
    fn sine_wave_copies(a in 0.2f64..0.6, angle in -180.0f64..180.0, ring in 10usize..20, phase in -3.1f64..3.1, corner in any::<bool>()) {
        let (g, amp) = grey_pupil_field(128);
        let cpa = snwfc::null::dark_rings(ring)[ring - 1];
        let w = SineWave::new(a, angle, cpa, phase).unwrap();
        let origin = if corner { Origin::Corner } else { Origin::Centre };
        let field = SineWaveSet::new(vec![w], origin).pupil_field(&g, &amp).unwrap();
        let wf = Wavefront::from_field(field, g, 1e-6).unwrap();
        let (kx, ky) = w.copy_position();
        let d = 0.25; // one pixel at beam ratio 4: the copy core drops ~15%, far more than the halo changes
        let pts = [(0.0, 0.0), (kx, ky), (-kx, -ky), (kx + d, ky), (kx - d, ky), (kx, ky + d), (kx, ky - d)];
        let i = FocalPoints::new(&g, &pts).unwrap().intensity(&wf).unwrap();
        let expected = (j1(a) / j0(a)).powi(2);
        for copy in [i[1], i[2]] {
            let ratio = copy / i[0];
            prop_assert!((ratio - expected).abs() / expected < 0.01, "ratio {} vs {}", ratio, expected);
        }
        // A local maximum at the predicted place.
        for side in &i[3..] {
            prop_assert!(i[1] > *side);
        }
    }
}
