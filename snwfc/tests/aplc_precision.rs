//! The APLC image in f32 against f64 at the paper's size (section 3: GPI pupil 253 px,
//! designed apodizer for the 5.6 lambda/D mask, GPI Lyot stop 080m12_04, 1012 x 1012 image),
//! without aberrations. The contrast the experiments report is the mean in an annulus: f32 must
//! change it by less than 1% at the 1e-8 level (5-15 lambda/D), and (measured) also at the
//! 1e-10 level of the 19-51 lambda/D dark hole. The per-pixel changes are printed; the limits
//! they set are written in `coronagraph::aplc`'s module docs.

use coronagraph::{annulus_mean, annulus_values};
use optics_core::Precision;
use snwfc::coronagraph::CoronagraphConfig;

const WL: f64 = 1.65e-6;

#[test]
fn f32_image_changes_the_annulus_contrast_by_less_than_one_percent() {
    let a64 = CoronagraphConfig::gpi_paper().build().unwrap().aplc;
    assert_eq!(a64.precision(), Precision::F64);
    let star = a64.entrance(WL).unwrap();
    let (img64, peak64) = (a64.image(&star).unwrap(), a64.reference_peak(WL).unwrap());
    let a32 = a64.with_precision(Precision::F32).unwrap();
    assert_eq!(a32.precision(), Precision::F32);
    let (img32, peak32) = (a32.image(&star).unwrap(), a32.reference_peak(WL).unwrap());
    let ig = a32.image_grid();
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    let c = |img, peak, r0, r1| annulus_mean(img, ig, peak, r0, r1);
    let (c5_64, c5_32) = (c(&img64, peak64, 5.0, 15.0), c(&img32, peak32, 5.0, 15.0));
    let (c19_64, c19_32) = (c(&img64, peak64, 19.0, 51.0), c(&img32, peak32, 19.0, 51.0));
    let pixel = img32
        .iter()
        .zip(img64.iter())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / peak64;
    // Per pixel in the dark hole: the largest change, absolute (contrast units) and relative.
    let (v64, v32) = (
        annulus_values(&img64, ig, peak64, 19.0, 51.0),
        annulus_values(&img32, ig, peak32, 19.0, 51.0),
    );
    let hole_abs = v32
        .iter()
        .zip(&v64)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let hole_rel = v32
        .iter()
        .zip(&v64)
        .map(|(x, y)| rel(*x, *y))
        .fold(0.0, f64::max);
    let hole_min = v64.iter().cloned().fold(f64::INFINITY, f64::min);
    eprintln!(
        "dark hole 19-51 per pixel: largest change {hole_abs:e} (contrast), {hole_rel:e} \
         (relative); faintest pixel {hole_min:e}"
    );
    eprintln!(
        "f32 vs f64: peak {:e}; 5-15 lambda/D {c5_64:e} -> {c5_32:e} ({:e}); 19-51 lambda/D \
         {c19_64:e} -> {c19_32:e} ({:e}); largest pixel change {pixel:e} of the peak",
        rel(peak32, peak64),
        rel(c5_32, c5_64),
        rel(c19_32, c19_64)
    );
    assert!(
        c5_64 > 1e-9 && c5_64 < 1e-7,
        "5-15 lambda/D annulus is not at the 1e-8 level: {c5_64:e}"
    );
    assert!(rel(peak32, peak64) < 1e-5);
    assert!(
        rel(c5_32, c5_64) < 0.01,
        "5-15 lambda/D: {c5_64:e} in f64, {c5_32:e} in f32"
    );
    // Measured 1.5e-7 relative at 1e-10 too (the annulus mean averages the rounding out).
    assert!(
        rel(c19_32, c19_64) < 0.01,
        "19-51 lambda/D: {c19_64:e} in f64, {c19_32:e} in f32"
    );
    // Guard that f32 really ran: its images differ from f64's.
    assert!(pixel > 0.0);
}
