//! The contrast curve of the GPI apodized pupil Lyot coronagraph (paper section 3) at a small
//! size: GPI pupil on 96 pixels, the 5.6 lambda/D H-band mask, the apodizer designed by the
//! eigen-solve, the 080m12_04 Lyot stop, a 384^2 image (4 pixels per lambda/D). Contrast is the
//! image over the peak of the image without the focal mask; the star's PSF without any
//! coronagraph is printed beside it.
//!
//! Run: `cargo run --release --example gpi_aplc_contrast -p coronagraph`

use coronagraph::{contrast, design_apodizer, Aplc, DesignCriterion, FocalPlaneMask, LyotStop};
use optics_core::{AmplitudeMask, FftPropagator, Grid};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (p, n, wavelength) = (96, 384, 1.65e-6);
    let grid = Grid::pupil_across(p)?;
    let pupil = AmplitudeMask::new(grid, pupil::gpi::pupil(&grid, 2)?)?;
    let fpm = FocalPlaneMask::occulting_disk(5.6, 4.0)?;
    let criterion = DesignCriterion::MaxPeakThroughput { candidates: 6 };
    let design = design_apodizer(&pupil, &fpm, criterion, 3)?;
    println!(
        "apodizer: eigenvalue {:.6} ({} mask samples), peak throughput {:.3}",
        design.eigenvalue, design.mask_samples, design.peak_throughput
    );
    let stop = LyotStop::gpi_080m12_04(&grid, 2)?;
    let aplc = Aplc::new(pupil.clone(), design.apodizer, fpm, stop, n)?;
    let star = aplc.image(&aplc.entrance(wavelength)?)?;
    let peak = aplc.reference_peak(wavelength)?;
    // The same pupil without a coronagraph, normalised to its own peak.
    let fft = FftPropagator::new(&grid, n)?;
    let psf = fft.intensity(&optics_core::Wavefront::from_field(
        pupil.transmission().mapv(|t| t.into()),
        grid,
        wavelength,
    )?)?;
    let psf_peak = psf.iter().cloned().fold(0.0, f64::max);
    let image_grid = *aplc.image_grid();
    let curve = contrast::radial_profile(&star, &image_grid, peak, 1.0, 20.0);
    let raw = contrast::radial_profile(&psf, fft.output_grid_ref(), psf_peak, 1.0, 20.0);
    println!("r (lambda/D)   APLC mean contrast   PSF without coronagraph");
    for (c, r) in curve.iter().zip(&raw).filter(|(c, _)| c.r_lambda_d >= 2.5) {
        println!(
            "{:12.1}   {:18.3e}   {:23.3e}",
            c.r_lambda_d, c.mean, r.mean
        );
    }
    let mean = contrast::annulus_mean(&star, &image_grid, peak, 3.0, 20.0);
    println!("mean contrast over 3-20 lambda/D: {mean:.3e}");
    Ok(())
}
