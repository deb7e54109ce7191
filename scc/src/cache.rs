//! The calibration cache (issue 5; issue 7 item 4): the least-squares solution saved to a file
//! keyed by a SHA-256 of the configuration and the code version, with a SHA-256 of its
//! contents. A file from another configuration or version, or a corrupted or truncated one, is
//! rejected with a one-line reason ([`load`]) and the caller recomputes it; it is never used.
//!
//! Format (little-endian): a text header of `key value` lines ending with an empty line —
//! `SNWFC-SCC-CALIBRATION 1`, `key`, `version`, `modes`, `measurements`, `kept`,
//! `regularisation`, `payload_bytes`, `sha256` (of the header lines above it and the payload)
//! — then the payload: `S` (row-major
//! `f64`) and the eigenvalues. Written to a temporary name in the same folder, flushed, then
//! renamed, so a reader never sees a half-written file.

use crate::calibration::{Regularisation, Solution};
use crate::error::{Error, Result};
use sha2::{Digest, Sha256};
use std::io::Write;
use std::path::Path;

const MAGIC: &str = "SNWFC-SCC-CALIBRATION 1";

/// The cache key: SHA-256 (hex) of the configuration text and the code version.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CacheKey {
    /// Hex digest.
    pub hex: String,
    /// Code version that went into it.
    pub version: String,
}

impl CacheKey {
    /// The key of a canonical configuration text (everything the calibration depends on) and
    /// the code version.
    pub fn new(config: &str, version: &str) -> Self {
        let mut h = Sha256::new();
        h.update(b"snwfc-scc-calibration\n");
        h.update(version.as_bytes());
        h.update(b"\n");
        h.update(config.as_bytes());
        Self {
            hex: hex(&h.finalize()),
            version: version.to_string(),
        }
    }

    /// A file name for the key: `scc-calibration-<first 16 hex digits>.bin`.
    pub fn file_name(&self) -> String {
        format!("scc-calibration-{}.bin", &self.hex[..16])
    }
}

/// What happened to the cache in a run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CacheStatus {
    /// No cache was asked for.
    Disabled,
    /// A valid cache was reused.
    Reused,
    /// The calibration was computed (and saved); the reason the cache was not used.
    Computed {
        /// One line: missing, other configuration, corrupted, truncated.
        reason: String,
    },
}

/// SHA-256 (hex) of the header lines before the checksum line and the payload.
fn checksum(head: &[u8], payload: &[u8]) -> String {
    let mut h = Sha256::new();
    h.update(head);
    h.update(payload);
    hex(&h.finalize())
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn reg_text(r: Regularisation) -> String {
    match r {
        Regularisation::Truncated { rcond } => format!("truncated {:016x}", rcond.to_bits()),
        Regularisation::Tikhonov { relative } => format!("tikhonov {:016x}", relative.to_bits()),
    }
}

fn parse_reg(s: &str) -> Option<Regularisation> {
    let (kind, bits) = s.split_once(' ')?;
    let v = f64::from_bits(u64::from_str_radix(bits, 16).ok()?);
    match kind {
        "truncated" => Some(Regularisation::Truncated { rcond: v }),
        "tikhonov" => Some(Regularisation::Tikhonov { relative: v }),
        _ => None,
    }
}

/// The file's bytes for `solution` under `key`.
pub fn to_bytes(key: &CacheKey, solution: &Solution) -> Vec<u8> {
    let mut payload = Vec::with_capacity(8 * (solution.data().len() + solution.modes()));
    for v in solution.data().iter().chain(solution.eigenvalues()) {
        payload.extend_from_slice(&v.to_le_bytes());
    }
    let head = format!(
        "{MAGIC}\nkey {}\nversion {}\nmodes {}\nmeasurements {}\nkept {}\nregularisation {}\n\
         payload_bytes {}\n",
        key.hex,
        key.version,
        solution.modes(),
        solution.measurements(),
        solution.kept(),
        reg_text(solution.regularisation()),
        payload.len()
    );
    let digest = checksum(head.as_bytes(), &payload);
    let header = format!("{head}sha256 {digest}\n\n");
    let mut out = header.into_bytes();
    out.extend_from_slice(&payload);
    out
}

/// Saves `solution` to `path` atomically (temporary file in the same folder, then rename).
pub fn save(path: &Path, key: &CacheKey, solution: &Solution) -> Result<()> {
    let io = |e: std::io::Error| Error::Cache {
        path: path.display().to_string(),
        reason: format!("cannot write: {e}"),
    };
    let bytes = to_bytes(key, solution);
    let tmp = path.with_extension(format!("tmp.{}", std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp).map_err(io)?;
        f.write_all(&bytes).map_err(io)?;
        f.sync_all().map_err(io)?;
    }
    std::fs::rename(&tmp, path).map_err(io)
}

/// Parses and verifies cache bytes against `key`; the error's reason says why it is unusable.
pub fn from_bytes(bytes: &[u8], key: &CacheKey, path: &str) -> Result<Solution> {
    let bad = |reason: String| Error::Cache {
        path: path.to_string(),
        reason,
    };
    let end = bytes
        .windows(2)
        .position(|w| w == b"\n\n")
        .ok_or_else(|| bad("truncated or not a calibration file (no header end)".into()))?;
    let header = std::str::from_utf8(&bytes[..end])
        .map_err(|_| bad("corrupted header (not text)".into()))?;
    let mut lines = header.lines();
    if lines.next() != Some(MAGIC) {
        return Err(bad("not a calibration file of this format".into()));
    }
    let mut field = std::collections::HashMap::new();
    for l in lines {
        let (k, v) = l
            .split_once(' ')
            .ok_or_else(|| bad(format!("corrupted header line {l:?}")))?;
        field.insert(k, v);
    }
    let get = |k: &str| {
        field
            .get(k)
            .copied()
            .ok_or_else(|| bad(format!("corrupted header: no {k}")))
    };
    if get("key")? != key.hex || get("version")? != key.version {
        return Err(bad(format!(
            "made for another configuration or code version (key {}, version {}); recomputing",
            &get("key")?.chars().take(16).collect::<String>(),
            get("version")?
        )));
    }
    let num = |k: &str| -> Result<usize> {
        get(k)?
            .parse::<usize>()
            .map_err(|_| bad(format!("corrupted header: {k}")))
    };
    let (modes, meas, kept, nbytes) = (
        num("modes")?,
        num("measurements")?,
        num("kept")?,
        num("payload_bytes")?,
    );
    let reg = parse_reg(get("regularisation")?)
        .ok_or_else(|| bad("corrupted header: regularisation".into()))?;
    let payload = &bytes[end + 2..];
    let expected = modes
        .checked_mul(meas)
        .and_then(|v| v.checked_add(modes))
        .and_then(|v| v.checked_mul(8));
    if expected != Some(nbytes) {
        return Err(bad("corrupted header: sizes disagree".into()));
    }
    if payload.len() != nbytes {
        return Err(bad(format!(
            "truncated or padded: {} payload bytes, expected {nbytes}",
            payload.len()
        )));
    }
    let sum_at = header
        .rfind("\nsha256 ")
        .ok_or_else(|| bad("corrupted header: no sha256".into()))?;
    if checksum(&bytes[..sum_at + 1], payload) != get("sha256")? {
        return Err(bad(
            "corrupted: the SHA-256 of the contents does not match".into()
        ));
    }
    let mut values = payload
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")));
    let data: Vec<f64> = values.by_ref().take(modes * meas).collect();
    let eig: Vec<f64> = values.collect();
    if data.iter().chain(&eig).any(|v| !v.is_finite()) {
        return Err(bad("corrupted: non-finite values".into()));
    }
    Solution::from_parts(modes, meas, data, eig, kept, reg)
}

/// Loads and verifies the cache at `path` for `key`.
pub fn load(path: &Path, key: &CacheKey) -> Result<Solution> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| Error::Cache {
        path: name.clone(),
        reason: if e.kind() == std::io::ErrorKind::NotFound {
            "not found; computing the calibration".into()
        } else {
            format!("cannot read: {e}")
        },
    })?;
    from_bytes(&bytes, key, &name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solution() -> Solution {
        let data: Vec<f64> = (0..12).map(|i| i as f64 * 0.5 - 1.0).collect();
        Solution::from_parts(
            3,
            4,
            data,
            vec![3.0, 2.0, 1.0],
            3,
            Regularisation::Truncated { rcond: 1e-4 },
        )
        .unwrap()
    }

    #[test]
    fn round_trip_and_key_mismatch() {
        let key = CacheKey::new("a = 1", "0.1.0");
        let s = solution();
        let bytes = to_bytes(&key, &s);
        assert_eq!(from_bytes(&bytes, &key, "x").unwrap(), s);
        let other = CacheKey::new("a = 2", "0.1.0");
        let e = from_bytes(&bytes, &other, "x").unwrap_err().to_string();
        assert!(e.contains("another configuration"), "{e}");
        let other_version = CacheKey::new("a = 1", "0.2.0");
        assert!(from_bytes(&bytes, &other_version, "x").is_err());
    }

    #[test]
    fn every_corrupted_byte_and_every_truncation_is_detected() {
        let key = CacheKey::new("a = 1", "0.1.0");
        let bytes = to_bytes(&key, &solution());
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0x5a;
            assert!(
                from_bytes(&b, &key, "x").is_err(),
                "flip at byte {i} not detected"
            );
        }
        for len in 0..bytes.len() {
            assert!(
                from_bytes(&bytes[..len], &key, "x").is_err(),
                "truncation to {len}"
            );
        }
    }

    #[test]
    fn save_and_load_atomically() {
        let dir = std::env::temp_dir().join(format!("scc-cache-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let key = CacheKey::new("b", "v");
        let path = dir.join(key.file_name());
        assert!(load(&path, &key)
            .unwrap_err()
            .to_string()
            .contains("not found"));
        save(&path, &key, &solution()).unwrap();
        assert_eq!(load(&path, &key).unwrap(), solution());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
