//! The Fourier rows: the unitary 2048^2 FFT of optics-core in f64 and f32 (against FFTW where
//! `--fftw` is given), and the PSF of a 512-px circular pupil zero-padded to 2048^2 (the
//! non-coronagraphic image of section 2.1).

use super::Plan;
use crate::report::Row;
use crate::timing::{fftw, fftw_f32, interleaved, time};
use anyhow::Result;
use ndarray::Array2;
use num_complex::Complex;
use optics_core::{FftPropagator, Grid, Wavefront};

/// `fft_2048_c64` and `fft_2048_c32`.
pub fn fft_rows(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    let (reps, threads) = (plan.repeats, plan.threads);
    if (plan.wanted)("fft_2048_c64") {
        let g = Grid::pupil_across(2048)?;
        let field = optics_core::Complex64::new(0.5, 0.25);
        let wf = Wavefront::from_field(Array2::from_elem((2048, 2048), field), g, 1e-6)?;
        let fft = FftPropagator::new(&g, 2048)?;
        let mut s = fft.make_scratch();
        let mut out = fft.output_wavefront(1e-6)?;
        let m = interleaved(
            reps,
            |r| time(r, || Ok(fft.forward_with_scratch(&wf, &mut out, &mut s)?)),
            plan.fftw
                .map(|p| move || fftw(p, 2048, threads, reps.max(5))),
        )?;
        rows.push(m.row(
            "fft_2048_c64 (full 2D FFT, normalised, phase factors)",
            &format!("FFTW_MEASURE {threads} thread(s)"),
            "ours: Wavefront in and out, sqrt(dx du) normalisation and phase factors fused; in \
             place: pass 1 streams the column transforms into the output, pass 2 transforms its \
             rows in place (64 MiB read and written per pass); FFTW: out of place, unnormalised; \
             timed alternately with ours in 3 rounds, ratio = median of the rounds' ratios",
        ));
    }
    if (plan.wanted)("fft_2048_c32") {
        let g = Grid::pupil_across(2048)?;
        let fft = FftPropagator::<f32>::in_precision(&g, 2048)?;
        let input = Array2::from_elem((2048, 2048), Complex::<f32>::new(0.5, 0.25));
        let mut out = Array2::from_elem((2048, 2048), Complex::<f32>::new(0.0, 0.0));
        let mut s = fft.make_scratch();
        let m = interleaved(
            reps,
            |r| {
                time(r, || {
                    Ok(fft.forward_array_with_scratch(&input, &mut out, &mut s)?)
                })
            },
            plan.fftw
                .map(|p| move || fftw(&fftw_f32(p), 2048, threads, reps.max(5))),
        )?;
        rows.push(m.row(
            "fft_2048_c32 (full 2D FFT, f32 arrays, normalised, phase factors)",
            &format!("FFTW_MEASURE single {threads} thread(s)"),
            "as fft_2048_c64 on c32 arrays (32 MiB each); FFTW built with -DSINGLE",
        ));
    }
    Ok(())
}

/// Median and minimum of the PSF of a 512-px grey circular pupil in 2048^2, computed in `T`.
fn time_psf<T: optics_core::FftFloat>(reps: usize) -> Result<(f64, f64)> {
    let g = Grid::pupil_across(512)?;
    let a = pupil::circular_pupil(&g, 10)?;
    let wf = Wavefront::from_field(a.mapv(|v| optics_core::Complex64::new(v, 0.0)), g, 1e-6)?;
    let fft = FftPropagator::<T>::in_precision(&g, 2048)?;
    let mut s = fft.make_scratch();
    let mut out = Array2::zeros((2048, 2048));
    time(reps, || {
        Ok(fft.intensity_with_scratch(&wf, &mut out, &mut s)?)
    })
}

/// `psf_512_in_2048` and `psf_512_in_2048_f32`, each against one single-thread FFTW 2048^2
/// transform where `--fftw` is given.
pub fn psf_rows(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    let reps = plan.repeats;
    for (name, f32, compared_with, note) in [
        (
            "psf_512_in_2048 (pad, FFT, |.|^2)",
            false,
            "one FFTW 2048^2 FFT, 1 thread",
            "only the 512 non-zero columns in the first pass; zero padding, phase, |.|^2 fused; \
             16 MiB intermediate, 32 MiB f64 image",
        ),
        (
            "psf_512_in_2048_f32 (pad, FFT in f32, |.|^2 in f64)",
            true,
            "one FFTW 2048^2 c64 FFT, 1 thread",
            "as psf_512_in_2048 with an 8 MiB c32 intermediate",
        ),
    ] {
        if !(plan.wanted)(name.split(' ').next().unwrap_or(name)) {
            continue;
        }
        let (med, min) = if f32 {
            time_psf::<f32>(reps)?
        } else {
            time_psf::<f64>(reps)?
        };
        let other = match plan.fftw {
            Some(p) => Some(fftw(p, 2048, 1, reps.max(5))?),
            None => None,
        };
        rows.push(Row {
            name: name.into(),
            median_ms: med,
            min_ms: min,
            repeats: reps,
            compared_with: other.map(|_| compared_with.into()),
            other_median_ms: other,
            ratio: other.map(|o| med / o),
            note: note.into(),
        });
    }
    Ok(())
}
