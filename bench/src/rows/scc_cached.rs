//! The parts of a cached `snwfc scc` run at the paper's size (`configs/scc-gpi.toml`), timed
//! alternately in each round so that a change of load from other processes hits them alike:
//! the whole run with the apodizer design and the calibration cached, its setup with the
//! design read from the cache and with the design computed, and the 113 MB calibration read
//! streamed (as `snwfc scc` does) and read whole before it is checked (the former path). The
//! cache lives in a fixed folder of the temporary directory, so that a second bench run skips
//! the cold calibration (the key still rejects a stale one).

use super::scc::{load_config, SCC_CONFIG};
use super::Plan;
use crate::report::Row;
use crate::timing::median_and_min;
use anyhow::Result;
use snwfc::super_nyquist::{run as scc_run, setup as scc_setup, NoProgress};
use std::path::PathBuf;
use std::time::Instant;

/// The rows (selected by `--only scc` or `--only scc_cached`).
pub fn rows(plan: &Plan, rows: &mut Vec<Row>) -> Result<()> {
    let path = PathBuf::from(SCC_CONFIG);
    if !(plan.wanted)("scc_cached") || !path.is_file() {
        return Ok(());
    }
    let mut config = load_config(&path)?;
    config.cache.enabled = true;
    config.cache.dir = Some(std::env::temp_dir().join("snwfc-bench-scc-cache"));
    scc_run(&config, &NoProgress)?; // fills the caches (or checks them)
    let mut designing = config.clone();
    designing.cache.enabled = false;
    let key = config.calibration_key();
    let file = config
        .cache
        .dir
        .as_ref()
        .expect("set")
        .join(key.file_name());
    let name = file.display().to_string();
    let reps = plan.repeats.clamp(3, 20);
    let mut t: [Vec<f64>; 5] = Default::default();
    let mut timed = |i: usize, f: &mut dyn FnMut() -> Result<()>| -> Result<()> {
        let s = Instant::now();
        f()?;
        t[i].push(s.elapsed().as_secs_f64() * 1e3);
        Ok(())
    };
    for _ in 0..reps {
        timed(0, &mut || {
            scc_run(&config, &NoProgress).map(drop).map_err(Into::into)
        })?;
        timed(1, &mut || scc_setup(&config).map(drop).map_err(Into::into))?;
        timed(2, &mut || {
            scc_setup(&designing).map(drop).map_err(Into::into)
        })?;
        timed(3, &mut || {
            scc::cache::load(&file, &key).map(drop).map_err(Into::into)
        })?;
        timed(4, &mut || {
            let bytes = std::fs::read(&file)?;
            scc::cache::from_bytes(&bytes, &key, &name)
                .map(drop)
                .map_err(Into::into)
        })?;
    }
    let [run, setup, design, streamed, whole] = t;
    for (name, mut v, note) in [
        (
            "scc_cached_run (whole snwfc scc, apodizer design and calibration cached)",
            run,
            "setup, aberrations, normalisation, 2 raw images, the cache read, 1 frame + step, 1 science image",
        ),
        (
            "scc_cached_setup (pupil, maps, model, regions, modes, aberrations, normalisation; design cached)",
            setup,
            "the apodizer design read from its 0.5 MB cache",
        ),
        (
            "scc_cached_setup_designing (the same setup, apodizer designed)",
            design,
            "the 949^2 eigenproblem on top",
        ),
        (
            "scc_cached_calibration_read (113 MB cache, streamed)",
            streamed,
            "key checked first; BLAKE3 and decoding per 4 MiB chunk, straight into the solution",
        ),
        (
            "scc_cached_calibration_read_whole (the same, the file read whole first)",
            whole,
            "the former path: a 113 MB copy, then the check and the decoding",
        ),
    ] {
        rows.push(Row::ours(name, median_and_min(&mut v), reps, note));
    }
    Ok(())
}
