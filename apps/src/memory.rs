//! The memory limit every experiment checks its peak-memory estimate against: the
//! machine's available memory (`MemAvailable` of `/proc/meminfo` on Linux; no machine limit
//! where it cannot be read) and the `--max-memory` option, whichever is lower.
//!
//! A large allocation that fails aborts the process (it cannot be caught), so each subcommand
//! estimates its peak from the config and refuses before the output folder is created and
//! before any large allocation. The refusal is the library's configuration error (bad input,
//! exit code 2), built by [`coronagraph::memory::memory_refusal`] and its callers.

/// Checks an `snwfc` experiment's estimate against [`limit`]: the library's configuration
/// error naming `reduce` (the parameters to lower) when it does not fit.
pub fn check(max_memory: Option<u64>, estimate: u64, reduce: &str) -> snwfc::Result<()> {
    match limit(max_memory) {
        None => Ok(()),
        Some(l) => snwfc::memory::check_peak(estimate, l.bytes, &l.source, reduce),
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
        if let Some(m) = mem_available() {
            let l = limit(Some(u64::MAX)).unwrap();
            assert_eq!(l.bytes, m);
        }
    }
}
