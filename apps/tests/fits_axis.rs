//! FITS world coordinates: `CRPIX` sits on the optical axis for odd and
//! even image sizes. Physics check: the brightest pixel of an on-axis PSF (no sine wave) read
//! back from `snwfc psf`'s `contrast.fits` has world coordinate `(p - CRPIX) * CDELT + CRVAL =
//! 0` along both axes, and every pixel's world coordinate is the optics' own pixel centre,
//! `optics_core::Grid::focal(n, 1 / beam_ratio).coord(index)`.

use fitsio_pure::value::Value;
use std::process::Command;

struct Image {
    cols: usize,
    data: Vec<f64>,
    card: std::collections::HashMap<String, f64>,
}

fn psf(image_size: usize, beam_ratio: f64) -> Image {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("psf.toml");
    std::fs::write(
        &cfg,
        format!("image_size = {image_size}\nbeam_ratio = {beam_ratio}\nsupersampling = 2\n"),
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
    let bytes = std::fs::read(out.join("contrast.fits")).unwrap();
    let fits = fitsio_pure::hdu::parse_fits(&bytes).unwrap();
    let hdu = &fits.hdus[0];
    let mut card = std::collections::HashMap::new();
    for c in &hdu.cards {
        let v = match c.value {
            Some(Value::Float(v)) => v,
            Some(Value::Integer(v)) => v as f64,
            _ => continue,
        };
        card.insert(c.keyword_str().to_string(), v);
    }
    let data = fitsio_pure::image::read_image_physical(&bytes, hdu).unwrap();
    Image {
        cols: card["NAXIS1"] as usize,
        data,
        card,
    }
}

fn check(image_size: usize, beam_ratio: f64) {
    let img = psf(image_size, beam_ratio);
    assert_eq!(img.cols, image_size);
    assert_eq!(img.card["NAXIS2"] as usize, image_size);
    let (mut best, mut at) = (f64::MIN, 0);
    for (i, v) in img.data.iter().enumerate() {
        if *v > best {
            (best, at) = (*v, i);
        }
    }
    // FITS pixel p (1-based) along NAXIS1 is the column index p - 1; the data are row-major
    // with NAXIS1 varying fastest.
    let (row, col) = (at / img.cols, at % img.cols);
    let world = |axis: u8, index: usize| {
        let k = |name: &str| img.card[&format!("{name}{axis}")];
        (index as f64 + 1.0 - k("CRPIX")) * k("CDELT") + k("CRVAL")
    };
    assert_eq!(
        (world(1, col), world(2, row)),
        (0.0, 0.0),
        "n = {image_size}: peak at (row {row}, col {col}), CRPIX {}",
        img.card["CRPIX1"]
    );
    let grid = optics_core::Grid::focal(image_size, 1.0 / beam_ratio).unwrap();
    for i in 0..image_size {
        for axis in [1, 2] {
            let (w, g) = (world(axis, i), grid.coord(i));
            assert!(
                (w - g).abs() <= 1e-12 * (1.0 + g.abs()),
                "n = {image_size}, index {i}"
            );
        }
    }
}

#[test]
fn crpix_is_on_the_optical_axis_for_an_odd_image_size() {
    check(45, 3.0); // 15-px pupil
    check(63, 3.5); // 18-px pupil: odd image, even pupil
}

#[test]
fn crpix_is_on_the_optical_axis_for_an_even_image_size() {
    check(64, 4.0); // 16-px pupil
    check(60, 4.0); // 15-px pupil: even image, odd pupil
}
