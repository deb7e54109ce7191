//! Shared helpers of the CLI integration tests: run `snwfc` on a config text, and check the
//! bad-input contract (exit code 2, one stderr line naming the field, no panic, no output).

#![allow(dead_code)] // each test binary uses some of these helpers

use std::path::Path;
use std::process::Command;

/// The paper's Table 1 Airy-ring spot and its speckle, as the TOML tables `[spot]` and
/// `[speckle]` (a macro, so that `concat!` builds the test configs as constants).
#[allow(unused_macros)] // each test binary uses some of these helpers
macro_rules! table1_spot_and_speckle {
    () => {
        "[spot]
amplitude_rad = 0.13
angle_deg = 1.0
cpa = 4.0
[speckle]
amplitude_rad = 0.064
angle_deg = 28.7
cpa = 2.95
"
    };
}
#[allow(unused_imports)]
pub(crate) use table1_spot_and_speckle;

/// The `snwfc <sub> --quiet --config <config> --out <out>` command, with a fixed
/// `SOURCE_DATE_EPOCH` (the FITS `DATE` card), so that two runs write the same bytes.
pub fn snwfc(sub: &str, config: &Path, out: &Path) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_snwfc"));
    cmd.args([sub, "--quiet", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .env("SOURCE_DATE_EPOCH", "1797552000");
    cmd
}

/// Writes `config` to `dir/config.toml` and returns that path.
pub fn write_config(dir: &Path, config: &str) -> std::path::PathBuf {
    let cfg = dir.join("config.toml");
    std::fs::write(&cfg, config).unwrap();
    cfg
}

/// Writes `config` to `dir/config.toml`, runs `snwfc <sub>` on it with `--out out`; returns the
/// exit code (-1 when killed), stdout and stderr.
pub fn run_to(sub: &str, config: &str, dir: &Path, out: &Path) -> (i32, String, String) {
    let out = snwfc(sub, &write_config(dir, config), out)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// [`run_to`] with the output folder `dir/out`.
pub fn run(sub: &str, config: &str, dir: &Path) -> (i32, String, String) {
    run_to(sub, config, dir, &dir.join("out"))
}

/// Asserts the error contract on stderr: one line starting `snwfc: error: ` that contains
/// `needle`, and no panic.
pub fn assert_one_line_error(err: &str, needle: &str) {
    assert!(err.starts_with("snwfc: error: "), "{needle}: {err}");
    assert!(err.contains(needle), "stderr should name {needle}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// Asserts that `config` is rejected: exit code 2, one stderr line containing `needle`, no
/// panic, nothing on stdout, no output folder.
pub fn assert_rejected(sub: &str, config: &str, needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let (code, stdout, err) = run(sub, config, dir.path());
    assert_eq!(code, 2, "exit code for {needle}: {err}");
    assert_one_line_error(&err, needle);
    assert!(stdout.is_empty());
    assert!(!dir.path().join("out").exists(), "no output on bad input");
}

/// [`assert_rejected`] for each edit `(from, to, needle)` of `base` (`from` must occur in it).
pub fn assert_edits_rejected(sub: &str, base: &str, edits: &[(&str, &str, &str)]) {
    for &(from, to, needle) in edits {
        assert!(base.contains(from), "{from:?} is not in the base config");
        assert_rejected(sub, &base.replacen(from, to, 1), needle);
    }
}

/// A folder no one can write into, kept alive by the returned temporary folder: a read-only
/// folder, or, where this process writes regardless of modes (root), `/proc/1` (procfs takes
/// no new file).
pub fn unwritable() -> (std::path::PathBuf, tempfile::TempDir) {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let ro = dir.path().join("read-only");
    std::fs::create_dir(&ro).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    if std::fs::write(ro.join("probe"), b"").is_err() {
        return (ro, dir);
    }
    (std::path::PathBuf::from("/proc/1"), dir)
}

/// Asserts that every file of `names` (separated by white space) exists in `out`.
pub fn assert_files(out: &Path, names: &str) {
    for f in names.split_whitespace() {
        assert!(out.join(f).is_file(), "missing {f}");
    }
}

/// Runs `sub` on `config` in a new temporary folder, asserts it succeeds, and returns the folder
/// (kept alive by the caller) and its `out` subfolder.
pub fn run_ok(sub: &str, config: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = run(sub, config, dir.path());
    assert_eq!(code, 0, "{sub}: {err}");
    let out = dir.path().join("out");
    (dir, out)
}

/// The parsed `out/summary.json`.
pub fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// Asserts that the JSON object `value` has every key of `keys`.
pub fn assert_keys(value: &serde_json::Value, keys: &[&str]) {
    for key in keys {
        assert!(value.get(key).is_some(), "summary lacks {key}");
    }
}

/// Runs `sub` on `config` twice into two folders and asserts the files `names` are the same
/// bytes (same seed, same bytes).
pub fn assert_reproducible(sub: &str, config: &str, names: &str) {
    let (_a, first) = run_ok(sub, config);
    let (_b, second) = run_ok(sub, config);
    assert_same_files(&first, &second, names);
}

/// Asserts that the files `names` (separated by white space) hold the same bytes in `a` and `b`.
pub fn assert_same_files(a: &Path, b: &Path, names: &str) {
    for f in names.split_whitespace() {
        let x = std::fs::read(a.join(f)).unwrap();
        let y = std::fs::read(b.join(f)).unwrap();
        assert!(x == y, "{f} differs between the two runs");
    }
}

/// Decodes the PNG at `path` with the `image` crate and asserts its pixel size is `size` and
/// that it holds at least `min_colours` distinct colours (a rendered plot or colour map, not a
/// blank or one-colour canvas).
pub fn assert_png(path: &Path, size: (u32, u32), min_colours: usize) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: cannot decode the PNG: {e}", path.display()))
        .to_rgb8();
    assert_eq!(img.dimensions(), size, "{}: PNG size", path.display());
    let colours: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    assert!(
        colours.len() >= min_colours,
        "{}: {} distinct colours",
        path.display(),
        colours.len()
    );
}

/// The pixel size of an image PNG of an `n x n` array (apps' `image_png_bytes`: the display side
/// is `n` clamped to [560, 800], plus 240 x 90 for the axes and the colour bar).
pub fn image_png_size(n: usize) -> (u32, u32) {
    let side = n.clamp(560, 800) as u32;
    (side + 240, side + 90)
}

/// The pixel size of a line-plot PNG (apps' `line_png_bytes`).
pub const LINE_PNG_SIZE: (u32, u32) = (900, 600);

/// Reads the first HDU of the FITS file at `path`: `(NAXIS2 rows, NAXIS1 columns, row-major
/// physical values)`.
pub fn read_fits(path: &Path) -> (usize, usize, Vec<f64>) {
    let bytes = std::fs::read(path).unwrap();
    let parsed = fitsio_pure::hdu::parse_fits(&bytes)
        .unwrap_or_else(|e| panic!("{}: invalid FITS {e:?}", path.display()));
    let hdu = &parsed.hdus[0];
    let data = fitsio_pure::image::read_image_physical(&bytes, hdu).unwrap();
    let head = String::from_utf8_lossy(&bytes[..2880]).to_string();
    let axis = |key: &str| -> usize {
        let card = head
            .as_bytes()
            .chunks(80)
            .map(|c| String::from_utf8_lossy(c).to_string())
            .find(|c| c.starts_with(key))
            .unwrap_or_else(|| panic!("{}: no {key}", path.display()));
        card[10..30].trim().parse().unwrap()
    };
    let (cols, rows) = (axis("NAXIS1  "), axis("NAXIS2  "));
    assert_eq!(data.len(), rows * cols);
    (rows, cols, data)
}

/// The primary HDU of the FITS file at `path`: its header cards (keyword -> value) and its
/// data in physical units (the wavelength-cube tests read `NAXIS3`, `CTYPE3`, ... from these).
pub fn read_fits_cards(
    path: &Path,
) -> (
    std::collections::HashMap<String, fitsio_pure::value::Value>,
    Vec<f64>,
) {
    let bytes = std::fs::read(path).unwrap();
    let fits = fitsio_pure::hdu::parse_fits(&bytes).unwrap();
    let hdu = &fits.hdus[0];
    let cards = hdu
        .cards
        .iter()
        .filter_map(|c| Some((c.keyword_str().to_string(), c.value.clone()?)))
        .collect();
    (
        cards,
        fitsio_pure::image::read_image_physical(&bytes, hdu).unwrap(),
    )
}

/// A numeric header value as `f64` (integers widened).
pub fn card_float(v: &fitsio_pure::value::Value) -> f64 {
    use fitsio_pure::value::Value;
    match v {
        Value::Float(v) => *v,
        Value::Integer(v) => *v as f64,
        other => panic!("not a number: {other:?}"),
    }
}
