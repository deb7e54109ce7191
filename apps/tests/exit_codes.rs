//! Exit codes through the binary: 2 for bad input (a config that cannot be
//! read or parsed, an unknown key, a value out of its range), 1 for a failure at run time
//! (here: the output folder, or the calibration cache folder, cannot be created because a
//! regular file is in the way). Either way one line on stderr and no panic.

mod common;
use std::process::Command;

const NULL: &str = concat!(
    "image_size = 128\nbeam_ratio = 4.0\nsupersampling = 2\n",
    common::table1_spot_and_speckle!(),
    "[scan]\nmax_alternations = 1\n"
);
const PSF: &str = "image_size = 64\nbeam_ratio = 4.0\nsupersampling = 2\n";
const SLOPES: &str = "subapertures_across = 9\n[[waves]]\namplitude_rad = 0.3\nangle_deg = 30.0\ncpa = 2.5\nphase_rad = 0.4\n";
const SCC: &str = include_str!("../../configs/scc-small.toml");

fn assert_code(code: i32, sub: &str, config: &str, needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("blocker");
    std::fs::write(&blocker, b"a regular file").unwrap();
    // A run-time failure is provoked by an output folder under a regular file.
    let out = if code == 1 {
        blocker.join("out")
    } else {
        dir.path().join("out")
    };
    let (got, _, err) = common::run_to(sub, config, dir.path(), &out);
    assert_eq!(got, code, "{sub} ({needle}): {err}");
    common::assert_one_line_error(&err, needle);
    if code == 2 {
        assert!(!out.exists(), "{sub}: output folder created on bad input");
    }
}

#[test]
fn bad_input_exits_with_2() {
    // Config cannot be read.
    let dir = tempfile::tempdir().unwrap();
    let o = common::snwfc(
        "psf",
        &dir.path().join("missing.toml"),
        &dir.path().join("out"),
    )
    .output()
    .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot read config"));
    // Not TOML, an unknown key, values out of range (each subcommand's own validation).
    assert_code(2, "psf", "image_size = = 3\n", "line 1");
    assert_code(2, "null", &format!("{NULL}colour = 1\n"), "colour");
    assert_code(
        2,
        "null",
        &NULL.replace("image_size = 128", "image_size = 3"),
        "image_size",
    );
    assert_code(
        2,
        "psf",
        &PSF.replace("beam_ratio = 4.0", "beam_ratio = 0.0"),
        "beam_ratio",
    );
    assert_code(
        2,
        "slopes",
        &SLOPES.replace("= 9", "= 1"),
        "subapertures_across",
    );
    assert_code(
        2,
        "scc",
        &format!("{SCC}\n[control]\niterations = 0\n"),
        "iterations",
    );
    assert_code(
        2,
        "scc",
        &SCC.replace("n_actuators = 16", "n_actuators = 1000"),
        "n_actuators",
    );
}

#[test]
fn run_time_failures_exit_with_1() {
    for (sub, config) in [
        ("null", NULL),
        ("psf", PSF),
        ("slopes", SLOPES),
        ("scc", SCC),
    ] {
        assert_code(1, sub, config, "cannot create output folder");
    }
}

/// An output folder that exists but cannot be written is found before any compute, in every
/// experiment: exit code 1 (the environment, as a folder that cannot be created), one line
/// naming the folder.
#[test]
fn an_unwritable_output_folder_exits_with_1_naming_it() {
    let (out, dir) = common::unwritable();
    let lab = include_str!("../../configs/lab.toml");
    let coronagraph = include_str!("common/coronagraph-small.toml");
    for (sub, config) in [
        ("null", NULL),
        ("psf", PSF),
        ("slopes", SLOPES),
        ("scc", SCC),
        ("lab", lab),
        ("coronagraph", coronagraph),
    ] {
        let (got, _, err) = common::run_to(sub, config, dir.path(), &out);
        assert_eq!(got, 1, "{sub}: {err}");
        common::assert_one_line_error(
            &err,
            &format!("output folder {} is not writable", out.display()),
        );
    }
}

#[test]
fn a_cache_folder_that_cannot_be_created_exits_with_1() {
    // The failure comes from inside the library (scc::Error::Cache), after the calibration.
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("blocker");
    std::fs::write(&blocker, b"a regular file").unwrap();
    let config = format!(
        "{SCC}\n[cache]\ndir = \"{}\"\n",
        blocker.join("cache").display()
    );
    let (got, _, err) = common::run("scc", &config, dir.path());
    assert_eq!(got, 1, "{err}");
    assert!(err.contains("calibration cache"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

/// A bad command-line argument (a `--max-memory` that does not parse, an unknown flag) is bad
/// input too: one line, exit code 2, no output folder; `--help` still prints in full.
#[test]
fn bad_arguments_exit_with_2_on_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = common::write_config(dir.path(), NULL);
    let out = dir.path().join("out");
    for extra in [
        ["--max-memory", "12 parsecs"],
        ["--max-memory", "-5"],
        ["--no-such-flag", "1"],
    ] {
        let o = common::snwfc("null", &cfg, &out)
            .args(extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.starts_with("snwfc: error: "), "{extra:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{extra:?}: {err}");
        if extra[0] == "--max-memory" {
            // A negative value reaches the parser, which names the flag.
            assert!(err.contains("--max-memory"), "{extra:?}: {err}");
        }
        assert!(!out.exists());
    }
    // A missing subcommand is named, in one line.
    for args in [&[][..], &["config"][..]] {
        let o = Command::new(env!("CARGO_BIN_EXE_snwfc"))
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        common::assert_one_line_error(&err, "a subcommand is required");
    }
    // A bad combination of flags is bad input too.
    let o = Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .args(["reproduce", "--fast", "--quiet", "--update-readme"])
        .arg(dir.path().join("README.md"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    common::assert_one_line_error(&err, "--update-readme needs the full run");
    assert!(!out.exists());
    let help = Command::new(env!("CARGO_BIN_EXE_snwfc"))
        .args(["null", "--help"])
        .output()
        .unwrap();
    assert_eq!(help.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&help.stdout).contains("--max-memory"));
}

/// A folder at the name of one of a run's files (here `summary.json`) fails the run before it
/// writes anything (exit code 1, one line naming the file): the earlier run's files in that
/// folder are kept as they were, never mixed with this run's.
#[test]
fn a_folder_in_the_way_of_an_output_fails_before_any_file_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("psf.toml");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/psf-clear.toml"),
        &cfg,
    )
    .unwrap();
    let out = dir.path().join("out");
    let small = ["--set", "image_size=64", "--set", "beam_ratio=4"];
    let first = common::snwfc("psf", &cfg, &out)
        .args(small)
        .output()
        .unwrap();
    assert!(first.status.success(), "{:?}", first);
    let before = std::fs::read(out.join("psf.npy")).unwrap();
    std::fs::remove_file(out.join("summary.json")).unwrap();
    std::fs::create_dir(out.join("summary.json")).unwrap();
    let wave = "sine_waves=[{amplitude_rad=0.05, angle_deg=0.0, cpa=4.0, phase_rad=0.0}]";
    let o = common::snwfc("psf", &cfg, &out)
        .args(small)
        .args(["--set", wave])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    common::assert_one_line_error(&err, "summary.json: a folder is in the way");
    assert_eq!(std::fs::read(out.join("psf.npy")).unwrap(), before);
}
