//! Section 3 in broadband light ([`crate::super_nyquist::broadband`]): the
//! paper's set-up with the broadband hole (`configs/scc-broadband.toml`: 1.75 D at 45
//! degrees, clear of the central MTF peak over a 20% band) at the bandwidths, seed 1,
//! and its README table (full run only). [`run`] alone regenerates it.
//!
//! The band's samples follow the fringes: the SCC fringe at `u` lambda/D dephases across a
//! sample's sub-band by `2 pi xi0 u dlambda / lambda`, so the samples are `max(5, 100 w + 1)`
//! (odd; at most 1% of the band's centre apart), not 5 everywhere: with 5 samples over 20%
//! the small case's fringe visibility came out non-monotonic in the width (0.23 at 10%, 0.59
//! at 20%: the per-sample phasors alias), a sampling artefact.
//!
//! The regularisation follows the band ([`regularisation`]): Tikhonov `alpha = 1e-3` of the
//! largest eigenvalue of `R^T R` (the paper set-up's) up to 10%, `0.1` at 20%. At 20% the
//! fringe blur (visibility 0.096) spreads the broadband interaction matrix's spectrum (396 of
//! the 944 eigenvalues below `1e-3 lambda_max`, 668 below `1e-2`), and with `1e-3` the least
//! squares puts a 300 nm rms command (1.1 rad at `lambda_ref`) on the weakly sensed modes,
//! far outside the linear range: the broadband `I-` is not reduced at all (7.00e-6 -> 7.04e-6)
//! and the contrast goes 1.61e-6 -> 1.02e-5. Measured at seed 1 with one correction (the
//! example `scc_broadband_diagnose`): `alpha` 1e-2 gives 3.32e-6 (104 nm), 3e-2 1.83e-6
//! (54 nm), 0.1 1.43e-6 (25 nm), the best of the four; gain 0.5 at 3e-2 1.47e-6. Neither the
//! estimate (the extracted `I-` is within 1.6% of the ideal one, which gives the same
//! contrast) nor the calibration point (the `full` model diverges as well, 9.65e-6) is the
//! cause; in the linear range (`alpha = 1e-2`) the `I-` falls as the model predicts and the
//! contrast still rises (3.3e-6): the blurred `I-` does not see the light the command adds.

use super::markdown::{fixed, sci, Table};
use super::record;
use super::step;
use crate::null::BandpassConfig;
use crate::super_nyquist::broadband::{run_broadband, BroadbandSccSummary};
use crate::super_nyquist::{NoProgress, SccConfig};
use crate::{Progress, Result};
use serde::Serialize;

/// The bandwidths of the table (fractional widths).
pub const WIDTHS: [f64; 5] = [0.0, 0.02, 0.05, 0.1, 0.2];

/// The seeds run.
pub const SEEDS: [u64; 1] = [1];

/// The Tikhonov parameter of both calibrations at a fractional width (module docs).
pub fn regularisation(width: f64) -> f64 {
    if width > 0.15 {
        WIDE_BAND_ALPHA
    } else {
        crate::super_nyquist::ControlConfig::default().regularisation_parameter
    }
}

/// The Tikhonov parameter at 20% (module docs: the best of 1e-3, 1e-2, 3e-2 and 0.1).
pub const WIDE_BAND_ALPHA: f64 = 0.1;

/// The band's samples for a fractional width (module docs).
pub fn samples(width: f64) -> usize {
    if width == 0.0 {
        return 1;
    }
    let n = ((100.0 * width).round() as usize + 1).max(5);
    n + 1 - n % 2
}

/// The broadband rows: one summary per width and seed.
#[derive(Debug, Clone, Serialize)]
pub struct SccBroadband {
    /// `(width, seed, summary)`.
    pub runs: Vec<(f64, u64, BroadbandSccSummary)>,
}

/// The number of runs of [`run`].
pub fn step_count() -> usize {
    WIDTHS.len() * SEEDS.len()
}

/// The configuration at `width` and `seed`.
pub fn config(width: f64, seed: u64) -> SccConfig {
    let mut c = SccConfig::broadband();
    c.cache.enabled = false;
    c.aberrations.seed = seed;
    c.bandpass = Some(BandpassConfig::uniform(width, samples(width)));
    c.control.regularisation_parameter = regularisation(width);
    c
}

/// Runs every width at every seed.
pub fn run(progress: &dyn Progress) -> Result<SccBroadband> {
    let mut runs = Vec::new();
    for &w in &WIDTHS {
        for &seed in &SEEDS {
            let what = format!("SCC broadband, {}% band, seed {seed}", 100.0 * w);
            let s = step(progress, &what, || {
                run_broadband(&config(w, seed), &NoProgress)
            })?;
            runs.push((w, seed, s));
        }
    }
    Ok(SccBroadband { runs })
}

/// The README table `scc-broadband`.
pub fn table(b: &SccBroadband) -> Table {
    table_from_record(&record::of(b))
}

/// [`table`] from a saved reproduction.
pub fn table_from_record(b: &record::SccBroadband) -> Table {
    let mut t = Table::new(
        "scc-broadband",
        "band | samples | seed | Tikhonov alpha | raw | corrected, monochromatic calibration | corrected, broadband calibration | spot smear (expected), λ/D | fringe visibility | side-lobe energy vs 0%",
        3,
    );
    let e0 = b
        .runs
        .iter()
        .find(|r| r.0 == 0.0)
        .map_or(f64::NAN, |r| r.2.fringe.sidelobe_energy);
    let last = |v: &[f64]| v.last().copied().unwrap_or(f64::NAN);
    for (w, seed, s) in &b.runs {
        t.push(vec![
            format!("{}%", fixed(100.0 * w, 0)),
            s.wavelengths_m.len().to_string(),
            seed.to_string(),
            format!("{:e}", regularisation(*w)),
            sci(s.raw_contrast, 2),
            sci(last(&s.corrected_monochromatic_calibration), 2),
            sci(last(&s.corrected_broadband_calibration), 2),
            format!(
                "{} ({})",
                fixed(s.spot.smear_lambda_d, 2),
                fixed(s.spot.expected_smear_lambda_d, 2)
            ),
            fixed(s.fringe.visibility, 3),
            fixed(s.fringe.sidelobe_energy / e0, 3),
        ]);
    }
    t
}
