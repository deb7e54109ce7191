//! The broadband row: a polychromatic PSF (paper's conclusion; [`optics_core::Polychromatic`])
//! against as many monochromatic FFT images, for the budget "an N-wavelength image costs at most
//! 1.1 x N monochromatic images".

use super::Plan;
use crate::report::Row;
use crate::timing::time;
use anyhow::Result;
use ndarray::Array2;
use optics_core::{Bandpass, Complex64, FftPropagator, Grid, Polychromatic, Wavefront};

/// `psf_broadband_5`: the grey circular pupil of `configs/psf-clear.toml` (256 px, 2048^2
/// image) in a 10% band of 5 wavelengths, plans made once, against 5 x the monochromatic
/// 2048^2 FFT image of the same pupil (ratio = broadband / (5 x monochromatic)).
pub fn broadband_rows(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    let name = "psf_broadband_5";
    if !(plan.wanted)(name) {
        return Ok(());
    }
    let reps = plan.repeats.clamp(1, 3);
    let g = Grid::pupil_across(256)?;
    let a = pupil::circular_pupil(&g, 10)?;
    let field = a.mapv(|v| Complex64::new(v, 0.0));
    let fft = FftPropagator::new(&g, 2048)?;
    let band = Bandpass::uniform(655e-9, 0.1, 5)?;
    let samples = band.len();
    let poly = Polychromatic::new(&g, fft.output_grid_ref(), band)?;
    let (mono_med, _) = {
        let wf = Wavefront::from_field(field.clone(), g, 655e-9)?;
        let mut s = fft.make_scratch();
        let mut out = Array2::zeros((2048, 2048));
        time(reps, || {
            Ok(fft.intensity_with_scratch(&wf, &mut out, &mut s)?)
        })?
    };
    let (med, min) = time(reps, || {
        poly.intensity(|l| Wavefront::from_field(field.clone(), g, l))?;
        Ok(())
    })?;
    let other = samples as f64 * mono_med;
    rows.push(Row {
        name: format!("{name} (grey pupil 256 px, 2048^2, 10% band, 5 wavelengths)"),
        median_ms: med,
        min_ms: min,
        repeats: reps,
        compared_with: Some(format!("{samples} x the monochromatic 2048^2 FFT image")),
        other_median_ms: Some(other),
        ratio: Some(med / other),
        note: "one plan per wavelength made before timing: the zero-padded FFT at the centre, \
               the MFT (two 2048 x 256 matrix products) at the other four; the budget is a \
               ratio <= 1.1"
            .into(),
    });
    Ok(())
}
