//! Same configuration, same bytes: FITS files (header and data, with the same
//! `SOURCE_DATE_EPOCH` for their `DATE`), `.npy`, CSV and `summary.json` (minus timing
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
        // The one input besides the config: the FITS `DATE` card is this instant when set.
        .env("SOURCE_DATE_EPOCH", "1797552000")
        .status()
        .unwrap();
    assert!(status.success(), "{sub} failed with {threads} thread(s)");
}

/// A wall time (or a rate from one): `*_s`, `*_seconds`, `*_per_s`.
fn is_timing(key: &str) -> bool {
    key.ends_with("_s") || key.ends_with("_seconds")
}

/// `summary.json` with every timing key removed, recursively, and the run's own output folder
/// (named in messages such as the SCC cache status) replaced by `<out>`.
fn without_timings(v: serde_json::Value, out: &str) -> serde_json::Value {
    match v {
        serde_json::Value::Object(m) => serde_json::Value::Object(
            m.into_iter()
                .filter(|(k, _)| !is_timing(k))
                .map(|(k, v)| (k, without_timings(v, out)))
                .collect(),
        ),
        serde_json::Value::Array(a) => {
            serde_json::Value::Array(a.into_iter().map(|v| without_timings(v, out)).collect())
        }
        serde_json::Value::String(s) => serde_json::Value::String(s.replace(out, "<out>")),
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
        if a.join(&name).is_dir() {
            continue; // the SCC calibration cache (verified by its own tests)
        }
        let (x, y) = (
            std::fs::read(a.join(&name)).unwrap(),
            std::fs::read(b.join(&name)).unwrap(),
        );
        if n.ends_with(".json") {
            let (x, y): (serde_json::Value, serde_json::Value) = (
                serde_json::from_slice(&x).unwrap(),
                serde_json::from_slice(&y).unwrap(),
            );
            assert_eq!(
                without_timings(x, &a.to_string_lossy()),
                without_timings(y, &b.to_string_lossy()),
                "{n} differs"
            );
        } else if n.ends_with(".fits") || n.ends_with(".csv") || n.ends_with(".npy") {
            assert!(
                x == y,
                "{n} differs between {} and {}",
                a.display(),
                b.display()
            );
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

#[test]
fn lab_is_deterministic_across_runs_and_threads() {
    check(
        "lab",
        "[spot]\namplitude_rad = 0.13\nangle_deg = 1.0\ncpa = 4.0\n[speckle]\namplitude_rad = 0.064\nangle_deg = 28.7\ncpa = 2.95\n[camera]\npupil_pixels = 64\n",
    );
}

#[test]
fn coronagraph_is_deterministic_across_runs_and_threads() {
    // 64 px: at 48 px every one of the GPI pupil's top 4 eigenfunctions has a negative lobe,
    // which the apodizer design now refuses.
    check(
        "coronagraph",
        r#"
wavelength_m = 1.65e-6
pupil_pixels = 64
image_size = 256
supersampling = 2
[coronagraph]
pupil = "gpi"
[coronagraph.focal_mask]
diameter_lambda_d = 5.6
samples_per_lambda_d = 4.0
[coronagraph.apodizer]
design = "eigen"
criterion = "max-peak-throughput"
candidates = 4
[coronagraph.lyot_stop]
kind = "gpi-080m12_04"
[aberrations]
phase_rms_nm = 40.0
amplitude_rms = 0.01
n_actuators = 16
zernikes_removed = 21
seed = 3
[contrast]
bin_width_lambda_d = 1.0
max_radius_lambda_d = 20.0
"#,
    );
}

#[test]
fn scc_is_deterministic_across_runs_and_threads() {
    check("scc", include_str!("../../configs/scc-small.toml"));
}
