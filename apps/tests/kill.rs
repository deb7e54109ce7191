//! Crash safety: a run killed with SIGKILL at any moment never
//! leaves a truncated or invalid file under a final name in its output folder, its
//! calibration cache included. Every writer writes a temporary dot-file
//! (`.<name>.<host>.<pid>.<serial>.tmp`, `optics_core::atomic`) in the same folder, fsyncs it, renames it and fsyncs the folder, so the temporaries are the only
//! partial files; the first trial of each command that leaves one in its output folder is
//! run again into that folder, which must end with none there.
//!
//! For each of `null` (at the paper's 2048 size: 64 MiB of FITS, so writing is a quarter of
//! the run), `coronagraph` and `scc` (with its calibration cache), one unkilled run is timed
//! first (the faster of two) while the output folder is watched; the kill moments are then
//! spread over that whole duration (one in each of `STRATA` equal slices, at a seeded random
//! point of it), plus one at the middle of each temporary's lifetime seen in the timed run (the
//! write phase), plus `WATCHED` trials killed the moment a temporary appears in the folder
//! (on a quiet machine the write phase is a few ms and timed moments miss it). A trial counts
//! as killed while running when its exit status is SIGKILL (one that ended by itself must have
//! succeeded). The test asserts that at least half of each command's trials were killed while
//! running and that at least one trial left a temporary behind (so the writes were really
//! interrupted), and it prints the counts.
//! Every file under a final name must parse (FITS header and data, PNG decoded, JSON, CSV of
//! numbers, the cache verified against its key); a file of any other kind fails the test.

use ndarray::ArrayD;
use num_complex::Complex64;
use std::collections::HashMap;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Kill moments spread evenly over the timed run, per command.
const STRATA: usize = 8;

/// Trials per command killed at the first temporary file seen (the write phase itself).
const WATCHED: usize = 3;

const NULL: &str = "image_size = 2048\nbeam_ratio = 4.0\nsupersampling = 4\n[spot]\namplitude_rad = 0.13\nangle_deg = 1.0\ncpa = 4.0\n[speckle]\namplitude_rad = 0.064\nangle_deg = 28.7\ncpa = 2.95\n";

const CORONAGRAPH: &str = include_str!("common/coronagraph-small.toml");

const SCC: &str = include_str!("../../configs/scc-small.toml");

fn spawn(sub: &str, cfg: &Path, out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .args([sub, "--quiet", "--config"])
        .arg(cfg)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Every file under `dir` and its sub-folders (the cache folder).
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut all = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                all.extend(files(&p));
            } else {
                all.push(p);
            }
        }
    }
    all
}

fn is_temporary(p: &Path) -> bool {
    let name = p.file_name().unwrap().to_string_lossy();
    name.starts_with('.') && name.ends_with(".tmp")
}

/// Runs once unkilled while watching `out`; returns the duration and the middle of each
/// temporary's lifetime as seen by the watcher (seconds from the start).
fn timed_run(sub: &str, cfg: &Path, out: &Path) -> (f64, Vec<f64>) {
    let t0 = Instant::now();
    let mut child = spawn(sub, cfg, out);
    let mut seen: HashMap<PathBuf, (f64, f64)> = HashMap::new();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        let t = t0.elapsed().as_secs_f64();
        for p in files(out).into_iter().filter(|p| is_temporary(p)) {
            seen.entry(p).or_insert((t, t)).1 = t;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    assert!(status.success(), "the unkilled {sub} run failed");
    let mut middles: Vec<f64> = seen.values().map(|(a, b)| 0.5 * (a + b)).collect();
    middles.sort_by(f64::total_cmp);
    (t0.elapsed().as_secs_f64(), middles)
}

fn check_fits(name: &str, bytes: &[u8]) {
    assert!(
        !bytes.is_empty() && bytes.len() % 2880 == 0,
        "{name}: truncated FITS ({} bytes)",
        bytes.len()
    );
    let parsed = fitsio_pure::hdu::parse_fits(bytes)
        .unwrap_or_else(|e| panic!("{name}: invalid FITS {e:?}"));
    let hdu = &parsed.hdus[0];
    let axis = |k: &str| {
        hdu.cards
            .iter()
            .find(|c| c.keyword_str() == k)
            .and_then(|c| match c.value {
                Some(fitsio_pure::value::Value::Integer(v)) => Some(v as usize),
                _ => None,
            })
            .unwrap_or_else(|| panic!("{name}: no {k}"))
    };
    let data = fitsio_pure::image::read_image_physical(bytes, hdu)
        .unwrap_or_else(|e| panic!("{name}: bad data {e:?}"));
    assert_eq!(
        data.len(),
        axis("NAXIS1") * axis("NAXIS2"),
        "{name}: data size"
    );
    assert!(
        data.iter().all(|v| v.is_finite()),
        "{name}: non-finite pixel"
    );
}

fn check_csv(name: &str, bytes: Vec<u8>) {
    let text = String::from_utf8(bytes).unwrap_or_else(|_| panic!("{name}: not UTF-8"));
    assert!(text.ends_with('\n'), "{name}: truncated CSV");
    let mut lines = text.lines();
    let cols = lines.next().unwrap().split(',').count();
    for l in lines {
        let fields: Vec<&str> = l.split(',').collect();
        assert_eq!(fields.len(), cols, "{name}: ragged CSV line {l:?}");
        for f in fields {
            f.parse::<f64>()
                .unwrap_or_else(|_| panic!("{name}: {f:?} is not a number"));
        }
    }
}

/// Checks one file left by a killed run; returns whether it is a temporary.
fn check_file(path: &Path, cache_key: Option<&scc::cache::CacheKey>) -> bool {
    if is_temporary(path) {
        return true; // an interrupted write: never under a final name
    }
    let name = path.file_name().unwrap().to_string_lossy().to_string();
    let bytes = std::fs::read(path).unwrap();
    match path.extension().and_then(|e| e.to_str()) {
        Some("fits") => check_fits(&name, &bytes),
        Some("png") => {
            let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
                .unwrap_or_else(|e| panic!("{name}: invalid PNG {e}"));
            assert!(img.width() > 0 && img.height() > 0, "{name}: empty PNG");
        }
        Some("json") => {
            serde_json::from_slice::<serde_json::Value>(&bytes)
                .unwrap_or_else(|e| panic!("{name}: invalid JSON {e}"));
        }
        Some("csv") => check_csv(&name, bytes),
        Some("npy") => {
            // Real images (float64) or complex fields (complex128).
            let real = ndarray_npy::ReadNpyExt::read_npy(&bytes[..]).map(|_: ArrayD<f64>| ());
            real.or_else(|_| {
                ndarray_npy::ReadNpyExt::read_npy(&bytes[..]).map(|_: ArrayD<Complex64>| ())
            })
            .unwrap_or_else(|e| panic!("{name}: invalid .npy {e}"));
        }
        Some("bin") if name.starts_with("aplc-apodizer-") => {
            snwfc::super_nyquist::apodizer_cache::verify(path)
                .unwrap_or_else(|e| panic!("{name}: invalid apodizer design cache: {e}"));
        }
        Some("bin") if name.starts_with("scc-aberrations-") => {
            snwfc::super_nyquist::aberration_cache::verify(path)
                .unwrap_or_else(|e| panic!("{name}: invalid aberrations cache: {e}"));
        }
        Some("bin") => {
            let key = cache_key.unwrap_or_else(|| panic!("{name}: a cache file outside scc"));
            scc::cache::from_bytes(&bytes, key, &name)
                .unwrap_or_else(|e| panic!("{name}: invalid calibration cache: {e}"));
        }
        _ => panic!(
            "{}: a file of unknown kind under a final name",
            path.display()
        ),
    }
    false
}

/// Kill trials of one command; returns (trials, killed while running, trials that left a
/// temporary).
fn trials(sub: &str, config: &str, seed: u64) -> (usize, usize, usize) {
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(&cfg, config).unwrap();
    let key = (sub == "scc").then(|| {
        toml::from_str::<snwfc::super_nyquist::SccConfig>(config)
            .unwrap()
            .calibration_key()
    });
    // The faster of two timed runs: the load of a shared machine swings between runs, and kill
    // moments past the end of a run test nothing.
    let (duration, middles) = (0..2)
        .map(|i| timed_run(sub, &cfg, &dir.path().join(format!("timed{i}"))))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    // The files of a whole run (its output folder's top level): a killed run that has written
    // summary.json has written all of them (summary.json goes last).
    let whole: Vec<std::ffi::OsString> = std::fs::read_dir(dir.path().join("timed0"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_file() && !is_temporary(&e.path()))
        .map(|e| e.file_name())
        .collect();
    assert!(
        whole.iter().any(|n| n == "summary.json"),
        "{sub}: {whole:?}"
    );
    let mut state = seed;
    let mut moments: Vec<f64> = (0..STRATA)
        .map(|k| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            duration * (k as f64 + u) / STRATA as f64
        })
        .collect();
    moments.extend(&middles);
    let (mut killed, mut left_temporary, mut cache_temporaries) = (0, 0, 0);
    let mut rerun = false;
    let mut finish = |trial: &str, mut child: Child, out: &Path| {
        let _ = child.kill(); // SIGKILL on Unix
        let status = child.wait().unwrap();
        if status.signal() == Some(9) {
            killed += 1;
        } else {
            assert!(
                status.success(),
                "{sub}: trial {trial} ended by itself and failed"
            );
        }
        if out.join("summary.json").is_file() {
            for n in &whole {
                assert!(
                    out.join(n).is_file(),
                    "{sub}: trial {trial} has summary.json but not {n:?}"
                );
            }
        }
        let mut temporary = false;
        for f in files(out) {
            let t = check_file(&f, key.as_ref());
            temporary |= t;
            cache_temporaries += usize::from(t && f.parent().is_some_and(|d| d.ends_with("cache")));
        }
        left_temporary += usize::from(temporary);
        // The next run into the folder removes the killed run's temporaries there.
        let top = |out: &Path| {
            std::fs::read_dir(out)
                .map(|d| d.flatten().filter(|e| is_temporary(&e.path())).count())
                .unwrap_or(0)
        };
        if !rerun && top(out) > 0 {
            rerun = true;
            assert!(
                spawn(sub, &cfg, out).wait().unwrap().success(),
                "{sub}: rerun"
            );
            assert_eq!(top(out), 0, "{sub}: trial {trial} rerun left a temporary");
        }
    };
    for (trial, at) in moments.iter().enumerate() {
        let out = dir.path().join(format!("out{trial}"));
        let child = spawn(sub, &cfg, &out);
        std::thread::sleep(Duration::from_secs_f64(*at));
        finish(&trial.to_string(), child, &out);
    }
    // Kills at the first temporary seen: a quiet machine writes through the page cache so fast
    // that the write phase is a few ms, which timed kill moments miss from run to run; these
    // trials kill while a writer is between creating its temporary and renaming it.
    for w in 0..WATCHED {
        let out = dir.path().join(format!("watched{w}"));
        let mut child = spawn(sub, &cfg, &out);
        let deadline = Instant::now() + Duration::from_secs_f64(3.0 * duration + 2.0);
        while Instant::now() < deadline
            && child.try_wait().unwrap().is_none()
            && !files(&out).iter().any(|p| is_temporary(p))
        {
            std::thread::sleep(Duration::from_micros(100));
        }
        finish(&format!("watched {w}"), child, &out);
    }
    let trials = moments.len() + WATCHED;
    eprintln!(
        "kill test {sub}: unkilled run {duration:.2} s, {} temporaries seen; {} trials, {killed} \
         killed while running, {left_temporary} left a temporary ({cache_temporaries} of the \
         calibration cache)",
        middles.len(),
        trials
    );
    assert!(
        2 * killed >= trials,
        "{sub}: only {killed} of {trials} trials were killed while running"
    );
    (trials, killed, left_temporary)
}

#[test]
fn sigkill_at_any_moment_leaves_only_valid_files() {
    let mut total = (0, 0, 0);
    for (sub, config, seed) in [
        ("null", NULL, 0x5eed),
        ("coronagraph", CORONAGRAPH, 0xc0de),
        ("scc", SCC, 0x5cc),
    ] {
        let (n, k, t) = trials(sub, config, seed);
        total = (total.0 + n, total.1 + k, total.2 + t);
    }
    eprintln!(
        "kill test: {} trials, {} killed while running, {} left a temporary behind",
        total.0, total.1, total.2
    );
    assert!(
        total.2 >= 1,
        "no trial was killed in the middle of a write: the test did not test the writers"
    );
}
