//! Atomic file writes and their temporaries, for every crate that writes files (the CLI's
//! outputs, the sweeps' case folders, the SCC's calibration, apodizer and aberration caches):
//! a file is written to a temporary dot-file `.<name>.<host>.<pid>.<serial>.tmp` beside it,
//! opened with `create_new` (`O_EXCL`: a file or a symlink already at that name is never
//! followed or truncated), `fsync`ed, renamed over the final name, and the folder `fsync`ed.
//! `<serial>` is a counter of this process, so two threads (or two writes of one thread) never
//! share a temporary. A process killed between the create and the rename leaves its temporary
//! behind; [`remove_stale`] removes, in one folder, the temporaries of this shape whose process
//! is gone (same host, no `/proc/<pid>`), and only those: another host's, or a live
//! process's, stay.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Temporaries of this process so far (the `<serial>` of the names).
static SERIAL: AtomicU64 = AtomicU64::new(0);

/// This machine's name as the temporaries carry it (`-` where none is known): ASCII letters,
/// digits and `-` (every other character becomes `-`), so the name splits on its dots.
pub fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| {
            h.trim()
                .replace(|c: char| !c.is_ascii_alphanumeric() && c != '-', "-")
        })
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "-".into())
}

/// A fresh temporary name for `name`: `.<name>.<host>.<pid>.<serial>.tmp`, unique among this
/// process's temporaries (every call takes the next serial).
pub fn name(name: &str) -> String {
    format!(
        ".{name}.{}.{}.{}.tmp",
        host(),
        std::process::id(),
        SERIAL.fetch_add(1, Ordering::Relaxed)
    )
}

/// The host and the process id of a temporary name of [`name`]'s shape (`None` for any other
/// name).
pub fn owner(file_name: &str) -> Option<(&str, u32)> {
    let inner = file_name.strip_prefix('.')?.strip_suffix(".tmp")?;
    let mut parts = inner.rsplitn(4, '.');
    let serial = parts.next()?;
    let pid = parts.next()?;
    let host = parts.next()?;
    let stem = parts.next()?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    (digits(serial) && digits(pid) && !host.is_empty() && !stem.is_empty())
        .then(|| pid.parse().ok().map(|p| (host, p)))
        .flatten()
}

/// Whether the temporary `file_name` is a leftover of a process that is gone: its name has
/// [`name`]'s shape, its host is this one and `/proc/<pid>` does not exist (Linux; where
/// `/proc` is not mounted nothing is stale).
pub fn is_stale(file_name: &str, this_host: &str) -> bool {
    let Some((host, pid)) = owner(file_name) else {
        return false;
    };
    host == this_host
        && pid != std::process::id()
        && Path::new("/proc/self").exists()
        && !Path::new("/proc").join(pid.to_string()).exists()
}

/// Removes the stale temporaries ([`is_stale`]) directly in `folder`, files and folders
/// (a sweep's unfinished cases); returns how many went. Best effort: an entry that cannot be
/// removed stays.
pub fn remove_stale(folder: &Path) -> usize {
    let me = host();
    let Ok(entries) = std::fs::read_dir(folder) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let file_name = e.file_name();
        if !is_stale(&file_name.to_string_lossy(), &me) {
            continue;
        }
        let path = e.path();
        // `file_type` does not follow a symlink: a link is removed, never its target.
        let gone = match e.file_type() {
            Ok(t) if t.is_dir() => std::fs::remove_dir_all(&path),
            _ => std::fs::remove_file(&path),
        };
        removed += usize::from(gone.is_ok());
    }
    removed
}

/// The folder of `path` (`.` for a bare file name).
pub fn folder_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Writes `bytes` to `path` atomically (module docs): a crash at any moment leaves either the
/// old file or the new one, complete, under `path`. On an error the temporary is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let file_name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} has no file name", path.display()),
        )
    })?;
    let folder = folder_of(path);
    let (tmp, mut file) = create_new(folder, &file_name.to_string_lossy())?;
    let written = (|| {
        file.write_all(bytes)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    sync_folder(folder)
}

/// Creates a fresh temporary for `name` in `folder` with `create_new`; a name already taken
/// (a leftover of an earlier process with this process's id) is skipped for the next serial.
pub fn create_new(folder: &Path, name: &str) -> std::io::Result<(PathBuf, std::fs::File)> {
    let mut tries = 0;
    loop {
        let tmp = folder.join(self::name(name));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && tries < 64 => tries += 1,
            Err(e) => return Err(e),
        }
    }
}

/// `fsync` of a folder (makes a rename in it durable); a no-op where folders cannot be opened.
fn sync_folder(dir: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        std::fs::File::open(dir)?.sync_all()
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_parse_back() {
        let (a, b) = (name("x.fits"), name("x.fits"));
        assert_ne!(a, b);
        assert_eq!(owner(&a), Some((host().as_str(), std::process::id())));
        for other in [
            ".x.fits.12.tmp",
            "x.fits.h.12.3.tmp",
            ".x.h.1a.3.tmp",
            ".h.1.2.tmp",
        ] {
            assert_eq!(owner(other), None, "{other}");
        }
        // This process is alive: its temporaries are never stale.
        assert!(!is_stale(&a, &host()));
    }

    #[test]
    fn a_stale_temporary_is_removed_and_a_live_one_kept() {
        let dir = tempfile::tempdir().unwrap();
        // No process has id 4294967295 (above any pid_max); this process is alive.
        let dead = format!(".c.bin.{}.4294967295.0.tmp", host());
        let live = name("c.bin");
        for n in [&dead, &live] {
            std::fs::write(dir.path().join(n), b"x").unwrap();
        }
        assert_eq!(remove_stale(dir.path()), 1);
        assert!(!dir.path().join(&dead).exists() && dir.path().join(&live).exists());
    }

    #[test]
    fn the_writer_never_follows_a_symlink_at_its_temporary_name() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("victim");
        std::fs::write(&target, b"keep").unwrap();
        // Links at the per-process name `.<name>.<pid>.tmp` and at the next temporary names of
        // this process (other test threads may take some serials meanwhile).
        let pid = std::process::id();
        let next = SERIAL.load(Ordering::Relaxed);
        let names = (next..next + 16).map(|k| format!(".out.json.{}.{pid}.{k}.tmp", host()));
        for n in names.chain([format!(".out.json.{pid}.tmp")]) {
            std::os::unix::fs::symlink(&target, dir.path().join(n)).unwrap();
        }
        write_atomic(&dir.path().join("out.json"), b"new").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"keep");
        assert_eq!(std::fs::read(dir.path().join("out.json")).unwrap(), b"new");
    }

    #[test]
    fn threads_writing_one_file_at_once_never_share_a_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("shared.csv");
        let texts: Vec<Vec<u8>> = (0..8).map(|t| vec![b'a' + t as u8; 4096]).collect();
        std::thread::scope(|s| {
            for t in &texts {
                let path = &path;
                s.spawn(move || {
                    for _ in 0..40 {
                        write_atomic(path, t).unwrap();
                    }
                });
            }
        });
        assert!(texts.contains(&std::fs::read(&path).unwrap()));
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().collect();
        assert_eq!(left.len(), 1, "temporaries left: {left:?}");
    }
}
