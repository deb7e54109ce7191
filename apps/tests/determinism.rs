//! Same configuration, same bytes (issue 7): FITS data and `summary.json` (minus timing
//! fields) are identical across runs and across rayon thread counts, for each subcommand at a
//! small size.

use std::path::Path;
use std::process::Command;

fn run(sub: &str, config: &Path, out: &Path, threads: &str) {
    let status = Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .args([sub, "--quiet", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .env("RAYON_NUM_THREADS", threads)
        .status()
        .unwrap();
    assert!(status.success(), "{sub} failed with {threads} thread(s)");
}

/// `summary.json` with every key ending in `_s` (wall times) removed, recursively.
fn without_timings(v: serde_json::Value) -> serde_json::Value {
    match v {
        serde_json::Value::Object(m) => serde_json::Value::Object(
            m.into_iter()
                .filter(|(k, _)| !k.ends_with("_s") && k != "stage_times_s")
                .map(|(k, v)| (k, without_timings(v)))
                .collect(),
        ),
        serde_json::Value::Array(a) => {
            serde_json::Value::Array(a.into_iter().map(without_timings).collect())
        }
        other => other,
    }
}

fn assert_same_outputs(a: &Path, b: &Path) {
    let mut names: Vec<_> = std::fs::read_dir(a)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert!(!names.is_empty());
    for name in names {
        let n = name.to_string_lossy().to_string();
        let (x, y) = (
            std::fs::read(a.join(&name)).unwrap(),
            std::fs::read(b.join(&name)).unwrap(),
        );
        if n.ends_with(".json") {
            let (x, y): (serde_json::Value, serde_json::Value) = (
                serde_json::from_slice(&x).unwrap(),
                serde_json::from_slice(&y).unwrap(),
            );
            assert_eq!(without_timings(x), without_timings(y), "{n} differs");
        } else if n.ends_with(".fits") || n.ends_with(".csv") {
            assert!(x == y, "{n} differs between runs");
        }
    }
}

fn check(sub: &str, config: &str) {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(&cfg, config).unwrap();
    let (one, two, again) = (
        dir.path().join("t1"),
        dir.path().join("t2"),
        dir.path().join("t2b"),
    );
    run(sub, &cfg, &one, "1");
    run(sub, &cfg, &two, "2");
    run(sub, &cfg, &again, "2");
    assert_same_outputs(&one, &two);
    assert_same_outputs(&two, &again);
}

#[test]
fn null_is_deterministic_across_runs_and_threads() {
    check(
        "null",
        "image_size = 256\nbeam_ratio = 4.0\nsupersampling = 4\n[spot]\namplitude_rad = 0.13\nangle_deg = 1.0\ncpa = 4.0\n[speckle]\namplitude_rad = 0.064\nangle_deg = 28.7\ncpa = 2.95\n[scan]\nmax_alternations = 3\n",
    );
}

#[test]
fn psf_is_deterministic_across_runs_and_threads() {
    check(
        "psf",
        "image_size = 256\nbeam_ratio = 8.0\nsupersampling = 4\n[[sine_waves]]\namplitude_rad = 0.2\nangle_deg = 30.0\ncpa = 5.0\n",
    );
}
