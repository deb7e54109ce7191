//! The metrics a sweep spec may name are declared per experiment
//! (`apps::cmd::sweep::metrics::summary_keys`), so that a misspelled one is refused before any
//! case runs. Regression check of that list against the real summaries: each experiment runs
//! at a tiny size in each of its summary variants (a `[bandpass]`, a vortex with its APLC
//! comparison, a segmented pupil, the dark-ring case), and the test asserts that every scalar
//! number of every `summary.json` (the sweep table's columns) is declared, and that every
//! declared key is in one of them. A summary that gains, loses or renames a number fails here.

mod common;

use apps::cmd::sweep::{metrics::summary_keys, table::summary_numbers};
use std::collections::BTreeSet;
use std::path::Path;

fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(root().join("configs").join(name)).unwrap()
}

/// The summary's numbers of one run of `sub` on `config` with the `--set` overrides `set`.
fn numbers(sub: &str, config: &str, set: &[&str]) -> BTreeSet<String> {
    let dir = tempfile::tempdir().unwrap();
    let cfg = common::write_config(dir.path(), config);
    let out = dir.path().join("out");
    let mut cmd = common::snwfc(sub, &cfg, &out);
    for s in set {
        cmd.args(["--set", s]);
    }
    let o = cmd.output().unwrap();
    assert!(
        o.status.success(),
        "{sub} {set:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    summary_numbers(&common::summary(&out))
        .into_iter()
        .map(|(k, _)| k)
        .collect()
}

fn assert_declared(sub: &str, variants: &[(&str, &[&str])]) {
    let declared: BTreeSet<String> = summary_keys(sub).iter().map(|k| k.to_string()).collect();
    let mut seen = BTreeSet::new();
    for (config, set) in variants {
        let keys = numbers(sub, config, set);
        let undeclared: Vec<&String> = keys.difference(&declared).collect();
        assert!(
            undeclared.is_empty(),
            "{sub} {set:?}: summary numbers not in metrics.rs: {undeclared:?}"
        );
        seen.extend(keys);
    }
    let stale: Vec<&String> = declared.difference(&seen).collect();
    assert!(
        stale.is_empty(),
        "{sub}: declared in metrics.rs but in no summary: {stale:?}"
    );
}

#[test]
fn the_declared_metrics_are_the_summary_numbers() {
    let null = concat!(
        "image_size = 128\nbeam_ratio = 4.0\nsupersampling = 2\n",
        common::table1_spot_and_speckle!(),
        "[scan]\nmax_alternations = 1\n"
    );
    let dark = shipped("dark-ring.toml");
    let no_set: &[&str] = &[];
    assert_declared(
        "null",
        &[
            (null, no_set),
            (&dark, &["image_size=128", "scan.max_alternations=1"]),
        ],
    );
    assert_declared(
        "psf",
        &[(
            "image_size = 64\nbeam_ratio = 4.0\nsupersampling = 2\n",
            no_set,
        )],
    );
    assert_declared(
        "slopes",
        &[(
            "subapertures_across = 9\n[[waves]]\namplitude_rad = 0.3\nangle_deg = 30.0\n\
             cpa = 2.5\nphase_rad = 0.4\n",
            no_set,
        )],
    );
    let coronagraph = include_str!("common/coronagraph-small.toml");
    assert_declared(
        "coronagraph",
        &[
            (coronagraph, no_set),
            (
                coronagraph,
                &["kind=vortex", "vortex.charge=2", "vortex.compare_aplc=true"],
            ),
            (
                coronagraph,
                &[
                    "coronagraph.pupil=tmt",
                    "coronagraph.lyot_stop.kind=segmented",
                    "coronagraph.focal_mask.diameter_lambda_d=4.0",
                ],
            ),
            (
                coronagraph,
                &["bandpass.fractional_width=0.1", "bandpass.samples=3"],
            ),
        ],
    );
    let scc = shipped("scc-small.toml");
    assert_declared(
        "scc",
        &[
            (&scc, no_set),
            (
                &scc,
                &[
                    "bandpass.fractional_width=0.1",
                    "bandpass.samples=3",
                    "reference_hole.separation_d=1.75",
                    "reference_hole.angle_deg=45.0",
                ],
            ),
        ],
    );
    assert_declared(
        "lab",
        &[
            (&shipped("lab.toml"), no_set),
            (&shipped("lab-broadband.toml"), &["bandpass.samples=3"]),
        ],
    );
}
