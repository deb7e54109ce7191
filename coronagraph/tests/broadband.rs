//! Physics checks of the broadband coronagraphs (`BroadbandCoronagraph`): one sample at the
//! reference is the monochromatic operator; the occulting disk's edge moves as `lambda_ref /
//! lambda` (measured from the operator against the Airy encircled energy); each wavelength's
//! image against an independent monochromatic APLC with a disk of the scaled diameter, imaged
//! by a naive DFT on the fixed-angle grid; the clear APLC's broadband contrast grows as the
//! square of the bandwidth; the ideal vortex rejects a clear circular pupil at every
//! wavelength of a 20 % band; the adjoint of every wavelength's operator.

mod common;
use common::small_vortex;
use coronagraph::{
    annulus_mean, design_apodizer, Aplc, Apodizer, BroadbandCoronagraph, DesignCriterion,
    FocalPlaneMask, LyotStop, Vortex, VortexSampling,
};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::bessel::{j0, j1};
use optics_core::testkit::{assert_adjoint, inner_product, naive_dft};
use optics_core::{AmplitudeMask, Bandpass, Grid, Operator, Wavefront};
use std::f64::consts::PI;

const LAMBDA: f64 = 1.65e-6;

/// The small GPI APLC of the crate's quick start (48 px, 4 lambda/D disk at 3.3 samples per
/// lambda/D, designed apodizer, GPI stop), its Lyot grid `lyot` px across.
fn small_aplc(lyot: usize) -> Aplc {
    let grid = Grid::pupil_across(48).unwrap();
    let pupil = AmplitudeMask::new(grid, pupil::gpi::pupil(&grid, 2).unwrap()).unwrap();
    let fpm = FocalPlaneMask::occulting_disk(4.0, 3.3).unwrap();
    let criterion = DesignCriterion::MaxPeakThroughput { candidates: 4 };
    let design = design_apodizer(&pupil, &fpm, criterion, 3).unwrap();
    let stop = LyotStop::gpi_080m12_04(&grid, 2).unwrap();
    let stop = if lyot == 48 {
        stop
    } else {
        let lg = coronagraph::lyot_grid_for(&grid, lyot).unwrap();
        let off = (lyot - 48) / 2;
        let mut t = Array2::zeros((lyot, lyot));
        t.slice_mut(ndarray::s![off..off + 48, off..off + 48])
            .assign(stop.transmission());
        t[[1, 2]] = 0.5; // a pixel outside the pupil (an SCC-like hole)
        LyotStop::new(lg, t).unwrap()
    };
    Aplc::new(pupil, design.apodizer, fpm, stop, 4 * 48).unwrap()
}

/// An aberrated entrance field `P exp(i phi)` at `lambda`, `phi` an OPD of `opd` metres rms
/// scale (so the phase scales as `1 / lambda`).
fn aberrated(pupil: &AmplitudeMask, lambda: f64, opd: f64) -> Wavefront {
    let g = *pupil.grid();
    let field = Array2::from_shape_fn((g.n(), g.n()), |(r, c)| {
        let (x, y) = (g.coord(c), g.coord(r));
        let w = opd * ((2.0 * PI * 3.0 * x).sin() + (2.0 * PI * (5.0 * y + 2.0 * x)).cos());
        Complex64::from_polar(pupil.transmission()[[r, c]], 2.0 * PI * w / lambda)
    });
    Wavefront::from_field(field, g, lambda).unwrap()
}

fn max_abs_diff(a: &Array2<f64>, b: &Array2<f64>) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn peak(a: &Array2<f64>) -> f64 {
    a.iter().cloned().fold(0.0, f64::max)
}

/// Physics check (identity): a band of one sample at `lambda_ref` is the monochromatic APLC
/// and vortex: image, focal field, adjoint and reference peak to 1e-12 of the peak (measured:
/// bit for bit, the plans are the same FFT and MFTs).
#[test]
fn one_sample_at_the_reference_is_the_monochromatic_operator() {
    let mono = small_aplc(52);
    let bb = BroadbandCoronagraph::aplc(small_aplc(52), Bandpass::monochromatic(LAMBDA).unwrap())
        .unwrap();
    let e = aberrated(mono.pupil(), LAMBDA, 2e-9);
    let (im, ib) = (mono.image(&e).unwrap(), bb.image(0, &e).unwrap());
    assert!(max_abs_diff(&im, &ib) <= 1e-12 * peak(&im));
    let (pm, pb) = (
        mono.reference_peak(LAMBDA).unwrap(),
        bb.reference_peak().unwrap(),
    );
    assert!((pm - pb).abs() <= 1e-12 * pm, "{pm} {pb}");
    let ch = bb.channel(0).unwrap();
    let (fm, fb) = (mono.forward(&e).unwrap(), ch.forward(&e).unwrap());
    let scale = fm.field().iter().map(|z| z.norm()).fold(0.0, f64::max);
    let d = (fm.field() - fb.field())
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    assert!(
        d <= 1e-12 * scale,
        "focal field differs by {d:e} of {scale:e}"
    );
    let mut fb = fm.clone();
    fb.retarget(*bb.focal_grid(), LAMBDA); // the same samples, labelled with lambda_ref
    let (am, ab) = (mono.backward(&fm).unwrap(), ch.backward(&fb).unwrap());
    let scale = am.field().iter().map(|z| z.norm()).fold(0.0, f64::max);
    let d = (am.field() - ab.field())
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    assert!(d <= 1e-12 * scale, "adjoint differs by {d:e} of {scale:e}");

    let v = small_vortex(4);
    let bv =
        BroadbandCoronagraph::vortex(small_vortex(4), Bandpass::monochromatic(LAMBDA).unwrap())
            .unwrap();
    let e = aberrated(v.pupil(), LAMBDA, 2e-9);
    let (im, ib) = (v.image(&e).unwrap(), bv.image(0, &e).unwrap());
    assert!(max_abs_diff(&im, &ib) <= 1e-12 * peak(&im));
    let (pm, pb) = (
        v.reference_peak(LAMBDA).unwrap(),
        bv.reference_peak().unwrap(),
    );
    assert!((pm - pb).abs() <= 1e-12 * pm, "{pm} {pb}");
}

/// Airy encircled energy within `r` lambda/D of a clear circular pupil: `1 - J0^2 - J1^2` at
/// `pi r`.
fn encircled_energy(r: f64) -> f64 {
    let x = PI * r;
    1.0 - j0(x).powi(2) - j1(x).powi(2)
}

/// The radius (lambda/D) whose Airy encircled energy is `e` (bisection: the encircled energy
/// increases with `r`, its derivative being `2 J1(x)^2 / x >= 0`).
fn radius_of(e: f64) -> f64 {
    let (mut lo, mut hi) = (0.3, 3.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if encircled_energy(mid) < e {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

/// Physics check (the mask's edge moves as `lambda_ref / lambda`). A clear circular pupil (no
/// apodizer) behind a 2 `lambda_ref/D` disk: the Lyot field is `L = E - B^H[b B E]`, so
/// `<E, E> - Re<L, E> = sum b |B E|^2` is the energy the disk blocks, measured from the
/// operator; over the pupil's area `sum t` (the continuous pupil's energy: the grey edge's
/// `sum t^2 < sum t` is energy beyond the grid's band, 0.8 % at 64 px) it must be the Airy
/// encircled energy `1 - J0^2 - J1^2` inside the disk's radius *in lambda/D of each
/// wavelength*, `lambda_ref / lambda`. The radius found by inverting the analytic curve is 1
/// at `lambda_ref` and moves as `lambda_ref / lambda` over a 20 % band, to 4e-3: the mask's
/// quadrature (the Riemann sum of `b |F|^2` on the mask's samples) is the limit, measured
/// 0.86 % / 0.58 % (radius / worst ratio) at 8 samples per lambda/D and 0.28 % / 0.29 % at 16
/// (this test; 128 px changes the fourth digit only). The unscaled disk would be 8.7 % off
/// at the blue end.
#[test]
fn the_disk_edge_moves_as_lambda_ref_over_lambda() {
    let (p, sm) = (64, 16.0);
    let grid = Grid::pupil_across(p).unwrap();
    let map = pupil::circular_pupil(&grid, 8).unwrap();
    let pupil = AmplitudeMask::new(grid, map).unwrap();
    let fpm = FocalPlaneMask::occulting_disk(2.0, sm).unwrap();
    let stop = LyotStop::new(grid, Array2::ones((p, p))).unwrap();
    let aplc = Aplc::new(pupil, Apodizer::clear(grid), fpm, stop, 4 * p).unwrap();
    let band = Bandpass::uniform(LAMBDA, 0.2, 5).unwrap();
    let bb = BroadbandCoronagraph::aplc(aplc, band.clone()).unwrap();
    let area = bb.pupil().transmission().sum();
    let blocked = |k: usize| {
        let e = bb.entrance(k).unwrap();
        let l = bb.channel(k).unwrap().lyot_field(&e).unwrap();
        (inner_product(&e, &e).re - inner_product(&l, &e).re) / area
    };
    let r_ref = radius_of(blocked(2));
    eprintln!("radius at lambda_ref {r_ref} (disk 1.0)");
    assert!((r_ref - 1.0).abs() < 4e-3, "{r_ref}");
    for (k, l) in (0..bb.len()).map(|k| (k, bb.wavelength(k).unwrap())) {
        let ratio = radius_of(blocked(k)) / r_ref;
        let expected = LAMBDA / l;
        eprintln!(
            "lambda/lambda_ref {}: edge ratio {ratio}, expected {expected}",
            l / LAMBDA
        );
        assert!(
            (ratio / expected - 1.0).abs() < 4e-3,
            "{ratio} vs {expected}"
        );
        let m = bb.focal_mask(k).unwrap();
        assert!((m.diameter() - 2.0 * expected).abs() < 1e-12);
    }
}

/// Physics check (independent small case): every wavelength's image of an aberrated field is
/// that of a monochromatic APLC built with a disk of the scaled diameter `4 lambda_ref /
/// lambda` (sampled at `3.3 lambda / lambda_ref` per lambda/D, the same angles) whose
/// stopped Lyot field is imaged by a naive DFT on the fixed-angle grid (`du lambda_ref /
/// lambda` lambda/D, the optics-core normalisation), to 1e-9 of the peak (the sums' rounding).
#[test]
fn each_wavelength_matches_a_scaled_disk_and_a_naive_dft() {
    let mono = small_aplc(48);
    let apodizer = mono.apodizer().clone();
    let band = Bandpass::uniform(LAMBDA, 0.1, 3).unwrap();
    let bb = BroadbandCoronagraph::aplc(small_aplc(48), band.clone()).unwrap();
    // A window of the focal grid around the mask edge and the first speckles (naive DFT cost).
    let fg = bb.focal_grid();
    let win = 41;
    for (k, l) in (0..bb.len()).map(|k| (k, bb.wavelength(k).unwrap())) {
        let f = LAMBDA / l;
        let fpm = FocalPlaneMask::occulting_disk(4.0 * f, 3.3 / f).unwrap();
        let ind = Aplc::new(
            mono.pupil().clone(),
            apodizer.clone(),
            fpm,
            mono.lyot_stop().clone(),
            4 * 48,
        )
        .unwrap();
        let e = aberrated(mono.pupil(), l, 3e-9);
        let mut lyot = ind.lyot_field(&e).unwrap();
        ndarray::Zip::from(lyot.field_mut())
            .and(mono.lyot_stop().transmission())
            .for_each(|z, &t| *z *= t);
        let sampled = Grid::focal(win, fg.pixel_scale() * f).unwrap();
        let naive = naive_dft(&lyot, &sampled).mapv(|z| z.norm_sqr());
        let img = bb.image(k, &e).unwrap();
        let c = fg.n() / 2;
        let h = win / 2;
        let ours = img
            .slice(ndarray::s![c - h..=c + h, c - h..=c + h])
            .to_owned();
        let d = max_abs_diff(&ours, &naive) / peak(&naive);
        eprintln!(
            "lambda/lambda_ref {}: max difference {d:e} of the window's peak",
            l / LAMBDA
        );
        assert!(d < 1e-9, "{d:e}");
    }
}

/// Physics check (second order in the band): the unaberrated APLC is designed at `lambda_ref`,
/// so its leak at `lambda_ref (1 + delta)` grows from the designed value as `delta` (the field)
/// and the broadband mean contrast of a symmetric uniform band as the band's variance
/// `w^2 / 12`: it increases with the bandwidth (0, 2, 5, 10, 20 %), and the excess over the
/// monochromatic value is four times larger at 10 % than at 5 %, within 10 % (the next
/// order is `w^4`). Measured (mean 3-10 lambda/D): 2.128e-6, 2.152e-6, 2.276e-6, 2.706e-6,
/// 4.279e-6; excess ratio 3.91.
#[test]
fn broadband_contrast_of_a_clear_aplc_grows_as_the_bandwidth_squared() {
    let widths = [0.0, 0.02, 0.05, 0.1, 0.2];
    let contrast: Vec<f64> = widths
        .iter()
        .map(|&w| {
            let band = if w == 0.0 {
                Bandpass::monochromatic(LAMBDA).unwrap()
            } else {
                Bandpass::uniform(LAMBDA, w, 7).unwrap()
            };
            let bb = BroadbandCoronagraph::aplc(small_aplc(48), band).unwrap();
            let peak = bb.reference_peak().unwrap();
            let img = bb.intensity(|k, _| bb.entrance(k)).unwrap().image;
            annulus_mean(&img, bb.focal_grid(), peak, 3.0, 10.0)
        })
        .collect();
    eprintln!("mean contrast 3-10 lambda/D at {widths:?}: {contrast:?}");
    for pair in contrast.windows(2) {
        assert!(pair[1] > pair[0], "{contrast:?}");
    }
    let ratio = (contrast[3] - contrast[0]) / (contrast[2] - contrast[0]);
    assert!(
        (ratio - 4.0).abs() < 0.4,
        "excess ratio 10 % / 5 %: {ratio}"
    );
}

/// Physics check (the ideal vortex is achromatic): `exp(i l theta)` has no length scale, so a
/// clear circular pupil (256 px) behind a stop of 0.99 D is rejected at every wavelength of a
/// 20 % band as at `lambda_ref` (the crate's monochromatic check: below 1e-8 of the
/// non-coronagraphic peak within 32 lambda_ref/D), while the clear-pupil reference peak of
/// each wavelength scales as `(lambda_ref / lambda)^2` (energy per fixed detector pixel).
#[test]
fn the_vortex_rejects_a_clear_pupil_at_every_wavelength() {
    let p = 256;
    let grid = Grid::pupil_across(p).unwrap();
    let map = pupil::circular_pupil(&grid, 8).unwrap();
    let stop = pupil::grey_mask(&grid, &pupil::Circular::new(0.99).unwrap(), 8)
        .unwrap()
        .mapv(|t| if t > 1.0 - 1e-5 { 1.0 } else { 0.0 });
    let pupil = AmplitudeMask::new(grid, map).unwrap();
    let stop = LyotStop::new(grid, stop).unwrap();
    let band = Bandpass::uniform(LAMBDA, 0.2, 3).unwrap();
    for charge in [2, 4, 6] {
        let v = Vortex::new(
            pupil.clone(),
            charge,
            VortexSampling::default(),
            stop.clone(),
            4 * p,
        )
        .unwrap();
        let bb = BroadbandCoronagraph::vortex(v, band.clone()).unwrap();
        let open: Vec<f64> = (0..bb.len())
            .map(|k| {
                let e = bb.entrance(k).unwrap();
                peak(&bb.image_propagators()[k].intensity(&e).unwrap())
            })
            .collect();
        let fg = *bb.focal_grid();
        for (k, l) in (0..bb.len()).map(|k| (k, bb.wavelength(k).unwrap())) {
            let img = bb.image(k, &bb.entrance(k).unwrap()).unwrap();
            let inside = img
                .indexed_iter()
                .filter(|((r, c), _)| fg.coord(*r).abs() <= 32.0 && fg.coord(*c).abs() <= 32.0)
                .map(|(_, &x)| x)
                .fold(0.0, f64::max);
            let r = inside / open[k];
            eprintln!(
                "charge {charge}, lambda/lambda_ref {}: residual {r:e}",
                l / LAMBDA
            );
            assert!(r < 1e-8, "charge {charge}: {r:e}");
            let scale = open[k] / open[1] * (l / LAMBDA).powi(2);
            assert!((scale - 1.0).abs() < 1e-3, "peak scaling {scale}");
        }
    }
}

/// Physics check (adjoint per wavelength): the dot-product test of every wavelength's
/// operator of a 10 % band, the APLC on a larger Lyot grid with a pixel outside the pupil and
/// the vortex with a grey stop, to 1e-12.
#[test]
fn every_wavelength_has_its_adjoint() {
    let band = Bandpass::uniform(LAMBDA, 0.1, 3).unwrap();
    let bb = BroadbandCoronagraph::aplc(small_aplc(52), band.clone()).unwrap();
    for (k, l) in (0..bb.len()).map(|k| (k, bb.wavelength(k).unwrap())) {
        assert_adjoint(&bb.channel(k).unwrap(), l, 7 + k as u64, 1e-12);
    }
    for charge in [2, 6] {
        let bv = BroadbandCoronagraph::vortex(small_vortex(charge), band.clone()).unwrap();
        for (k, l) in (0..bv.len()).map(|k| (k, bv.wavelength(k).unwrap())) {
            assert_adjoint(&bv.channel(k).unwrap(), l, 11 + k as u64, 1e-12);
        }
    }
    assert!(bb.channel(3).is_err());
}
