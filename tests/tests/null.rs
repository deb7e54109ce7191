//! Reproduction and correctness tests of the deterministic speckle nulling
//! (paper section 2.1-2.2, Table 1).

use dm::SineWaveSet;
use num_complex::Complex64;
use optics_core::bessel::{j0, j1};
use optics_core::{FftPropagator, FocalPoints};
use snwfc::null::{self, FigureOfMerit, NullConfig, NullSetup, OriginChoice, Side};
use std::f64::consts::PI;

/// The Jacobi-Anger engine equals a direct DFT of the full three-wave pupil field.
#[test]
fn engine_equals_direct_evaluation() {
    let mut c = NullConfig::airy_ring();
    c.image_size = 512; // 128-px pupil: fast, same physics
    for origin in [OriginChoice::Corner, OriginChoice::Centre] {
        c.origin = origin;
        let setup = NullSetup::new(&c).unwrap();
        for &(a, phi) in &[(0.0, 0.0), (0.883, -2.5), (1.7, 1.1), (0.3, 3.0)] {
            let engine = setup.engine.fields(a, phi);
            let anti = setup
                .anti
                .with_amplitude(a)
                .unwrap()
                .with_phase(phi)
                .unwrap();
            let field = SineWaveSet::new(vec![setup.spot, setup.speckle, anti], origin.origin())
                .pupil_field(&setup.grid, &setup.amplitude)
                .unwrap();
            let direct = FocalPoints::new(&setup.grid, setup.engine.points())
                .unwrap()
                .field_of(&field);
            let peak = direct[0].norm();
            for (e, d) in engine.iter().zip(&direct) {
                assert!((e - d).norm() < 1e-12 * peak, "engine {e} vs direct {d}");
            }
        }
    }
}

/// The pixel figure of merit (the engine: Jacobi-Anger and a direct DFT at the point) equals
/// the instrument's FFT image at the nearest pixel.
#[test]
fn pixel_merit_equals_the_fft_image() {
    let mut c = NullConfig::dark_ring();
    c.image_size = 512;
    let setup = NullSetup::new(&c).unwrap();
    let fft = FftPropagator::new(&setup.grid, c.image_size).unwrap();
    let (a, phi) = (0.9, 0.4);
    let band = optics_core::Bandpass::monochromatic(c.wavelength_m.get()).unwrap();
    let img = setup
        .band_image(fft.output_grid_ref(), &band, Some((a, phi)))
        .unwrap();
    let px = setup.engine.points()[2];
    let (col, row) = (
        (px.0 * 4.0).round() as i64 + 256,
        (px.1 * 4.0).round() as i64 + 256,
    );
    let from_fft = img[[row as usize, col as usize]];
    let from_engine = setup.engine.contrasts(a, phi).pixel;
    assert!(
        (from_fft - from_engine).abs() < 1e-9 * from_engine,
        "{from_fft} vs {from_engine}"
    );
}

fn brute_force_minimum(setup: &NullSetup, a0: f64, fom: FigureOfMerit) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..360 {
        let phi = -PI + i as f64 * std::f64::consts::TAU / 360.0;
        for j in 0..=150 {
            let f = 0.5 + 1.5 * j as f64 / 150.0;
            best = best.min(setup.engine.contrasts(f * a0, phi).get(fom));
        }
    }
    best
}

/// Physics check: the alternating scans end at (or below) the minimum of a dense brute-force
/// grid of 360 phases x 151 fudge factors in [0.5, 2] (0.0175 rad x 0.01 in f), evaluated
/// independently of the scans, and below the contrast without the anti-speckle.
fn check_scan_reaches_the_brute_force_minimum(c: &NullConfig) {
    let r = null::run(c).unwrap();
    let s = &r.summary;
    let fom = c.figure_of_merit;
    let setup = NullSetup::new(c).unwrap();
    let brute = brute_force_minimum(&setup, s.initial_amplitude_bessel_rad, fom);
    let found = s.final_contrast.get(fom);
    eprintln!(
        "{} {:?} {:?} {fom:?}: scan {found:.3e}, brute force {brute:.3e}",
        s.case, c.origin, c.side
    );
    assert!(
        found <= brute * (1.0 + 1e-6) + 1e-18,
        "{} {:?} {fom:?}: scan {found:e} vs brute force {brute:e}",
        s.case,
        c.side
    );
    assert!(found < s.initial_contrast.get(fom));
}

/// Both Table 1 cases at the paper's full size (2048 x 2048, beam ratio 4, 10 x 10 binning),
/// plus side (the default), disc and pixel figures of merit: the exact geometry against Table 1's
/// rounding, and the scans at the brute-force minimum.
#[test]
fn physics_table1_cases_at_full_size_reach_the_brute_force_minimum() {
    for (config, paper_cpa, paper_angle) in [
        (NullConfig::airy_ring(), 2.0, 135.0),
        (NullConfig::dark_ring(), 2.4, 142.0),
    ] {
        // Table 1 rounds the geometry: about 1.4 deg and 0.05 cpa.
        let setup = NullSetup::new(&config).unwrap();
        let (cpa, angle) = (setup.anti.cpa(), setup.anti.angle().to_degrees());
        assert!((angle - paper_angle).abs() < 1.5 && (angle - paper_angle).abs() > 1.0);
        assert!((cpa - paper_cpa).abs() < 0.06);
        for fom in [FigureOfMerit::Disc, FigureOfMerit::Pixel] {
            let mut c = config.clone();
            c.figure_of_merit = fom;
            check_scan_reaches_the_brute_force_minimum(&c);
        }
    }
}

/// The point figure of merit (plus side) and the minus side with all three figures of merit,
/// both cases, corner origin, at a quarter of the paper's size (512 x 512, beam ratio 4,
/// 128-px pupil, 10 x 10 binning: the same physics, a sixteenth of the cost): the scans reach
/// the brute-force minimum.
#[test]
fn physics_minus_side_and_point_merit_reach_the_brute_force_minimum() {
    for config in [NullConfig::airy_ring(), NullConfig::dark_ring()] {
        let mut cases = vec![(Side::Plus, FigureOfMerit::Point)];
        for fom in [
            FigureOfMerit::Point,
            FigureOfMerit::Pixel,
            FigureOfMerit::Disc,
        ] {
            cases.push((Side::Minus, fom));
        }
        for (side, fom) in cases {
            let mut c = config.clone();
            c.image_size = 512;
            c.side = side;
            c.figure_of_merit = fom;
            check_scan_reaches_the_brute_force_minimum(&c);
        }
    }
}

/// Naive DFT `sum_pixels field(x, y) exp(-2 pi i (u x + v y))` at `(u, v)` lambda/D, with the
/// pupil-grid coordinates (units of D, row 0 at the bottom, y up): written here, independent of
/// optics-core's propagators.
fn naive_dft(
    grid: &optics_core::Grid,
    field: &ndarray::Array2<Complex64>,
    u: f64,
    v: f64,
) -> Complex64 {
    let mut sum = Complex64::new(0.0, 0.0);
    for ((r, c), e) in field.indexed_iter() {
        let (x, y) = (grid.coord(c), grid.coord(r));
        sum += e * Complex64::from_polar(1.0, -2.0 * PI * (u * x + v * y));
    }
    sum
}

/// Physics check of the two sides: the point of interest of `side = "minus"` is where the
/// speckle's `-1` copy lands, and that of `plus` its `+1` copy. With the speckle alone on the
/// pupil, the field minus `J0(a)` times the clear pupil's field is the sum of the copies
/// (Jacobi-Anger); a naive DFT of it at the point of interest, over the clear pupil's on-axis
/// field, is `J1(a) / J0(a)` to within the other copies' wings (the `+-1` copy's Airy wing
/// `2 cpa` away and the `+-2` copies, below 2% in amplitude at 128 px and 2.6-3 cpa: 5%
/// allowed in intensity). A quarter turn away from the point there is no copy: below 1% of it.
#[test]
fn physics_each_side_puts_the_point_of_interest_on_its_copy() {
    for config in [NullConfig::airy_ring(), NullConfig::dark_ring()] {
        for side in [Side::Plus, Side::Minus] {
            let mut c = config.clone();
            c.image_size = 512; // 128-px pupil
            c.side = side;
            let setup = NullSetup::new(&c).unwrap();
            let a = setup.speckle.amplitude();
            let clear = setup.amplitude.mapv(|t| Complex64::new(t, 0.0));
            let speckle = SineWaveSet::new(vec![setup.speckle], c.origin.origin())
                .pupil_field(&setup.grid, &setup.amplitude)
                .unwrap();
            let copies = &speckle - &clear.mapv(|e| e * j0(a));
            let (u, v) = setup.poi;
            let on_axis = naive_dft(&setup.grid, &clear, 0.0, 0.0) * j0(a);
            let ratio = (naive_dft(&setup.grid, &copies, u, v) / on_axis).norm_sqr();
            let expected = (j1(a) / j0(a)).powi(2);
            assert!(
                (ratio / expected - 1.0).abs() < 0.05,
                "{} {side:?}: copy {ratio:e} vs (J1/J0)^2 {expected:e}",
                c.case
            );
            let off = (naive_dft(&setup.grid, &copies, -v, u) / on_axis).norm_sqr();
            assert!(
                off < 0.01 * expected,
                "{} {side:?}: {off:e} off the copy",
                c.case
            );
            // The two sides' points are opposite: the copies are the +1 and -1 orders.
            let sign = if side == Side::Plus { 1.0 } else { -1.0 };
            let (kx, ky) = setup.speckle.wave_vector();
            assert!((u - sign * kx).abs() < 1e-12 && (v - sign * ky).abs() < 1e-12);
        }
    }
}

/// Physics check: the rings of a clear circular pupil are the zeros of `J1(pi r)` (dark) and
/// `J2(pi r)` (bright), tabulated (Abramowitz & Stegun 9.5: j_{1,k} = 3.83171, 7.01559,
/// 10.17347; j_{2,k} = 5.13562, 8.41724, 11.61984) over pi; and the star's own contrast the
/// summary reports at each point of interest is the Airy pattern `(2 J1(pi r) / (pi r))^2`
/// there, to the grey pupil's departure from the ideal disc at 512 px (measured 2.0e-4 and
/// 5e-5 relative; 1e-3 allowed).
#[test]
fn physics_rings_and_the_stars_contrast_at_the_points_of_interest() {
    let dark = null::dark_rings(3);
    let bright = null::bright_rings(3);
    for (got, j) in dark.iter().zip([3.83171, 7.01559, 10.17347]) {
        assert!((got - j / PI).abs() < 2e-5, "dark ring {got} vs {}", j / PI);
    }
    for (got, j) in bright.iter().zip([5.13562, 8.41724, 11.61984]) {
        assert!(
            (got - j / PI).abs() < 2e-5,
            "bright ring {got} vs {}",
            j / PI
        );
    }
    for config in [NullConfig::airy_ring(), NullConfig::dark_ring()] {
        let mut c = config.clone();
        c.scan.max_alternations = 0;
        let r = null::run(&c).unwrap();
        let g = &r.summary.point_geometry;
        let x = PI * c.speckle.cpa;
        let airy = (2.0 * j1(x) / x).powi(2);
        eprintln!(
            "{}: star contrast {:.4e} vs Airy {airy:.4e}",
            c.case, g.star_contrast
        );
        assert!(
            (g.star_contrast / airy - 1.0).abs() < 1e-3,
            "{}: {} vs Airy {airy}",
            c.case,
            g.star_contrast
        );
    }
}
