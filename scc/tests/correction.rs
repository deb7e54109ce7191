//! One SCC iteration on a classical sub-Nyquist half dark hole (no phase plate) on a small
//! grid lowers the contrast by at least 10x; the fast calibration equals the
//! straightforward one, so does the correction it gives.

mod common;

use common::*;
use dm::FourierModeSet;
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::RobustStd;
use scc::{
    contrast, interaction_matrix_by_differences, mean_contrast, reference_weights, Calibration,
    Extractor, LinearResponse, Method, Reconstructor, ReferenceHole, Regularisation,
};

struct Case {
    floor: f64,
    raw: f64,
    corrected: f64,
    raw_mean: f64,
    corrected_mean: f64,
    /// `corrected` with the f32 copy of the solution.
    corrected_f32: f64,
}

/// One iteration; `weighted` weights the least squares by the reference field.
fn one_iteration(seed: u64, reg: Regularisation, weighted: bool) -> Case {
    // 64-pixel clear pupil, beam ratio 4, a 16x16 DM, a 4 lambda/D occulting disk, the hole on
    // the diagonal at 1.5 D with Mazoyer's diameter.
    let n_act = 16;
    let hole = ReferenceHole::new(1.5, ReferenceHole::mazoyer_diameter(n_act), 45.0).unwrap();
    let model = apodized_model(64, 256, 0.95, 4.0, hole);
    let control = half_dh(&model, 2.0, 8.0, 8.0);
    let score = half_dh(&model, 3.0, 7.0, 7.0);
    let ex = model.extractor(&control).unwrap();
    let modes = FourierModeSet::half_nyquist(n_act, 0.0, 0.5).unwrap();
    let amp = 2.0 * std::f64::consts::PI * 21e-9 / 1.65e-6;
    // Aberrations inside the DM band and outside the mask (3 to 7 cycles per D, as the
    // paper's removal of the low orders keeps the SCC reference stable): 0.1 rad rms phase
    // (26 nm at 1.65 um) and 3% amplitude. The apodized coronagraph's own floor sits about
    // 20x below the raw speckles, so the test measures the correction, not the floor.
    let phase = band_screen(&model, 0.1, 3.0, 7.0, seed);
    let ampl = band_screen(&model, 0.03, 3.0, 7.0, seed + 100);
    let target = |dm: &Array2<f64>| {
        ndarray::Zip::from(model.pupil())
            .and(&phase)
            .and(&ampl)
            .and(dm)
            .map_collect(|t, p, a, d| Complex64::from_polar(t * (1.0 + a), p + d))
    };
    let peak = model.reference_peak().unwrap();
    let zero = Array2::zeros(phase.dim());
    // Calibrated around the unaberrated pupil (model (a) of `snwfc scc`'s
    // `control.calibration`: the calibration knows none of the aberrations; a daytime
    // calibration on an instrument would see its static part, `snwfc scc`'s default).
    let lr = LinearResponse::new(&model, &ex, model.entrance()).unwrap();
    let im = lr.interaction_matrix(&modes, amp, &|| ()).unwrap();
    let ctrl = Calibration {
        modes,
        amplitude_rad: amp,
        solution: if weighted {
            let a_ref = model
                .reference_field(&model.entrance(), ex.pixels())
                .unwrap();
            Reconstructor::weighted(
                &im,
                reg,
                Method::NormalEquations,
                &reference_weights(&a_ref, 0.05),
            )
            .unwrap()
        } else {
            Reconstructor::new(&im, reg, Method::NormalEquations).unwrap()
        },
    };
    let before = model.image(&target(&zero), true).unwrap();
    let y = Extractor::measurement(&ex.extract_dh(&before).unwrap());
    let c = ctrl.coefficients(&y, 1.0).unwrap();
    let dm = ctrl.phase(model.grid(), &c).unwrap();
    let after_closed = model.image(&target(&dm), false).unwrap();
    let mut c32 = vec![0.0; c.len()];
    ctrl.coefficients_into(&y, 1.0, Some(&ctrl.solution.to_f32()), &mut c32)
        .unwrap();
    let dm32 = ctrl.phase(model.grid(), &c32).unwrap();
    let after32 = model.image(&target(&dm32), false).unwrap();
    let before_closed = model.image(&target(&zero), false).unwrap();
    let floor = model.image(&model.entrance(), false).unwrap();
    let floor = contrast(&floor, &score, peak, RobustStd::Biweight);
    Case {
        floor,
        raw: contrast(&before_closed, &score, peak, RobustStd::Biweight),
        corrected: contrast(&after_closed, &score, peak, RobustStd::Biweight),
        raw_mean: mean_contrast(&before_closed, &score, peak),
        corrected_mean: mean_contrast(&after_closed, &score, peak),
        corrected_f32: contrast(&after32, &score, peak, RobustStd::Biweight),
    }
}

#[test]
fn one_iteration_on_a_sub_nyquist_half_dark_hole_gains_at_least_10x() {
    for (seed, weighted) in [(11, false), (12, false), (13, true)] {
        let c = one_iteration(seed, Regularisation::Truncated { rcond: 1e-4 }, weighted);
        assert!(c.raw > 10.0 * c.floor, "raw {} floor {}", c.raw, c.floor);
        eprintln!(
            "seed {seed} (weighted {weighted}): robust std {:.3e} -> {:.3e} (x{:.1}); mean {:.3e} -> {:.3e} (x{:.1})",
            c.raw,
            c.corrected,
            c.raw / c.corrected,
            c.raw_mean,
            c.corrected_mean,
            c.raw_mean / c.corrected_mean
        );
        assert!(c.raw / c.corrected >= 10.0, "gain {}", c.raw / c.corrected);
        assert!(c.raw_mean / c.corrected_mean >= 10.0);
        // f32 storage of the solution changes the corrected contrast by far less than 1%.
        let change = (c.corrected_f32 / c.corrected - 1.0).abs();
        eprintln!("seed {seed}: f32 solution changes the corrected contrast by {change:e}");
        assert!(
            change < 0.01,
            "f32 changes the corrected contrast by {change}"
        );
    }
}

#[test]
fn fast_interaction_matrix_equals_the_difference_of_full_images() {
    // Few modes on a small grid: the nonlinear +-a differences agree with the exact linear
    // response to O(a^2) (21 nm: a = 0.08 rad).
    let hole = ReferenceHole::new(1.5, 0.1, 0.0).unwrap();
    let model = lyot_model(32, 128, 0.95, 3.0, hole);
    let region = half_dh(&model, 2.0, 6.0, 6.0);
    let ex = model.extractor(&region).unwrap();
    let modes = FourierModeSet::half_nyquist(8, 0.0, 0.5)
        .unwrap()
        .filtered(|m| m.fy.abs() < 2.0);
    let e0 = field(&model, &phase_screen(&model, 0.05, 6.0, 5));
    let lr = LinearResponse::new(&model, &ex, e0.clone()).unwrap();
    let worst = |amp: f64| {
        let fast = lr.interaction_matrix(&modes, amp, &|| ()).unwrap();
        let slow = interaction_matrix_by_differences(&model, &ex, &e0, &modes, amp).unwrap();
        (0..modes.len())
            .map(|m| {
                let (a, b) = (fast.response(m), slow.response(m));
                let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
                let den: f64 = b.iter().map(|y| y * y).sum();
                (num / den).sqrt()
            })
            .fold(0.0, f64::max)
    };
    // 21 nm at 1.65 um is 0.08 rad; the difference is second order in the amplitude.
    let (r1, r2) = (worst(0.08), worst(0.04));
    assert!(
        r1 < 2.0 * 0.08 * 0.08,
        "relative difference {r1} at 0.08 rad"
    );
    assert!(
        r2 < r1 / 3.0,
        "not second order: {r1} at 0.08 rad, {r2} at 0.04 rad"
    );
}
