//! Writing outputs so that they are never half-written or mixed, and never
//! in place of what skysail did not write.
//!
//! A run's folder is one transaction (`Staged`): everything goes into a
//! staging folder beside the destination, and only a complete run replaces
//! the destination, by renaming the old folder aside, the staging folder
//! into place and then removing the old one. Only a folder that does not
//! exist, is empty, or holds skysail's marker file (`MARKER`, written into
//! every folder skysail makes) is replaced; any other is refused before
//! anything moves. Paths are resolved (symbolic links included) before the
//! check, and a lock file beside the resolved destination makes a second
//! run into the same folder fail at once. A run killed between the two
//! renames leaves the previous folder set aside; the next run puts it back.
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

/// The file skysail writes into every folder it makes. A folder is
/// replaced only when it does not exist, is empty, or holds this marker:
/// any other folder is someone else's and is refused, untouched.
pub const MARKER: &str = ".skysail";

/// What the marker says, for a person who finds it.
const MARKER_TEXT: &str =
    "This folder was written by skysail. skysail replaces a folder only when it holds this file.\n";

/// An output folder being written: the staging folder and the lock.
#[derive(Debug)]
pub struct Staged {
    /// The destination as the user named it (for messages).
    shown: PathBuf,
    /// The destination with its symbolic links resolved.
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

/// Whether `dir` (an existing folder) is one skysail may replace: empty, or
/// holding the marker. Reads only the folder's listing.
fn replaceable(dir: &Path) -> Result<bool> {
    let mut entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    Ok(entries.next().is_none() || dir.join(MARKER).is_file())
}

/// `path` with its symbolic links resolved: the path itself when it exists,
/// else its nearest existing ancestor resolved and the rest appended.
pub fn resolved(path: &Path) -> Result<PathBuf> {
    let abs = std::path::absolute(path).map_err(|e| Error::io(path, e))?;
    if std::fs::symlink_metadata(&abs).is_ok() {
        return std::fs::canonicalize(&abs).map_err(|e| {
            output_error(
                path,
                format!(
                    "cannot be resolved ({e}); a symbolic link must point at an existing folder"
                ),
            )
        });
    }
    let mut rest = Vec::new();
    let mut at = abs.as_path();
    while std::fs::symlink_metadata(at).is_err() {
        rest.push(at.file_name().map(|n| n.to_os_string()).unwrap_or_default());
        at = match at.parent() {
            Some(p) => p,
            None => break,
        };
    }
    let mut out = std::fs::canonicalize(at).map_err(|e| Error::io(at, e))?;
    for part in rest.iter().rev() {
        match part.to_str() {
            Some("..") => {
                out.pop();
            }
            Some(".") => {}
            _ => out.push(part),
        }
    }
    Ok(out)
}

/// Refuses `dest` (resolved) unless skysail may replace it: an error naming
/// `shown` and what to do. A folder that holds the working directory is
/// never replaced.
fn check_replaceable(shown: &Path, dest: &Path) -> Result<()> {
    if let Ok(cwd) = std::env::current_dir().and_then(std::fs::canonicalize) {
        if cwd.starts_with(dest) {
            return Err(output_error(
                shown,
                "holds the working directory; skysail will not replace it: choose another --out",
            ));
        }
    }
    if dest.is_file() {
        return Err(output_error(
            shown,
            "is a file; an output location must be a folder",
        ));
    }
    if dest.is_dir() && !replaceable(dest)? {
        return Err(output_error(
            shown,
            format!(
                "is a folder that skysail did not write (it has files and no {MARKER} marker); \
                 skysail replaces only its own folders and has left it as it is: \
                 choose another --out (or output.dir), or move or remove this folder yourself"
            ),
        ));
    }
    Ok(())
}

/// Makes `dir` a skysail folder that stays in place (a study's folder
/// while single cases are flown into it): created with the marker, or
/// marked when empty; refused when it holds files of someone else's.
pub fn claim(dir: &Path) -> Result<()> {
    let dest = resolved(dir)?;
    check_replaceable(dir, &dest)?;
    std::fs::create_dir_all(&dest).map_err(|e| Error::io(dir, e))?;
    if !dest.join(MARKER).is_file() {
        write_atomic(&dest.join(MARKER), MARKER_TEXT.as_bytes())?;
    }
    Ok(())
}

/// The folders a killed run left beside `dest` (named `name`), each with
/// whether it is a set-aside previous folder (`.NAME.old-PID`): those
/// first, then staging folders.
fn leftovers(parent: &Path, name: &str) -> Vec<(bool, PathBuf)> {
    let mut found: Vec<(u8, PathBuf)> = std::fs::read_dir(parent)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            let order = if n.starts_with(&format!(".{name}.old-")) {
                0
            } else if n.starts_with(&format!(".{name}.staging-")) {
                1
            } else {
                return None;
            };
            e.file_type().ok()?.is_dir().then(|| (order, e.path()))
        })
        .collect();
    found.sort();
    found.into_iter().map(|(o, p)| (o == 0, p)).collect()
}

/// The subfolders a study (`cases`) or an optimisation (`evaluations`,
/// `optimum`) carries over into its new folder.
pub const KEPT: [&str; 3] = ["cases", "evaluations", "optimum"];

impl Staged {
    /// Checks and locks `dest`, restores or clears what killed runs left
    /// beside it, and creates a fresh staging folder; fails before anything
    /// is flown when the location cannot be used. `dest` may not exist, or
    /// be an empty folder or one that skysail wrote (it holds `MARKER`);
    /// any other folder is refused and left as it is.
    pub fn begin(shown: &Path) -> Result<Self> {
        let only_dots = shown.components().all(|c| matches!(c, Component::CurDir));
        if only_dots || shown.as_os_str().is_empty() {
            return Err(output_error(
                shown,
                "is not a usable output folder: name a folder below the working directory or elsewhere, not the file system root, '' or '.'",
            ));
        }
        let dest = resolved(shown)?;
        let (Some(parent), Some(name)) = (dest.parent(), dest.file_name()) else {
            return Err(output_error(
                shown,
                "is not a usable output folder: name a folder below the working directory or elsewhere, not the file system root, '' or '.'",
            ));
        };
        let (parent, name) = (parent.to_path_buf(), name.to_string_lossy().into_owned());
        check_replaceable(shown, &dest)?;
        std::fs::create_dir_all(&parent).map_err(|e| Error::io(&parent, e))?;
        // Keyed on the resolved path: two spellings of one folder share it.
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
                    shown,
                    format!(
                        "another skysail process is writing this folder (it holds {}); wait for it or choose another --out",
                        lock.display()
                    ),
                ))
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(Error::io(&lock, e)),
        }
        // Under the lock, anything set aside or staged for this destination
        // belongs to a run that was killed.
        for (is_old, left) in leftovers(&parent, &name) {
            let shown_left = left.display();
            if is_old && !dest.exists() {
                // Killed between its two renames: the previous folder is
                // the only complete one. Put it back.
                std::fs::rename(&left, &dest).map_err(|e| Error::io(&left, e))?;
                eprintln!(
                    "restored {} from {shown_left}, where a run killed while replacing it had set it aside",
                    shown.display()
                );
                continue;
            }
            if !replaceable(&left)? {
                eprintln!(
                    "left {shown_left} as it is: it is named like a skysail leftover but has no {MARKER} marker"
                );
                continue;
            }
            // A study or optimisation killed while committing left its
            // finished cases or evaluations in the staging folder: move
            // them back first.
            for sub in KEPT {
                let (kept, home) = (left.join(sub), dest.join(sub));
                if !is_old && kept.is_dir() && !home.exists() && dest.is_dir() {
                    std::fs::rename(&kept, &home).map_err(|err| Error::io(&kept, err))?;
                    eprintln!(
                        "moved the finished {sub} in {shown_left} back into {}",
                        shown.display()
                    );
                }
            }
            std::fs::remove_dir_all(&left).map_err(|err| Error::io(&left, err))?;
            eprintln!("removed {shown_left}, left by an interrupted run");
        }
        // The folder may have been restored above: check it again.
        check_replaceable(shown, &dest)?;
        // A staging folder of this process id left unmarked above stays
        // too: creating it then fails, naming it.
        let staging = parent.join(format!(".{name}.staging-{}", std::process::id()));
        std::fs::create_dir(&staging).map_err(|e| Error::io(&staging, e))?;
        // The marker first; it also proves the location writable now, not
        // after the flight.
        write_atomic(&staging.join(MARKER), MARKER_TEXT.as_bytes())?;
        Ok(Self {
            shown: shown.to_path_buf(),
            dest,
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
        // Checked again: someone may have put files there during the run.
        if let Err(e) = check_replaceable(&self.shown, &self.dest) {
            // The results are kept where they are, and said where.
            self.committed = true;
            return Err(output_error(
                &self.shown,
                format!(
                    "{e}; the new results were left in {}",
                    self.staging.display()
                ),
            ));
        }
        let had = self.dest.exists();
        if had {
            std::fs::rename(&self.dest, &old).map_err(|e| Error::io(&self.shown, e))?;
            test_hook::between_renames();
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.dest) {
            if had {
                // Put the previous folder back before reporting.
                let _ = std::fs::rename(&old, &self.dest);
            }
            return Err(Error::io(&self.shown, e));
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
        self.commit_keeping_all(&[keep])
    }

    /// `commit_keeping` for several subfolders.
    pub fn commit_keeping_all(self, keep: &[&str]) -> Result<()> {
        for k in keep {
            let from = self.dest.join(k);
            if from.is_dir() {
                let to = self.staging.join(k);
                std::fs::rename(&from, &to).map_err(|e| Error::io(&from, e))?;
            }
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
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Refuses to replace `path` when it exists and does not start with
/// `signature`, the first bytes skysail writes into such a file: a single
/// file a user names (`--out` of `table export`, `wind sample`, ...) is
/// replaced only when skysail wrote it. Reads only those first bytes.
pub fn check_owned_file(path: &Path, signature: &[u8]) -> Result<()> {
    use std::io::Read;
    let Ok(meta) = std::fs::metadata(path) else {
        return Ok(());
    };
    if meta.is_dir() {
        return Err(output_error(path, "is a folder; name a file to write"));
    }
    let mut head = vec![0u8; signature.len()];
    let ours = std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok()
        && head == signature;
    if !ours {
        return Err(output_error(
            path,
            "exists and is not a file skysail wrote; skysail replaces only its own files and has \
             left it as it is: choose another --out, or move or remove it yourself",
        ));
    }
    Ok(())
}

/// Writes `path` atomically from `write`, which streams into a buffered
/// temporary file beside it (bounded memory, whatever the size); the file
/// replaces `path` only when `write` succeeded.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    test_hook::file_written();
    // A new file of a name nobody else holds (created exclusively), removed
    // again unless it replaces `path` whole.
    let result = (|| {
        let tmp = tempfile::Builder::new()
            .prefix(&format!(".{name}."))
            .suffix(".tmp")
            .tempfile_in(dir)?;
        let mut f = std::io::BufWriter::with_capacity(1 << 20, tmp);
        write(&mut f)?;
        let tmp = f.into_inner().map_err(|e| e.into_error())?;
        tmp.as_file().sync_all()?;
        tmp.persist(path).map(drop).map_err(|e| e.error)
    })();
    result.map_err(|e| Error::io(path, e))
}

/// Faults injected for tests of interrupted runs: with
/// `SKYSAIL_TEST_ABORT_AFTER_FILES=N` the process aborts (as a kill -9
/// would end it) before writing file N + 1; with
/// `SKYSAIL_TEST_ABORT_BETWEEN_RENAMES=1` it aborts after setting the
/// previous folder aside and before moving the new one into place.
mod test_hook {
    use std::sync::atomic::{AtomicUsize, Ordering};

    pub fn between_renames() {
        if std::env::var_os("SKYSAIL_TEST_ABORT_BETWEEN_RENAMES").is_some() {
            std::process::abort();
        }
    }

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
