//! The APLC against physics. The semi-analytic (MFT) Lyot propagation against a
//! brute-force padded FFT, the defining property of the eigen-apodizer, the exact small
//! eigenproblem against a dense one, and the GPI APLC's diffraction floor in section 3's
//! super-Nyquist dark hole (19-51 lambda/D).

use coronagraph::{
    annulus_mean, design_apodizer, lyot_grid_for, Aplc, Apodizer, DesignCriterion, FocalPlaneMask,
    LyotStop, PerfectCoronagraph,
};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::testkit::{max_relative_difference, random_field};
use optics_core::{AmplitudeMask, FftPropagator, Grid, Operator, Wavefront};
use proptest::prelude::*;

const WL: f64 = 1.65e-6;

fn gpi_pupil(n: usize, ss: usize) -> AmplitudeMask {
    let g = Grid::pupil_across(n).unwrap();
    AmplitudeMask::new(g, pupil::gpi::pupil(&g, ss).unwrap()).unwrap()
}

/// The GPI pupil of `n` px (`ss` supersampling), its grid, and an occulting disk of
/// `diameter` lambda/D sampled `q` times per lambda/D.
fn gpi_with_disk(
    n: usize,
    ss: usize,
    diameter: f64,
    q: f64,
) -> (AmplitudeMask, Grid, FocalPlaneMask) {
    let pupil = gpi_pupil(n, ss);
    let g = *pupil.grid();
    let fpm = FocalPlaneMask::occulting_disk(diameter, q).unwrap();
    (pupil, g, fpm)
}

/// The Lyot field by brute force: embed on the Lyot grid, zero-padded FFT to `n_fft`, multiply
/// by `1 - b` on the FFT samples, inverse FFT back to the Lyot grid.
fn brute_force_lyot(
    apodized: &Wavefront,
    lyot_grid: &Grid,
    fpm: &FocalPlaneMask,
    n_fft: usize,
) -> Array2<Complex64> {
    let (p, l) = (apodized.grid().n(), lyot_grid.n());
    let off = (l - p) / 2;
    let mut e = Wavefront::zeros(*lyot_grid, WL).unwrap();
    e.field_mut()
        .slice_mut(ndarray::s![off..off + p, off..off + p])
        .assign(apodized.field());
    let fft = FftPropagator::new(lyot_grid, n_fft).unwrap();
    let mut f = fft.output_wavefront(WL).unwrap();
    fft.forward_into(&e, &mut f, &mut Operator::make_scratch(&fft))
        .unwrap();
    // The FFT focal pixel equals the mask's sample pitch; place the mask about index n/2.
    let fg = fft.output_grid_ref();
    assert!((fg.pixel_scale() - fpm.grid().pixel_scale()).abs() < 1e-12);
    let half = fpm.grid().n() / 2;
    let c = n_fft / 2;
    for ((r, cc), b) in fpm.blocked().indexed_iter() {
        let (rr, ccc) = (c + r - half, c + cc - half);
        f.field_mut()[[rr, ccc]] *= 1.0 - b;
    }
    let mut back = Wavefront::zeros(*lyot_grid, WL).unwrap();
    fft.backward_into(&f, &mut back, &mut Operator::make_scratch(&fft))
        .unwrap();
    back.into_field()
}

#[test]
fn mft_lyot_field_equals_a_brute_force_padded_fft() {
    // 24-px pupil, 16 samples per lambda/D -> the FFT needs 384 px; a Lyot grid of 40 px holds
    // the diffraction outside the pupil too.
    let p = 24;
    let (pupil, g, fpm) = gpi_with_disk(p, 4, 3.3, 16.0);
    let apod = Array2::from_shape_fn((p, p), |(r, c)| {
        let (x, y) = (g.coord(c), g.coord(r));
        (1.0 - 2.0 * (x * x + y * y)).max(0.0) + 0.1 * x
    });
    for l in [p, 40] {
        let lg = lyot_grid_for(&g, l).unwrap();
        let stop = LyotStop::new(lg, Array2::ones((l, l))).unwrap();
        let aplc = Aplc::new(
            pupil.clone(),
            Apodizer::new(g, apod.clone()).unwrap(),
            fpm.clone(),
            stop,
            16 * p,
        )
        .unwrap();
        // An aberrated, complex entrance field.
        let mut entrance = aplc.entrance(WL).unwrap();
        let noise = random_field(p, 11);
        ndarray::Zip::from(entrance.field_mut())
            .and(&noise)
            .for_each(|e, n| *e *= Complex64::new(1.0, 0.0) + 0.2 * n);
        let mft = aplc.lyot_field(&entrance).unwrap();
        let mut apodized = entrance.clone();
        let mut view = apodized.field_mut();
        view *= &apod.mapv(|a| Complex64::new(a, 0.0));
        let brute = brute_force_lyot(&apodized, &lg, &fpm, 16 * p);
        let d = max_relative_difference(mft.field(), &brute);
        assert!(
            d < 1e-8,
            "Lyot grid {l}: MFT vs FFT differ by {d:e} of the peak"
        );
        // And the masked part is not negligible (the test can fail).
        let d_open = max_relative_difference(&apodized_on(&apodized, &lg), &brute);
        assert!(d_open > 1e-2, "the mask removes {d_open:e} only");
    }
}

fn apodized_on(apodized: &Wavefront, lg: &Grid) -> Array2<Complex64> {
    let (p, l) = (apodized.grid().n(), lg.n());
    let off = (l - p) / 2;
    let mut out = Array2::zeros((l, l));
    out.slice_mut(ndarray::s![off..off + p, off..off + p])
        .assign(apodized.field());
    out
}

/// The defining property: with the Lyot stop equal to the pupil, the Lyot field where the
/// pupil is fully open is (1 - Lambda) times the apodized field.
fn check_eigen_property(n: usize, diameter: f64, q: f64, criterion: DesignCriterion) -> f64 {
    let (pupil, g, fpm) = gpi_with_disk(n, 4, diameter, q);
    let d = design_apodizer(&pupil, &fpm, criterion, 4).unwrap();
    let stop = LyotStop::new(g, pupil.transmission().clone()).unwrap();
    let apod = d.apodizer.transmission().clone();
    let aplc = Aplc::new(pupil.clone(), d.apodizer, fpm, stop, 4 * n).unwrap();
    let lyot = aplc.lyot_field(&aplc.entrance(WL).unwrap()).unwrap();
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    let mut inside = 0usize;
    for ((r, c), t) in pupil.transmission().indexed_iter() {
        let e_apod = t * apod[[r, c]];
        scale = scale.max(e_apod.abs());
        if *t == 1.0 {
            inside += 1;
            let expected = (1.0 - d.eigenvalue) * e_apod;
            worst = worst.max((lyot.field()[[r, c]] - Complex64::new(expected, 0.0)).norm());
        }
    }
    assert!(inside > n * n / 2);
    let rel = worst / scale;
    assert!(
        rel < 1e-6,
        "Lyot field departs from (1 - {}) x apodized field by {rel:e}",
        d.eigenvalue
    );
    // Not trivially satisfied: (1 - Lambda) is far from 0 and 1.
    assert!(d.eigenvalue > 0.5 && d.eigenvalue < 1.0 - 1e-4);
    d.eigenvalue
}

#[test]
fn lyot_field_is_one_minus_eigenvalue_times_the_apodized_pupil() {
    // The GPI pupil's top eigenfunction has a negative lobe (rejected): the best of the top 6.
    check_eigen_property(
        64,
        4.0,
        4.0,
        DesignCriterion::MaxPeakThroughput { candidates: 6 },
    );
    check_eigen_property(
        64,
        5.6,
        4.0,
        DesignCriterion::MaxPeakThroughput { candidates: 6 },
    );
}

/// Power iteration on a clear pupil (well-separated spectrum) converges to the design.
#[test]
fn power_iteration_on_a_clear_pupil_agrees_with_the_eigen_solver() {
    let n = 48;
    let g = Grid::pupil_across(n).unwrap();
    let pupil = AmplitudeMask::new(g, pupil::circular_pupil(&g, 4).unwrap()).unwrap();
    let fpm = FocalPlaneMask::occulting_disk(2.0, 4.0).unwrap();
    let d = design_apodizer(&pupil, &fpm, DesignCriterion::LargestEigenvalue, 3).unwrap();
    assert!(
        d.top_eigenvalues[0] - d.top_eigenvalues[1] > 0.05,
        "{:?}",
        d.top_eigenvalues
    );
    // psi <- P K P psi with K = A^H b A through the APLC's own pieces: the masked part is
    // E - E_Lyot with a clear apodizer.
    let stop = LyotStop::new(g, Array2::ones((n, n))).unwrap();
    let mut psi = pupil.transmission().clone();
    let mut lambda = 0.0;
    for _ in 0..60 {
        let aplc = Aplc::new(
            pupil.clone(),
            Apodizer::new(g, psi.clone()).unwrap(),
            fpm.clone(),
            stop.clone(),
            4 * n,
        )
        .unwrap();
        let lyot = aplc.lyot_field(&aplc.entrance(WL).unwrap()).unwrap();
        let next = Array2::from_shape_fn((n, n), |(r, c)| {
            let t = pupil.transmission()[[r, c]];
            t * (t * psi[[r, c]] - lyot.field()[[r, c]].re)
        });
        let norm = |a: &Array2<f64>| a.iter().map(|v| v * v).sum::<f64>().sqrt();
        lambda = next.iter().zip(psi.iter()).map(|(a, b)| a * b).sum::<f64>() / norm(&psi).powi(2);
        psi = &next / norm(&next);
    }
    assert!(
        (lambda - d.eigenvalue).abs() < 1e-9,
        "{lambda} vs {}",
        d.eigenvalue
    );
    let a = d.apodizer.transmission();
    let scale = psi.iter().cloned().fold(0.0, f64::max);
    let diff = psi
        .iter()
        .zip(a.iter())
        .map(|(x, y)| (x / scale - y).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-6, "apodizers differ by {diff:e}");
}

/// Section 3's coronagraph at the paper's size: GPI pupil (253 px), designed apodizer for a
/// 5.6 lambda/D mask, GPI Lyot stop 080m12_04, 1012 x 1012 image. Physics check: the mean
/// contrasts in 5-15 lambda/D and in the super-Nyquist dark hole (19-51 lambda/D) equal those
/// of an independent brute-force propagation (zero-padded FFT of 1518 px to apply the mask at
/// its 6 samples per lambda/D, inverse FFT to the Lyot plane, the stop, an FFT to the image),
/// normalised by the brute-force peak of the same optics without the mask. (The levels
/// themselves, 1.04e-8 and 1.19e-10, are README regression pins; the floors of 1e-6 and 1e-7
/// that stood here were 96x and 840x above them.)
#[test]
fn physics_gpi_aplc_contrast_equals_a_brute_force_propagation() {
    let (pupil, g, fpm) = gpi_with_disk(253, 4, 5.6, 6.0);
    let d = design_apodizer(
        &pupil,
        &fpm,
        DesignCriterion::MaxPeakThroughput { candidates: 8 },
        6,
    )
    .unwrap();
    let stop = LyotStop::gpi_080m12_04(&g, 4).unwrap();
    let aplc = Aplc::new(pupil.clone(), d.apodizer.clone(), fpm, stop.clone(), 1012).unwrap();
    let star = aplc.entrance(WL).unwrap();
    let img = aplc.image(&star).unwrap();
    let peak = aplc.reference_peak(WL).unwrap();
    let ig = aplc.image_grid();
    let c19_51 = annulus_mean(&img, ig, peak, 19.0, 51.0);
    let c5_15 = annulus_mean(&img, ig, peak, 5.0, 15.0);
    eprintln!(
        "GPI APLC: eigenvalue {} (top {:?}), throughput {}, peak throughput {}, mean contrast \
         5-15 {c5_15:e}, 19-51 {c19_51:e}",
        d.eigenvalue, d.top_eigenvalues, d.throughput, d.peak_throughput
    );
    {
        let apod = d.apodizer.transmission().mapv(|a| Complex64::new(a, 0.0));
        let mut apodized = star.clone();
        let mut view = apodized.field_mut();
        view *= &apod;
        let fpm6 = FocalPlaneMask::occulting_disk(5.6, 6.0).unwrap();
        let lyot = brute_force_lyot(&apodized, &g, &fpm6, 6 * 253);
        let t = stop.transmission().mapv(|v| Complex64::new(v, 0.0));
        let fft = FftPropagator::new(&g, 1012).unwrap();
        let image_of = |field: Array2<Complex64>| {
            fft.intensity(&Wavefront::from_field(field, g, WL).unwrap())
                .unwrap()
        };
        let brute = image_of(&lyot * &t);
        let brute_peak = image_of(apodized.field() * &t)
            .iter()
            .cloned()
            .fold(0.0, f64::max);
        assert!(
            (brute_peak / peak - 1.0).abs() < 1e-9,
            "peak {peak:e} vs brute force {brute_peak:e}"
        );
        for (lo, hi, mft) in [(5.0, 15.0, c5_15), (19.0, 51.0, c19_51)] {
            let b = annulus_mean(&brute, ig, brute_peak, lo, hi);
            eprintln!("{lo}-{hi} lambda/D: MFT {mft:e}, brute force {b:e}");
            // Both sample the same operator exactly (the MFT is the DFT at the mask's
            // samples): measured 9e-15 and 2e-15 relative, rounding only; 1e-9 allowed.
            assert!(
                (mft / b - 1.0).abs() < 1e-9,
                "{lo}-{hi}: MFT {mft:e} vs brute force {b:e}"
            );
        }
    }
    // The same optics without the apodizer (a classical Lyot) are far worse: the floor is the
    // design's doing, not the stop's.
    let lyot_only = Aplc::new(
        pupil.clone(),
        Apodizer::clear(g),
        FocalPlaneMask::occulting_disk(5.6, 6.0).unwrap(),
        stop,
        1012,
    )
    .unwrap();
    let img2 = lyot_only.image(&star).unwrap();
    let peak2 = lyot_only.reference_peak(WL).unwrap();
    let c2 = annulus_mean(&img2, ig, peak2, 5.0, 15.0);
    assert!(c2 > 10.0 * c5_15, "classical Lyot {c2:e} vs APLC {c5_15:e}");
    // The defining property at the paper's size: with the stop equal to the pupil, the Lyot
    // field where the pupil is open is (1 - Lambda) times the apodized field.
    let a = d.apodizer.transmission();
    let same_stop = LyotStop::new(g, pupil.transmission().clone()).unwrap();
    let aplc_p = Aplc::new(
        pupil.clone(),
        d.apodizer.clone(),
        FocalPlaneMask::occulting_disk(5.6, 6.0).unwrap(),
        same_stop,
        1012,
    )
    .unwrap();
    let lyot = aplc_p.lyot_field(&star).unwrap();
    let mut worst = 0.0f64;
    for ((r, c), t) in pupil.transmission().indexed_iter() {
        if *t == 1.0 {
            let expected = (1.0 - d.eigenvalue) * a[[r, c]];
            worst = worst.max((lyot.field()[[r, c]] - Complex64::new(expected, 0.0)).norm());
        }
    }
    assert!(worst < 1e-6, "paper-size eigen property off by {worst:e}");
    // Real, max 1, zero outside the pupil.
    assert!((a.iter().cloned().fold(f64::MIN, f64::max) - 1.0).abs() < 1e-12);
    for (t, v) in pupil.transmission().iter().zip(a.iter()) {
        if *t == 0.0 {
            assert_eq!(*v, 0.0);
        }
    }
}

#[test]
fn perfect_coronagraph_cancels_the_star_and_passes_a_planet() {
    let n = 64;
    let pupil = gpi_pupil(n, 4);
    let g = *pupil.grid();
    let pc = PerfectCoronagraph::new(pupil.clone(), 4 * n).unwrap();
    let star = Wavefront::from_field(pupil.transmission().mapv(|t| Complex64::new(t, 0.0)), g, WL)
        .unwrap();
    let peak = pc.reference_peak(WL).unwrap();
    let img = pc.image(&star).unwrap();
    assert!(img.iter().cloned().fold(0.0, f64::max) < 1e-28 * peak);
    // A planet 10 lambda/D off axis keeps almost all of its light (its overlap with the pupil
    // mode is tiny).
    let mut planet = star.clone();
    for ((_, c), e) in planet.field_mut().indexed_iter_mut() {
        *e *= Complex64::from_polar(1.0, 2.0 * std::f64::consts::PI * 10.0 * g.coord(c));
    }
    let pimg = pc.image(&planet).unwrap();
    let kept = pimg.sum() / planet.power();
    assert!(kept > 0.99, "planet throughput {kept}");
}

#[test]
fn bad_coronagraph_input_is_rejected() {
    let pupil = gpi_pupil(32, 2);
    let g = *pupil.grid();
    assert!(FocalPlaneMask::occulting_disk(0.9, 4.0).is_err());
    // A mask wider than the 32 lambda/D image field.
    let big = FocalPlaneMask::occulting_disk(40.0, 2.0).unwrap();
    let stop = LyotStop::new(g, pupil.transmission().clone()).unwrap();
    let e = Aplc::new(pupil.clone(), Apodizer::clear(g), big, stop.clone(), 128)
        .err()
        .unwrap();
    assert!(e.to_string().contains("focal mask diameter"), "{e}");
    // A Lyot stop larger than its array.
    let e = LyotStop::annular(&g, &pupil::gpi::pupil_aperture(), 1.2, 0.3, 0.04, 2).unwrap_err();
    assert!(e.to_string().contains("outer_diameter"), "{e}");
    // A Lyot grid of the wrong parity or scale.
    assert!(lyot_grid_for(&g, 33).is_err());
    let other = LyotStop::new(Grid::pupil_across(40).unwrap(), Array2::ones((40, 40))).unwrap();
    let fpm = FocalPlaneMask::occulting_disk(3.0, 4.0).unwrap();
    assert!(Aplc::new(pupil, Apodizer::clear(g), fpm, other, 128).is_err());
}

proptest! {
    #![proptest_config(optics_core::testkit::fixed_seed_config(6, 0x5eed0302, "proptest-regressions/coronagraph.txt"))]
    /// For any obscured pupil and mask, the design is an exact eigenfunction with an
    /// eigenvalue in (0, 1), and the Lyot field is linear in the entrance field.
    #[test]
    fn design_is_an_eigenfunction_and_propagation_is_linear(
        n in 20usize..40,
        inner in 0.0f64..0.35,
        diameter in 1.5f64..5.0,
        seed in any::<u64>(),
    ) {
        let g = Grid::pupil_across(n).unwrap();
        let ap = pupil::ObstructedAperture::new(1.0, inner, pupil::gpi::pupil_aperture().spiders().to_vec()).unwrap();
        let pupil = AmplitudeMask::new(g, ap.mask(&g, 3).unwrap()).unwrap();
        let fpm = FocalPlaneMask::occulting_disk(diameter, 3.0).unwrap();
        let d = design_apodizer(&pupil, &fpm, DesignCriterion::LargestEigenvalue, 2).unwrap();
        prop_assert!(d.eigenvalue > 0.0 && d.eigenvalue < 1.0 + 1e-12);
        prop_assert!(d.residual < 1e-10, "residual {}", d.residual);
        prop_assert!(d.top_eigenvalues[0] >= d.top_eigenvalues[1]);
        let stop = LyotStop::new(g, pupil.transmission().clone()).unwrap();
        let aplc = Aplc::new(pupil, d.apodizer, fpm, stop, 4 * n).unwrap();
        let a = Wavefront::from_field(random_field(n, seed), g, WL).unwrap();
        let b = Wavefront::from_field(random_field(n, seed ^ 1), g, WL).unwrap();
        let k = Complex64::new(0.3, -1.2);
        let ab = Wavefront::from_field(a.field() + b.field().mapv(|v| v * k), g, WL).unwrap();
        let la = aplc.lyot_field(&a).unwrap();
        let lb = aplc.lyot_field(&b).unwrap();
        let lab = aplc.lyot_field(&ab).unwrap();
        let expected = la.field() + lb.field().mapv(|v| v * k);
        prop_assert!(max_relative_difference(lab.field(), &expected) < 1e-12);
    }
}

/// The allocation-free paths agree with the allocating ones, with a scratch reused across
/// different fields (stale contents must not leak), and the complex focal field squares to the
/// image.
#[test]
fn scratch_paths_agree_with_allocating_paths() {
    let n = 40;
    let (pupil, g, fpm) = gpi_with_disk(n, 2, 4.0, 4.0);
    let crit = DesignCriterion::MaxPeakThroughput { candidates: 6 };
    let d = design_apodizer(&pupil, &fpm, crit, 1).unwrap();
    let lg = lyot_grid_for(&g, 60).unwrap();
    let stop = LyotStop::gpi_080m12_04(&lg, 2).unwrap();
    let aplc = Aplc::new(pupil, d.apodizer, fpm, stop, 160).unwrap();
    let mut s = aplc.make_scratch(WL).unwrap();
    let mut img = Array2::zeros((160, 160));
    let mut focal = Wavefront::zeros(*aplc.image_grid(), WL).unwrap();
    let mut lyot = Wavefront::zeros(*aplc.lyot_grid(), WL).unwrap();
    for seed in [1u64, 2, 3] {
        let mut e = aplc.entrance(WL).unwrap();
        let noise = random_field(n, seed);
        ndarray::Zip::from(e.field_mut())
            .and(&noise)
            .for_each(|x, y| *x *= Complex64::new(1.0, 0.0) + 0.3 * y);
        aplc.image_with_scratch(&e, &mut img, &mut s).unwrap();
        let fresh = aplc.image(&e).unwrap();
        let peak = fresh.iter().cloned().fold(0.0, f64::max);
        let diff = img
            .iter()
            .zip(fresh.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(diff <= 1e-14 * peak, "image paths differ by {diff:e}");
        aplc.focal_field_with_scratch(&e, &mut focal, &mut s)
            .unwrap();
        let diff = focal
            .field()
            .iter()
            .zip(fresh.iter())
            .map(|(f, i)| (f.norm_sqr() - i).abs())
            .fold(0.0, f64::max);
        assert!(
            diff <= 1e-12 * peak,
            "focal field and image differ by {diff:e}"
        );
        aplc.lyot_field_with_scratch(&e, &mut lyot, &mut s).unwrap();
        let alloc = aplc.lyot_field(&e).unwrap();
        assert!(max_relative_difference(lyot.field(), alloc.field()) < 1e-15);
    }
}
