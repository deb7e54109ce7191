//! The broadband row: a polychromatic PSF (paper's conclusion; [`optics_core::Polychromatic`])
//! against as many monochromatic FFT images, for the budget "an N-wavelength image costs at most
//! 1.1 x N monochromatic images": against N times the centre wavelength's 2048^2 image, and
//! against the N monochromatic images of the band's own wavelengths, each a whole `M_k^2` FFT
//! image of its own (`FftPropagator::new(pupil, M_k)`, a plan per size made before timing: what
//! a user computes for one wavelength at the same sampling in angle).

use super::Plan;
use crate::report::Row;
use crate::timing::median_and_min;
use anyhow::Result;
use ndarray::Array2;
use optics_core::{Bandpass, Complex64, FftPropagator, Grid, Polychromatic, Wavefront};
use std::time::Instant;

/// `psf_broadband_5`: the grey circular pupil of `configs/psf-clear.toml` (256 px, 2048^2
/// image) in a 10% band of 5 wavelengths, plans made once, against 5 x the monochromatic
/// 2048^2 FFT image of the same pupil (ratio = broadband / (5 x monochromatic)).
pub fn broadband_rows(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    let name = "psf_broadband_5";
    if !(plan.wanted)(name) {
        return Ok(());
    }
    let reps = plan.repeats.clamp(1, 5);
    let g = Grid::pupil_across(256)?;
    let a = pupil::circular_pupil(&g, 10)?;
    let field = a.mapv(|v| Complex64::new(v, 0.0));
    let fft = FftPropagator::new(&g, 2048)?;
    let band = Bandpass::uniform(655e-9, 0.1, 5)?;
    let samples = band.len();
    let poly = Polychromatic::new(&g, fft.output_grid_ref(), band)?;
    let wf = Wavefront::from_field(field.clone(), g, 655e-9)?;
    let mut s = fft.make_scratch();
    let mut out = Array2::zeros((2048, 2048));
    // The broadband image reused across calls, as the monochromatic one is (a fresh 2048^2
    // result costs its page faults: about one wavelength's FFT).
    let mut sum = Array2::zeros((2048, 2048));
    let fast = Polychromatic::with_fft_size_tolerance(
        &g,
        fft.output_grid_ref(),
        poly.bandpass().clone(),
        0.01,
    )?;
    let describe = |p: &Polychromatic| {
        let sizes: Vec<String> = p
            .propagators()
            .iter()
            .map(|q| q.fft_size().map_or("MFT".into(), |m| m.to_string()))
            .collect();
        format!(
            "FFT sizes {}, largest wavelength move {:.1e}",
            sizes.join("/"),
            p.largest_wavelength_move()
        )
    };
    // The band's own monochromatic images: one FFT image of side M_k per wavelength.
    let own = |p: &Polychromatic| -> Result<Vec<(FftPropagator, Wavefront)>> {
        p.propagators()
            .iter()
            .filter_map(|q| q.fft_size().map(|m| (m, q.wavelength())))
            .map(|(m, l)| {
                Ok((
                    FftPropagator::new(&g, m)?,
                    Wavefront::from_field(field.clone(), g, l)?,
                ))
            })
            .collect()
    };
    let own_sets = [own(&poly)?, own(&fast)?];
    let mut own_scratch: Vec<Vec<_>> = own_sets
        .iter()
        .map(|set| set.iter().map(|(f, _)| f.make_scratch()).collect())
        .collect();
    let mut own_out: Vec<Vec<Array2<f64>>> = own_sets
        .iter()
        .map(|set| {
            set.iter()
                .map(|(f, _)| {
                    let m = f.output_grid_ref().n();
                    Array2::zeros((m, m))
                })
                .collect()
        })
        .collect();
    // Interleaved, after one warm-up each: the monochromatic image, the nearest sizes, the fast
    // sizes, the band's own monochromatic images at both, again (the same load on the shared
    // machine for all five).
    let mut runs = [Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    for rep in 0..=reps {
        let start = Instant::now();
        fft.intensity_with_scratch(&wf, &mut out, &mut s)?;
        let mono = start.elapsed().as_secs_f64() * 1e3;
        let mut times = vec![mono];
        for p in [&poly, &fast] {
            let start = Instant::now();
            p.intensity_into(|l| Wavefront::from_field(field.clone(), g, l), &mut sum)?;
            times.push(start.elapsed().as_secs_f64() * 1e3);
        }
        for ((set, scratch), out) in own_sets.iter().zip(&mut own_scratch).zip(&mut own_out) {
            let start = Instant::now();
            for (((f, w), s), o) in set.iter().zip(scratch.iter_mut()).zip(out.iter_mut()) {
                f.intensity_with_scratch(w, o, s)?;
            }
            times.push(start.elapsed().as_secs_f64() * 1e3);
        }
        if rep > 0 {
            for (r, t) in runs.iter_mut().zip(times) {
                r.push(t);
            }
        }
    }
    let mono_med = median_and_min(&mut runs[0]).0;
    let other = samples as f64 * mono_med;
    for (k, (label, p, budget)) in [
        (
            "nearest integer padding per wavelength (moves <= 1/(2 M))",
            &poly,
            "the budget is a ratio <= 1.1",
        ),
        (
            "the cheapest FFT size within 1% per wavelength",
            &fast,
            "Polychromatic::with_fft_size_tolerance(.., 0.01)",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let (med, min) = median_and_min(&mut runs[k + 1]);
        let own_med = median_and_min(&mut runs[k + 3]).0;
        let suffix = if k == 0 { "" } else { "_fast_sizes" };
        rows.push(Row {
            name: format!(
                "{name}{suffix} (grey pupil 256 px, 2048^2, 10% band, 5 wavelengths, {label})"
            ),
            median_ms: med,
            min_ms: min,
            repeats: reps,
            compared_with: Some(format!("{samples} x the monochromatic 2048^2 FFT image")),
            other_median_ms: Some(other),
            ratio: Some(med / other),
            note: format!(
                "one plan and scratch per wavelength made before timing, the image written into a reused \
                 2048^2 array (`Polychromatic::intensity_into`), each wavelength moved \
                 to an integer padding and imaged by that FFT kept on the 2048^2 grid ({}); {budget}; \
                 against the band's own {samples} monochromatic images (each a whole M_k^2 FFT \
                 image) {own_med:.1} ms: ratio {:.2}",
                describe(p),
                med / own_med
            ),
        });
    }
    Ok(())
}
