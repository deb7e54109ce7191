//! The rows of the report, one module per part of the paper's pipeline: Fourier propagation
//! ([`fourier`]: the 2048^2 FFT and the PSF of eq. 5's pupil), the section 3 coronagraph
//! ([`aplc`]), the Shack-Hartmann loop of section 2.3 ([`shwfs`]), the self-coherent camera of
//! section 3 ([`mod@scc`], and the parts of its cached run, [`scc_cached`]), model-based control
//! ([`wfsc`]: the model's Jacobian), the ELT's segmented pupil ([`segmented`]), whole `snwfc` runs
//! ([`end_to_end`]) and a broadband PSF ([`broadband`]).

pub mod aplc;
pub mod broadband;
pub mod end_to_end;
pub mod fourier;
pub mod scc;
pub mod scc_broadband;
pub mod scc_cached;
pub mod segmented;
pub mod shwfs;
pub mod wfsc;

use std::path::Path;

/// What every row reads: the repeats, the threads, the comparison programs and the selection.
pub struct Plan<'a> {
    /// Repetitions per row (`--repeats`; some rows take fewer or more, as their note says).
    pub repeats: usize,
    /// rayon threads.
    pub threads: usize,
    /// The FFTW program of `bench/fftw.sh` (`--fftw`).
    pub fftw: Option<&'a Path>,
    /// The `snwfc` program the end-to-end rows run.
    pub snwfc: &'a Path,
    /// Whether a row of this name (or key) is selected (`--only`).
    pub wanted: &'a dyn Fn(&str) -> bool,
}
