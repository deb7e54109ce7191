//! The aberrations of the super-Nyquist SCC experiment (paper section 3: "40 nm rms phase
//! aberrations with a -2 power law, 1% rms amplitude aberrations", the first Zernikes removed,
//! and their static part for the calibration; [`super::physics::aberration_parts`]), cached in
//! the calibration's cache folder beside the calibration and the apodizer design, so that a
//! cached run draws no screen and fits no Zernike (they were half of its setup: four seeded
//! power-law screens and five Zernike fits).
//!
//! The key ([`key`]) covers everything the aberrations' bytes depend on: the pupil grid and a
//! BLAKE3 of the pupil map (the screens' rms and the Zernike fit are weighted by it), the whole
//! `[aberrations]` table (seed, rms, exponent, band, Zernikes removed), the number of actuators
//! (the band of the rms), the wavelength (nm to radians), the calibration model and the static
//! fraction (the static part), and [`ABERRATIONS_VERSION`] (bump it in any commit that changes
//! what the screens, the split or the Zernike removal compute;
//! `snwfc/tests/aberration_cache.rs` ties it to the code). The file is the calibration cache's
//! checked layout ([`scc::cache::checked_to_bytes`]) with its own magic line: a file for
//! another key, a corrupted or a truncated one is never used (the run says why and draws the
//! screens again).

use super::config::SccConfig;
use super::physics::Aberrations;
use crate::error::Result;
use ndarray::Array2;
use scc::cache::{self, CacheKey};
use std::path::{Path, PathBuf};

/// Version of the aberrations' bytes (the key's second input): bump it whenever the screens,
/// the static split or the Zernike removal change what they compute.
pub const ABERRATIONS_VERSION: u32 = 1;

/// What the small test configuration's aberrations (`configs/scc-small.toml`) gave when
/// [`ABERRATIONS_VERSION`] was set: ramp-weighted sums of the amplitude maps and of the phase
/// maps, and the band rms in nm (the definitions are in `tests/tests/scc_aberration_cache.rs`).
pub const ABERRATIONS_FINGERPRINT: [f64; 3] =
    [384.9604185309418, -128.43748403550126, 12.359088567762184];

/// The magic line of the file.
const MAGIC: &str = "SNWFC-SCC-ABERRATIONS 1";

/// The key of the aberrations of `c` on `pupil` (module docs).
pub fn key(c: &SccConfig, pupil: &Array2<f64>) -> CacheKey {
    let text = format!(
        "pupil {:?} {}\naberrations {}\nactuators {}\nwavelength {:016x}\ncalibration {:?}\n\
         static-fraction {:016x}\n",
        pupil.dim(),
        cache::digest_f64(pupil.iter().copied()),
        serde_json::to_string(&c.aberrations).expect("the aberrations serialise"),
        c.n_actuators,
        c.wavelength_m.get().to_bits(),
        c.control.calibration,
        c.control.static_fraction.to_bits(),
    );
    CacheKey::new(&text, &format!("scc-aberrations {ABERRATIONS_VERSION}"))
}

/// The file name for `key`: `scc-aberrations-<first 16 hex digits>.bin`.
pub fn file_name(key: &CacheKey) -> String {
    format!("scc-aberrations-{}.bin", &key.hex[..16])
}

/// Saves `a` under `key` at `path` atomically.
pub fn save(path: &Path, key: &CacheKey, a: &Aberrations) -> Result<()> {
    let (rows, cols) = a.amplitude.dim();
    let maps = [&a.amplitude, &a.phase, &a.static_amplitude, &a.static_phase];
    let payload: Vec<f64> = maps.iter().flat_map(|m| m.iter().copied()).collect();
    let fields = [
        ("rows", rows.to_string()),
        ("cols", cols.to_string()),
        (
            "band_rms_after_zernikes_nm",
            format!("{:016x}", a.band_rms_after_zernikes_nm.to_bits()),
        ),
    ];
    let failed = |what: &str, e: std::io::Error, p: &Path| -> crate::Error {
        scc::Error::Cache {
            path: p.display().to_string(),
            reason: format!("cannot {what}: {e}"),
        }
        .into()
    };
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| failed("create", e, d))?;
    }
    cache::write_atomic(
        path,
        &cache::checked_to_bytes(MAGIC, key, &fields, &[&payload]),
    )
    .map_err(|e| failed("write", e, path))
}

/// Verifies that `path` is a whole aberrations file under its own name, its payload the four
/// maps its header's sizes say ([`scc::cache::verify_named`]: a truncated, corrupted or
/// foreign file fails). Does not say which configuration it is for: [`load`] checks that,
/// against the key.
pub fn verify(path: &Path) -> Result<()> {
    let name = path.display().to_string();
    let f = cache::verify_named(path, MAGIC, "an aberrations file", file_name)?;
    let n = f.count("rows", &name)? * f.count("cols", &name)?;
    if f.payload.len() != 4 * n {
        return Err(scc::Error::Cache {
            path: name,
            reason: "the payload is not four maps of the header's sizes".into(),
        }
        .into());
    }
    Ok(())
}

/// Loads and verifies the aberrations at `path` for `key` on a pupil of `dim`; the error says
/// why the file is unusable.
pub fn load(path: &Path, key: &CacheKey, dim: (usize, usize)) -> Result<Aberrations> {
    let name = path.display().to_string();
    let f = cache::read_checked(cache::open_checked(path)?, MAGIC, key, &name)?;
    let bad = || scc::Error::Cache {
        path: name.clone(),
        reason: "sizes disagree with the pupil grid".into(),
    };
    let (rows, cols) = (f.count("rows", &name)?, f.count("cols", &name)?);
    let n = rows * cols;
    if (rows, cols) != dim || f.payload.len() != 4 * n {
        return Err(bad().into());
    }
    let bits =
        u64::from_str_radix(f.field("band_rms_after_zernikes_nm", &name)?, 16).map_err(|_| {
            scc::Error::Cache {
                path: name.clone(),
                reason: "corrupted header: band_rms_after_zernikes_nm".into(),
            }
        })?;
    let map = |i: usize| Array2::from_shape_vec(dim, f.payload[i * n..(i + 1) * n].to_vec());
    Ok(Aberrations {
        amplitude: map(0).map_err(|_| bad())?,
        phase: map(1).map_err(|_| bad())?,
        static_amplitude: map(2).map_err(|_| bad())?,
        static_phase: map(3).map_err(|_| bad())?,
        band_rms_after_zernikes_nm: f64::from_bits(bits),
    })
}

/// What became of the aberrations' cache in a setup.
#[derive(Debug, Clone)]
pub enum AberrationCache {
    /// No cache folder.
    Disabled,
    /// Valid cached aberrations were used.
    Reused,
    /// The aberrations were computed; they are to be saved at `path` under `key` once the run
    /// starts ([`super::physics::Setup::save_caches`]), with the reason the cache was not used.
    Computed {
        /// The file they go to.
        path: PathBuf,
        /// Its key.
        key: CacheKey,
        /// Why no cached aberrations were used (one line).
        reason: String,
    },
}

/// The aberrations of `c` on `pupil`, read from the cache folder `dir` when it holds valid ones
/// for the key, else made by `compute`; and what became of the cache.
pub fn build(
    c: &SccConfig,
    pupil: &Array2<f64>,
    dir: Option<&Path>,
    compute: impl FnOnce() -> Result<Aberrations>,
) -> Result<(Aberrations, AberrationCache)> {
    let Some(dir) = dir else {
        return Ok((compute()?, AberrationCache::Disabled));
    };
    let key = key(c, pupil);
    let path = dir.join(file_name(&key));
    let reason = match load(&path, &key, pupil.dim()) {
        Ok(a) => return Ok((a, AberrationCache::Reused)),
        Err(e) => e.to_string(),
    };
    Ok((compute()?, AberrationCache::Computed { path, key, reason }))
}
