//! Memory estimates and the refusal: every subcommand estimates its peak memory
//! from the config before it allocates, reports it as `peak_memory_estimate_bytes` in
//! `summary.json`, and refuses (exit code 2, one line naming the parameters to reduce, no
//! output folder) when the estimate times the margin `apps::memory::MARGIN` exceeds the
//! machine's available memory or `--max-memory`.
//!
//! Checks of the accounting (no physics): the estimate against the measured peak resident set
//! of the child process (`VmHWM` of `/proc/<pid>/status`, polled), within 10% either way (the
//! band `[1 / MARGIN, MARGIN]` the refusal relies on), at a small and a larger size of every
//! experiment (`psf`, `null`, `lab`, `slopes`, `coronagraph`, `scc`), for the lab's band of
//! 1, 5 and 9 samples, the vortex and the SCC behind it; each ratio is printed (`--nocapture`). The ignored
//! `estimates_match_at_the_largest_sizes` runs the largest sizes in bounds that fit a 24 GiB
//! machine. No wall-clock limits: that a refusal or a failure comes before the compute is read
//! from the peak resident set instead (a run refused before it allocates peaks at a few MiB).

mod common;

use apps::memory::MARGIN;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// A peak resident set that no compute stage reaches: a run refused (or failed) before it
/// allocates its arrays peaks at the binary's own few MiB (6-14 MiB measured).
const BEFORE_ANY_ARRAY: u64 = 48 << 20;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(root().join("configs").join(name)).unwrap()
}

/// `config` with its top-level `key = ...` line replaced (or added) by `key = value`.
fn with(config: &str, key: &str, value: &str) -> String {
    let mut out = format!("{key} = {value}\n");
    for line in config.lines() {
        let k = line.split('=').next().unwrap_or("").trim();
        if k != key {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

struct Run {
    code: i32,
    stderr: String,
    /// Peak resident set of the child, bytes.
    max_rss: u64,
    seconds: f64,
    out: PathBuf,
    _dir: tempfile::TempDir,
}

/// `VmHWM` (the kernel's peak resident set of the process) from `/proc/<pid>/status`, bytes.
fn vm_hwm(pid: u32) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = text.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Runs `snwfc <sub> --quiet --config <config> --out <tmp>/out [extra]`, polling the child's
/// `VmHWM` every millisecond until it exits. (`wait4`'s `ru_maxrss` would not do: a child
/// started with `posix_spawn` shares this process's memory until its `exec`, and the kernel
/// keeps that high-water mark, the test harness's own, in the child's `ru_maxrss`.) `VmHWM` is
/// a high-water mark, so the last reading before the exit is the peak unless memory rises in
/// the last millisecond (every measured run ends by writing files at its peak or below it).
fn run(sub: &str, config: &str, extra: &[&str]) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    run_into(sub, config, extra, out, dir)
}

/// [`run`] into the output folder `out` (the config in `dir`).
fn run_into(sub: &str, config: &str, extra: &[&str], out: PathBuf, dir: tempfile::TempDir) -> Run {
    let cfg = dir.path().join("config.toml");
    std::fs::write(&cfg, config).unwrap();
    let t = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .args([sub, "--quiet", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .args(extra)
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(dir.path().join("stderr")).unwrap())
        .spawn()
        .unwrap();
    let pid = child.id();
    let mut max_rss = 0;
    let status = loop {
        if let Some(b) = vm_hwm(pid) {
            max_rss = max_rss.max(b);
        }
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    };
    let seconds = t.elapsed().as_secs_f64();
    Run {
        code: status.code().unwrap_or(-1),
        stderr: std::fs::read_to_string(dir.path().join("stderr")).unwrap(),
        max_rss,
        seconds,
        out,
        _dir: dir,
    }
}

fn estimate(r: &Run) -> u64 {
    let text = std::fs::read_to_string(r.out.join("summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["peak_memory_estimate_bytes"]
        .as_u64()
        .expect("peak_memory_estimate_bytes in summary.json")
}

/// The estimate within 10% of the measured peak either way: `[1 / MARGIN, MARGIN]` (the
/// refusal holds a measured peak up to [`MARGIN`] (1.1) times the estimate). Prints the ratio.
fn assert_estimate_close(sub: &str, config: &str, label: &str) {
    let (e, peak, ratio) = measured_ratio(sub, config, label);
    assert!(
        (1.0 / MARGIN..=MARGIN).contains(&ratio),
        "{label}: estimate {e} B vs measured peak {peak} B (ratio {ratio:.3})"
    );
}

/// Runs `sub` on `config` and prints its estimate, its measured peak and their ratio:
/// `(estimate, peak, ratio)`, bytes.
fn measured_ratio(sub: &str, config: &str, label: &str) -> (u64, u64, f64) {
    let r = run(sub, config, &[]);
    assert_eq!(r.code, 0, "{label}: {}", r.stderr);
    let e = estimate(&r);
    let ratio = e as f64 / r.max_rss as f64;
    eprintln!(
        "{label}: estimate {:.1} MiB, measured peak {:.1} MiB, ratio {ratio:.3}, {:.2} s",
        e as f64 / 1048576.0,
        r.max_rss as f64 / 1048576.0,
        r.seconds
    );
    (e, r.max_rss, ratio)
}

/// `base` with its top-level `image_size` and `pupil_pixels` set.
fn sized(base: &str, pupil: usize, image: usize) -> String {
    with(
        &with(base, "pupil_pixels", &pupil.to_string()),
        "image_size",
        &image.to_string(),
    )
}

/// `configs/scc-small.toml` at `pupil` px, a `4 x pupil` image and `pupil / 4` actuators.
fn scc_sized(pupil: usize) -> String {
    let base = sized(&shipped("scc-small.toml"), pupil, 4 * pupil);
    with(&base, "n_actuators", &(pupil / 4).to_string())
}

/// `configs/lab.toml` with a `pupil`-px camera.
fn lab_sized(pupil: usize) -> String {
    let base = shipped("lab.toml");
    assert!(
        base.contains("\npupil_pixels = 128 "),
        "the shipped camera is 128 px"
    );
    base.replacen(
        "\npupil_pixels = 128 ",
        &format!("\npupil_pixels = {pupil} "),
        1,
    )
}

fn assert_refused(r: &Run, needles: &[&str]) {
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert_eq!(
        r.stderr.trim_end().lines().count(),
        1,
        "one line: {}",
        r.stderr
    );
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    for n in needles {
        assert!(r.stderr.contains(n), "stderr should name {n}: {}", r.stderr);
    }
    assert!(!r.out.exists(), "no output folder on a refusal");
}

#[test]
fn max_memory_refuses_every_subcommand_before_any_output() {
    for (sub, cfg, names) in [
        ("null", "airy-ring.toml", "image_size"),
        ("psf", "psf-clear.toml", "image_size"),
        ("lab", "lab.toml", "camera.pupil_pixels"),
        ("slopes", "slopes-lab.toml", "subapertures_across"),
        ("coronagraph", "gpi-aplc.toml", "pupil_pixels"),
        ("scc", "scc-small.toml", "pupil_pixels"),
    ] {
        let r = run(sub, &shipped(cfg), &["--max-memory", "1M"]);
        assert_refused(
            &r,
            &[
                names,
                "estimated peak memory",
                "--max-memory",
                "1.0 MiB",
                "/ 1.1 =",
            ],
        );
    }
    // A limit under 1 MiB in KiB, not "0.0 MiB".
    let r = run("psf", &shipped("psf-clear.toml"), &["--max-memory", "1K"]);
    assert_refused(&r, &["at most 1.0 KiB (--max-memory) / 1.1 = 930 B"]);
}

/// The refusal keeps the margin: a limit between the estimate and 1.1x the estimate (where
/// the measured peak may be) refuses the run; 1.1x the estimate lets it through.
#[test]
fn a_limit_under_the_estimate_times_the_margin_refuses() {
    let config = shipped("slopes-lab.toml");
    let r = run("slopes", &config, &[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let e = estimate(&r);
    let tight = format!("{}", (1.05 * e as f64) as u64);
    let r = run("slopes", &config, &["--max-memory", &tight]);
    assert_refused(
        &r,
        &[
            "estimated peak memory",
            "(--max-memory) / 1.1 =",
            "the margin",
        ],
    );
    let enough = format!("{}", (MARGIN * e as f64).ceil() as u64 + 16);
    let r = run("slopes", &config, &["--max-memory", &enough]);
    assert_eq!(r.code, 0, "{}", r.stderr);
}

/// An output folder that cannot be written is a failure at run time (exit code 1, the
/// environment) found before any compute: one line naming the folder, and the peak resident
/// set of a 2048 px `psf` stays under any of its arrays (it used to compute, then fail).
#[test]
fn an_unwritable_output_folder_fails_before_the_compute() {
    let (out, dir) = common::unwritable();
    let r = run_into("psf", &shipped("psf-clear.toml"), &[], out.clone(), dir);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert_eq!(r.stderr.trim_end().lines().count(), 1, "{}", r.stderr);
    assert!(
        r.stderr
            .contains(&format!("output folder {} is not writable", out.display())),
        "{}",
        r.stderr
    );
    assert!(r.max_rss < BEFORE_ANY_ARRAY, "peak {} B", r.max_rss);
}

#[test]
fn a_limit_above_the_estimate_lets_the_run_through() {
    let r = run(
        "slopes",
        &shipped("slopes-lab.toml"),
        &["--max-memory", "1GiB"],
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(estimate(&r) < 1 << 30);
}

#[test]
fn bad_max_memory_values_are_bad_input() {
    for bad in ["0", "12X", "1.5G", "-3", "99999999999T"] {
        let arg = format!("--max-memory={bad}");
        let r = run("slopes", &shipped("slopes-lab.toml"), &[&arg]);
        assert_eq!(r.code, 2, "{bad}: {}", r.stderr);
        assert!(r.stderr.contains("--max-memory"), "{bad}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
        assert!(!r.out.exists());
    }
}

/// Config inside the documented bounds that used to abort allocating 34 GB (the
/// interaction matrix alone; the least squares holds three such matrices): refused at once by
/// the machine limit. On a machine with more memory than its estimate the same refusal is
/// checked through a 24 GiB `--max-memory`.
#[test]
fn the_34_gb_scc_config_is_refused_at_once() {
    let config = "pupil_pixels = 1024\nimage_size = 4096\nn_actuators = 128\n";
    let needs = 3 * 34_000_000_000u64;
    let available = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        })
        .map(|kb| kb * 1024);
    let extra: &[&str] = match available {
        Some(a) if a < needs => &[],
        _ => &["--max-memory", "24G"],
    };
    let r = run("scc", config, extra);
    assert_refused(
        &r,
        &[
            "n_actuators",
            "pupil_pixels",
            "image_size",
            "estimated peak memory",
        ],
    );
    // Refused before any array (no wall-clock limit: a loaded machine can take any time).
    assert!(r.max_rss < BEFORE_ANY_ARRAY, "peak {} B", r.max_rss);
    eprintln!("refused in {:.3} s: {}", r.seconds, r.stderr.trim_end());
}

#[test]
fn null_estimate_matches_the_measured_peak_at_1024_and_2048() {
    let base = shipped("airy-ring.toml");
    assert_estimate_close("null", &with(&base, "image_size", "1024"), "null 1024");
    assert_estimate_close("null", &base, "null 2048");
}

#[test]
fn psf_estimate_matches_the_measured_peak_at_1024_and_4096() {
    let base = shipped("psf-clear.toml");
    assert_estimate_close("psf", &with(&base, "image_size", "1024"), "psf 1024");
    assert_estimate_close("psf", &with(&base, "image_size", "4096"), "psf 4096");
}

#[test]
fn slopes_estimate_matches_the_measured_peak_at_two_lattices() {
    // Not the shipped 29 subapertures: there the arrays are a few PNG canvases and the peak is
    // the binary's baseline, which differs from one subcommand to the next by 1-2 MiB.
    let base = shipped("slopes-lab.toml");
    let lattice = |n: &str, i: &str| {
        with(
            &with(&base, "subapertures_across", n),
            "lattice_intervals",
            i,
        )
    };
    assert_estimate_close("slopes", &lattice("128", "16"), "slopes 128 x 16");
    assert_estimate_close("slopes", &lattice("256", "32"), "slopes 256 x 32");
}

#[test]
fn lab_estimate_matches_the_measured_peak_at_128_and_256() {
    assert_estimate_close("lab", &shipped("lab.toml"), "lab 128");
    assert_estimate_close("lab", &lab_sized(256), "lab 256");
}

#[test]
fn coronagraph_estimate_matches_the_measured_peak_at_two_sizes() {
    // At 128 px the apodizer design (949 blocked samples, independent of the pupil) is the
    // peak; at 512 px the writing stage.
    let base = shipped("gpi-aplc.toml");
    assert_estimate_close(
        "coronagraph",
        &sized(&base, 128, 512),
        "coronagraph 128 / 512",
    );
    assert_estimate_close(
        "coronagraph",
        &sized(&base, 512, 2048),
        "coronagraph 512 / 2048",
    );
    assert_estimate_close(
        "coronagraph",
        &shipped("gpi-vortex.toml"),
        "vortex 253 / 1012",
    );
    // The FQPM on the instrument's band path, without the comparison APLC.
    let fqpm = shipped("gpi-vortex.toml")
        .replacen("\nkind = \"vortex\"", "\nkind = \"fqpm\"", 1)
        .replacen("\ncompare_aplc = true", "\ncompare_aplc = false", 1);
    assert!(
        fqpm.contains("\nkind = \"fqpm\""),
        "the shipped vortex config names its kind"
    );
    assert_estimate_close("coronagraph", &fqpm, "fqpm 253 / 1012");
}

#[test]
fn coronagraph_estimate_follows_its_band() {
    // A `[bandpass]` adds the reference and the two cubes (3 (K + 1) images) and the band
    // coronagraph's own arrays above the monochromatic images; the estimate counted none of
    // it (94 MiB estimated against 284 MiB measured for 5 samples, APLC at GPI size).
    let band = "\n[bandpass]\nfractional_width = 0.1\nsamples = 3\n";
    let aplc = format!("{}{band}", shipped("gpi-aplc.toml"));
    assert_estimate_close(
        "coronagraph",
        &aplc,
        "coronagraph 253 / 1012, 3-sample band",
    );
    let vortex = format!("{}{band}", shipped("gpi-vortex.toml"));
    assert_estimate_close(
        "coronagraph",
        &vortex,
        "vortex 253 / 1012 with its comparison APLC, 3-sample band",
    );
}

#[test]
fn scc_estimate_matches_the_measured_peak_at_two_sizes() {
    // Not the shipped 64-px config: there the peak is the writing stage's PNG panels over the
    // binary's baseline; from 96 px on the least squares' matrices dominate.
    assert_estimate_close("scc", &scc_sized(96), "scc 96 px / 24 actuators");
    assert_estimate_close("scc", &scc_sized(128), "scc 128 px / 32 actuators");
    // Behind a vortex, the general Lyot path on the grid padded for the reference hole: at
    // 64 px the calibration's fill (two threads' scratch, the coronagraph's own included) is
    // the peak. No cache, so the aberrations are made in both runs.
    assert_estimate_close("scc", &scc_vortex(64), "scc behind a vortex, 64 px");
}

/// [`scc_sized`] behind a vortex, without the cache.
fn scc_vortex(pupil: usize) -> String {
    let config = scc_sized(pupil);
    format!("kind = \"vortex\"\n{config}\n[cache]\nenabled = false\n")
}

/// The largest sizes in bounds that fit a 24 GiB machine with about 30% to spare (or that
/// run in about two minutes, where that is smaller), each estimate within 10% of the measured
/// peak: `psf` and `null` at their largest image (8192 px, about 2 GiB), `slopes` at its
/// largest lattice (256 subapertures of 64 intervals, 2 GiB), the lab at its largest camera
/// (1024 px, 0.8 GiB); the coronagraph (its 2048-px pupil on an 8192-px image, 5.4 GiB) and
/// the SCC (256 px, 6.4 GiB) at the largest that run in about two minutes on two cores, and
/// the SCC behind a vortex at its second size (96 px, about a minute). Not in
/// the default run (`cargo test --release --workspace --test memory -- --ignored --nocapture`).
#[test]
#[ignore = "multi-GiB runs, minutes each"]
fn estimates_match_at_the_largest_sizes() {
    let psf = shipped("psf-clear.toml");
    assert_estimate_close("psf", &with(&psf, "image_size", "8192"), "psf 8192");
    let null = shipped("airy-ring.toml");
    assert_estimate_close("null", &with(&null, "image_size", "8192"), "null 8192");
    let slopes = shipped("slopes-lab.toml");
    let slopes = with(
        &with(&slopes, "subapertures_across", "256"),
        "lattice_intervals",
        "64",
    );
    assert_estimate_close("slopes", &slopes, "slopes 256 x 64");
    assert_estimate_close("lab", &lab_sized(LAB_LARGEST), "lab largest");
    let aplc = shipped("gpi-aplc.toml");
    let (p, n) = CORONAGRAPH_LARGEST;
    assert_estimate_close("coronagraph", &sized(&aplc, p, n), "coronagraph largest");
    assert_estimate_close("scc", &scc_sized(SCC_LARGEST), "scc largest");
    assert_estimate_close("scc", &scc_vortex(96), "scc behind a vortex, 96 px (56 s)");
}

/// The lab's camera pupil in [`estimates_match_at_the_largest_sizes`] (its bound).
const LAB_LARGEST: usize = 1024;
/// The coronagraph's pupil (its bound) and image in [`estimates_match_at_the_largest_sizes`].
const CORONAGRAPH_LARGEST: (usize, usize) = (2048, 8192);
/// The SCC pupil in [`estimates_match_at_the_largest_sizes`] (`4 x` its image, a quarter of it
/// in actuators).
const SCC_LARGEST: usize = 256;

/// The lab's estimate counts its `[bandpass]` (`LabConfig::band`): within 10% of the
/// measured peak at 1, 5 and 9 samples of `configs/lab-broadband.toml` (128 px, 10% band), and
/// `--max-memory` between the 1- and the 9-sample estimates refuses the 9-sample run and lets
/// the 1-sample one through.
#[test]
fn the_lab_estimate_follows_its_band() {
    let samples = |n: &str| {
        let base = shipped("lab-broadband.toml");
        assert!(
            base.contains("\nsamples = 5 "),
            "the shipped band has 5 samples"
        );
        base.replacen("\nsamples = 5 ", &format!("\nsamples = {n} "), 1)
    };
    for n in ["1", "5", "9"] {
        assert_estimate_close("lab", &samples(n), &format!("lab, {n}-sample band"));
    }
    let r = run("lab", &samples("9"), &["--max-memory", "100M"]);
    assert_refused(
        &r,
        &[
            "camera.pupil_pixels",
            "estimated peak memory",
            "--max-memory",
        ],
    );
    let r = run("lab", &samples("1"), &["--max-memory", "100M"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
}

/// Unreachable bound: `coronagraph` accepted pupils its screen stage refused. The
/// largest image with the largest pupil now passes validation and is refused by the memory
/// check (its message, at once), never by an inner constructor after seconds of work; one
/// pixel more pupil is refused by validation.
#[test]
fn the_largest_coronagraph_sizes_reach_the_memory_check_not_an_inner_limit() {
    let base = shipped("gpi-aplc.toml");
    let big = with(&with(&base, "pupil_pixels", "2048"), "image_size", "16384");
    let r = run("coronagraph", &big, &["--max-memory", "1G"]);
    assert_refused(&r, &["estimated peak memory", "--max-memory"]);
    // Refused before any array, never by an inner constructor (no wall-clock limit).
    assert!(r.max_rss < BEFORE_ANY_ARRAY, "peak {} B", r.max_rss);
    let r = run("coronagraph", &with(&big, "pupil_pixels", "2050"), &[]);
    assert_refused(&r, &["pupil_pixels = 2050", "[8, 2048]"]);
}
