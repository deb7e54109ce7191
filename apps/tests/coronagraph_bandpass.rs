//! `snwfc coronagraph` with a `[bandpass]`: the two wavelength cubes (`CTYPE3 = 'WAVE'`), the
//! broadband images as their weighted sums, each wavelength's means in the summary (the centre
//! one equal to the monochromatic run's), and a bad band rejected in one line (exit 2).

mod common;
use common::{assert_edits_rejected, assert_files, card_float, read_fits_cards, run_ok, summary};
use fitsio_pure::value::Value;

const SMALL: &str = include_str!("common/coronagraph-small.toml");

/// Physics checks: the broadband image is the mean of the cube's planes (uniform weights, each
/// plane over the broadband peak); the centre wavelength's 5-15 lambda/D mean (over its own
/// peak) is the monochromatic run's to 1e-9 (at `lambda_ref` the band's operator is the
/// monochromatic one); and the APLC's band leaks more than its monochromatic design point.
#[test]
fn a_band_writes_cubes_their_weighted_sums_and_per_wavelength_means() {
    for kind in ["", "kind = \"vortex\"\n"] {
        let config = SMALL.replace("\n[coronagraph]\n", &format!("{kind}\n[coronagraph]\n"));
        let (_d0, mono) = run_ok("coronagraph", &config);
        let band = format!("{config}\n[bandpass]\nfractional_width = 0.1\nsamples = 3\n");
        let (_d1, out) = run_ok("coronagraph", &band);
        assert_files(&out, "image_cube.fits image_aberrated_cube.fits image.fits");
        for (cube_file, image_file) in [
            ("image_cube.fits", "image.fits"),
            ("image_aberrated_cube.fits", "image_aberrated.fits"),
        ] {
            let (cards, cube) = read_fits_cards(&out.join(cube_file));
            assert_eq!(card_float(&cards["NAXIS3"]), 3.0);
            assert_eq!(cards["CTYPE3"], Value::String("WAVE".into()));
            let (_, image) = read_fits_cards(&out.join(image_file));
            let plane = 256 * 256;
            assert_eq!(cube.len(), 3 * plane);
            for (i, b) in image.iter().enumerate() {
                let mean = (0..3).map(|k| cube[k * plane + i]).sum::<f64>() / 3.0;
                assert!(
                    (b - mean).abs() <= 1e-12 * b.abs().max(1e-300),
                    "{b} {mean}"
                );
            }
        }
        let (s, m) = (summary(&out), summary(&mono));
        let per = s["bandpass"]["per_wavelength"].as_array().unwrap();
        assert_eq!(per.len(), 3);
        let centre = per[1]["mean_contrast_5_15"].as_f64().unwrap();
        let mono_5_15 = m["mean_contrast_5_15"].as_f64().unwrap();
        assert!(
            (centre / mono_5_15 - 1.0).abs() < 1e-9,
            "{centre} vs {mono_5_15}"
        );
        let broad = s["mean_contrast_5_15"].as_f64().unwrap();
        eprintln!("{kind}: 5-15 mono {mono_5_15:e}, 10 % band {broad:e}");
        if kind.is_empty() {
            // The APLC is designed at lambda_ref: the band leaks more (coronagraph/tests/
            // broadband.rs: the excess grows as the bandwidth squared).
            assert!(broad > mono_5_15, "{broad} vs {mono_5_15}");
        }
    }
}

#[test]
fn a_bad_band_gives_one_line_exit_2() {
    assert_edits_rejected(
        "coronagraph",
        SMALL,
        &[
            (
                "[contrast]",
                "[bandpass]\nfractional_width = 3.0\n[contrast]",
                "bandpass.fractional_width",
            ),
            (
                "[contrast]",
                "[bandpass]\nsamples = 0\n[contrast]",
                "bandpass.samples",
            ),
        ],
    );
}
