//! `snwfc psf`: the image of the grey circular pupil with any set of sine waves. Writes
//! `summary.json` (`peak`, `total_power`, `lambda_d_per_pixel`), `psf.fits` (intensity, unitary
//! normalisation, and `contrast.fits` normalised to the peak) and `psf.png` (log contrast).

use crate::output::{self, HeaderCard, ImagePlot, Scale};
use crate::RunArgs;
use anyhow::Result;
use snwfc::psf::PsfConfig;

/// Runs the subcommand.
pub fn run(args: &RunArgs) -> Result<()> {
    let config: PsfConfig = crate::config::load(&args.config)?;
    config.validate()?;
    let (img, summary) = snwfc::psf::run(&config)?;
    super::create_out_dir(&args.out)?;
    let n = config.image_size as f64;
    let q = config.beam_ratio;
    let mut cards = vec![
        HeaderCard::float("BEAMRAT", q, "pixels per lambda/D"),
        HeaderCard::float("WAVELEN", config.wavelength_m, "wavelength (m)"),
        HeaderCard::float("CDELT1", 1.0 / q, "lambda/D per pixel along x"),
        HeaderCard::float("CDELT2", 1.0 / q, "lambda/D per pixel along y"),
        HeaderCard::float("CRPIX1", n / 2.0 + 1.0, "optical axis pixel (1-based)"),
        HeaderCard::float("CRPIX2", n / 2.0 + 1.0, "optical axis pixel (1-based)"),
        HeaderCard::text("CUNIT1", "lambda/D", ""),
        HeaderCard::text("CUNIT2", "lambda/D", ""),
        HeaderCard::int(
            "PUPILPX",
            summary.pupil_pixels as i64,
            "pupil pixels across",
        ),
    ];
    let mut intensity_cards = cards.clone();
    intensity_cards.push(HeaderCard::text(
        "BUNIT",
        "intensity",
        "unitary FFT: sum = pupil power",
    ));
    output::write_fits(&args.out.join("psf.fits"), &img, &intensity_cards)?;
    let contrast = img.mapv(|v| v / summary.peak);
    cards.push(HeaderCard::text("BUNIT", "contrast", "intensity / peak"));
    output::write_fits(&args.out.join("contrast.fits"), &contrast, &cards)?;
    let (view, half) = super::null::crop(&contrast, q, config.view_half_width_lambda_d);
    output::write_image_png(
        &args.out.join("psf.png"),
        &view,
        &ImagePlot {
            title: &format!("PSF, {} sine wave(s)", config.sine_waves.len()),
            bar_label: "contrast",
            axis_label: "lambda/D",
            extent: (-half, half),
            scale: Scale::Log { lo: 1e-8, hi: 1.0 },
        },
    )?;
    output::write_json(&args.out.join("summary.json"), &summary)?;
    if !args.quiet {
        println!(
            "psf: peak {:.6e}, total power {:.6e}, {} lambda/D per pixel; outputs in {}",
            summary.peak,
            summary.total_power,
            summary.lambda_d_per_pixel,
            args.out.display()
        );
    }
    Ok(())
}
