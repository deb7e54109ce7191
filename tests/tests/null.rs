//! Issue 2 reproduction and correctness tests of the deterministic speckle nulling
//! (paper section 2.1-2.2, Table 1).

use dm::SineWaveSet;
use optics_core::{FftPropagator, FocalPoints};
use snwfc::null::{self, FigureOfMerit, NullConfig, NullSetup, OriginChoice, Side};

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
            let mut anti = setup.anti;
            anti.amplitude = a;
            anti.phase = phi;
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

/// The pixel figure of merit equals the FFT image at the nearest pixel.
#[test]
fn pixel_merit_equals_the_fft_image() {
    let mut c = NullConfig::dark_ring();
    c.image_size = 512;
    let setup = NullSetup::new(&c).unwrap();
    let fft = FftPropagator::new(&setup.grid, c.image_size).unwrap();
    let (a, phi) = (0.9, 0.4);
    let img = setup.image(&fft, Some((a, phi))).unwrap();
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
        let phi = -std::f64::consts::PI + i as f64 * std::f64::consts::TAU / 360.0;
        for j in 0..=150 {
            let f = 0.5 + 1.5 * j as f64 / 150.0;
            best = best.min(setup.engine.contrasts(f * a0, phi).get(fom));
        }
    }
    best
}

/// Both Table 1 cases at the paper's full size (2048 x 2048, beam ratio 4, 10 x 10 binning):
/// exact geometry, scans at the brute-force minimum, f within [0.5, 2].
#[test]
fn table1_cases_at_full_size() {
    for (config, paper_cpa, paper_angle) in [
        (NullConfig::airy_ring(), 2.0, 135.0),
        (NullConfig::dark_ring(), 2.4, 142.0),
    ] {
        for fom in [FigureOfMerit::Disc, FigureOfMerit::Pixel] {
            let mut c = config.clone();
            c.figure_of_merit = fom;
            let r = null::run(&c).unwrap();
            let s = &r.summary;
            // Table 1 rounds the geometry: about 1.4 deg and 0.05 cpa.
            assert!((s.anti_speckle.angle_deg - paper_angle).abs() < 1.5);
            assert!((s.anti_speckle.angle_deg - paper_angle).abs() > 1.0);
            assert!((s.anti_speckle.cpa - paper_cpa).abs() < 0.06);
            assert!((0.5..=2.0).contains(&s.fudge_factor));
            assert_eq!(r.before.dim(), (2048, 2048));
            // The scans reach the minimum of a dense brute-force grid (0.0175 rad x 0.01 in f).
            let setup = NullSetup::new(&c).unwrap();
            let brute = brute_force_minimum(&setup, s.initial_amplitude_bessel_rad, fom);
            let found = s.final_contrast.get(fom);
            assert!(
                found <= brute * (1.0 + 1e-6) + 1e-18,
                "{} {fom:?}: scan {found:e} vs brute force {brute:e}",
                s.case
            );
            // The alternation never ends worse than the paper's single pass.
            assert!(found <= s.single_pass.contrast.get(fom) * (1.0 + 1e-12));
            // Nulling lowers the figure of merit.
            assert!(found < s.initial_contrast.get(fom));
        }
    }
}

/// Where the points of interest sit: the Table 1 names do not match a clear pupil's rings.
#[test]
fn points_of_interest_geometry() {
    let setup = NullSetup::new(&NullConfig::airy_ring()).unwrap();
    let r = (setup.poi.0.powi(2) + setup.poi.1.powi(2)).sqrt();
    assert!((r - 2.95).abs() < 1e-12);
    let d = null::dark_rings(3);
    let b = null::bright_rings(3);
    // 2.95 lies about midway between the bright ring 2.679 and the dark ring 3.238.
    assert!(r > b[1] && r < d[2]);
    // 2.57 is 0.11 lambda/D from the bright ring at 2.679.
    assert!((2.57f64 - b[1]).abs() < 0.12);
    let _ = Side::Plus;
}
