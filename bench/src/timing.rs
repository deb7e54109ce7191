//! How a row is timed: a warm-up run, then the median and minimum of repeated runs
//! ([`time`]); an FFT row alternated with FFTW in rounds ([`interleaved`]) so that a change of
//! load from other processes hits both sides alike; the FFTW program of `bench/fftw.sh`
//! ([`fftw`]).

use crate::report::Row;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Median and minimum wall time of `f`, milliseconds, over `repeats` runs after one warm-up run
/// (plans, page faults).
pub fn time<F: FnMut() -> Result<()>>(repeats: usize, mut f: F) -> Result<(f64, f64)> {
    f()?;
    let mut t = Vec::with_capacity(repeats);
    for _ in 0..repeats {
        let s = Instant::now();
        f()?;
        t.push(s.elapsed().as_secs_f64() * 1e3);
    }
    Ok(median_and_min(&mut t))
}

/// The median (the upper one for an even count) and the minimum of `v`, sorting it.
pub fn median_and_min(v: &mut [f64]) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0])
}

/// What [`interleaved`] measured.
pub struct Interleaved {
    median: f64,
    min: f64,
    repeats: usize,
    /// FFTW's median and the median ratio ours / FFTW.
    other: Option<(f64, f64)>,
}

impl Interleaved {
    /// The row, compared with `tool` where FFTW was timed.
    pub fn row(self, name: &str, tool: &str, note: &str) -> Row {
        Row {
            name: name.into(),
            median_ms: self.median,
            min_ms: self.min,
            repeats: self.repeats,
            compared_with: self.other.map(|_| tool.to_string()),
            other_median_ms: self.other.map(|o| o.0),
            ratio: self.other.map(|o| o.1),
            note: note.into(),
        }
    }
}

/// Rounds in which an FFT row and FFTW are timed alternately (see [`interleaved`]).
const FFT_ROUNDS: usize = 3;

/// Our timing `ours(reps)` (median, min) and, with `other`, FFTW's median, alternated over
/// [`FFT_ROUNDS`] rounds so that a change of load from other processes hits both sides alike:
/// returns our median (of the rounds' medians) and minimum, the repeats timed, and FFTW's
/// median over the rounds' medians with the median of the per-round ratios (ours / FFTW).
pub fn interleaved(
    reps: usize,
    mut ours: impl FnMut(usize) -> Result<(f64, f64)>,
    mut other: Option<impl FnMut() -> Result<f64>>,
) -> Result<Interleaved> {
    let rounds = if other.is_some() { FFT_ROUNDS } else { 1 };
    let per_round = reps.div_ceil(rounds).max(1);
    let (mut med, mut min, mut theirs, mut ratios) =
        (Vec::new(), f64::INFINITY, Vec::new(), Vec::new());
    for _ in 0..rounds {
        let (m, lo) = ours(per_round)?;
        med.push(m);
        min = min.min(lo);
        if let Some(f) = other.as_mut() {
            let o = f()?;
            theirs.push(o);
            ratios.push(m / o);
        }
    }
    let other = if theirs.is_empty() {
        None
    } else {
        Some((median_and_min(&mut theirs).0, median_and_min(&mut ratios).0))
    };
    Ok(Interleaved {
        median: median_and_min(&mut med).0,
        min,
        repeats: rounds * per_round,
        other,
    })
}

/// FFTW's median of `repeats` `n x n` transforms on `threads` threads, milliseconds: runs the
/// program of `bench/fftw.sh` at `path` and reads its `med_ms=` word.
pub fn fftw(path: &Path, n: usize, threads: usize, repeats: usize) -> Result<f64> {
    let out = std::process::Command::new(path)
        .args([n.to_string(), threads.to_string(), repeats.to_string()])
        .output()
        .with_context(|| format!("cannot run {}", path.display()))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let med = text
        .split_whitespace()
        .find_map(|w| w.strip_prefix("med_ms="))
        .with_context(|| format!("unexpected FFTW output: {text}"))?;
    Ok(med.parse()?)
}

/// The single-precision FFTW program built beside `path` by `bench/fftw.sh` (`<path>_f32`).
pub fn fftw_f32(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push("_f32");
    PathBuf::from(name)
}
