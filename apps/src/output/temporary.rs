//! The CLI's output folders: [`OutputFolder::prepare`] creates a run's folder, checks that it
//! is writable and clears it of stale temporaries before any compute. The temporaries and the
//! one atomic writer are [`optics_core::atomic`]'s (re-exported here).

use anyhow::{Context, Result};
use optics_core::atomic::create_new;
pub use optics_core::atomic::{host, is_stale, name, owner, remove_stale, write_atomic};
use std::path::{Path, PathBuf};

/// An output folder made ready before a run computes anything: created, checked writable with
/// a probe file (created with `create_new`, then removed) and cleared of stale temporaries.
#[derive(Debug)]
pub struct OutputFolder {
    /// The folder.
    path: PathBuf,
    /// The outermost folder this call created (`None` when the folder existed).
    created: Option<PathBuf>,
}

impl OutputFolder {
    /// Creates `path` (and its missing parents), writes and removes a probe file in it, and
    /// removes the stale temporaries of earlier killed runs ([`remove_stale`]). The errors
    /// are failures at run time (the environment, exit code 1) naming the folder.
    pub fn prepare(path: &Path) -> Result<Self> {
        let created = path
            .ancestors()
            .take_while(|a| !a.as_os_str().is_empty() && !a.exists())
            .last()
            .map(Path::to_path_buf);
        std::fs::create_dir_all(path)
            .with_context(|| format!("cannot create output folder {}", path.display()))?;
        let folder = Self {
            path: path.to_path_buf(),
            created,
        };
        let probe = create_new(path, "write-probe").map(|(p, _)| p);
        match probe {
            Ok(p) => std::fs::remove_file(&p).with_context(|| {
                format!(
                    "output folder {}: cannot remove {}",
                    path.display(),
                    p.display()
                )
            })?,
            Err(e) => {
                folder.remove_if_empty();
                return Err(e)
                    .with_context(|| format!("output folder {} is not writable", path.display()));
            }
        }
        remove_stale(path);
        Ok(folder)
    }

    /// Removes the folders [`OutputFolder::prepare`] created, innermost first, while they are
    /// empty (a run refused after the check leaves no folder; a folder that another run has
    /// written into meanwhile stays, with its files).
    pub fn remove_if_empty(&self) {
        let Some(top) = &self.created else { return };
        for folder in self.path.ancestors() {
            if std::fs::remove_dir(folder).is_err() || folder == top.as_path() {
                break;
            }
        }
    }
}
