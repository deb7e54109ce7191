//! Super-Nyquist wavefront control with the SCC (section 3, Fig. 6): the default configuration
//! ([`SccConfig::default`], what `configs/scc-gpi.toml` describes) for aberration seeds 1-4
//! under both regularisations, the geometry it implies (modes, dark-hole pixels, reference hole,
//! side lobe), and the variants the README's "why ours differ" and "beyond the paper"
//! paragraphs quote, each the default with one thing changed.

use super::markdown::{fixed, sci, Table};
use super::step;
use crate::super_nyquist::{self, NoProgress, SccConfig, SccSummary};
use crate::{Progress, Result};
use serde::Serialize;
use std::path::Path;

/// The aberration seeds of the full run; the fast run has the first.
pub const SEEDS: [u64; 4] = [1, 2, 3, 4];

/// Gerard's truncated pseudo-inverse: rcond of `R^T R`.
pub const TRUNCATED_RCOND: f64 = 1e-4;

/// One SCC run: a name, its config and its whole summary.
#[derive(Debug, Clone, Serialize)]
pub struct SccCase {
    /// What the run is (`seed 1`, `seed 1, truncated pinv`, a variant's description).
    pub name: String,
    /// The configuration.
    pub config: SccConfig,
    /// The run's `summary.json`.
    pub summary: SccSummary,
}

/// The SCC runs.
#[derive(Debug, Clone, Serialize)]
pub struct SccTable {
    /// Per seed: the default (Tikhonov) run.
    pub seeds: Vec<SccCase>,
    /// Per seed: the truncated-pinv run.
    pub truncated: Vec<SccCase>,
    /// The variants of seed 1 (full run only).
    pub variants: Vec<SccCase>,
}

fn case(
    name: String,
    mut config: SccConfig,
    cache: &Path,
    progress: &dyn Progress,
) -> Result<SccCase> {
    config.cache.enabled = true;
    config.cache.dir = Some(cache.to_path_buf());
    let summary = step(progress, &format!("SCC, {name}"), || {
        Ok(super_nyquist::run(&config, &NoProgress)?.summary)
    })?;
    // The cache folder is the reproduction's, not part of the configuration a user reruns.
    config.cache.dir = None;
    Ok(SccCase {
        name,
        config,
        summary,
    })
}

fn seed(s: u64) -> SccConfig {
    let mut c = SccConfig::default();
    c.aberrations.seed = s;
    c
}

/// One variant's change to the default configuration.
type Edit = fn(&mut SccConfig);

/// The variants of the default configuration (seed 1) that the README quotes.
pub fn variants() -> Vec<(&'static str, SccConfig)> {
    let edits: [(&'static str, Edit); 7] = [
        ("calibrated without the aberrations", |c| {
            c.control.calibrate_with_aberrations = false;
        }),
        ("reference hole at 45 deg (no side-lobe wrap)", |c| {
            c.reference_hole.angle_deg = 45.0;
        }),
        ("no plate: sub-Nyquist half dark hole, 40 nm", |c| {
            c.phase_plate.enabled = false;
        }),
        ("no plate: sub-Nyquist half dark hole, 10 nm", |c| {
            c.phase_plate.enabled = false;
            c.aberrations.phase_rms_nm = 10.0;
        }),
        ("3 iterations, no recalibration", |c| {
            c.control.iterations = 3
        }),
        ("3 iterations, recalibrated around the current DM", |c| {
            c.control.iterations = 3;
            c.control.recalibrate = true;
        }),
        ("photon noise, 1e9 photons in the peak", |c| {
            c.photon_noise.enabled = true;
            c.photon_noise.peak_photons = 1e9;
        }),
    ];
    edits
        .into_iter()
        .map(|(name, edit)| {
            let mut c = SccConfig::default();
            edit(&mut c);
            (name, c)
        })
        .collect()
}

/// Runs the seeds (the first only when `fast`) under both regularisations, and the variants
/// when not `fast`; calibrations are cached in `cache` and reused where they coincide.
pub fn run(fast: bool, cache: &Path, progress: &dyn Progress) -> Result<SccTable> {
    let seeds: &[u64] = if fast { &SEEDS[..1] } else { &SEEDS };
    let mut t = SccTable {
        seeds: Vec::new(),
        truncated: Vec::new(),
        variants: Vec::new(),
    };
    for &s in seeds {
        t.seeds
            .push(case(format!("seed {s}"), seed(s), cache, progress)?);
        let mut c = seed(s);
        c.control.regularisation = crate::super_nyquist::RegularisationChoice::Truncated;
        c.control.regularisation_parameter = TRUNCATED_RCOND;
        t.truncated.push(case(
            format!("seed {s}, truncated pinv"),
            c,
            cache,
            progress,
        )?);
    }
    if !fast {
        for (name, c) in variants() {
            t.variants.push(case(name.into(), c, cache, progress)?);
        }
    }
    Ok(t)
}

/// The per-seed table, with the paper's row.
pub fn seeds_table(t: &SccTable) -> Table {
    let mut tab = Table::new(
        "scc",
        "seed | raw (plate in) | raw, same region without the plate | \
         corrected | gain | gain, truncated pinv",
        1,
    );
    for (a, b) in t.seeds.iter().zip(&t.truncated) {
        let s = &a.summary;
        tab.push(vec![
            a.config.aberrations.seed.to_string(),
            sci(s.raw_contrast, 2),
            sci(s.raw_contrast_without_plate, 2),
            sci(s.corrected_contrast, 2),
            fixed(s.gain, 2),
            fixed(b.summary.gain, 2),
        ]);
    }
    if t.seeds.len() > 1 {
        let gains = t.seeds.iter().map(|c| c.summary.gain);
        let (lo, hi) = gains.fold((f64::INFINITY, 0.0f64), |(l, h), g| (l.min(g), h.max(g)));
        tab.push(vec![
            format!("{} seeds", t.seeds.len()),
            "".into(),
            "".into(),
            "".into(),
            format!("{}-{}", fixed(lo, 2), fixed(hi, 2)),
            "".into(),
        ]);
    }
    tab.push(vec![
        "paper".into(),
        "7.3e-7".into(),
        "".into(),
        "1.6e-7".into(),
        "about 5".into(),
        "".into(),
    ]);
    tab
}

/// The second zero of J1, over pi: the second dark ring of an Airy pattern in lambda/D.
fn second_dark_ring() -> f64 {
    let (mut a, mut b) = (6.5, 7.5);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if optics_core::bessel::j1(a) * optics_core::bessel::j1(m) <= 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    0.5 * (a + b) / std::f64::consts::PI
}

/// The geometry of the default configuration (from seed 1's run).
pub fn geometry_table(t: &SccTable) -> Table {
    let mut tab = Table::new("scc-geometry", "quantity | value", 1);
    let Some(first) = t.seeds.first() else {
        return tab;
    };
    let s = &first.summary;
    let mut row = |q: &str, v: String| tab.push(vec![q.into(), v]);
    row(
        "DM modes (sine and cosine; copies within the spot exclusion dropped)",
        s.modes.to_string(),
    );
    row(
        "control pixels / scored pixels",
        format!("{} / {}", s.dark_hole.pixels, s.dark_hole.scored_pixels),
    );
    row(
        "control region x / y (lambda/D)",
        format!(
            "{} to {} / {} to {}",
            fixed(s.dark_hole.x_range_lambda_d.0, 1),
            fixed(s.dark_hole.x_range_lambda_d.1, 1),
            fixed(s.dark_hole.y_range_lambda_d.0, 1),
            fixed(s.dark_hole.y_range_lambda_d.1, 1)
        ),
    );
    row("plate cpa", fixed(s.plate_cpa, 1));
    row(
        "reference hole separation / diameter (D)",
        format!(
            "{} / {}",
            fixed(s.reference_hole.separation_d, 2),
            fixed(s.reference_hole.diameter_d, 4)
        ),
    );
    row(
        "reference PSF's second null (lambda/D)",
        fixed(second_dark_ring() / s.reference_hole.diameter_d, 1),
    );
    row(
        "side lobe radius / reach / sampled limit (D)",
        format!(
            "{} / {} / {}",
            fixed(s.sideband.lobe_radius_d, 3),
            fixed(s.sideband.reach_d, 3),
            fixed(s.sideband.limit_d, 3)
        ),
    );
    row(
        "sampling that avoids the wrap (px per lambda/D)",
        fixed(2.0 * s.sideband.reach_d, 2),
    );
    row("modes kept by the regularisation", s.modes_kept.to_string());
    tab
}

/// The variants table (full run).
pub fn variants_table(t: &SccTable) -> Table {
    let mut tab = Table::new(
        "scc-variants",
        "seed 1, default but | raw | corrected | gain | contrast per iteration",
        1,
    );
    for v in &t.variants {
        let s = &v.summary;
        tab.push(vec![
            v.name.clone(),
            sci(s.raw_contrast, 2),
            sci(s.corrected_contrast, 2),
            fixed(s.gain, 2),
            s.iterations
                .iter()
                .map(|i| sci(i.contrast, 2))
                .collect::<Vec<_>>()
                .join(" -> "),
        ]);
    }
    tab
}
