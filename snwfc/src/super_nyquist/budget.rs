//! The error budget of the corrected dark hole (paper section 3, Fig. 6): what keeps the
//! default configuration's corrected contrast above the paper's 1.6e-7, measured by changing
//! one thing at a time ([`terms`], each "the default with one change", so the budget follows
//! whatever the default is), over the same aberration seeds, and each term's share of the gap
//! between the default and the paper ([`TermResult::share_of_gap`]).
//!
//! The terms: (1) the perfect estimator (the true field at the dark-hole pixels instead of
//! `I-`: the floor of the controller and the DM basis); (2) a sampling above the side lobe's
//! reach (no wrap); (3) a reference hole whose PSF has its first null beyond the dark hole,
//! against Mazoyer's sub-Nyquist `D_R = 1.22 sqrt(2) / N_act`, whose second null (41 lambda/D
//! for 32 actuators) falls inside the super-Nyquist hole; (4) the regularisation and the gain
//! swept, and three iterations recalibrated around the current field (with the exact response
//! and with the reference's response frozen, [`super::ReferenceResponse`]); (5) an actuator DM
//! sampling the modes; (6) the amplitude errors alone and the phase errors alone; and the
//! physical combination of (2), (3) and (4)'s iterations. The contrast of a term is its last
//! iteration's.

use super::config::{DmKind, FieldEstimator, ReferenceResponse, SccConfig};
use super::summary::SccSummary;
use serde::Serialize;

/// The paper's corrected contrast (section 3).
pub const PAPER_CONTRAST: f64 = 1.6e-7;

/// The seeds of the default and of every term (the multi-seed table's): the terms are compared
/// over the same aberrations.
pub const SEEDS: [u64; 8] = [1, 2, 3, 4, 5, 6, 7, 8];

/// The image side of term (2): 1040 px for the 253-px pupil is 4.11 px per lambda/D, above
/// the 4.05 that the side lobe's reach (2.023 D) needs.
pub const UNWRAPPED_IMAGE_SIZE: usize = 1040;

/// The first zero of the Airy amplitude, lambda/D for a unit aperture (`j_{1,1} / pi`).
pub const AIRY_FIRST_NULL: f64 = 1.219_669_891_266_504_5;

/// Fraction of the largest diameter whose first null is the dark hole's far corner (term 3):
/// the null then lies 5% beyond it.
pub const HOLE_MARGIN: f64 = 0.95;

/// One term: a name, the change to the default, and its seeds.
#[derive(Debug, Clone)]
pub struct Term {
    /// What changes (`perfect estimator`, ...).
    pub name: String,
    /// The default with the change, at seed 1 (the seed is set per run).
    pub config: SccConfig,
    /// The aberration seeds.
    pub seeds: &'static [u64],
}

/// The reference-hole diameter (units of D) whose PSF's first null lies just beyond the far
/// corner of `c`'s half dark hole (plate in: the spot at `cpa` lambda/D, the hole out to
/// `cpa + N_act/2` along the plate and `N_act/2` across): [`HOLE_MARGIN`] of
/// `AIRY_FIRST_NULL / r_corner`.
pub fn sized_hole_diameter(c: &SccConfig) -> f64 {
    let half = 0.5 * c.n_actuators as f64;
    let cpa = c.phase_plate.cpa_factor * c.n_actuators as f64;
    HOLE_MARGIN * AIRY_FIRST_NULL / (cpa + half).hypot(half)
}

/// The physical changes that close the most of the gap together: the sized hole, the
/// unwrapped sampling and three iterations recalibrated around the current field.
fn combined(c: &mut SccConfig) {
    c.reference_hole.diameter_d = Some(sized_hole_diameter(c));
    c.image_size = UNWRAPPED_IMAGE_SIZE;
    iterated(c);
}

fn iterated(c: &mut SccConfig) {
    c.control.iterations = 3;
    c.control.recalibrate = true;
}

/// The budget's terms on `default` (module docs), the default itself first.
pub fn terms(default: &SccConfig) -> Vec<Term> {
    let term = |name: String, seeds: &'static [u64], edit: &dyn Fn(&mut SccConfig)| {
        let mut config = default.clone();
        edit(&mut config);
        Term {
            name,
            config,
            seeds,
        }
    };
    let all = &SEEDS[..];
    let alpha = default.control.regularisation_parameter;
    let gain = default.control.gain;
    let d_r = sized_hole_diameter(default);
    let px = UNWRAPPED_IMAGE_SIZE as f64 / default.pupil_pixels as f64;
    vec![
        term("default".into(), &SEEDS, &|_| {}),
        term("1. perfect estimator".into(), all, &|c| {
            c.field_estimator = FieldEstimator::Perfect;
        }),
        term(
            format!("2. sampling {px:.2} px per lambda/D (no side-lobe wrap)"),
            all,
            &|c| c.image_size = UNWRAPPED_IMAGE_SIZE,
        ),
        term(
            format!(
                "3. reference hole {d_r:.4} D (first null at {:.1} lambda/D)",
                AIRY_FIRST_NULL / d_r
            ),
            all,
            &|c| c.reference_hole.diameter_d = Some(d_r),
        ),
        term(
            format!("4. regularisation {:.0e}", alpha / 10.0),
            all,
            &|c| {
                c.control.regularisation_parameter = alpha / 10.0;
            },
        ),
        term(
            format!("4. regularisation {:.0e}", alpha * 10.0),
            all,
            &|c| {
                c.control.regularisation_parameter = alpha * 10.0;
            },
        ),
        term(format!("4. gain {:.1}", 0.8 * gain), &SEEDS, &|c| {
            c.control.gain = 0.8 * gain;
        }),
        term(format!("4. gain {:.1}", 1.2 * gain), &SEEDS, &|c| {
            c.control.gain = 1.2 * gain;
        }),
        term(
            "4. 3 iterations, recalibrated around the current field".into(),
            &SEEDS,
            &iterated,
        ),
        term(
            "4. 3 iterations recalibrated, the reference's response frozen".into(),
            all,
            &|c| {
                iterated(c);
                c.control.reference_response = ReferenceResponse::Frozen;
            },
        ),
        term("5. actuator DM (32 x 32, coupling 0.3)".into(), all, &|c| {
            c.dm = DmKind::Actuator;
        }),
        term("6. amplitude errors alone".into(), all, &|c| {
            c.aberrations.phase_rms_nm = 0.0;
        }),
        term("6. phase errors alone".into(), all, &|c| {
            c.aberrations.amplitude_rms = 0.0;
        }),
        term(
            format!("2 + 3 + 3 iterations recalibrated ({px:.2} px, {d_r:.4} D)"),
            &SEEDS,
            &combined,
        ),
    ]
}

/// A term's runs.
#[derive(Debug, Clone, Serialize)]
pub struct TermResult {
    /// The term's name.
    pub name: String,
    /// Its configuration at the first seed.
    pub config: SccConfig,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// Each seed's summary.
    pub summaries: Vec<SccSummary>,
}

impl TermResult {
    /// The corrected contrast of each seed: its last iteration's.
    pub fn contrasts(&self) -> Vec<f64> {
        self.summaries
            .iter()
            .map(|s| {
                s.iterations
                    .last()
                    .map_or(s.corrected_contrast, |i| i.contrast)
            })
            .collect()
    }

    /// Mean and sample standard deviation (`n - 1`; 0 for one seed) of [`Self::contrasts`].
    pub fn mean_sd(&self) -> (f64, f64) {
        mean_sd(&self.contrasts())
    }

    /// The share of the gap between `default`'s mean and [`PAPER_CONTRAST`] that this term
    /// closes, `(default - term) / (default - paper)`, over the default's runs at this term's
    /// seeds (so that both means are over the same seeds): 1 reaches the paper, negative is
    /// worse than the default.
    pub fn share_of_gap(&self, default: &TermResult) -> f64 {
        let d: Vec<f64> = default
            .seeds
            .iter()
            .zip(default.contrasts())
            .filter(|(s, _)| self.seeds.contains(s))
            .map(|(_, c)| c)
            .collect();
        let d = mean_sd(&d).0;
        (d - self.mean_sd().0) / (d - PAPER_CONTRAST)
    }
}

/// Mean and sample standard deviation (`n - 1`; 0 for fewer than two values).
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, 0.0);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sized_hole_puts_its_first_null_beyond_the_far_corner() {
        let c = SccConfig::default();
        let d = sized_hole_diameter(&c);
        // The far corner of the paper's hole: 35.2 + 16 along the plate, 16 across.
        let corner = 51.2f64.hypot(16.0);
        let null = AIRY_FIRST_NULL / d;
        assert!(null > corner && null < 1.1 * corner, "{null} vs {corner}");
        // Mazoyer's diameter has its second null (2.2331 lambda/D) inside the hole.
        let mazoyer = scc::ReferenceHole::mazoyer_diameter(32);
        let second = 2.233_130_594_364_45 / mazoyer;
        assert!((35.2..51.2).contains(&second), "{second}");
        // J1 vanishes at pi * AIRY_FIRST_NULL.
        let j1 = optics_core::bessel::j1(std::f64::consts::PI * AIRY_FIRST_NULL);
        assert!(j1.abs() < 1e-12, "{j1}");
    }

    #[test]
    fn every_term_changes_one_thing_of_the_default() {
        let d = SccConfig::default();
        let t = terms(&d);
        assert_eq!(t[0].config, d);
        for term in &t[1..] {
            assert_ne!(term.config, d, "{}", term.name);
            term.config.validate().unwrap();
        }
        assert!(UNWRAPPED_IMAGE_SIZE as f64 / d.pupil_pixels as f64 > 4.05);
    }

    #[test]
    fn the_perfect_estimator_and_the_actuator_dm_correct_the_small_case() {
        let mut c = SccConfig::small();
        c.cache.enabled = false;
        let scc = crate::super_nyquist::run(&c, &crate::NoProgress)
            .unwrap()
            .summary;
        for (estimator, dm) in [
            (FieldEstimator::Perfect, DmKind::Fourier),
            (FieldEstimator::Scc, DmKind::Actuator),
        ] {
            let mut v = c.clone();
            v.field_estimator = estimator;
            v.dm = dm;
            let s = crate::super_nyquist::run(&v, &crate::NoProgress)
                .unwrap()
                .summary;
            assert_eq!(s.raw_contrast, scc.raw_contrast);
            assert!(s.gain > 1.5, "{estimator:?} {dm:?}: {}", s.gain);
            // A different estimator or DM is a different calibration: its own cache key.
            assert_ne!(v.calibration_key(), c.calibration_key());
        }
    }

    /// The whole budget at the paper's size (minutes): `cargo test --release -p snwfc --lib
    /// budget -- --ignored --nocapture` prints its table and writes `budget.json` to
    /// `$SNWFC_BUDGET_OUT` (default: the temporary folder); `SNWFC_BUDGET_SEEDS=n` keeps each
    /// term's first `n` seeds.
    #[test]
    #[ignore]
    fn budget_at_the_papers_size() {
        let out = std::env::var_os("SNWFC_BUDGET_OUT")
            .map(std::path::PathBuf::from)
            .unwrap_or_else(std::env::temp_dir);
        let seeds = std::env::var("SNWFC_BUDGET_SEEDS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(usize::MAX);
        let cache = out.join("cache");
        let b = crate::reproduce::budget::run_seeds(&cache, &crate::NoProgress, seeds).unwrap();
        let json = serde_json::to_string_pretty(&b).unwrap();
        std::fs::write(out.join("budget.json"), json).unwrap();
        print!("{}", crate::reproduce::budget::table(&b).markdown());
    }

    #[test]
    fn mean_sd_and_share() {
        let (m, s) = mean_sd(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        assert!((s - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(mean_sd(&[2.0]), (2.0, 0.0));
    }
}
