//! Writing outputs so that they are never half-written or mixed.
//!
//! A run's folder is one transaction (`Staged`): everything goes into a
//! staging folder beside the destination, and only a complete run replaces
//! the destination, by renaming the old folder aside, the staging folder
//! into place and then removing the old one. A lock file beside the
//! destination makes a second run into the same folder fail at once.
//! Single files (`write_atomic`) go to a temporary name and are renamed.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Component, Path, PathBuf};

/// Whether `name` is a safe folder name: letters, digits, `-`, `_`, `=` and `.`,
/// not starting with a dot, at most 128 characters.
pub fn is_slug(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 128
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.=".contains(c))
}

/// `name` with every character a slug does not allow replaced by `_`.
pub fn safe_chars(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.=".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// `name` made a slug: other characters become `_`, leading dots go.
pub fn slug_of(name: &str) -> String {
    let s: String = safe_chars(name.trim_start_matches('.'))
        .chars()
        .take(128)
        .collect();
    if s.is_empty() {
        "scenario".into()
    } else {
        s
    }
}

/// What a valid name looks like, for messages.
pub const SLUG: &str =
    "must be 1 to 128 letters, digits, '-', '_', '=' or '.', not starting with '.', without path separators";

/// An output folder being written: the staging folder and the lock.
#[derive(Debug)]
pub struct Staged {
    dest: PathBuf,
    staging: PathBuf,
    /// The open lock file; the lock lasts as long as this handle.
    _held: std::fs::File,
    committed: bool,
}

fn output_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Output {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

impl Staged {
    /// Checks and locks `dest`, clears staging folders that killed runs
    /// left, and creates a fresh staging folder beside it; fails before
    /// anything is flown when the location cannot be written.
    pub fn begin(dest: &Path) -> Result<Self> {
        let only_dots = dest.components().all(|c| matches!(c, Component::CurDir));
        let name = dest.file_name().map(|n| n.to_string_lossy().into_owned());
        let name = match name {
            Some(n) if !only_dots && !dest.as_os_str().is_empty() => n,
            _ => {
                return Err(output_error(
                    dest,
                    "is not a usable output folder: name a folder below the working directory or elsewhere, not the file system root, '' or '.'",
                ))
            }
        };
        if dest.is_file() {
            return Err(output_error(
                dest,
                "is a file; an output location must be a folder",
            ));
        }
        let parent = dest
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."))
            .to_path_buf();
        std::fs::create_dir_all(&parent).map_err(|e| Error::io(&parent, e))?;
        let lock = parent.join(format!(".{name}.lock"));
        let held = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock)
            .map_err(|e| Error::io(&lock, e))?;
        match held.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(output_error(
                    dest,
                    format!(
                        "another skysail process is writing this folder (it holds {}); wait for it or choose another --out",
                        lock.display()
                    ),
                ))
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(Error::io(&lock, e)),
        }
        // Under the lock, any staging or set-aside folder of this
        // destination belongs to a run that was killed.
        if let Ok(entries) = std::fs::read_dir(&parent) {
            for e in entries.flatten() {
                let n = e.file_name().to_string_lossy().into_owned();
                let stale = [".staging-", ".old-"]
                    .iter()
                    .any(|tag| n.starts_with(&format!(".{name}{tag}")));
                if stale && e.path().is_dir() {
                    // A study killed while committing left its finished
                    // cases in the staging folder: move them back first.
                    let (kept, home) = (e.path().join("cases"), dest.join("cases"));
                    if kept.is_dir() && !home.exists() {
                        std::fs::create_dir_all(dest).map_err(|err| Error::io(dest, err))?;
                        std::fs::rename(&kept, &home).map_err(|err| Error::io(&kept, err))?;
                    }
                    std::fs::remove_dir_all(e.path()).map_err(|err| Error::io(e.path(), err))?;
                    eprintln!("removed {}, left by an interrupted run", e.path().display());
                }
            }
        }
        let staging = parent.join(format!(".{name}.staging-{}", std::process::id()));
        std::fs::create_dir(&staging).map_err(|e| Error::io(&staging, e))?;
        // Prove the location writable now, not after the flight.
        write_atomic(&staging.join(".probe"), b"")?;
        std::fs::remove_file(staging.join(".probe")).map_err(|e| Error::io(&staging, e))?;
        Ok(Self {
            dest: dest.to_path_buf(),
            staging,
            _held: held,
            committed: false,
        })
    }

    /// The folder to write into.
    pub fn dir(&self) -> &Path {
        &self.staging
    }

    /// Replaces the destination with the staging folder.
    pub fn commit(mut self) -> Result<()> {
        let old = self.staging.with_file_name(format!(
            ".{}.old-{}",
            self.dest.file_name().unwrap_or_default().to_string_lossy(),
            std::process::id()
        ));
        let had = self.dest.exists();
        if had {
            std::fs::rename(&self.dest, &old).map_err(|e| Error::io(&self.dest, e))?;
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.dest) {
            if had {
                // Put the previous folder back before reporting.
                let _ = std::fs::rename(&old, &self.dest);
            }
            return Err(Error::io(&self.dest, e));
        }
        self.committed = true;
        if had {
            std::fs::remove_dir_all(&old).map_err(|e| Error::io(&old, e))?;
        }
        Ok(())
    }
}

impl Staged {
    /// Replaces the destination like `commit`, carrying its `keep`
    /// subfolder (a study's finished `cases/`) over into the new folder
    /// first. Should the process die between the two renames, the next
    /// `begin` on this destination moves `keep` back out of the stale
    /// staging folder before clearing it, so nothing finished is lost.
    pub fn commit_keeping(self, keep: &str) -> Result<()> {
        let from = self.dest.join(keep);
        if from.is_dir() {
            let to = self.staging.join(keep);
            std::fs::rename(&from, &to).map_err(|e| Error::io(&from, e))?;
        }
        self.commit()
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        // A run that failed leaves the destination as it was, and no staging folder.
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// Writes `bytes` to `path` atomically (temporary file + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    test_hook::file_written();
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// A fault injected for tests of interrupted runs: with
/// `SKYSAIL_TEST_ABORT_AFTER_FILES=N` the process aborts (as a kill -9
/// would end it) before writing file N + 1.
mod test_hook {
    use std::sync::atomic::{AtomicUsize, Ordering};

    static WRITTEN: AtomicUsize = AtomicUsize::new(0);

    pub fn file_written() {
        if let Some(n) = std::env::var("SKYSAIL_TEST_ABORT_AFTER_FILES")
            .ok()
            .and_then(|v| v.parse::<usize>().ok())
        {
            if WRITTEN.fetch_add(1, Ordering::SeqCst) >= n {
                std::process::abort();
            }
        }
    }
}

/// Copies the files of `from` (recursively) into `to`, which exists.
pub fn copy_tree(from: &Path, to: &Path) -> Result<()> {
    for e in std::fs::read_dir(from).map_err(|e| Error::io(from, e))? {
        let e = e.map_err(|err| Error::io(from, err))?;
        let target = to.join(e.file_name());
        let kind = e.file_type().map_err(|err| Error::io(e.path(), err))?;
        if kind.is_dir() {
            std::fs::create_dir_all(&target).map_err(|err| Error::io(&target, err))?;
            copy_tree(&e.path(), &target)?;
        } else if kind.is_file() {
            std::fs::copy(e.path(), &target).map_err(|err| Error::io(e.path(), err))?;
        }
    }
    Ok(())
}
