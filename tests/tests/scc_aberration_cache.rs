//! The aberrations' cache of `snwfc scc` (`snwfc/src/super_nyquist/aberration_cache.rs`): cached
//! aberrations are the computed ones bit for bit, every input of the aberrations moves the key
//! (another seed, rms, calibration model, static fraction, pupil size, wavelength), a corrupted
//! or truncated file is recomputed with the reason, and a cached run writes the bytes of an
//! uncached one. At `configs/scc-small.toml`'s size.
//!
//! `regression_pin_aberrations_fingerprint_matches_the_version` ties
//! [`ABERRATIONS_VERSION`] to the code the way `snwfc/tests/calibration_version.rs` ties the
//! calibration's: a regression pin, not a physics check (the screens' physics checks are in
//! `optics-core/src/screens.rs` and `tests/tests/scc_setup_peak.rs`).

use snwfc::super_nyquist::aberration_cache::{
    self, AberrationCache, ABERRATIONS_FINGERPRINT, ABERRATIONS_VERSION,
};
use snwfc::super_nyquist::{run, setup, CalibrationModel, NoProgress, SccConfig, Setup};
use std::path::{Path, PathBuf};

fn cached(dir: &Path) -> SccConfig {
    let mut c = SccConfig::small();
    c.cache.enabled = true;
    c.cache.dir = Some(dir.to_path_buf());
    c
}

fn bits(s: &Setup) -> Vec<u64> {
    let a = &s.aberrations;
    a.amplitude
        .iter()
        .chain(&a.phase)
        .chain(&a.static_amplitude)
        .chain(&a.static_phase)
        .chain([&a.band_rms_after_zernikes_nm, &s.peak])
        .map(|v| v.to_bits())
        .collect()
}

fn reason(s: &Setup) -> String {
    match &s.aberration_cache {
        AberrationCache::Computed { reason, .. } => reason.clone(),
        other => panic!("expected computed aberrations, got {other:?}"),
    }
}

#[test]
fn cached_aberrations_are_the_computed_ones_and_a_changed_input_misses() {
    let tmp = tempfile::tempdir().unwrap();
    let c = cached(tmp.path());
    let fresh = setup(&c).unwrap();
    assert!(reason(&fresh).contains("not found"), "{}", reason(&fresh));
    fresh.save_caches().unwrap();
    let again = setup(&c).unwrap();
    assert!(matches!(again.aberration_cache, AberrationCache::Reused));
    assert_eq!(bits(&fresh), bits(&again));
    let mut uncached = c.clone();
    uncached.cache.enabled = false;
    let plain = setup(&uncached).unwrap();
    assert!(matches!(plain.aberration_cache, AberrationCache::Disabled));
    assert_eq!(bits(&plain), bits(&again));

    let mut changes: Vec<(&str, SccConfig)> = Vec::new();
    let mut d = c.clone();
    d.aberrations.seed += 1;
    changes.push(("seed", d));
    let mut d = c.clone();
    d.aberrations.phase_rms_nm *= 0.5;
    changes.push(("phase rms", d));
    let mut d = c.clone();
    d.aberrations.zernikes_removed -= 1;
    changes.push(("zernikes", d));
    let mut d = c.clone();
    d.control.calibration = CalibrationModel::Full;
    changes.push(("calibration model", d));
    let mut d = c.clone();
    d.control.static_fraction = 0.25;
    changes.push(("static fraction", d));
    let mut d = c.clone();
    d.pupil_pixels += 2;
    d.image_size += 8;
    changes.push(("pupil size", d));
    let mut d = c.clone();
    d.wavelength_m = snwfc::bounded::Real::new(1.1 * c.wavelength_m.get()).unwrap();
    changes.push(("wavelength", d));
    for (what, d) in changes {
        let s = setup(&d).unwrap();
        assert!(reason(&s).contains("not found"), "{what}: {}", reason(&s));
        let AberrationCache::Computed { key, .. } = &s.aberration_cache else {
            unreachable!()
        };
        assert_ne!(key, &aberration_cache::key(&c, &fresh.pupil), "{what}");
    }
}

/// A fresh setup in `dir`'s cache with its aberrations saved, and the file's path.
fn saved(dir: &Path) -> (SccConfig, Setup, PathBuf) {
    let c = cached(dir);
    let fresh = setup(&c).unwrap();
    fresh.save_caches().unwrap();
    let AberrationCache::Computed { path, .. } = &fresh.aberration_cache else {
        panic!("a fresh setup computes its aberrations")
    };
    let path = path.clone();
    (c, fresh, path)
}

#[test]
fn a_corrupted_or_truncated_file_is_recomputed_with_the_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let (c, fresh, path) = saved(tmp.path());
    let path = &path;
    let good = std::fs::read(path).unwrap();
    let mut flipped = good.clone();
    let at = good.len() - 1000;
    flipped[at] ^= 0x40;
    for (what, bytes) in [("flipped", flipped), ("truncated", good[..at].to_vec())] {
        std::fs::write(path, &bytes).unwrap();
        let s = setup(&c).unwrap();
        let r = reason(&s);
        assert!(
            r.contains("BLAKE3") || r.contains("truncated"),
            "{what}: {r}"
        );
        assert_eq!(bits(&s), bits(&fresh), "{what}");
        s.save_caches().unwrap();
        assert_eq!(std::fs::read(path).unwrap(), good, "{what}: rewritten");
    }
}

/// `aberration_cache::verify` (what the kill test checks a killed run's leftovers with) passes
/// the saved file and fails it flipped, truncated, under another name, or with another kind's
/// magic line.
#[test]
fn verify_passes_the_saved_file_only() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, _, path) = saved(tmp.path());
    let path = &path;
    aberration_cache::verify(path).unwrap();
    let good = std::fs::read(path).unwrap();
    let mut flipped = good.clone();
    flipped[good.len() - 1000] ^= 0x40;
    let foreign = [b"SNWFC-SCC-CALIBRATION".as_slice(), &good[23..]].concat();
    for (what, bytes, expect) in [
        ("flipped", flipped, "BLAKE3"),
        ("truncated", good[..good.len() - 1000].to_vec(), "truncated"),
        ("another kind", foreign, "not an aberrations file"),
    ] {
        std::fs::write(path, &bytes).unwrap();
        let e = aberration_cache::verify(path).unwrap_err().to_string();
        assert!(e.contains(expect), "{what}: {e}");
    }
    let renamed = path.with_file_name("scc-aberrations-0000000000000000.bin");
    std::fs::write(&renamed, &good).unwrap();
    let e = aberration_cache::verify(&renamed).unwrap_err().to_string();
    assert!(e.contains("its key is not its name"), "{e}");
}

#[test]
fn a_cached_run_is_the_uncached_run() {
    let tmp = tempfile::tempdir().unwrap();
    let c = cached(tmp.path());
    let first = run(&c, &NoProgress).unwrap();
    let second = run(&c, &NoProgress).unwrap();
    let mut plain = c.clone();
    plain.cache.enabled = false;
    let third = run(&plain, &NoProgress).unwrap();
    for (a, b) in [(&first, &second), (&first, &third)] {
        assert_eq!(
            a.summary.corrected_contrast.to_bits(),
            b.summary.corrected_contrast.to_bits()
        );
        assert_eq!(
            a.summary.raw_contrast.to_bits(),
            b.summary.raw_contrast.to_bits()
        );
    }
    let n = std::fs::read_dir(tmp.path())
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with("scc-aberrations-")
        })
        .count();
    assert_eq!(n, 1, "one aberrations file for one configuration");
}

/// Three numbers of the small configuration's aberrations (sums of the four maps weighted by
/// a fixed ramp, and the band rms) against [`ABERRATIONS_FINGERPRINT`], recorded with
/// [`ABERRATIONS_VERSION`]. When it fails, the aberrations' values changed: bump the version and
/// record the printed values.
#[test]
fn regression_pin_aberrations_fingerprint_matches_the_version() {
    let mut c = SccConfig::small();
    c.cache.enabled = false;
    let s = setup(&c).unwrap();
    let a = &s.aberrations;
    let ramp = |m: &ndarray::Array2<f64>| -> f64 {
        m.indexed_iter()
            .map(|((i, j), v)| v * (1.0 + i as f64 + 0.5 * j as f64))
            .sum()
    };
    let got = [
        ramp(&a.amplitude) + ramp(&a.static_amplitude),
        ramp(&a.phase) + ramp(&a.static_phase),
        a.band_rms_after_zernikes_nm,
    ];
    eprintln!("aberrations fingerprint (version {ABERRATIONS_VERSION}): {got:?}");
    let want = ABERRATIONS_FINGERPRINT;
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        // 1e-9 relative: far above the last-bit differences of FFT orderings, far below what a
        // change of the screens, the split or the Zernike removal moves these sums by.
        assert!(
            (g - w).abs() <= 1e-9 * w.abs(),
            "aberrations fingerprint [{i}] = {g:e}, recorded {w:e}: bump ABERRATIONS_VERSION in \
             snwfc/src/super_nyquist/aberration_cache.rs and record ABERRATIONS_FINGERPRINT = \
             {got:?}"
        );
    }
}
