//! Section 3 with a segmented pupil: the paper's SCC set-up behind the TMT
//! pupil (492 segments, its segmented Lyot stop, a 4 lambda_ref/D occulter and the apodizer
//! designed for this pupil, as `configs/tmt-aplc.toml`) with and without segment phasing
//! errors ([`crate::super_nyquist::segment_phasing`]: 10 nm rms of surface piston, 20 nm of
//! wavefront), monochromatic and over a 10% band, seed 1, and its README table (full run
//! only). The reference hole is the broadband section's (1.75 D at 45 degrees,
//! [`SccConfig::broadband`]) in every case, so the four runs differ only in the piston and
//! the band; the band is sampled as [`super::scc_broadband`] samples it (11 samples at 10%).
//! Each run corrects with both the monochromatic and the broadband calibration
//! ([`run_broadband`]; at 0% the two are the same calibration).
//!
//! Size: [`PUPIL_PIXELS`] px across the pupil at the paper's beam ratio 4 and 32 x 32 DM,
//! not the paper's 253 px: one paper-size run at 10% (11 samples, 10 nm piston) took 247 s on
//! the 2-core machine at load 8 (its broadband calibration 218 s), over the ~3 min a
//! reproduce step may take there, so the four runs would take about 9 min. At 128 px a TMT
//! segment (1.44 m of 30 m) is about 6 px across.

use super::markdown::{fixed, sci, Table};
use super::record;
use super::scc_broadband::samples;
use super::step;
use crate::coronagraph::{LyotStopKind, PupilKind};
use crate::null::BandpassConfig;
use crate::super_nyquist::broadband::{run_broadband, BroadbandSccSummary};
use crate::super_nyquist::{NoProgress, SccConfig};
use crate::{Progress, Result};
use serde::Serialize;

/// The segment pistons' rms of the table, m of surface.
pub const PISTONS_M: [f64; 2] = [0.0, 10e-9];

/// The bandwidths of the table (fractional widths).
pub const WIDTHS: [f64; 2] = [0.0, 0.1];

/// The seed run.
pub const SEED: u64 = 1;

/// Pixels across the pupil (module docs); the image is 4 times wider (beam ratio 4).
pub const PUPIL_PIXELS: usize = 128;

/// The occulter's diameter with the TMT pupil, lambda_ref/D (`configs/tmt-aplc.toml`: at 5.6
/// every one of the top 40 eigenfunctions of the TMT pupil has a negative lobe).
pub const TMT_MASK_LAMBDA_D: f64 = 4.0;

/// One run of the table.
#[derive(Debug, Clone, Serialize)]
pub struct SegmentedRun {
    /// Segment piston rms, m of surface.
    pub piston_rms_m: f64,
    /// Fractional bandwidth.
    pub width: f64,
    /// The run.
    pub summary: BroadbandSccSummary,
}

/// The section's runs, pistons outer, widths inner.
#[derive(Debug, Clone, Serialize)]
pub struct SccSegmented {
    /// The runs.
    pub runs: Vec<SegmentedRun>,
}

/// The number of runs of [`run`].
pub fn step_count() -> usize {
    PISTONS_M.len() * WIDTHS.len()
}

/// The configuration with `piston_m` of segment piston rms at `width`.
pub fn config(piston_m: f64, width: f64) -> SccConfig {
    let mut c = SccConfig::broadband();
    c.cache.enabled = false;
    c.pupil_pixels = PUPIL_PIXELS;
    c.image_size = 4 * PUPIL_PIXELS;
    c.coronagraph.pupil = PupilKind::Tmt;
    c.coronagraph.lyot_stop.kind = LyotStopKind::Segmented;
    c.coronagraph.focal_mask.diameter_lambda_d = TMT_MASK_LAMBDA_D;
    c.aberrations.seed = SEED;
    c.aberrations.segment_piston_rms_m = piston_m;
    c.bandpass = (width > 0.0).then(|| BandpassConfig::uniform(width, samples(width)));
    c
}

/// Runs the four cases.
pub fn run(progress: &dyn Progress) -> Result<SccSegmented> {
    let mut runs = Vec::new();
    for &p in &PISTONS_M {
        for &w in &WIDTHS {
            let what = format!(
                "SCC, TMT pupil, {} nm rms segment piston, {}% band",
                optics_core::units::m_to_nm(p),
                100.0 * w
            );
            let summary = step(progress, &what, || {
                run_broadband(&config(p, w), &NoProgress)
            })?;
            runs.push(SegmentedRun {
                piston_rms_m: p,
                width: w,
                summary,
            });
        }
    }
    Ok(SccSegmented { runs })
}

/// The last entry (the final iteration's contrast), NaN if none.
fn last(v: &[f64]) -> f64 {
    v.last().copied().unwrap_or(f64::NAN)
}

/// The README table `scc-segmented`.
pub fn table(s: &SccSegmented) -> Table {
    table_from_record(&record::of(s))
}

/// [`table`] from a saved reproduction.
pub fn table_from_record(s: &record::SccSegmented) -> Table {
    let mut t = Table::new(
        "scc-segmented",
        "segment piston (surface rms) | band | samples | raw | corrected, monochromatic calibration | corrected, broadband calibration | gain, broadband calibration",
        3,
    );
    for r in &s.runs {
        let b = last(&r.summary.corrected_broadband_calibration);
        t.push(vec![
            format!(
                "{} nm",
                fixed(optics_core::units::m_to_nm(r.piston_rms_m), 0)
            ),
            format!("{}%", fixed(100.0 * r.width, 0)),
            r.summary.wavelengths_m.len().to_string(),
            sci(r.summary.raw_contrast, 2),
            sci(last(&r.summary.corrected_monochromatic_calibration), 2),
            sci(b, 2),
            fixed(r.summary.raw_contrast / b, 1),
        ]);
    }
    t
}

/// The figure's curves: `(label, points (band in %, contrast))`, raw and corrected with the
/// broadband calibration for each piston.
pub fn curves(s: &SccSegmented) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut out = Vec::new();
    for &p in &PISTONS_M {
        let runs: Vec<&SegmentedRun> = s.runs.iter().filter(|r| r.piston_rms_m == p).collect();
        let name = format!("{} nm piston", optics_core::units::m_to_nm(p));
        let pts = |f: &dyn Fn(&SegmentedRun) -> f64| -> Vec<(f64, f64)> {
            runs.iter().map(|r| (100.0 * r.width, f(r))).collect()
        };
        out.push((format!("{name}, raw"), pts(&|r| r.summary.raw_contrast)));
        out.push((
            format!("{name}, corrected"),
            pts(&|r| last(&r.summary.corrected_broadband_calibration)),
        ));
    }
    out
}
