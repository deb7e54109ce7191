//! Every optimised path of the SCC loop agrees with the straightforward one it replaces:
//! the restricted-pixel `I-` extraction (two real rows per complex FFT, only the
//! mask's columns, only the dark hole's pixels, in parallel) with the full 2D FFT extraction;
//! the DM synthesis with precomputed exponentials with `FourierModeSet::phase`; the exact
//! linear response with the difference of two full images. (The least-squares product's
//! eight-sum dot product is tested in the `control` crate, where it lives.)

mod common;

use common::*;
use dm::FourierModeSet;
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::Grid;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use scc::{Extractor, LinearResponse, ModeSynthesis, ReferenceHole, Region, SidebandReport};

/// A random image, a random disk mask (wrapping allowed) and a random set of dark-hole pixels.
fn random_case(n: usize, seed: u64) -> (Array2<f64>, Extractor, Region) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let image = Array2::from_shape_fn((n, n), |_| rng.gen::<f64>());
    let (cy, cx) = (rng.gen_range(0.0..n as f64), rng.gen_range(0.0..n as f64));
    let r = rng.gen_range(1.5..0.3 * n as f64);
    let mut mask = Vec::new();
    for jy in 0..n {
        for jx in 0..n {
            // Distance on the torus, so that the disk may wrap like the paper's side lobe.
            let d = |a: f64, b: f64| {
                let t = (a - b).abs();
                t.min(n as f64 - t)
            };
            if d(jy as f64, cy).hypot(d(jx as f64, cx)) <= r {
                mask.push((jy, jx, rng.gen_range(0.5..1.0)));
            }
        }
    }
    let pixels: Vec<(usize, usize)> = (0..n * n)
        .filter(|_| rng.gen_bool(0.2))
        .map(|i| (i / n, i % n))
        .collect();
    let region = Region::from_pixels(n, pixels).unwrap();
    let sb = SidebandReport::new((0.0, 0.0), 1.0, 0.1, 1.0, 2.0);
    let ex = Extractor::new(n, mask, &region, sb).unwrap();
    (image, ex, region)
}

proptest! {
    #![proptest_config(optics_core::testkit::fixed_seed_config(24, 0x5eed0402, "proptest-regressions/fast_paths.txt"))]

    /// Restricted extraction = full extraction at the dark-hole pixels, to FFT rounding: both
    /// are the same linear operator computed by different FFT passes, so they differ by a few
    /// `log2(N) eps` of the image norm (1e-12 relative leaves two orders of margin); the
    /// sequential and the parallel inverse are the same operations (equal bytes).
    #[test]
    fn restricted_extraction_equals_full_extraction(n in 9usize..48, seed in 0u64..10_000) {
        let (image, ex, region) = random_case(n, seed);
        let full = ex.extract_full(&image).unwrap();
        let slow: Vec<Complex64> = region.pixels().iter().map(|&(r, c)| full[[r, c]]).collect();
        let fast = ex.extract_dh(&image).unwrap();
        let num: f64 = fast.iter().zip(&slow).map(|(a, b)| (a - b).norm_sqr()).sum::<f64>().sqrt();
        let scale: f64 = slow.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
            + image.iter().map(|v| v * v).sum::<f64>().sqrt() / (n * n) as f64;
        prop_assert!(num <= 1e-12 * scale, "{} vs {}", num, scale);
        let mut spec = vec![Complex64::default(); ex.mask().len()];
        ex.mask_spectrum(&image, &mut spec).unwrap();
        let mut seq = vec![Complex64::default(); ex.pixels().len()];
        let mut s = ex.make_scratch();
        ex.dh_from_spectrum(&spec, &mut seq, &mut s).unwrap();
        prop_assert_eq!(&seq, &fast);
        // The loop's measurement with reused buffers: the same values, twice over.
        let mut ms = ex.make_measure_scratch();
        let mut y = vec![0.0; 2 * fast.len()];
        for _ in 0..2 {
            ex.measure(&image, &mut ms, &mut y).unwrap();
            prop_assert_eq!(&y, &Extractor::measurement(&fast));
        }
    }

    /// The DM synthesis with precomputed exponentials equals `FourierModeSet::phase`: the
    /// same sum in another order, so equal to `modes x eps` of `sum |c| a` (1e-13 of it here,
    /// about 50x the worst case for 64 modes).
    #[test]
    fn mode_synthesis_equals_the_mode_set_phase(n_act in 2usize..9, px in 12usize..40, seed in 0u64..1000) {
        let grid = Grid::pupil_across(px).unwrap();
        let modes = FourierModeSet::half_nyquist(n_act, 0.0, 0.5).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let c: Vec<f64> = (0..modes.len())
            .map(|_| if rng.gen_bool(0.1) { 0.0 } else { rng.gen_range(-2.0..2.0) })
            .collect();
        let amp = 0.08;
        let plain = modes.phase(&grid, &c, amp).unwrap();
        let synth = ModeSynthesis::new(&modes, &grid, amp);
        let mut s = synth.make_scratch();
        let mut fast = Array2::zeros((px, px));
        synth.phase_into(&c, &mut s, &mut fast).unwrap();
        let scale: f64 = c.iter().map(|v| v.abs()).sum::<f64>() * amp;
        let worst = fast.iter().zip(&plain).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        prop_assert!(worst <= 1e-13 * scale, "{} vs scale {}", worst, scale);
    }
}

proptest! {
    #![proptest_config(optics_core::testkit::fixed_seed_config(4, 0x5eed0402, "proptest-regressions/fast_paths.txt"))]

    /// The exact linear response equals half the difference of the full images of
    /// `E0 +- dE` (an exact identity for the bilinear `I-`: the straightforward path), for
    /// random fields and hole angles, wrapping (0 deg at beam ratio 4) or not. 1e-8 relative:
    /// the difference of two images cancels their common part, which is about 1e4 larger.
    #[test]
    fn linear_response_equals_the_difference_of_full_images(seed in 0u64..1000, angle in 0.0f64..90.0) {
        let model = lyot_model(32, 128, 0.95, 3.0, ReferenceHole::new(1.5, 0.08, angle).unwrap());
        let region = half_dh(&model, 2.0, 10.0, 8.0);
        let ex = model.extractor(&region).unwrap();
        let e0 = field(&model, &phase_screen(&model, 0.02, 6.0, seed));
        let lr = LinearResponse::new(&model, &ex, e0.clone()).unwrap();
        let mut s = lr.make_scratch();
        let phi = phase_screen(&model, 1.0, 10.0, seed + 7);
        let de = ndarray::Zip::from(&e0).and(&phi).map_collect(|e, p| e * Complex64::new(0.01 * p, 0.3 * p));
        let fast = lr.response(&de, &mut s).unwrap().to_vec();
        let ip = ex.extract_dh(&model.image(&(&e0 + &de), true).unwrap()).unwrap();
        let im = ex.extract_dh(&model.image(&(&e0 - &de), true).unwrap()).unwrap();
        let slow: Vec<Complex64> = ip.iter().zip(&im).map(|(a, b)| 0.5 * (a - b)).collect();
        prop_assert!(rel(&fast, &slow) < 1e-8, "{}", rel(&fast, &slow));
    }
}

/// The frozen-reference response (`LinearResponse::with_frozen_reference`) equals half the
/// difference of the images whose Lyot pupil window is `P0 +- dP` with the hole window held
/// at `E0`'s `H0` (`dP` the pupil window of `dE`): the brute-force path, through
/// `SccModel::focal_field` on the windows. And the full response differs from it (the
/// reference's change is not zero for this field), so the check can tell the two apart.
#[test]
fn frozen_reference_response_equals_the_difference_of_images_with_the_hole_held() {
    let model = lyot_model(
        32,
        128,
        0.95,
        3.0,
        ReferenceHole::new(1.5, 0.08, 30.0).unwrap(),
    );
    let region = half_dh(&model, 2.0, 10.0, 8.0);
    let ex = model.extractor(&region).unwrap();
    let e0 = field(&model, &phase_screen(&model, 0.02, 6.0, 3));
    let phi = phase_screen(&model, 1.0, 10.0, 10);
    let de = ndarray::Zip::from(&e0)
        .and(&phi)
        .map_collect(|e, p| e * Complex64::new(0.01 * p, 0.3 * p));
    let lr = LinearResponse::new(&model, &ex, e0.clone()).unwrap();
    let mut s = lr.make_scratch();
    let full = lr.response(&de, &mut s).unwrap().to_vec();
    let frozen = lr.with_frozen_reference();
    let mut s = frozen.make_scratch();
    let fast = frozen.response(&de, &mut s).unwrap().to_vec();
    let mut w0 = model.make_scratch();
    model.lyot_windows(&e0, true, &mut w0).unwrap();
    let mut wd = model.make_scratch();
    model.lyot_windows(&de, true, &mut wd).unwrap();
    let extract = |sign: f64| {
        let pupil = &w0.pupil + &wd.pupil.mapv(|z| z * sign);
        let image = model
            .focal_field(&pupil, Some(&w0.hole))
            .mapv(|z| z.norm_sqr());
        ex.extract_dh(&image).unwrap()
    };
    let (ip, im) = (extract(1.0), extract(-1.0));
    let slow: Vec<Complex64> = ip.iter().zip(&im).map(|(a, b)| 0.5 * (a - b)).collect();
    // 1e-8 relative, as for the full response: the difference cancels the common part.
    assert!(rel(&fast, &slow) < 1e-8, "{}", rel(&fast, &slow));
    assert!(rel(&full, &slow) > 1e-4, "{}", rel(&full, &slow));
}
