//! Shared builders for the scc integration tests: a small clear-pupil Lyot coronagraph with an
//! SCC hole.

#![allow(dead_code)]

use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{AmplitudeMask, Grid};
use scc::{classical_lyot, HalfDarkHole, ReferenceHole, Region, SccModel};

/// The SCC hole at `separation_d` from the stop centre, `diameter_d` across, at `angle_deg`.
pub fn reference_hole(separation_d: f64, diameter_d: f64, angle_deg: f64) -> ReferenceHole {
    ReferenceHole::new(separation_d, diameter_d, angle_deg).unwrap()
}

/// A clear circular pupil of `p` pixels, Lyot stop undersized to `stop` of the pupil, an
/// occulting disk of `fpm` lambda/D, a hole, an `n`-pixel image.
pub fn lyot_model(p: usize, n: usize, stop: f64, fpm: f64, hole: ReferenceHole) -> SccModel {
    let grid = Grid::pupil_across(p).unwrap();
    let pupil = pupil::circular_pupil(&grid, 4).unwrap();
    let stop_map = pupil::grey_mask(&grid, &pupil::Circular::new(stop).unwrap(), 4).unwrap();
    // 8 sub-samples on the disk edge: the numbers these tests pin were made with the former
    // `scc::occulting_disk`, whose arithmetic `FocalPlaneMask` now holds at that parameter.
    let coronagraph = classical_lyot(
        AmplitudeMask::new(grid, pupil).unwrap(),
        stop_map,
        fpm,
        4.0,
        8,
        n,
    )
    .unwrap();
    SccModel::new(coronagraph, hole, 1.65e-6, None).unwrap()
}

/// As [`lyot_model`] with a smooth `(1 - 4 r^2)^2` apodizer (low coronagraphic floor, so the
/// aberrations dominate the dark hole).
pub fn apodized_model(p: usize, n: usize, stop: f64, fpm: f64, hole: ReferenceHole) -> SccModel {
    let grid = Grid::pupil_across(p).unwrap();
    let pupil = pupil::circular_pupil(&grid, 4).unwrap();
    let stop_map = pupil::grey_mask(&grid, &pupil::Circular::new(stop).unwrap(), 4).unwrap();
    let apodizer = Array2::from_shape_fn((p, p), |(r, c)| {
        let rho2 = 4.0 * (grid.coord(r).powi(2) + grid.coord(c).powi(2));
        (1.0 - rho2).max(0.0).powi(2)
    });
    let coronagraph = coronagraph::Aplc::new(
        AmplitudeMask::new(grid, pupil).unwrap(),
        coronagraph::Apodizer::new(grid, apodizer).unwrap(),
        coronagraph::FocalPlaneMask::occulting_disk_supersampled(fpm, 4.0, 8).unwrap(),
        coronagraph::LyotStop::new(grid, stop_map).unwrap(),
        n,
    )
    .unwrap();
    SccModel::new(coronagraph, hole, 1.65e-6, None).unwrap()
}

/// A deterministic pseudo-random phase screen of `rms` radians with frequencies up to `fmax`
/// cycles per D (a sum of sines, amplitude ~ 1/f), on the model's entrance grid.
pub fn phase_screen(model: &SccModel, rms: f64, fmax: f64, seed: u64) -> Array2<f64> {
    band_screen(model, rms, 0.0, fmax, seed)
}

/// As [`phase_screen`] with frequencies in `[fmin, fmax]` only.
pub fn band_screen(model: &SccModel, rms: f64, fmin: f64, fmax: f64, seed: u64) -> Array2<f64> {
    let grid = *model.grid();
    let p = grid.n();
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64) / ((1u64 << 53) as f64)
    };
    let mut out = Array2::<f64>::zeros((p, p));
    let k = fmax.floor() as i64;
    for fy in -k..=k {
        for fx in 0..=k {
            if (fx == 0 && fy <= 0)
                || (fx as f64).hypot(fy as f64) > fmax
                || (fx as f64).hypot(fy as f64) < fmin
            {
                continue;
            }
            let f = (fx as f64).hypot(fy as f64);
            let amp = 1.0 / f;
            let ph = 2.0 * std::f64::consts::PI * rnd();
            for ((r, c), v) in out.indexed_iter_mut() {
                let (x, y) = (grid.coord(c), grid.coord(r));
                *v +=
                    amp * (2.0 * std::f64::consts::PI * (fx as f64 * x + fy as f64 * y) + ph).sin();
            }
        }
    }
    let pupil = model.pupil();
    let (mut s, mut s2, mut w) = (0.0, 0.0, 0.0);
    for (v, t) in out.iter().zip(pupil.iter()) {
        s += v * t;
        s2 += v * v * t;
        w += t;
    }
    let mean = s / w;
    let std = (s2 / w - mean * mean).sqrt();
    out.mapv(|v| (v - mean) * rms / std)
}

/// `P exp(i phase)`.
pub fn field(model: &SccModel, phase: &Array2<f64>) -> Array2<Complex64> {
    ndarray::Zip::from(model.pupil())
        .and(phase)
        .map_collect(|t, p| Complex64::from_polar(*t, *p))
}

/// The half dark hole `x in [x0, x1]`, `|y| <= w` as a region.
pub fn half_dh(model: &SccModel, x0: f64, x1: f64, w: f64) -> Region {
    let dh = HalfDarkHole::new((0.0, 0.0), 0.0, (x0, x1), w).unwrap();
    Region::from_half_dark_hole(&model.image_grid(), &dh, &[], "dark_hole").unwrap()
}

/// Relative L2 distance.
pub fn rel(a: &[Complex64], b: &[Complex64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y).norm_sqr()).sum();
    let den: f64 = b.iter().map(|y| y.norm_sqr()).sum();
    (num / den).sqrt()
}
