//! `snwfc sweep` end to end on the shipped CI spec
//! `configs/sweeps/psf-small.toml` (8 PSF cases of a fraction of a second): a killed sweep
//! restarted runs only the missing cases and writes the table of an uninterrupted run, byte for
//! byte; the shards merged give the serial table; the table's rows are the case folders'
//! summaries; bad specs are refused with one line and exit code 2, before any folder exists.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn spec() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sweeps/psf-small.toml")
}

fn sweep(args: &[&str]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_snwfc"));
    cmd.arg("sweep")
        .args(args)
        .env("SOURCE_DATE_EPOCH", "1797552000");
    cmd
}

fn ok(o: Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn run(out: &Path, extra: &[&str]) -> String {
    let spec = spec();
    let mut args = vec![
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    ok(sweep(&args).output().unwrap())
}

fn read(p: PathBuf) -> Vec<u8> {
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_killed_sweep_resumes_the_missing_cases_and_writes_the_same_table() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    assert!(run(&whole, &[]).contains("8 cases (8 run now, 0 already done)"));
    // Killed as soon as its first case folder is complete.
    let killed = dir.path().join("killed");
    let spec = spec();
    let mut child = sweep(&[
        "--quiet",
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        killed.to_str().unwrap(),
    ])
    .spawn()
    .unwrap();
    let cases = killed.join("cases");
    // Finished cases only: a case runs in a `.<hash>....tmp` folder renamed when complete, and
    // its files (summary.json among them) are written in parallel, so a temporary folder can
    // hold summary.json before the case is done.
    let done = || {
        std::fs::read_dir(&cases).map_or(0, |d| {
            d.flatten()
                .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
                .filter(|e| e.path().join("summary.json").is_file())
                .count()
        })
    };
    while done() == 0 && child.try_wait().unwrap().is_none() {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().ok();
    child.wait().unwrap();
    let before = done();
    assert!(before >= 1);
    let said = run(&killed, &[]);
    assert!(
        said.contains(&format!("({} run now, {before} already done)", 8 - before)),
        "{said}"
    );
    for f in ["results.csv", "results.parquet", "groups.csv", "groups.md"] {
        assert_eq!(read(killed.join(f)), read(whole.join(f)), "{f}");
    }
    // Run again: nothing to do, the same bytes.
    assert!(run(&killed, &[]).contains("(0 run now, 8 already done)"));
    assert_eq!(
        read(killed.join("results.csv")),
        read(whole.join("results.csv"))
    );
    // Four plots: two metrics against each of the two parameters.
    assert_eq!(std::fs::read_dir(whole.join("plots")).unwrap().count(), 4);
}

#[test]
fn shards_merged_are_the_serial_table_and_rows_are_the_case_summaries() {
    let dir = tempfile::tempdir().unwrap();
    let serial = dir.path().join("serial");
    run(&serial, &["--quiet"]);
    let shards: Vec<PathBuf> = (1..=3).map(|k| dir.path().join(format!("s{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        run(d, &["--quiet", "--shard", &format!("{}/3", k + 1)]);
    }
    // Shard 2 of 3 holds cases 1, 4, 7.
    let slice = String::from_utf8(read(shards[1].join("shard-2-of-3.csv"))).unwrap();
    let first: Vec<&str> = slice.lines().skip(1).map(|l| &l[..2]).collect();
    assert_eq!(first, ["1,", "4,", "7,"]);
    let merged = dir.path().join("merged");
    let mut args = vec!["merge", "--quiet", "--out", merged.to_str().unwrap()];
    args.extend(shards.iter().map(|d| d.to_str().unwrap()));
    ok(sweep(&args).output().unwrap());
    for f in ["results.csv", "results.parquet", "groups.csv"] {
        assert_eq!(read(merged.join(f)), read(serial.join(f)), "{f}");
    }
    // A merge with a shard missing fails at run time, naming how many cases are missing.
    let o = sweep(&["merge", shards[0].to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    common::assert_one_line_error(
        &String::from_utf8_lossy(&o.stderr),
        "5 of 8 cases are missing",
    );
    // Each row's peak is its case folder's summary (the table reads, it does not recompute).
    let csv = String::from_utf8(read(serial.join("results.csv"))).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let peak = head.iter().position(|c| *c == "peak").unwrap();
    for line in csv.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let summary = read(serial.join("cases").join(cells[1]).join("summary.json"));
        let v: serde_json::Value = serde_json::from_slice(&summary).unwrap();
        assert_eq!(
            cells[peak].parse::<f64>().unwrap(),
            v["peak"].as_f64().unwrap()
        );
    }
}

#[test]
fn bad_specs_are_refused_in_one_line_before_any_output() {
    let bad = [
        (
            "experiment = \"psf\"\n[[parameter]]\nkey = \"beam_ratio\"\nvalues = []\n",
            "parameter[0] (beam_ratio): values is empty",
        ),
        (
            "experiment = \"psf\"\n[[parameter]]\nkey = \"beam_ratio\"\n\
             range = { start = 4.0, stop = 2.0, step = 1.0 }\n",
            "range: stop = 2 is below start = 4",
        ),
        (
            "experiment = \"psf\"\n[[parameter]]\nkey = \"beam_ratio\"\n\
             range = { start = 2.0, stop = 4.0, step = -1.0 }\n",
            "step = -1: allowed > 0",
        ),
        (
            "experiment = \"psf\"\n[[parameter]]\nkey = \"no_such_key\"\nvalues = [1]\n",
            "parameter no_such_key = 1: unknown field `no_such_key`",
        ),
        ("experiment = \"psf\"\nseed = 3\n", "unknown field `seed`"),
        (
            "experiment = \"bench\"\n",
            "experiment = \"bench\": allowed null, psf",
        ),
        (
            "experiment = \"psf\"\n[base]\nimage_size = 96\n[[parameter]]\nkey = \"beam_ratio\"\n\
             values = [4.0, 5.0]\n",
            "case 1 (beam_ratio = 5.0): beam_ratio = 5 is out of range",
        ),
    ];
    for (text, needle) in bad {
        let dir = tempfile::tempdir().unwrap();
        let spec = dir.path().join("spec.toml");
        std::fs::write(&spec, text).unwrap();
        let out = dir.path().join("out");
        let o = sweep(&[
            "--spec",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
        assert_eq!(o.status.code(), Some(2), "{needle}");
        common::assert_one_line_error(&String::from_utf8_lossy(&o.stderr), needle);
        assert!(!out.exists(), "{needle}: no output on bad input");
    }
    let o = sweep(&["--shard", "4/3", "--spec", "x", "--out", "y"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    common::assert_one_line_error(&String::from_utf8_lossy(&o.stderr), "--shard 4/3");
}

/// Regression pin of the shipped spec against the README's `reproduce:scc-models` runs: the 24
/// cases of `configs/sweeps/scc-models.toml` are, in order, `snwfc reproduce`'s models table
/// (`snwfc::reproduce::scc::{MODELS, MODEL_SEEDS}` on `SccConfig::default()`), config for
/// config (each case's hash is the BLAKE3 of the experiment and the full config the reproduce
/// run uses), so the spec's `groups.md` is that table (checked once by hand: 18 of 18 cells).
#[test]
fn the_scc_models_spec_runs_the_readme_tables_configs() {
    use snwfc::reproduce::scc::{MODELS, MODEL_SEEDS};
    use snwfc::super_nyquist::SccConfig;
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sweeps/scc-models.toml");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let listed = ok(sweep(&[
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--list",
    ])
    .output()
    .unwrap());
    let lines: Vec<serde_json::Value> = listed
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let mut expected = Vec::new();
    for model in MODELS {
        for &s in &MODEL_SEEDS {
            let mut c = SccConfig::default();
            c.aberrations.seed = s;
            c.control.calibration = model;
            let text = format!("scc\n{}", toml::to_string(&c).unwrap());
            expected.push(blake3::hash(text.as_bytes()).to_hex()[..16].to_string());
        }
    }
    let hashes: Vec<&str> = lines.iter().map(|l| l["hash"].as_str().unwrap()).collect();
    assert_eq!(hashes, expected);
    assert!(!out.exists(), "--list writes nothing");
}

/// A case that fails at run time (here the SCC's calibration cache folder is a file) ends the
/// sweep with exit code 1 and one line naming the case, and leaves no temporary case folder.
#[test]
fn a_failed_case_leaves_no_temporary_folder() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("a-file");
    std::fs::write(&blocker, "just a file\n").unwrap();
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/scc-small.toml");
    let spec = dir.path().join("sweep.toml");
    std::fs::write(
        &spec,
        format!(
            "experiment = \"scc\"\nconfig = \"{config}\"\nmetrics = [\"corrected_contrast\"]\n\n\
             [base.cache]\ndir = \"{}\"\n\n[[parameter]]\nkey = \"aberrations.seed\"\n\
             values = [3, 4]\n",
            blocker.display()
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = sweep(&[
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ])
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("a case failed"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let left: Vec<_> = std::fs::read_dir(out.join("cases"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert!(left.is_empty(), "left in cases/: {left:?}");
}
