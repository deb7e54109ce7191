//! `snwfc psf`: the image of the grey circular pupil with any set of sine waves (eq. 5).
//! Writes `summary.json` (`peak`, `total_power`, `lambda_d_per_pixel`), `psf.fits`
//! (intensity, unitary normalisation), `contrast.fits` (normalised to the peak), their `.npy`
//! twins, and `psf.png` (log contrast); with a `[bandpass]` of more than one wavelength the
//! images are broadband (the weighted sum) and `psf_cube.fits` holds each wavelength's image
//! (`NAXIS3` = wavelengths, `CTYPE3 = 'WAVE'` with `CRVAL3` / `CDELT3` for a uniform band).

use crate::experiment::{Experiment, Report, RunContext};
use crate::output::{Artefact, FocalView, Header, HeaderCard, Quantity, Scale};
use anyhow::Result;
use optics_core::Grid;
use snwfc::psf::PsfConfig;
use snwfc::Progress;

/// The PSF experiment.
pub struct Psf;

impl Experiment for Psf {
    type Config = PsfConfig;
    const NAME: &'static str = "psf";
    const BOUNDS: &'static [&'static [snwfc::bounds::Bound]] =
        &[snwfc::psf::BOUNDS, snwfc::null::BANDPASS_BOUNDS];
    const REDUCE: &'static str = "image_size, beam_ratio";

    fn run(config: PsfConfig, _: RunContext, _: &dyn Progress) -> Result<Report> {
        let out = snwfc::psf::run_with_cube(&config)?;
        let (img, summary) = (out.image, out.summary);
        let q = config.beam_ratio;
        let grid = Grid::focal(config.image_size, 1.0 / q)?;
        let header = Header::focal(&grid, config.wavelength_m.get(), None).with([HeaderCard::int(
            "PUPILPX",
            summary.pupil_pixels as i64,
            "pupil pixels across",
        )]);
        let contrast = img.mapv(|v| v / summary.peak);
        let view = FocalView {
            beam_ratio: q,
            half_width: config.view_half_width_lambda_d,
            scale: Scale::Log { lo: 1e-8, hi: 1.0 },
            markers: Vec::new(),
        };
        let png = view.image(
            "psf.png",
            &contrast,
            format!("PSF, {} sine wave(s)", config.sine_waves.len()),
        )?;
        let artefacts = vec![
            Artefact::fits(
                "psf",
                img,
                header.clone().quantity(Quantity::Dimensionless(
                    "intensity, unitary FFT: sum = pupil power",
                )),
            ),
            Artefact::fits(
                "contrast",
                contrast,
                header
                    .clone()
                    .quantity(Quantity::Dimensionless("contrast: intensity / peak")),
            ),
            png,
            Artefact::json("summary.json", &summary)?,
        ];
        let mut artefacts = artefacts;
        if let Some(cube) = out.cube {
            artefacts.push(Artefact::wavelength_cube(
                "psf_cube",
                &cube.images,
                &cube.bandpass,
                header.clone(),
                Quantity::Dimensionless("intensity per wavelength, unweighted: sum = pupil power"),
            ));
        }
        Ok(Report {
            artefacts,
            summary: format!(
                "psf: peak {:.6e}, total power {:.6e}, {} lambda/D per pixel",
                summary.peak, summary.total_power, summary.lambda_d_per_pixel,
            ),
            ..Report::default()
        })
    }
}
