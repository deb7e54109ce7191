//! `snwfc psf` with a `[bandpass]`: `psf_cube.fits` holds one plane per wavelength (`NAXIS3`),
//! with a spectral axis `CTYPE3 = 'WAVE'` in metres whose planes are the band's midpoints, and
//! the broadband `psf.fits` is the weighted sum of the planes (uniform weights: their mean).

mod common;
use common::{card_float, read_fits_cards};
use fitsio_pure::value::Value;
use std::process::Command;

#[test]
fn a_band_writes_a_wavelength_cube_and_its_weighted_sum() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("psf.toml");
    std::fs::write(
        &cfg,
        "image_size = 64\nbeam_ratio = 4.0\nsupersampling = 2\nwavelength_m = 1e-6\n\
         [bandpass]\nfractional_width = 0.2\nsamples = 4\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .args(["psf", "--quiet", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (cube_cards, cube) = read_fits_cards(&out.join("psf_cube.fits"));
    assert_eq!(card_float(&cube_cards["NAXIS"]), 3.0);
    assert_eq!(card_float(&cube_cards["NAXIS3"]), 4.0);
    assert_eq!(cube_cards["CTYPE3"], Value::String("WAVE".into()));
    assert_eq!(cube_cards["CUNIT3"], Value::String("m".into()));
    // Midpoints of 4 sub-bands of [0.9, 1.1] um: 0.925, 0.975, ... (plane k = CRVAL3 + (k - 1)
    // CDELT3 with CRPIX3 = 1).
    assert_eq!(card_float(&cube_cards["CRPIX3"]), 1.0);
    assert!((card_float(&cube_cards["CRVAL3"]) - 0.925e-6).abs() < 1e-18);
    assert!((card_float(&cube_cards["CDELT3"]) - 0.05e-6).abs() < 1e-18);
    let (_, broadband) = read_fits_cards(&out.join("psf.fits"));
    let plane = 64 * 64;
    assert_eq!(cube.len(), 4 * plane);
    for (i, b) in broadband.iter().enumerate() {
        let mean = (0..4).map(|k| 0.25 * cube[k * plane + i]).sum::<f64>();
        assert!(
            (b - mean).abs() <= 1e-12 * b.abs().max(1e-300),
            "pixel {i}: {b} vs {mean}"
        );
    }
    // Each plane conserves the pupil power on its own (Parseval), so the planes' sums agree
    // with each other to the power the MFT's finite field misses (the Airy halo beyond
    // +-8 lambda/D: ~2% of it, more at the red end).
    let sums: Vec<f64> = (0..4)
        .map(|k| cube[k * plane..(k + 1) * plane].iter().sum())
        .collect();
    for s in &sums {
        assert!((s / sums[0] - 1.0).abs() < 0.05, "{sums:?}");
    }
}
