//! The pieces of the experiments' peak-memory estimates that belong to the optics:
//! the bytes of a power-law screen, the process baseline, and the refusal message shared by
//! every experiment (the estimates themselves are in `snwfc`, next to the configs).
//!
//! A large allocation that fails aborts the process, so an estimate must come first: it sums
//! the arrays a run holds at once at its largest stage, counted in the code.

use optics_core::ParamError;

/// The `snwfc` binary's resident set without its arrays, measured: the pages of its code and
/// libraries that a run touches, the threads' stacks and the small blocks. At the peak of runs
/// whose arrays are known (`/proc/<pid>/smaps`), the file-backed pages were 7.3 MiB (`slopes`)
/// to 11.6 MiB (`scc`, while it writes its PNGs) and the rest under 1 MiB; a run refused
/// before it starts the thread pool peaks at 5-6 MiB.
pub const PROCESS_BASELINE_BYTES: u64 = 10 << 20;

const F64: u64 = 8;
const C64: u64 = 16;

/// Bytes in GiB with two decimals (`34.12 GiB`), or MiB below 1 GiB.
pub fn format_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    if bytes >= 1 << 30 {
        format!("{:.2} GiB", b / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", b / (1u64 << 20) as f64)
    }
}

/// `None` when `estimate <= limit_bytes`; otherwise the configuration error, named by the
/// parameters to reduce (`reduce`, a comma-separated list, joined by `/`), with the estimate as
/// its value and the limit and its source as the allowed range.
pub fn memory_refusal(
    estimate: u64,
    limit_bytes: u64,
    limit_source: &str,
    reduce: &str,
) -> Option<ParamError> {
    (estimate > limit_bytes).then(|| {
        ParamError::new(
            reduce.replace(", ", "/"),
            format!("an estimated peak memory of {}", format_bytes(estimate)),
            format!(
                "at most {} ({limit_source}): reduce {reduce}",
                format_bytes(limit_bytes)
            ),
        )
    })
}

/// The peak of one power-law screen (optics-core `PowerLawScreen::periodic` on its `M x M`
/// array, `M = 4 x` the pupil grid): the complex spectrum, its band-limited copy, the
/// transposed copy of the inverse FFT and the real result (56 bytes per oversized sample).
pub fn screen_bytes(pupil: usize) -> u64 {
    let m = 4 * pupil as u64;
    (3 * C64 + F64) * m * m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_in_words() {
        assert_eq!(format_bytes(3 << 30), "3.00 GiB");
        assert_eq!(format_bytes(3 << 20), "3.0 MiB");
        assert!(memory_refusal(5, 5, "x", "y").is_none());
        let e = memory_refusal(6 << 30, 5 << 30, "--max-memory", "image_size, beam_ratio").unwrap();
        assert_eq!(e.name(), "image_size/beam_ratio");
        assert_eq!(
            e.value().to_string(),
            "an estimated peak memory of 6.00 GiB"
        );
        assert_eq!(
            e.allowed(),
            "at most 5.00 GiB (--max-memory): reduce image_size, beam_ratio"
        );
    }
}
