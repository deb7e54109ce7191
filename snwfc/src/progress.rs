//! The one progress protocol of the experiments: a run reports the length of each phase of
//! its work and every step it finishes; the caller draws (the CLI's bars) or ignores it
//! ([`NoProgress`]). The nulling passes of section 2.1-2.2, the lab bench's phase levels of
//! section 2.3, the SCC calibration's modes of section 3 and the reproduction's runs
//! ([`crate::reproduce`]) all report through it.

/// Receives the progress of a run. Calls may come from several threads at once (the SCC
/// calibration ticks once per mode, in parallel), hence `Sync` and `&self`.
pub trait Progress: Sync {
    /// A phase of `steps` steps, named `what`, starts (it replaces the previous phase).
    fn start(&self, _what: &str, _steps: u64) {}
    /// One step of the current phase is done.
    fn tick(&self) {}
    /// The next step of the current phase is `what` (for phases of long, named steps: the
    /// reproduction's runs); by default not reported.
    fn step(&self, _what: &str) {}
}

/// No progress reporting.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}
