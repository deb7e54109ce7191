//! Replays the committed corpus of the run fuzz targets (`fuzz/corpus/<target>/` and
//! `fuzz/regressions/<target>/`) as ordinary tests on stable: each input once through the same
//! body the fuzz target runs (`fuzz/bodies/`, compiled here as a module), so a panic or a
//! non-finite output that a fuzzing run once found, or that the corpus reaches after a change,
//! fails `cargo test --release --workspace`.
//!
//! Kind: regression checks (each input must run without a panic and give only finite numbers,
//! the physics property the targets assert): `<target>_corpus` replays the corpus, after one
//! check that the target's preset (the empty input) validates and runs, so the corpus exercises
//! the physics at all; `<target>_regressions` replays the inputs a fuzzing run found failing.

#[path = "../../fuzz/bodies/mod.rs"]
mod bodies;

use bodies::Outcome;
use std::path::{Path, PathBuf};

/// The files of `fuzz/<folder>/<target>/`, sorted (none when the folder is absent).
fn inputs(folder: &str, target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz")
        .join(folder)
        .join(target);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    let mut paths: Vec<PathBuf> = entries
        .map(|entry| entry.expect("a directory entry").path())
        .filter(|path| path.is_file())
        .collect();
    paths.sort();
    paths
}

/// Runs `body` on every file of `fuzz/<folder>/<target>/`, naming the file of the first
/// failure, and prints how many inputs ran the physics, ended in a typed error or were skipped.
fn replay_folder(folder: &str, target: &str, body: fn(&[u8]) -> Outcome) -> usize {
    let paths = inputs(folder, target);
    let mut counts = [0usize; 3];
    for path in &paths {
        let data = std::fs::read(path).expect("a readable input");
        let outcome = std::panic::catch_unwind(|| body(&data))
            .unwrap_or_else(|_| panic!("{target}: {} failed (panic above)", path.display()));
        counts[outcome as usize] += 1;
    }
    println!(
        "{target} {folder}: {} inputs: {} ran, {} typed errors, {} invalid or beyond the sizes",
        paths.len(),
        counts[Outcome::Ran as usize],
        counts[Outcome::Error as usize],
        counts[Outcome::Invalid as usize]
    );
    paths.len()
}

/// The preset (the empty input) runs, then every file of the committed corpus.
fn replay(target: &str, body: fn(&[u8]) -> Outcome) {
    assert_eq!(
        body(&[]),
        Outcome::Ran,
        "{target}: the preset (the empty input) must validate and run"
    );
    let count = replay_folder("corpus", target, body);
    assert!(count > 0, "{target}: no committed corpus");
}

/// Every input a fuzzing run of `target` found failing (`fuzz/regressions/<target>/`).
fn regressions(target: &str, body: fn(&[u8]) -> Outcome) {
    replay_folder("regressions", target, body);
}

#[test]
fn psf_run_corpus() {
    replay("psf_run", bodies::psf::run);
}

#[test]
fn psf_run_regressions() {
    regressions("psf_run", bodies::psf::run);
}

#[test]
fn null_run_corpus() {
    replay("null_run", bodies::null::run);
}

#[test]
fn null_run_regressions() {
    regressions("null_run", bodies::null::run);
}

#[test]
fn lab_run_corpus() {
    replay("lab_run", bodies::lab::run);
}

#[test]
fn lab_run_regressions() {
    regressions("lab_run", bodies::lab::run);
}

#[test]
fn coronagraph_run_corpus() {
    replay("coronagraph_run", bodies::coronagraph::run);
}

#[test]
fn coronagraph_run_regressions() {
    regressions("coronagraph_run", bodies::coronagraph::run);
}

#[test]
fn scc_run_corpus() {
    replay("scc_run", bodies::scc::run);
}

#[test]
fn scc_run_regressions() {
    regressions("scc_run", bodies::scc::run);
}
