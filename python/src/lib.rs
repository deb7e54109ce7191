//! `snwfc._snwfc`: the Python extension module of snwfc-rs (pyo3 + the `numpy` crate).
//!
//! [`experiments`] runs each experiment of the paper (Gerard & Marois 2016: `psf`, `null`,
//! `lab`, `coronagraph`, `scc`, `slopes`) through the CLI's own in-memory path
//! ([`apps::experiment::run_in_memory`]): the same parsing, validation, messages and numbers
//! as the `snwfc` binary. [`optics`] binds the library: grids, wavefronts, pupils, sine waves,
//! the FFT/MFT propagators, operators and `System`; [`instruments`] the coronagraphs (APLC,
//! vortex) and the SCC camera built from their config tables, [`controller`] the section 3 loop
//! one correction step at a time. The Python package
//! (`python/snwfc/`) wraps this module.

use pyo3::prelude::*;

mod controller;
mod errors;
mod experiments;
mod instruments;
mod optics;

/// The extension module.
#[pymodule]
fn _snwfc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    experiments::register(m)?;
    optics::register(m)?;
    instruments::register(m)?;
    controller::register(m)?;
    Ok(())
}
