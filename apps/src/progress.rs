//! Progress bars for long work (indicatif), silent with `--quiet`: [`Bar`] draws the library's
//! one progress protocol ([`snwfc::Progress`]) on stderr.

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar of `len` steps labelled `what`; hidden when `quiet`.
pub fn bar(len: u64, what: &str, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template(
            "{msg:>14} [{bar:40}] {pos}/{len} {elapsed_precise} eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}

/// An indicatif bar driven by an experiment's [`snwfc::Progress`] reports: each phase the
/// run starts resets its length and label.
pub struct Bar(ProgressBar);

impl Bar {
    /// A bar labelled `what` until the run names its first phase; hidden when `quiet`.
    pub fn new(what: &str, quiet: bool) -> Self {
        Self(bar(1, what, quiet))
    }

    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl snwfc::Progress for Bar {
    fn start(&self, what: &str, steps: u64) {
        self.0.set_length(steps);
        self.0.set_position(0);
        self.0.set_message(what.to_string());
    }
    fn tick(&self) {
        self.0.inc(1);
    }
    fn step(&self, what: &str) {
        self.0.set_message(what.to_string());
    }
}
