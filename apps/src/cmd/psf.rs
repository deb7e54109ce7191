//! `snwfc psf`: the image of the grey circular pupil with any set of sine waves. Writes
//! `summary.json` (`peak`, `total_power`, `lambda_d_per_pixel`), `psf.fits` (intensity, unitary
//! normalisation, and `contrast.fits` normalised to the peak) and `psf.png` (log contrast).

use crate::output::{self, HeaderCard, ImagePlot, Scale};
use crate::RunArgs;
use anyhow::Result;
use snwfc::psf::PsfConfig;

/// Runs the subcommand.
pub fn run(args: &RunArgs) -> Result<()> {
    let config: PsfConfig = crate::config::load(args)?;
    config.validate()?;
    crate::memory::check(
        args.max_memory,
        config.peak_memory_bytes(),
        "image_size, beam_ratio",
    )?;
    let (img, summary) = snwfc::psf::run(&config)?;
    super::create_out_dir(&args.out)?;
    let q = config.beam_ratio;
    let mut cards = output::focal_plane_cards(config.image_size, q, config.wavelength_m)?;
    cards.push(HeaderCard::int(
        "PUPILPX",
        summary.pupil_pixels as i64,
        "pupil pixels across",
    ));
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
    let (view, half) = output::crop_focal(&contrast, q, config.view_half_width_lambda_d);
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
