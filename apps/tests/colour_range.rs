//! `--vmin` / `--vmax`: the colour range of the image PNGs, in the units of
//! the plotted quantity. A known value, the PSF's peak (contrast exactly 1: the image over its
//! own peak), must show the colour the map has at that stretch; bad ranges are bad input.

mod common;
use common::{assert_one_line_error, write_config};
use std::path::Path;

/// A small clear-pupil PSF (log-scale image).
const PSF: &str = "image_size = 64\nbeam_ratio = 4.0\nsupersampling = 2\n";

/// Runs `snwfc psf` on [`PSF`] into `<dir>/out` with `args`.
fn psf(dir: &Path, args: &[&str]) -> std::process::Output {
    let cfg = write_config(dir, PSF);
    common::snwfc("psf", &cfg, &dir.join("out"))
        .args(args)
        .output()
        .unwrap()
}

/// The magma colour at `t` in [0, 1] (matplotlib's map, as the `colorous` crate evaluates it).
fn magma(t: f64) -> [u8; 3] {
    let c = colorous::MAGMA.eval_continuous(t);
    [c.r, c.g, c.b]
}

/// The pixels of the image panel of `png` (left of its colour bar, which holds every colour of
/// the map).
fn image_panel(png: &Path) -> Vec<[u8; 3]> {
    let img = image::open(png).unwrap().to_rgb8();
    // The layout of `plot::image_rgb`: the colour bar is the rightmost 150 px.
    let panel = img.width() - 150;
    img.enumerate_pixels()
        .filter(|(x, _, _)| *x < panel)
        .map(|(_, _, p)| p.0)
        .collect()
}

#[test]
fn a_set_range_stretches_the_psf_png() {
    // Default stretch, log 1e-8..1: the peak (contrast 1) is the top of the map.
    let plain = tempfile::tempdir().unwrap();
    let o = psf(plain.path(), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let default = image_panel(&plain.path().join("out/psf.png"));
    assert!(default.contains(&magma(1.0)));
    // log10 1e-4 = -4 and log10 1e4 = 4: contrast 1 sits at t = (0 + 4) / 8 = 0.5, and no
    // pixel is brighter than the peak.
    let dir = tempfile::tempdir().unwrap();
    let o = psf(dir.path(), &["--vmin", "1e-4", "--vmax", "1e4"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stretched = image_panel(&dir.path().join("out/psf.png"));
    assert!(stretched.contains(&magma(0.5)), "no pixel at magma(0.5)");
    for t in [0.6, 0.75, 0.9, 1.0] {
        assert!(!stretched.contains(&magma(t)), "a pixel at magma({t})");
    }
    // The data files are the same bytes: only the PNG changes.
    for name in ["psf.fits", "contrast.fits", "contrast.npy"] {
        let a = std::fs::read(plain.path().join("out").join(name)).unwrap();
        let b = std::fs::read(dir.path().join("out").join(name)).unwrap();
        assert_eq!(a, b, "{name}");
    }
}

#[test]
fn bad_ranges_are_bad_input_with_one_line() {
    for (args, needle) in [
        (
            &["--vmin", "1e-3", "--vmax", "1e-5"][..],
            "--vmax = 0.00001 out of range: must be > --vmin",
        ),
        (
            &["--vmin", "0", "--vmax", "1"],
            "--vmin = 0 out of range: must be > 0",
        ),
        (
            &["--vmin", "-1", "--vmax", "1"],
            "--vmin = -1 out of range: must be > 0",
        ),
        (&["--vmin", "nan", "--vmax", "1"], "--vmin"),
        (&["--vmin", "1e-6", "--vmax", "inf"], "--vmax"),
        (&["--vmin", "1e-6"], "--vmin = 0.000001 needs --vmax"),
        (&["--vmax", "1"], "--vmax = 1 needs --vmin"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let o = psf(dir.path(), args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_one_line_error(&err, needle);
        assert!(
            !dir.path().join("out").exists(),
            "{args:?} wrote its folder"
        );
    }
    // Non-finite values are refused by name, with the allowed range.
    let dir = tempfile::tempdir().unwrap();
    let err = String::from_utf8_lossy(&psf(dir.path(), &["--vmin", "nan", "--vmax", "1"]).stderr)
        .into_owned();
    assert!(err.contains("must be a finite number"), "{err}");
}

#[test]
fn linear_images_take_negative_ends() {
    // `slopes` plots signed slopes on a linear scale: a negative --vmin is a valid range.
    let dir = tempfile::tempdir().unwrap();
    let cfg = write_config(
        dir.path(),
        "subapertures_across = 8\n[[waves]]\namplitude_rad = 0.1\nangle_deg = 0.0\ncpa = 2.5\n",
    );
    let o = common::snwfc("slopes", &cfg, &dir.path().join("out"))
        .args(["--vmin", "-0.5", "--vmax", "0.5"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.path().join("out/x_slopes.png").is_file());
}
