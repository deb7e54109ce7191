//! The memory limit every experiment checks its peak-memory estimate against: the
//! machine's available memory (`MemAvailable` of `/proc/meminfo` on Linux; no machine limit
//! where it cannot be read) and the `--max-memory` option, whichever is lower.
//!
//! A large allocation that fails aborts the process (it cannot be caught), so each subcommand
//! estimates its peak from the config and refuses before the output folder is created and
//! before any large allocation. The estimate is not the peak: measured peaks are within 10% of
//! the estimates either way (`apps/tests/memory.rs`), so a run is refused when
//! `MARGIN x estimate` exceeds the limit. The refusal is the library's configuration error
//! (bad input, exit code 2) naming the estimate, the margin, the limit and `--max-memory`
//! ([`refusal`]).

use optics_core::ParamError;

/// How far the measured peak may exceed the estimate: the band `apps/tests/memory.rs` holds
/// every estimate to is `[1 / MARGIN, MARGIN]` times the measured peak (`VmHWM`), within 10%
/// either way, at a small and a larger size of every experiment.
pub const MARGIN: f64 = 1.1;

/// The allocation size from which glibc's `malloc` maps each block on its own
/// ([`release_freed_arrays`]): its default starting value, 128 KiB.
pub const MMAP_THRESHOLD_BYTES: usize = 128 << 10;

/// Makes the resident set follow the arrays alive at once, which is what the estimates count:
/// glibc's `malloc` maps every block of [`MMAP_THRESHOLD_BYTES`] or more on its own and unmaps
/// it when freed. By default glibc raises that threshold to the size of each mapped block
/// freed (up to 32 MiB), after which blocks below it come from its heaps, where a freed one
/// stays resident until the blocks above it are freed too: measured with the default, `snwfc
/// lab` (`configs/lab.toml`) peaked at 38.6 MiB against 26.6 MiB with the threshold fixed, `snwfc
/// null` (`configs/airy-ring.toml`) at 156.8 MiB against 138.3 MiB. Setting the threshold turns
/// the raising off. Blocks reallocated at every step then fault their pages in again: measured
/// on `snwfc scc` (128 px, 32 actuators) a few tenths of a second of system time on a 4 s run.
/// Called first in `main`, before any other thread exists; nothing elsewhere than Linux with
/// glibc.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
#[allow(unsafe_code)]
pub fn release_freed_arrays() {
    use std::os::raw::c_int;
    /// `M_MMAP_THRESHOLD` of glibc's `<malloc.h>`.
    const M_MMAP_THRESHOLD: c_int = -3;
    extern "C" {
        fn mallopt(param: c_int, value: c_int) -> c_int;
    }
    // SAFETY: `mallopt` takes two integers and only sets a parameter of the allocator, which
    // glibc guards with the allocator's own lock; no Rust object is touched.
    unsafe {
        mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES as c_int);
    }
}

/// Elsewhere than Linux with glibc the allocator is left as it is.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn release_freed_arrays() {}

/// Checks an `snwfc` experiment's estimate against [`limit`]: the library's configuration
/// error naming `reduce` (the parameters to lower) when it does not fit.
pub fn check(max_memory: Option<u64>, estimate: u64, reduce: &str) -> snwfc::Result<()> {
    match limit(max_memory).and_then(|l| refusal(estimate, &l, reduce)) {
        None => Ok(()),
        Some(e) => Err(e.into()),
    }
}

/// The largest estimate that fits `limit`: `limit / MARGIN`, bytes.
pub fn usable(limit: &Limit) -> u64 {
    (limit.bytes as f64 / MARGIN) as u64
}

/// `None` when `estimate` fits `limit` with the [`MARGIN`]; otherwise the configuration error,
/// named by the parameters to reduce (`reduce`, comma-separated, joined by `/`), with the
/// estimate as its value and the limit, the margin and `--max-memory` in the allowed range.
pub fn refusal(estimate: u64, limit: &Limit, reduce: &str) -> Option<ParamError> {
    (estimate > usable(limit)).then(|| {
        ParamError::new(
            reduce.replace(", ", "/"),
            format!("an estimated peak memory of {}", format_bytes(estimate)),
            format!("{}: reduce {reduce}", allowance(limit)),
        )
    })
}

/// `at most <limit> (<source>) / <margin> = <usable>, ...`: the words of a refusal's range.
pub fn allowance(limit: &Limit) -> String {
    let lower = if limit.source == "--max-memory" {
        String::new()
    } else {
        "; --max-memory sets a lower limit".into()
    };
    format!(
        "at most {} ({}{lower}) / {MARGIN} = {} (the margin: measured peaks reach {MARGIN}x \
         the estimate)",
        format_bytes(limit.bytes),
        limit.source,
        format_bytes(usable(limit)),
    )
}

/// Bytes in words: GiB from 1 GiB, MiB from 1 MiB, KiB from 1 KiB, else bytes.
pub fn format_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    if bytes >= 1 << 30 {
        format!("{:.2} GiB", b / (1u64 << 30) as f64)
    } else if bytes >= 1 << 20 {
        format!("{:.1} MiB", b / (1u64 << 20) as f64)
    } else if bytes >= 1 << 10 {
        format!("{:.1} KiB", b / 1024.0)
    } else {
        format!("{bytes} B")
    }
}

/// The limit a run's peak memory must fit, and where it comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Limit {
    /// Bytes.
    pub bytes: u64,
    /// Where the limit comes from, in words (`--max-memory`, `MemAvailable of this machine`).
    pub source: String,
}

/// The lower of `--max-memory` and the machine's available memory; `None` when neither is
/// known.
pub fn limit(max_memory: Option<u64>) -> Option<Limit> {
    let machine = mem_available().map(|bytes| Limit {
        bytes,
        source: "the MemAvailable of this machine".into(),
    });
    let option = max_memory.map(|bytes| Limit {
        bytes,
        source: "--max-memory".into(),
    });
    match (machine, option) {
        (Some(m), Some(o)) => Some(if o.bytes <= m.bytes { o } else { m }),
        (m, o) => m.or(o),
    }
}

/// `MemAvailable` from `/proc/meminfo`, bytes (`None` where the file or the line is missing).
pub fn mem_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    parse_meminfo(&text)
}

/// The `MemAvailable:  N kB` line of a `/proc/meminfo` text, in bytes.
pub fn parse_meminfo(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let mut words = line["MemAvailable:".len()..].split_whitespace();
    let value: u64 = words.next()?.parse().ok()?;
    match words.next() {
        Some("kB") => value.checked_mul(1024),
        None => Some(value),
        Some(_) => None,
    }
}

/// Parses `--max-memory`: a whole number of bytes with an optional binary suffix `K`, `M`, `G`
/// or `T` (also written `KiB`, `MiB`, `GiB`, `TiB`; case-insensitive), at least 1 byte.
pub fn parse_bytes(text: &str) -> Result<u64, String> {
    let allowed = "a whole number of bytes >= 1 with an optional K, M, G or T suffix (KiB, MiB, \
                   GiB, TiB: powers of 1024), e.g. 512M or 2GiB";
    let t = text.trim();
    let digits = t.bytes().take_while(u8::is_ascii_digit).count();
    let (number, suffix) = t.split_at(digits);
    let shift = match suffix.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 0,
        "k" | "kib" => 10,
        "m" | "mib" => 20,
        "g" | "gib" => 30,
        "t" | "tib" => 40,
        _ => return Err(format!("{text:?}: allowed {allowed}")),
    };
    let value: u64 = number
        .parse()
        .map_err(|_| format!("{text:?}: allowed {allowed}"))?;
    let bytes = value
        .checked_mul(1u64 << shift)
        .ok_or_else(|| format!("{text:?} overflows 64 bits: allowed {allowed}"))?;
    if bytes == 0 {
        return Err(format!("{text:?}: allowed {allowed}"));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_with_suffixes() {
        assert_eq!(parse_bytes("1000"), Ok(1000));
        assert_eq!(parse_bytes("512K"), Ok(512 * 1024));
        assert_eq!(parse_bytes("3m"), Ok(3 << 20));
        assert_eq!(parse_bytes("2GiB"), Ok(2 << 30));
        assert_eq!(parse_bytes("2 gib"), Ok(2 << 30));
        assert_eq!(parse_bytes("1T"), Ok(1 << 40));
        for bad in [
            "",
            "0",
            "0G",
            "-1",
            "1.5G",
            "G",
            "12X",
            "99999999999999999999",
            "16777216T",
        ] {
            assert!(parse_bytes(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn the_refusal_keeps_the_margin_and_prints_small_limits_in_kib() {
        let l = |bytes| Limit {
            bytes,
            source: "--max-memory".into(),
        };
        // An estimate 10% under its peak: it fits only where the limit holds the peak it may
        // reach, 1.1x the estimate.
        assert!(refusal(1000 << 20, &l(1050 << 20), "image_size").is_some());
        assert!(refusal(1000 << 20, &l(1101 << 20), "image_size").is_none());
        let e = refusal(950, &l(1024), "image_size, beam_ratio").unwrap();
        assert_eq!(e.name(), "image_size/beam_ratio");
        assert_eq!(
            e.to_string(),
            "image_size/beam_ratio = an estimated peak memory of 950 B is out of range: \
             allowed at most 1.0 KiB (--max-memory) / 1.1 = 930 B (the margin: measured peaks \
             reach 1.1x the estimate): reduce image_size, beam_ratio"
        );
        assert_eq!(format_bytes(3 << 10), "3.0 KiB");
        assert_eq!(format_bytes(3 << 20), "3.0 MiB");
        assert_eq!(format_bytes(3 << 30), "3.00 GiB");
    }

    #[test]
    fn meminfo_line() {
        let text = "MemTotal:       24683540 kB\nMemFree:  1 kB\nMemAvailable:   22544696 kB\n";
        assert_eq!(parse_meminfo(text), Some(22544696 * 1024));
        assert_eq!(parse_meminfo("MemTotal: 5 kB\n"), None);
        assert_eq!(parse_meminfo("MemAvailable: x kB\n"), None);
    }

    #[test]
    fn the_lower_limit_wins() {
        let l = limit(Some(1)).expect("an option is a limit");
        assert_eq!((l.bytes, l.source.as_str()), (1, "--max-memory"));
        // Against the machine's MemAvailable, read again inside `limit`: it moves between two
        // reads on a busy machine, so the test checks which limit won, not the bytes.
        if mem_available().is_some() {
            let l = limit(Some(u64::MAX)).unwrap();
            assert_eq!(l.source, "the MemAvailable of this machine");
            assert!(l.bytes < u64::MAX);
        }
    }
}
