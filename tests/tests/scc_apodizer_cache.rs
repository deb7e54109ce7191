//! The apodizer design's cache of `snwfc scc` (`snwfc/src/super_nyquist/apodizer_cache.rs`):
//! a cached design is the computed one bit for bit, and a design parameter, the
//! non-negativity rule, another configuration's file or a corrupted file always misses (the
//! design is recomputed, never read from a stale file). At `configs/scc-small.toml`'s size.

use snwfc::super_nyquist::apodizer_cache::{self, DesignCache};
use snwfc::super_nyquist::{setup, SccConfig, Setup};
use std::path::Path;

fn cached(dir: &Path) -> SccConfig {
    let mut c = SccConfig::small();
    c.cache.enabled = true;
    c.cache.dir = Some(dir.to_path_buf());
    c
}

fn bits(s: &Setup) -> Vec<u64> {
    let t = s.model.coronagraph().apodizer().transmission();
    t.iter()
        .chain([&s.apodizer_eigenvalue, &s.peak, &s.unaberrated_peak])
        .map(|v| v.to_bits())
        .collect()
}

fn reason(s: &Setup) -> String {
    match &s.apodizer_cache {
        DesignCache::Computed { reason, .. } => reason.clone(),
        other => panic!("expected a computed design, got {other:?}"),
    }
}

/// A saved design is read back bit for bit (the apodizer, its eigenvalue and the peaks that
/// depend on it), and every input of the design moves the key: another candidate count,
/// another focal mask, another pupil size, another negative-lobe rule.
#[test]
fn a_cached_design_is_the_computed_one_and_a_changed_parameter_misses() {
    let tmp = tempfile::tempdir().unwrap();
    let c = cached(tmp.path());
    let fresh = setup(&c).unwrap();
    assert!(reason(&fresh).contains("not found"), "{}", reason(&fresh));
    fresh.save_caches().unwrap();
    let again = setup(&c).unwrap();
    assert!(matches!(again.apodizer_cache, DesignCache::Reused));
    assert_eq!(bits(&fresh), bits(&again));
    let mut uncached = c.clone();
    uncached.cache.enabled = false;
    let plain = setup(&uncached).unwrap();
    assert!(matches!(plain.apodizer_cache, DesignCache::Disabled));
    assert_eq!(bits(&plain), bits(&again));

    let mut changes = Vec::new();
    let mut d = c.clone();
    d.coronagraph.apodizer.candidates += 1;
    changes.push(("candidates", d));
    // (The other criterion, the largest eigenvalue, has a negative lobe at this size and is
    // rejected by the design itself; the key's criterion text is the candidate count's.)
    let mut d = c.clone();
    d.coronagraph.focal_mask.diameter_lambda_d += 0.2;
    changes.push(("focal mask", d));
    let mut d = c.clone();
    d.pupil_pixels += 2;
    d.image_size += 8;
    changes.push(("pupil", d));
    for (what, d) in changes {
        let s = setup(&d).unwrap();
        assert!(reason(&s).contains("not found"), "{what}: {}", reason(&s));
    }
    // The non-negativity rule is part of the key.
    let pupil = fresh.model.coronagraph().pupil().clone();
    let fpm = c.coronagraph.focal_mask.build().unwrap();
    let criterion = c.coronagraph.apodizer.criterion();
    let rule = coronagraph::apodizer::NEGATIVE_LOBE_TOLERANCE;
    assert_eq!(
        apodizer_cache::design_key(&pupil, &fpm, criterion, rule),
        apodizer_cache::key(&pupil, &fpm, criterion)
    );
    assert_ne!(
        apodizer_cache::design_key(&pupil, &fpm, criterion, 2.0 * rule),
        apodizer_cache::key(&pupil, &fpm, criterion)
    );
}

/// A file under the right name with another key's contents, a flipped byte and a truncated
/// file are each rejected with their reason, and the design is recomputed (bit for bit the
/// uncached one).
#[test]
fn a_foreign_corrupted_or_truncated_file_is_never_used() {
    let tmp = tempfile::tempdir().unwrap();
    let c = cached(tmp.path());
    let fresh = setup(&c).unwrap();
    let DesignCache::Computed { path, .. } = &fresh.apodizer_cache else {
        panic!("computed")
    };
    let path = path.clone();
    fresh.save_caches().unwrap();
    let good = std::fs::read(&path).unwrap();
    // Another configuration's design under this name.
    let mut other = cached(tmp.path());
    other.coronagraph.apodizer.candidates += 1;
    let o = setup(&other).unwrap();
    o.save_caches().unwrap();
    let DesignCache::Computed { path: opath, .. } = &o.apodizer_cache else {
        panic!("computed")
    };
    std::fs::copy(opath, &path).unwrap();
    let s = setup(&c).unwrap();
    assert!(
        reason(&s).contains("another configuration"),
        "{}",
        reason(&s)
    );
    assert_eq!(bits(&s), bits(&fresh));
    // A flipped payload byte, then a truncation.
    let mut bad = good.clone();
    let at = bad.len() - 100;
    bad[at] ^= 0x10;
    std::fs::write(&path, &bad).unwrap();
    let s = setup(&c).unwrap();
    assert!(reason(&s).contains("corrupted"), "{}", reason(&s));
    assert_eq!(bits(&s), bits(&fresh));
    std::fs::write(&path, &good[..good.len() - 8]).unwrap();
    let s = setup(&c).unwrap();
    assert!(reason(&s).contains("truncated"), "{}", reason(&s));
    std::fs::write(&path, &good).unwrap();
    assert!(matches!(
        setup(&c).unwrap().apodizer_cache,
        DesignCache::Reused
    ));
}
