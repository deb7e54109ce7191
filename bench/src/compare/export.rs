//! `snwfc-bench --export DIR`: the inputs and our reference outputs of every compared row,
//! one folder per row key, for the scripts of `bench/compare/` (the SCC rows share `scc/`,
//! written by [`super::export_scc`]). Images are FITS of 64-bit floats without extra header
//! cards (the scripts read the data only), complex fields `_re`/`_im` pairs; every file is
//! written atomically ([`scc::cache::write_atomic`]).

use crate::report::{write_bytes, write_json};
use anyhow::{Context, Result};
use fitsio_pure::image::{build_image_hdu, ImageData};
use ndarray::Array2;
use num_complex::Complex64;
use optics_core::{FftPropagator, Grid, Wavefront};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Writes `image` (`[row, col]`, row 0 first) as a FITS primary HDU of 64-bit floats.
pub(super) fn write_fits(path: &Path, image: &Array2<f64>) -> Result<()> {
    let data = ImageData::F64(image.iter().copied().collect());
    let bytes = build_image_hdu(-64, &[image.ncols(), image.nrows()], &data)
        .map_err(|e| anyhow::anyhow!("FITS image {}: {e:?}", path.display()))?;
    write_bytes(path, &bytes)
}

/// Writes a complex field as the two images `<name>_re.fits` and `<name>_im.fits`.
pub(super) fn write_complex(dir: &Path, name: &str, field: &Array2<Complex64>) -> Result<()> {
    write_fits(&dir.join(format!("{name}_re.fits")), &field.mapv(|z| z.re))?;
    write_fits(&dir.join(format!("{name}_im.fits")), &field.mapv(|z| z.im))
}

/// The rows the Python scripts compare, by key (the first word of our row's name).
pub const COMPARED_ROWS: &[&str] = &[
    "fft_2048_c64",
    "psf_512_in_2048",
    "shwfs_slopes_closed_form",
    "shwfs_slopes_numeric",
    "aplc_gpi_253_in_1012",
    "scc_calibration_mode",
    "scc_correction_step",
    "scc_frame",
    "scc_run_cold",
    "scc_run_cached",
    "null_table1_airy",
    "elt_pupil_1024_ss8",
];

/// The rows the SCC export serves (one folder, `scc/`).
const SCC_ROWS: &[&str] = &[
    "scc_calibration_mode",
    "scc_correction_step",
    "scc_frame",
    "scc_run_cold",
    "scc_run_cached",
];

/// The deterministic, non-trivial field of the FFT row's agreement check (the timed field is a
/// constant; an FFT's time does not depend on the values). The same integer formula is in
/// `bench/compare/rows/fft.py`.
pub fn fft_check_field(n: usize) -> Array2<Complex64> {
    Array2::from_shape_fn((n, n), |(r, c)| {
        let k = (r * r * 7 + c * 13 + r * c * 3) % 1009;
        let theta = 2.0 * std::f64::consts::PI * k as f64 / 1009.0;
        let amp = 1.0 + 0.5 * (0.01 * (r + 2 * c) as f64).sin();
        Complex64::from_polar(amp, theta)
    })
}

/// A grid as JSON: its size, pixel scale and origin.
pub(super) fn grid_json(g: &Grid) -> serde_json::Value {
    json!({"n": g.n(), "pixel_scale": g.pixel_scale(), "origin": g.origin()})
}

fn sub(dir: &Path, key: &str) -> Result<PathBuf> {
    let d = dir.join(key);
    std::fs::create_dir_all(&d).with_context(|| format!("cannot create {}", d.display()))?;
    Ok(d)
}

/// Writes the inputs and reference outputs of every compared row `wanted` selects into `dir`
/// (one folder per row key). Returns the keys written.
pub fn export(dir: &Path, wanted: &dyn Fn(&str) -> bool) -> Result<Vec<&'static str>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut done = Vec::new();
    for &key in COMPARED_ROWS {
        if !wanted(key) {
            continue;
        }
        let write: fn(&Path) -> Result<()> = match key {
            "fft_2048_c64" => export_fft,
            "psf_512_in_2048" => export_psf,
            "shwfs_slopes_closed_form" => export_shwfs_closed,
            "shwfs_slopes_numeric" => export_shwfs_numeric,
            "aplc_gpi_253_in_1012" => export_aplc,
            "null_table1_airy" => export_null,
            "elt_pupil_1024_ss8" => export_elt,
            _ => continue,
        };
        write(&sub(dir, key)?)?;
        done.push(key);
    }
    if SCC_ROWS.iter().any(|k| wanted(k)) {
        super::export_scc::export_scc(&sub(dir, "scc")?)?;
        done.extend(SCC_ROWS.iter().filter(|k| wanted(k)));
    }
    Ok(done)
}

fn export_fft(d: &Path) -> Result<()> {
    let n = 2048;
    let g = Grid::pupil_across(n)?;
    let wf = Wavefront::from_field(fft_check_field(n), g, 1e-6)?;
    let fft = FftPropagator::new(&g, n)?;
    let mut out = fft.output_wavefront(1e-6)?;
    let mut s = fft.make_scratch();
    fft.forward_with_scratch(&wf, &mut out, &mut s)?;
    let f = out.field();
    let power: f64 = f.iter().map(|z| z.norm_sqr()).sum();
    let max_abs = f.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let samples: Vec<[f64; 4]> = (0..64)
        .map(|i| {
            let (r, c) = ((i * 331 + 7) % n, (i * 977 + 1024) % n);
            [r as f64, c as f64, f[[r, c]].re, f[[r, c]].im]
        })
        .collect();
    write_json(
        &d.join("ref.json"),
        &json!({
            "n": n, "grid": grid_json(&g), "focal": grid_json(fft.output_grid_ref()),
            "power": power, "max_abs": max_abs, "samples": samples,
        }),
    )
}

fn export_psf(d: &Path) -> Result<()> {
    let g = Grid::pupil_across(512)?;
    let a = pupil::circular_pupil(&g, 10)?;
    let wf = Wavefront::from_field(a.mapv(|v| Complex64::new(v, 0.0)), g, 1e-6)?;
    let fft = FftPropagator::new(&g, 2048)?;
    let img = fft.intensity(&wf)?;
    write_fits(&d.join("pupil.fits"), &a)?;
    write_fits(&d.join("image.fits"), &img)?;
    write_json(
        &d.join("ref.json"),
        &json!({
            "pupil_pixels": 512, "image_size": 2048, "beam_ratio": fft.beam_ratio(),
            "supersampling": 10,
            "peak": img.iter().fold(0.0, |m: f64, v| m.max(*v)),
            "total": img.sum(), "pupil_power": a.mapv(|v| v * v).sum(),
        }),
    )
}

fn waves_json(set: &dm::SineWaveSet) -> serde_json::Value {
    let shift = set.origin().offset() - dm::Origin::Corner.offset();
    let waves: Vec<_> = set
        .waves()
        .iter()
        .map(|w| json!({"amplitude": w.amplitude(), "angle_rad": w.angle(), "cpa": w.cpa(), "phase": w.phase()}))
        .collect();
    json!({"waves": waves, "shift": shift})
}

fn export_shwfs_closed(d: &Path) -> Result<()> {
    let (sensor, set) = crate::rows::shwfs::sensor_and_waves()?;
    let slopes = sensor.closed_form_slopes(&set);
    let centres: Vec<[f64; 2]> = (0..sensor.n_used())
        .map(|i| {
            let (x, y) = sensor.centre(i);
            [x, y]
        })
        .collect();
    write_json(
        &d.join("ref.json"),
        &json!({
            "n_across": sensor.n_across(), "subaperture_side": sensor.subaperture_side(),
            "set": waves_json(&set), "centres": centres, "sx": slopes.x, "sy": slopes.y,
        }),
    )
}

fn export_shwfs_numeric(d: &Path) -> Result<()> {
    use wfs::{EdgeLattice, EdgeRule};
    let (sensor, set) = crate::rows::shwfs::sensor_and_waves()?;
    let lattice = EdgeLattice::new(16, EdgeRule::Simpson)?;
    let phase = sensor.sample_sine_set(&lattice, &set);
    let slopes = sensor.numeric_slopes(&lattice, &phase)?;
    let used: Vec<[usize; 2]> = (0..sensor.n_used())
        .map(|i| {
            let (r, c) = sensor.index(i);
            [r, c]
        })
        .collect();
    write_fits(&d.join("phase.fits"), &phase)?;
    write_json(
        &d.join("ref.json"),
        &json!({
            "n_across": sensor.n_across(), "intervals": lattice.intervals(), "rule": "simpson",
            "used": used, "sx": slopes.x, "sy": slopes.y,
        }),
    )
}

fn export_aplc(d: &Path) -> Result<()> {
    // The bench row's coronagraph, the paper's (`CoronagraphConfig::gpi_paper`): 253-px GPI
    // pupil, 5.6 lambda/D mask at 6 samples per lambda/D, designed apodizer, GPI Lyot stop,
    // 1012^2 image at 1.65 um.
    let config = snwfc::coronagraph::CoronagraphConfig::gpi_paper();
    let setup = config.build()?;
    let g = setup.grid;
    let pupil_map = setup.pupil.clone();
    let design = setup
        .design
        .as_ref()
        .context("the paper's apodizer is designed")?;
    let apod = design.apodizer.transmission().clone();
    let fpm = config.coronagraph.focal_mask.build()?;
    let blocked = fpm.blocked().clone();
    let fpm_grid = *fpm.grid();
    let stop_map = config
        .coronagraph
        .lyot_stop
        .build(&g, setup.aperture.as_ref(), config.supersampling.get())?
        .transmission()
        .clone();
    let aplc = setup.aplc;
    let img = aplc.image(&aplc.entrance(1.65e-6)?)?;
    let peak = aplc.reference_peak(1.65e-6)?;
    write_fits(&d.join("pupil.fits"), &pupil_map)?;
    write_fits(&d.join("apodizer.fits"), &apod)?;
    write_fits(&d.join("blocked.fits"), &blocked)?;
    write_fits(&d.join("lyot_stop.fits"), &stop_map)?;
    write_fits(&d.join("image.fits"), &img)?;
    // Mean contrast in the 3-20 lambda/D annulus.
    let n = img.nrows();
    let (h, q) = ((n / 2) as f64, 4.0);
    let (mut sum, mut count) = (0.0, 0usize);
    for ((r, c), v) in img.indexed_iter() {
        let rad = ((r as f64 - h).hypot(c as f64 - h)) / q;
        if (3.0..=20.0).contains(&rad) {
            sum += v / peak;
            count += 1;
        }
    }
    write_json(
        &d.join("ref.json"),
        &json!({
            "grid": grid_json(&g), "fpm_grid": grid_json(&fpm_grid), "image_size": n,
            "beam_ratio": q, "reference_peak": peak, "peak": img.iter().fold(0.0, |m: f64, v| m.max(*v)),
            "total": img.sum(), "annulus_lambda_d": [3.0, 20.0],
            "annulus_mean_contrast": sum / count as f64,
        }),
    )
}

fn export_elt(d: &Path) -> Result<()> {
    // The bench row's pupil: the ELT on 1024 px, supersampling 8, one pupil (D = the
    // circumscribed diameter of the kept segments, `pupil::elt::diameter_m`) across.
    use crate::rows::segmented::{ELT_PIXELS, ELT_SUPERSAMPLING};
    let grid = Grid::pupil_across(ELT_PIXELS)?;
    let ap = pupil::elt::aperture();
    let sampled = pupil::SegmentedPupil::sample(&grid, &ap, ELT_SUPERSAMPLING)?;
    write_fits(&d.join("pupil.fits"), sampled.transmission())?;
    write_json(
        &d.join("ref.json"),
        &json!({
            "grid": grid_json(&grid), "supersampling": ELT_SUPERSAMPLING,
            "diameter_m": pupil::elt::diameter_m(),
            "analytic_area_d2": pupil::SegmentedAperture::analytic_area(&ap),
        }),
    )
}

fn export_null(d: &Path) -> Result<()> {
    use snwfc::null::{run as null_run, NullConfig, NullSetup};
    let config = NullConfig::airy_ring();
    let setup = NullSetup::new(&config)?;
    let result = null_run(&config)?;
    let s = &result.summary;
    let wave = |w: &dm::SineWave| json!({"amplitude": w.amplitude(), "angle_rad": w.angle(), "cpa": w.cpa(), "phase": w.phase()});
    let anti = setup
        .anti
        .with_amplitude(s.anti_speckle.amplitude_rad)?
        .with_phase(s.anti_speckle.phase_rad)?;
    write_fits(&d.join("pupil.fits"), &setup.amplitude)?;
    write_fits(&d.join("after.fits"), &result.after)?;
    write_json(
        &d.join("ref.json"),
        &json!({
            "grid": grid_json(&setup.grid), "image_size": s.image_size,
            "origin_offset": config.origin.origin().offset(),
            "waves": [wave(&setup.spot), wave(&setup.speckle), wave(&anti)],
            "evaluations": s.evaluations,
            "point_of_interest_lambda_d": s.point_of_interest_lambda_d,
            "nearest_pixel_lambda_d": s.nearest_pixel_lambda_d,
            "beam_ratio": s.beam_ratio,
            "final_pixel_contrast": s.final_contrast.pixel,
        }),
    )
}
