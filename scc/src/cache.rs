//! The calibration cache: the least-squares
//! solution of the paper's section 3 correction (the SCC interaction matrix's regularised
//! inverse) saved to a file keyed by a BLAKE3 of the configuration and of the calibration-format
//! version (what determines the calibration's bytes, not the crate version, which never
//! changes), with a BLAKE3 of its contents. A file from another configuration or format, or a
//! corrupted or truncated one, is rejected with a one-line reason ([`load`]) and the caller
//! recomputes it; it is never used.
//!
//! Format (little-endian): a text header of `key value` lines ending with an empty line —
//! `SNWFC-SCC-CALIBRATION 2`, `key`, `version`, `modes`, `measurements`, `kept`,
//! `regularisation`, `payload_bytes`, `blake3` (of the header lines above it and the payload)
//! — then the payload: `S` (row-major `f64`) and the eigenvalues ([`checked_to_bytes`], the
//! layout the apodizer design's cache shares with its own magic line). [`load`] streams the
//! file ([`read_checked`]): the key is checked before the payload is read, and the payload is
//! hashed and decoded chunk by chunk straight into the solution, so no copy of the 113 MB file
//! is held. Written by [`write_atomic`]
//! (a temporary dot-file in the same folder, fsync, rename, fsync of the folder), so a reader
//! never sees a half-written file under the final name.

use crate::error::{Error, Result};
use control::{Reconstructor, Regularisation};
use std::io::{BufRead, Read};
use std::path::Path;

/// Layout of the file (the `sha256` of format 1 became `blake3`).
const MAGIC: &str = "SNWFC-SCC-CALIBRATION 2";

/// The cache key: BLAKE3 (hex) of the configuration text and the calibration version.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CacheKey {
    /// Hex digest.
    pub hex: String,
    /// Calibration version that went into it (what the caller says determines the bytes of
    /// the calibration besides the configuration, e.g. `calibration-format 2`).
    pub version: String,
}

impl CacheKey {
    /// The key of a canonical configuration text (everything the calibration depends on) and
    /// the calibration version.
    pub fn new(config: &str, version: &str) -> Self {
        let mut h = blake3::Hasher::new();
        h.update(b"snwfc-scc-calibration\n");
        h.update(version.as_bytes());
        h.update(b"\n");
        h.update(config.as_bytes());
        Self {
            hex: h.finalize().to_hex().to_string(),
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

impl std::fmt::Display for CacheStatus {
    /// `disabled`, `reused` or `computed: <reason>` (the summaries' `cache` field).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CacheStatus::Disabled => f.write_str("disabled"),
            CacheStatus::Reused => f.write_str("reused"),
            CacheStatus::Computed { reason } => write!(f, "computed: {reason}"),
        }
    }
}

/// BLAKE3 (hex) of the header lines before the checksum line and the payload (the payload,
/// 113 MB at the paper's size, is hashed on the rayon pool).
fn checksum(head: &[u8], payload: &[u8]) -> String {
    let mut h = blake3::Hasher::new();
    h.update(head);
    h.update_rayon(payload);
    h.finalize().to_hex().to_string()
}

fn reg_text(r: Regularisation) -> String {
    match r {
        Regularisation::Truncated { rcond } => format!("truncated {:016x}", rcond.to_bits()),
        Regularisation::Tikhonov { alpha } => format!("tikhonov {:016x}", alpha.to_bits()),
    }
}

fn parse_reg(s: &str) -> Option<Regularisation> {
    let (kind, bits) = s.split_once(' ')?;
    let v = f64::from_bits(u64::from_str_radix(bits, 16).ok()?);
    match kind {
        "truncated" => Some(Regularisation::Truncated { rcond: v }),
        "tikhonov" => Some(Regularisation::Tikhonov { alpha: v }),
        _ => None,
    }
}

/// The bytes of a checked file of format `magic`: the header (`magic`, `key`, `version`, then
/// `fields` in order, `payload_bytes`, and `blake3` of the lines before it and the payload),
/// an empty line, then the `payload` slices, one after the other, as little-endian `f64`. The
/// one layout of the workspace's cache files ([`to_bytes`] for the calibration; the apodizer
/// design uses it too). The payload is written once, straight into the returned buffer (the
/// header's length is known before its digest), so a save holds one copy of the solution
/// besides the solution itself (the SCC's peak-memory estimate counts one).
pub fn checked_to_bytes(
    magic: &str,
    key: &CacheKey,
    fields: &[(&str, String)],
    payload: &[&[f64]],
) -> Vec<u8> {
    let payload_bytes = 8 * payload.iter().map(|p| p.len()).sum::<usize>();
    let mut head = format!("{magic}\nkey {}\nversion {}\n", key.hex, key.version);
    for (k, v) in fields {
        head.push_str(&format!("{k} {v}\n"));
    }
    head.push_str(&format!("payload_bytes {payload_bytes}\n"));
    // "blake3 " + 64 hex digits + "\n\n".
    let header_len = head.len() + 7 + 64 + 2;
    let mut out = Vec::with_capacity(header_len + payload_bytes);
    out.resize(header_len, 0);
    for v in payload.iter().flat_map(|p| p.iter()) {
        out.extend_from_slice(&v.to_le_bytes());
    }
    let digest = checksum(head.as_bytes(), &out[header_len..]);
    let header = format!("{head}blake3 {digest}\n\n");
    debug_assert_eq!(header.len(), header_len);
    out[..header_len].copy_from_slice(header.as_bytes());
    out
}

/// A verified checked file: its header fields (besides `key`, `version`, `payload_bytes` and
/// `blake3`, which [`read_checked`] has checked) and its payload.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedFile {
    /// `name value` header fields, in any order.
    pub fields: std::collections::HashMap<String, String>,
    /// The payload, decoded.
    pub payload: Vec<f64>,
}

impl CheckedFile {
    /// The header field `k` as text; the error names the file.
    pub fn field(&self, k: &str, path: &str) -> Result<&str> {
        self.fields
            .get(k)
            .map(String::as_str)
            .ok_or_else(|| Error::Cache {
                path: path.to_string(),
                reason: format!("corrupted header: no {k}"),
            })
    }

    /// The header field `k` as a count.
    pub fn count(&self, k: &str, path: &str) -> Result<usize> {
        self.field(k, path)?.parse().map_err(|_| Error::Cache {
            path: path.to_string(),
            reason: format!("corrupted header: {k}"),
        })
    }
}

/// Payload bytes decoded and hashed per read: large enough that the hash runs on the rayon
/// pool, small enough to stay in cache between the read, the hash and the decoding.
const READ_CHUNK: usize = 1 << 22;

/// Reads and verifies a checked file of format `magic` for `key` from `reader` (module docs):
/// the header is parsed and the key checked first (a file for another configuration is
/// rejected before its payload is read); the payload is then read in chunks, each hashed
/// and decoded while it is in cache, straight into the returned `Vec<f64>` (no copy of the
/// whole file is held); a short or long payload, a checksum that does not match, or a
/// non-finite value is rejected. `path` names the file in errors.
pub fn read_checked(
    mut reader: impl std::io::BufRead,
    magic: &str,
    key: &CacheKey,
    path: &str,
) -> Result<CheckedFile> {
    let bad = |reason: String| Error::Cache {
        path: path.to_string(),
        reason,
    };
    let io = |e: std::io::Error| bad(format!("cannot read: {e}"));
    // The header: lines up to the first empty one (at most 64 KiB).
    let mut head = Vec::new();
    loop {
        let start = head.len();
        let n = (&mut reader)
            .take(65_536)
            .read_until(b'\n', &mut head)
            .map_err(io)?;
        if n == 0 || head.len() >= 65_536 || head[start..].last() != Some(&b'\n') {
            return Err(bad(
                "truncated or not a calibration file (no header end)".into()
            ));
        }
        if n == 1 {
            if head.len() < 2 {
                return Err(bad("corrupted header (empty)".into()));
            }
            break;
        }
    }
    let header = std::str::from_utf8(&head[..head.len() - 2])
        .map_err(|_| bad("corrupted header (not text)".into()))?;
    let mut lines = header.lines();
    if lines.next() != Some(magic) {
        return Err(bad("not a calibration file of this format".into()));
    }
    let mut fields = std::collections::HashMap::new();
    for l in lines {
        let (k, v) = l
            .split_once(' ')
            .ok_or_else(|| bad(format!("corrupted header line {l:?}")))?;
        fields.insert(k.to_string(), v.to_string());
    }
    let mut file = CheckedFile {
        fields,
        payload: Vec::new(),
    };
    if file.field("key", path)? != key.hex || file.field("version", path)? != key.version {
        return Err(bad(format!(
            "made for another configuration or code version (key {}, version {}); recomputing",
            &file
                .field("key", path)?
                .chars()
                .take(16)
                .collect::<String>(),
            file.field("version", path)?
        )));
    }
    let nbytes = file.count("payload_bytes", path)?;
    if nbytes % 8 != 0 {
        return Err(bad("corrupted header: payload_bytes".into()));
    }
    let sum_at = header
        .rfind("\nblake3 ")
        .ok_or_else(|| bad("corrupted header: no blake3".into()))?;
    let expected = file.field("blake3", path)?.to_string();
    let mut h = blake3::Hasher::new();
    h.update(&head[..sum_at + 1]);
    let mut payload = Vec::new();
    payload
        .try_reserve_exact(nbytes / 8)
        .map_err(|_| bad(format!("corrupted header: {nbytes} payload bytes")))?;
    let mut chunk = vec![0u8; READ_CHUNK.min(nbytes)];
    let mut left = nbytes;
    while left > 0 {
        let c = &mut chunk[..READ_CHUNK.min(left)];
        reader.read_exact(c).map_err(|e| {
            if e.kind() == std::io::ErrorKind::UnexpectedEof {
                bad(format!(
                    "truncated: {} payload bytes, expected {nbytes}",
                    nbytes - left
                ))
            } else {
                io(e)
            }
        })?;
        h.update_rayon(c);
        payload.extend(
            c.chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))),
        );
        left -= c.len();
    }
    let mut extra = [0u8; 1];
    if reader.read(&mut extra).map_err(io)? != 0 {
        return Err(bad(format!(
            "truncated or padded: more than {nbytes} payload bytes"
        )));
    }
    if h.finalize().to_hex().as_str() != expected {
        return Err(bad(
            "corrupted: the BLAKE3 of the contents does not match".into()
        ));
    }
    if payload.iter().any(|v| !v.is_finite()) {
        return Err(bad("corrupted: non-finite values".into()));
    }
    file.payload = payload;
    Ok(file)
}

/// Opens `path` for [`read_checked`]; a missing file's error says so.
pub fn open_checked(path: &Path) -> Result<std::io::BufReader<std::fs::File>> {
    std::fs::File::open(path)
        .map(|f| std::io::BufReader::with_capacity(1 << 16, f))
        .map_err(|e| Error::Cache {
            path: path.display().to_string(),
            reason: if e.kind() == std::io::ErrorKind::NotFound {
                "not found; computing the calibration".into()
            } else {
                format!("cannot read: {e}")
            },
        })
}

/// Verifies that `path` is a whole checked file of `magic` under its own name: the header's
/// key gives the name (`file_name` of it), and [`read_checked`]'s checksum covers the header
/// and the payload, so a truncated, corrupted or foreign file fails; `what` names the kind in
/// the error ("an apodizer design file"). It does not say which inputs the file is for: the
/// caller's `load` checks that against the key it computes. Returns the verified file.
pub fn verify_named(
    path: &Path,
    magic: &str,
    what: &str,
    file_name: impl Fn(&CacheKey) -> String,
) -> Result<CheckedFile> {
    let name = path.display().to_string();
    let bad = |reason: String| Error::Cache {
        path: name.clone(),
        reason,
    };
    let mut lines = open_checked(path)?.lines();
    let mut next = || -> Option<String> { lines.next()?.ok() };
    if next().as_deref() != Some(magic) {
        return Err(bad(format!("not {what}")));
    }
    let field = |l: Option<String>, k: &str| {
        l.and_then(|l| l.strip_prefix(&format!("{k} ")).map(str::to_string))
    };
    let (Some(hex), Some(version)) = (field(next(), "key"), field(next(), "version")) else {
        return Err(bad("corrupted header".into()));
    };
    let key = CacheKey { hex, version };
    if key.hex.len() < 16 || path.file_name().and_then(|n| n.to_str()) != Some(&file_name(&key)) {
        return Err(bad("its key is not its name".into()));
    }
    read_checked(open_checked(path)?, magic, &key, &name)
}

/// Hex BLAKE3 of `values` as little-endian bytes: a key input for arrays (a pupil map, a
/// mask), so that a cache keyed by it misses whenever any value changes.
pub fn digest_f64(values: impl IntoIterator<Item = f64>) -> String {
    let mut h = blake3::Hasher::new();
    for v in values {
        h.update(&v.to_le_bytes());
    }
    h.finalize().to_hex().to_string()
}

/// The file's bytes for `solution` under `key`.
pub fn to_bytes(key: &CacheKey, solution: &Reconstructor) -> Vec<u8> {
    let fields = [
        ("modes", solution.modes().to_string()),
        ("measurements", solution.measurements().to_string()),
        ("kept", solution.kept().to_string()),
        ("regularisation", reg_text(solution.regularisation())),
    ];
    checked_to_bytes(
        MAGIC,
        key,
        &fields,
        &[solution.data(), solution.eigenvalues()],
    )
}

/// Writes `bytes` to `path` so that a crash at any moment leaves either the old file, or the
/// new one complete, under `path` ([`optics_core::atomic::write_atomic`], the one atomic
/// writer of the workspace: a fresh `create_new` dot-file beside `path`, `fsync`ed and
/// renamed over it). The temporaries that killed processes left in the same folder are
/// removed first ([`optics_core::atomic::remove_stale`]), so a cache folder never keeps them.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let folder = optics_core::atomic::folder_of(path);
    optics_core::atomic::remove_stale(folder);
    optics_core::atomic::write_atomic(path, bytes)
}

/// Saves `solution` to `path` atomically ([`write_atomic`]).
pub fn save(path: &Path, key: &CacheKey, solution: &Reconstructor) -> Result<()> {
    write_atomic(path, &to_bytes(key, solution)).map_err(|e| Error::Cache {
        path: path.display().to_string(),
        reason: format!("cannot write: {e}"),
    })
}

/// Parses and verifies cache bytes against `key`; the error's reason says why it is unusable.
pub fn from_bytes(bytes: &[u8], key: &CacheKey, path: &str) -> Result<Reconstructor> {
    solution_of(read_checked(bytes, MAGIC, key, path)?, path)
}

/// The solution of a verified calibration file.
fn solution_of(file: CheckedFile, path: &str) -> Result<Reconstructor> {
    let bad = |reason: String| Error::Cache {
        path: path.to_string(),
        reason,
    };
    let (modes, meas, kept) = (
        file.count("modes", path)?,
        file.count("measurements", path)?,
        file.count("kept", path)?,
    );
    let reg = parse_reg(file.field("regularisation", path)?)
        .ok_or_else(|| bad("corrupted header: regularisation".into()))?;
    let expected = modes.checked_mul(meas).and_then(|v| v.checked_add(modes));
    if expected != Some(file.payload.len()) {
        return Err(bad("corrupted header: sizes disagree".into()));
    }
    let mut data = file.payload;
    let eig = data.split_off(modes * meas);
    Ok(Reconstructor::from_parts(
        modes, meas, data, eig, kept, reg,
    )?)
}

/// Loads and verifies the cache at `path` for `key`, streaming the file ([`read_checked`]),
/// after removing the temporaries that killed runs left in its folder
/// ([`optics_core::atomic::remove_stale`]).
pub fn load(path: &Path, key: &CacheKey) -> Result<Reconstructor> {
    // A cache hit writes nothing: the temporaries of killed runs go here too.
    optics_core::atomic::remove_stale(optics_core::atomic::folder_of(path));
    let name = path.display().to_string();
    solution_of(read_checked(open_checked(path)?, MAGIC, key, &name)?, &name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solution() -> Reconstructor {
        let data: Vec<f64> = (0..12).map(|i| i as f64 * 0.5 - 1.0).collect();
        Reconstructor::from_parts(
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
    fn a_format_1_file_is_rejected_as_foreign() {
        // The older layout (SHA-256 line): never parsed as this format.
        let key = CacheKey::new("a = 1", "0.1.0");
        let bytes = to_bytes(&key, &solution());
        let text = String::from_utf8_lossy(&bytes).replacen(MAGIC, "SNWFC-SCC-CALIBRATION 1", 1);
        let e = from_bytes(text.as_bytes(), &key, "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a calibration file of this format"), "{e}");
    }

    #[test]
    fn the_checksum_is_blake3_of_header_and_payload() {
        // Independent computation: the one-shot `blake3::hash` of the bytes before the checksum
        // line and of the payload, concatenated.
        let key = CacheKey::new("a = 1", "0.1.0");
        let bytes = to_bytes(&key, &solution());
        let text = String::from_utf8_lossy(&bytes).to_string();
        let at = text.find("blake3 ").unwrap();
        let end = text.find("\n\n").unwrap();
        let mut joined = bytes[..at].to_vec();
        joined.extend_from_slice(&bytes[end + 2..]);
        assert_eq!(&text[at + 7..end], blake3::hash(&joined).to_hex().as_str());
    }

    #[test]
    fn a_save_removes_the_temporaries_of_killed_runs() {
        let dir = tempfile::tempdir().unwrap();
        let key = CacheKey::new("b", "v");
        let path = dir.path().join(key.file_name());
        // A killed run's temporary (no process has id 4294967295).
        let host = optics_core::atomic::host();
        let left = dir
            .path()
            .join(format!(".{}.{host}.4294967295.0.tmp", key.file_name()));
        std::fs::write(&left, b"partial").unwrap();
        save(&path, &key, &solution()).unwrap();
        assert!(!left.exists());
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    #[test]
    fn a_failed_write_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("scc-cache-fail-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // The target is an existing non-empty folder: the rename fails after the temporary
        // was written; the error is reported and the temporary removed.
        let target = dir.join("occupied");
        std::fs::create_dir_all(target.join("inside")).unwrap();
        assert!(write_atomic(&target, b"bytes").is_err());
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("occupied")]);
        std::fs::remove_dir_all(&dir).unwrap();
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
