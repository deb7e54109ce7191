//! Section 3 in broadband light ([`crate::super_nyquist::broadband`]; issue 16 part 4): the
//! paper's set-up with the broadband hole (`configs/scc-broadband.toml`: 1.75 D at 45
//! degrees, clear of the central MTF peak over a 20% band) at the bandwidths, seed 1,
//! and its README table (full run only). [`run`] alone regenerates it.
//!
//! The band's samples follow the fringes: the SCC fringe at `u` lambda/D dephases across a
//! sample's sub-band by `2 pi xi0 u dlambda / lambda`, so the samples are `max(5, 100 w + 1)`
//! (odd; at most 1% of the band's centre apart), not 5 everywhere: with 5 samples over 20%
//! the small case's fringe visibility came out non-monotonic in the width (0.23 at 10%, 0.59
//! at 20%: the per-sample phasors alias), a sampling artefact.

use super::markdown::{fixed, sci, Table};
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
    let mut t = Table::new(
        "scc-broadband",
        "band | samples | seed | raw | corrected, monochromatic calibration | corrected, broadband calibration | spot smear (expected), λ/D | fringe visibility | side-lobe energy vs 0%",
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
