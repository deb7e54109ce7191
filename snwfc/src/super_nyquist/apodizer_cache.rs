//! The APLC apodizer design of the super-Nyquist SCC experiment (paper section 3: GPI's
//! apodized-pupil Lyot coronagraph; the design is Soummer 2005's eigenproblem,
//! [`coronagraph::apodizer::design_apodizer`], 0.12 s at the paper's size), cached in the
//! calibration's cache folder so that a cached run does not solve it again.
//!
//! The key ([`design_key`]) covers everything the design's bytes depend on: the pupil map and
//! its grid (a BLAKE3 of the transmission, so the pupil kind, its size and supersampling, and
//! any change to the pupil code all miss), the focal mask's samples and grid, the criterion
//! and its candidate count, the number of eigenvalues reported, the non-negativity rule that
//! rejects candidates with negative lobes ([`NEGATIVE_LOBE_TOLERANCE`]), the size limit, and
//! [`APODIZER_DESIGN_VERSION`] (bump it in any commit that changes what the design computes).
//! The file is the calibration cache's checked layout ([`scc::cache::checked_to_bytes`]) with
//! its own magic line: a file for another key, a corrupted or truncated one is never used.

use crate::coronagraph::{ApodizerConfig, ApodizerKind};
use crate::error::Result;
use coronagraph::apodizer::{
    Apodizer, ApodizerDesign, DesignCriterion, MAX_DESIGN_SAMPLES, NEGATIVE_LOBE_TOLERANCE,
};
use coronagraph::FocalPlaneMask;
use optics_core::{AmplitudeMask, Grid};
use scc::cache::{self, CacheKey};
use std::path::Path;

/// Version of the design's bytes (the key's second input): bump it whenever
/// `design_apodizer` or what it is given changes.
pub const APODIZER_DESIGN_VERSION: u32 = 1;

/// The eigenvalues a design reports (`ApodizerConfig::build`'s count).
pub const REPORTED_EIGENVALUES: usize = 6;

/// The magic line of the file.
const MAGIC: &str = "SNWFC-APLC-APODIZER 1";

/// The key of the design of `pupil` behind `fpm` chosen by `criterion`, with candidates whose
/// minimum is below `-tolerance` rejected (module docs).
pub fn design_key(
    pupil: &AmplitudeMask,
    fpm: &FocalPlaneMask,
    criterion: DesignCriterion,
    tolerance: f64,
) -> CacheKey {
    let text = format!(
        "pupil {:?} {}\nfocal-mask {:?} {}\ncriterion {criterion:?}\nreported {REPORTED_EIGENVALUES}\n\
         negative-lobe-tolerance {:016x}\nmax-samples {MAX_DESIGN_SAMPLES}\n",
        pupil.grid(),
        cache::digest_f64(pupil.transmission().iter().copied()),
        fpm.grid(),
        cache::digest_f64(fpm.blocked().iter().copied()),
        tolerance.to_bits(),
    );
    CacheKey::new(&text, &format!("apodizer-design {APODIZER_DESIGN_VERSION}"))
}

/// The key with the workspace's rule ([`NEGATIVE_LOBE_TOLERANCE`]).
pub fn key(pupil: &AmplitudeMask, fpm: &FocalPlaneMask, criterion: DesignCriterion) -> CacheKey {
    design_key(pupil, fpm, criterion, NEGATIVE_LOBE_TOLERANCE)
}

/// The file name for `key`: `aplc-apodizer-<first 16 hex digits>.bin`.
pub fn file_name(key: &CacheKey) -> String {
    format!("aplc-apodizer-{}.bin", &key.hex[..16])
}

fn bits(v: f64) -> String {
    format!("{:016x}", v.to_bits())
}

/// Saves `design` under `key` at `path` atomically.
pub fn save(path: &Path, key: &CacheKey, design: &ApodizerDesign) -> Result<()> {
    let t = design.apodizer.transmission();
    let mut payload: Vec<f64> = t.iter().copied().collect();
    payload.extend(&design.top_eigenvalues);
    payload.extend(design.candidates.iter().flat_map(|&(e, p)| [e, p]));
    payload.extend(&design.candidate_minima);
    let fields = [
        ("side", t.nrows().to_string()),
        ("reported", design.top_eigenvalues.len().to_string()),
        ("candidates", design.candidates.len().to_string()),
        ("mask_samples", design.mask_samples.to_string()),
        ("eigenvalue", bits(design.eigenvalue)),
        ("throughput", bits(design.throughput)),
        ("peak_throughput", bits(design.peak_throughput)),
        ("residual", bits(design.residual)),
        ("minimum", bits(design.minimum)),
    ];
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| scc::Error::Cache {
            path: d.display().to_string(),
            reason: format!("cannot create: {e}"),
        })?;
    }
    cache::write_atomic(
        path,
        &cache::checked_to_bytes(MAGIC, key, &fields, &[&payload]),
    )
    .map_err(|e| {
        scc::Error::Cache {
            path: path.display().to_string(),
            reason: format!("cannot write: {e}"),
        }
        .into()
    })
}

/// Verifies that `path` is a whole design file under its own name: the header's key gives the
/// name, and the checksum covers the header and the payload (a truncated, corrupted or foreign
/// file fails). Does not say which pupil it is for: [`load`] checks that, against the key.
pub fn verify(path: &Path) -> Result<()> {
    cache::verify_named(path, MAGIC, "an apodizer design file", file_name)?;
    Ok(())
}

/// Loads and verifies the design at `path` for `key` on `grid` (chosen by `criterion`, which
/// the key covers); the error says why the file is unusable.
pub fn load(
    path: &Path,
    key: &CacheKey,
    grid: Grid,
    criterion: DesignCriterion,
) -> Result<ApodizerDesign> {
    let name = path.display().to_string();
    let f = cache::read_checked(cache::open_checked(path)?, MAGIC, key, &name)?;
    let bad = |reason: &str| scc::Error::Cache {
        path: name.clone(),
        reason: reason.into(),
    };
    let real = |k: &str| -> Result<f64> {
        let v = u64::from_str_radix(f.field(k, &name)?, 16).map_err(|_| bad(k))?;
        Ok(f64::from_bits(v))
    };
    let (side, reported, n_cand) = (
        f.count("side", &name)?,
        f.count("reported", &name)?,
        f.count("candidates", &name)?,
    );
    if side != grid.n() || side * side + reported + 3 * n_cand != f.payload.len() {
        return Err(bad("sizes disagree with the pupil grid").into());
    }
    let (t, rest) = f.payload.split_at(side * side);
    let (top, rest) = rest.split_at(reported);
    let (cand, minima) = rest.split_at(2 * n_cand);
    let transmission = ndarray::Array2::from_shape_vec((side, side), t.to_vec())
        .map_err(|_| bad("sizes disagree with the pupil grid"))?;
    Ok(ApodizerDesign {
        apodizer: Apodizer::new(grid, transmission)?,
        eigenvalue: real("eigenvalue")?,
        top_eigenvalues: top.to_vec(),
        throughput: real("throughput")?,
        peak_throughput: real("peak_throughput")?,
        mask_samples: f.count("mask_samples", &name)?,
        residual: real("residual")?,
        criterion,
        candidates: cand.chunks_exact(2).map(|c| (c[0], c[1])).collect(),
        candidate_minima: minima.to_vec(),
        minimum: real("minimum")?,
    })
}

/// What became of the design's cache in a setup.
#[derive(Debug, Clone)]
pub enum DesignCache {
    /// No cache folder, or no design (a clear apodizer).
    Disabled,
    /// A valid cached design was used.
    Reused,
    /// The design was computed; it is to be saved at `path` under `key` (once the whole setup
    /// is known valid) with the reason the cache was not used.
    Computed {
        /// The file it goes to.
        path: std::path::PathBuf,
        /// Its key.
        key: CacheKey,
        /// The design.
        design: Box<ApodizerDesign>,
        /// Why no cached design was used (one line).
        reason: String,
    },
}

/// The apodizer of `config` for `pupil` and `fpm` ([`ApodizerConfig::build`]), read from the
/// cache folder `dir` when it holds a valid design for the key, and what became of the cache.
pub fn build(
    config: &ApodizerConfig,
    pupil: &AmplitudeMask,
    fpm: &FocalPlaneMask,
    dir: Option<&Path>,
) -> Result<(Apodizer, Option<ApodizerDesign>, DesignCache)> {
    let dir = match (dir, config.design) {
        (Some(d), ApodizerKind::Eigen) => d,
        _ => {
            let (a, d) = config.build(pupil, fpm)?;
            return Ok((a, d, DesignCache::Disabled));
        }
    };
    config.validate()?;
    let criterion = config.criterion();
    let key = key(pupil, fpm, criterion);
    let path = dir.join(file_name(&key));
    let reason = match load(&path, &key, *pupil.grid(), criterion) {
        Ok(d) => return Ok((d.apodizer.clone(), Some(d), DesignCache::Reused)),
        Err(e) => e.to_string(),
    };
    let (a, d) = config.build(pupil, fpm)?;
    let design = d.clone().expect("an eigen apodizer has a design");
    Ok((
        a,
        d,
        DesignCache::Computed {
            path,
            key,
            design: Box::new(design),
            reason,
        },
    ))
}
