//! Writing outputs so that they are never half-written or mixed, and never
//! in place of what skysail did not write.
//!
//! A run's folder is one transaction (`Staged`): everything goes into a
//! staging folder beside the destination, and only a complete run replaces
//! the destination, by renaming the old folder aside, the staging folder
//! into place and then removing the old one. Only a folder that does not
//! exist, is empty, or holds exactly the files its manifest lists (the
//! marker file `MARKER`, written into every folder skysail makes, with the
//! size and SHA-256 of each file) is replaced; any other is refused before
//! anything moves, with what is in the way. Paths are resolved (symbolic links included) before the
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

/// The file skysail writes into every folder it makes: the folder's
/// manifest (`Marker`), every file skysail wrote there with its size and
/// SHA-256. A folder is replaced only when every file in it is one its
/// manifest lists, unchanged; anything else is someone else's and the
/// folder is refused, untouched. A marker copied elsewhere proves nothing
/// about the files it does not list.
pub const MARKER: &str = ".skysail";

/// What a marker says to a person who finds it.
const MARKER_ABOUT: &str = "This folder was written by skysail. It lists every file skysail wrote here, with its size and SHA-256; skysail replaces the folder only when every file in it is listed here, unchanged, and refuses it otherwise.";

/// Largest marker read, bytes (a manifest of a million files).
const MAX_MARKER_BYTES: u64 = 256 << 20;

/// Most entries an error lists of what is in the way.
const SHOWN_IN_THE_WAY: usize = 10;

/// A folder's marker: the manifest of what skysail wrote into it.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Marker {
    pub written_by: String,
    pub about: String,
    /// `staging` while a run writes the folder, `complete` once committed.
    pub state: String,
    /// Path relative to the folder (`/`-separated) -> (bytes, SHA-256 in hex).
    pub files: std::collections::BTreeMap<String, (u64, String)>,
    /// Folders skysail made here (relative paths), so that an empty one is
    /// known as its own.
    #[serde(default)]
    pub folders: Vec<String>,
    /// SHA-256 (hex) of the marker as written with this field empty: a
    /// marker whose bytes changed in any way reads as none.
    #[serde(default)]
    pub seal: String,
}

const STAGING: &str = "staging";
const COMPLETE: &str = "complete";

impl Marker {
    fn new(state: &str) -> Self {
        Self {
            written_by: format!("skysail {}", env!("CARGO_PKG_VERSION")),
            about: MARKER_ABOUT.into(),
            state: state.into(),
            ..Self::default()
        }
    }

    /// The marker of `dir`, when it has one that skysail wrote (a marker
    /// of an older skysail, without its manifest, reads as none).
    pub fn of(dir: &Path) -> Option<Self> {
        let path = dir.join(MARKER);
        let meta = std::fs::symlink_metadata(&path).ok()?;
        if !meta.is_file() || meta.len() > MAX_MARKER_BYTES {
            return None;
        }
        let text = std::fs::read_to_string(&path).ok()?;
        let m: Self = serde_json::from_str(&text).ok()?;
        // Whole: the text is this marker's, sealed, to the byte.
        let whole = serde_json::to_string_pretty(&m.sealed()).ok()? == text;
        (whole
            && m.written_by.starts_with("skysail")
            && [STAGING, COMPLETE].contains(&m.state.as_str()))
        .then_some(m)
    }

    /// The marker with its seal: the SHA-256 of its text with the seal
    /// empty.
    fn sealed(&self) -> Self {
        use sha2::Digest;
        let mut m = self.clone();
        m.seal.clear();
        let text = serde_json::to_string_pretty(&m).expect("a marker serialises");
        m.seal = sha2::Sha256::digest(text.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        m
    }

    /// Writes the marker, sealed, into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(&self.sealed()).expect("a marker serialises");
        write_atomic(&dir.join(MARKER), text.as_bytes())
    }
}

/// Size and SHA-256 (hex) of the file at `path`, read in blocks.
pub fn sha256_file(path: &Path) -> std::io::Result<(u64, String)> {
    use sha2::Digest;
    let mut f = std::fs::File::open(path)?;
    let mut h = sha2::Sha256::new();
    let n = std::io::copy(&mut f, &mut h)?;
    let hex = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
    Ok((n, hex))
}

/// `name` is `.X.lock`: a lock file skysail keeps beside a folder `X`.
fn is_lock_name(name: &str) -> bool {
    name.len() > 6 && name.starts_with('.') && name.ends_with(".lock")
}

/// `name` is `.{of}.{kind}-PID` for a whole number PID; returns the PID.
fn leftover_pid(name: &str, of: &str, kind: &str) -> Option<u32> {
    let rest = name.strip_prefix(&format!(".{of}.{kind}-"))?;
    (!rest.is_empty() && rest.bytes().all(|b| b.is_ascii_digit()))
        .then(|| rest.parse().ok())
        .flatten()
}

/// A staging or set-aside folder of skysail's own: `.X.staging-PID` or
/// `.X.old-PID` for any `X`.
fn is_leftover_name(name: &str) -> bool {
    let Some(rest) = name.strip_prefix('.') else {
        return false;
    };
    ["staging", "old"].iter().any(|kind| {
        rest.rfind(&format!(".{kind}-")).is_some_and(|at| {
            let of = &rest[..at];
            !of.is_empty() && leftover_pid(name, of, kind).is_some()
        })
    })
}

/// The subfolders a study (`cases`) or an optimisation (`evaluations`,
/// `optimum`) carries over into its new folder.
pub const KEPT: [&str; 3] = ["cases", "evaluations", "optimum"];

/// A folder skysail makes to hold folders of its own before the manifest
/// above it is written: a study's `cases/`, an optimisation's
/// `evaluations/`, a case's `NAME.shards/`.
fn is_container_name(name: &str) -> bool {
    KEPT.contains(&name) || name.ends_with(".shards")
}

/// What is in the way of replacing a folder, one line per entry (its path
/// relative to the folder and why).
#[derive(Debug, Default)]
struct InTheWay(Vec<String>);

impl InTheWay {
    fn add(&mut self, rel: &str, why: &str) {
        self.0.push(format!("{rel} ({why})"));
    }
}

fn rel_join(rel: &str, name: &str) -> String {
    if rel.is_empty() {
        name.to_string()
    } else {
        format!("{rel}/{name}")
    }
}

/// Walks the folder `root` (the unit that `marker` describes) below `rel`,
/// adding to `out` every entry that is not skysail's: a file the manifest
/// does not list or that changed, a link, a folder skysail did not make.
/// A subfolder with a marker of its own is its own unit, checked against
/// its own manifest. Returns whether the folder below `rel` holds anything.
fn walk_unit(root: &Path, rel: &str, marker: &Marker, out: &mut InTheWay) -> Result<bool> {
    let here = if rel.is_empty() {
        root.to_path_buf()
    } else {
        root.join(rel)
    };
    // An entry that vanishes while it is walked (a case of a concurrent
    // job-array task being committed) was skysail's.
    let listing = match std::fs::read_dir(&here) {
        Ok(l) => l,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(false),
        Err(e) => return Err(Error::io(&here, e)),
    };
    let mut names: Vec<std::ffi::OsString> = listing
        .map(|e| e.map(|e| e.file_name()))
        .collect::<std::io::Result<_>>()
        .map_err(|e| Error::io(&here, e))?;
    names.sort();
    let any = !names.is_empty();
    for os in names {
        let Some(name) = os.to_str() else {
            out.add(
                &rel_join(rel, &os.to_string_lossy()),
                "not written by skysail",
            );
            continue;
        };
        let r = rel_join(rel, name);
        let path = here.join(name);
        if rel.is_empty() && name == MARKER {
            continue;
        }
        let meta = match std::fs::symlink_metadata(&path) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(Error::io(&path, e)),
        };
        if meta.is_dir() {
            if std::fs::symlink_metadata(path.join(MARKER)).is_ok() {
                let mut inner = InTheWay::default();
                check_unit(&path, name, &mut inner)?;
                for line in inner.0 {
                    out.0.push(format!("{r}/{line}"));
                }
                continue;
            }
            let held = walk_unit(root, &r, marker, out)?;
            let made = marker.folders.iter().any(|f| f == &r)
                || marker.files.keys().any(|f| f.starts_with(&format!("{r}/")))
                || is_container_name(name);
            if !held && !made {
                out.add(&format!("{r}/"), "an empty folder skysail did not make");
            }
        } else if meta.is_file() {
            match marker.files.get(&r) {
                Some((size, hash)) => {
                    let same = meta.len() == *size
                        && match sha256_file(&path) {
                            Ok(sum) => sum.1 == *hash,
                            Err(e) if e.kind() == std::io::ErrorKind::NotFound => true,
                            Err(e) => return Err(Error::io(&path, e)),
                        };
                    if !same {
                        out.add(&r, "changed since skysail wrote it");
                    }
                }
                None if is_lock_name(name) && meta.len() == 0 => {}
                None => out.add(&r, "not written by skysail"),
            }
        } else if meta.file_type().is_symlink() {
            out.add(&r, "a link skysail did not make");
        } else {
            out.add(&r, "not a regular file");
        }
    }
    Ok(any)
}

/// Checks the skysail folder `dir` (named `name` in its parent) against
/// its marker, adding what is in the way to `out`. A staging folder is
/// skysail's whole only where its name is one skysail gives staging
/// folders (`.X.staging-PID`); a folder without a readable marker is
/// nobody's of skysail's.
fn check_unit(dir: &Path, name: &str, out: &mut InTheWay) -> Result<()> {
    match Marker::of(dir) {
        Some(m) if m.state == COMPLETE => {
            walk_unit(dir, "", &m, out)?;
        }
        Some(_) if is_leftover_name(name) => {}
        Some(_) => out.add(
            MARKER,
            "a marker of a folder still being written, outside the place skysail writes one",
        ),
        None => out.add(
            MARKER,
            "not a manifest skysail wrote: changed since it was written, an older skysail's marker, or another file of that name",
        ),
    }
    Ok(())
}

/// What stands in the way of replacing the existing folder `dir`: empty
/// when it is empty or holds exactly what its manifest lists.
fn in_the_way(dir: &Path) -> Result<Vec<String>> {
    let mut entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    if entries.next().is_none() {
        return Ok(Vec::new());
    }
    let mut out = InTheWay::default();
    if std::fs::symlink_metadata(dir.join(MARKER)).is_err() {
        return Ok(vec!["(no .skysail manifest)".into()]);
    }
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    check_unit(dir, &name, &mut out)?;
    Ok(out.0)
}

/// Whether `dir` (an existing folder) is one skysail may replace: empty, or
/// holding exactly the files its manifest lists, unchanged.
fn replaceable(dir: &Path) -> Result<bool> {
    Ok(in_the_way(dir)?.is_empty())
}

/// Checks that every file the manifest of the run folder `dir` lists is
/// there as skysail wrote it, before a command reads it (`compare`,
/// `merge`, `report`); files added beside them do not matter to a reader.
pub fn verify_for_reading(dir: &Path) -> Result<()> {
    let fail = |message: String| Error::Malformed {
        file: dir.display().to_string(),
        message,
    };
    if !dir.is_dir() {
        return Err(fail("is not a folder; name a run's folder".into()));
    }
    let m = Marker::of(dir)
        .filter(|m| m.state == COMPLETE)
        .ok_or_else(|| {
            fail(format!(
                "is not a folder skysail finished: it has no {MARKER} manifest (fly it again)"
            ))
        })?;
    for (rel, (size, hash)) in &m.files {
        let path = dir.join(rel);
        match sha256_file(&path) {
            Ok((n, h)) if n == *size && h == *hash => {}
            Ok(_) => {
                return Err(fail(format!(
                    "{rel} changed since skysail wrote it; results are read only as they were written (fly the run again)"
                )))
            }
            Err(_) => {
                return Err(fail(format!(
                    "{rel} is missing; results are read only as they were written (fly the run again)"
                )))
            }
        }
    }
    Ok(())
}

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

/// `path` made absolute with its symbolic links resolved: each existing
/// prefix resolved as the file system resolves it, and after the first
/// part that does not exist, `.` and `..` taken lexically (`y/../c` with
/// `y` missing is `c`), so that the path checked and locked is the path
/// written.
pub fn resolved(path: &Path) -> Result<PathBuf> {
    let abs = std::path::absolute(path).map_err(|e| Error::io(path, e))?;
    let mut out = PathBuf::new();
    let mut exists = true;
    for c in abs.components() {
        match c {
            Component::Prefix(_) | Component::RootDir => out.push(c.as_os_str()),
            Component::CurDir => {}
            Component::ParentDir => {
                // `out` is resolved while it exists: its parent is the
                // file system's parent.
                out.pop();
                exists = std::fs::symlink_metadata(&out).is_ok();
            }
            Component::Normal(part) => {
                out.push(part);
                if exists {
                    if std::fs::symlink_metadata(&out).is_ok() {
                        out = std::fs::canonicalize(&out).map_err(|e| {
                            output_error(
                                path,
                                format!(
                                    "cannot be resolved ({e}); a symbolic link must point at an existing folder"
                                ),
                            )
                        })?;
                    } else {
                        exists = false;
                    }
                }
            }
        }
    }
    Ok(out)
}

/// Refuses `dest` (resolved) unless skysail may replace it: an error naming
/// `shown`, what is in the way and what to do. A folder that holds the
/// working directory is never replaced.
fn check_replaceable(shown: &Path, dest: &Path) -> Result<()> {
    if let Ok(cwd) = std::env::current_dir().and_then(std::fs::canonicalize) {
        if cwd.starts_with(dest) {
            return Err(output_error(
                shown,
                "holds the working directory; skysail will not replace it: choose another --out",
            ));
        }
    }
    let Ok(meta) = std::fs::symlink_metadata(dest) else {
        return Ok(());
    };
    if !meta.is_dir() {
        return Err(output_error(
            shown,
            "is not a folder (a file or another kind of entry); an output location must be a folder",
        ));
    }
    let lines = in_the_way(dest)?;
    if lines.is_empty() {
        return Ok(());
    }
    if lines.len() == 1 && lines[0] == "(no .skysail manifest)" {
        return Err(output_error(
            shown,
            format!(
                "is a folder that skysail did not write (it has files and no {MARKER} manifest); \
                 skysail replaces only its own folders and has left it as it is: \
                 choose another --out (or output.dir), or move or remove this folder yourself"
            ),
        ));
    }
    let mut list: String = lines
        .iter()
        .take(SHOWN_IN_THE_WAY)
        .map(|l| format!("\n  {}", crate::input::shown(l)))
        .collect();
    if lines.len() > SHOWN_IN_THE_WAY {
        list += &format!("\n  and {} more", lines.len() - SHOWN_IN_THE_WAY);
    }
    Err(output_error(
        shown,
        format!(
            "holds files that skysail did not write there, or that changed since it wrote them; \
             skysail replaces a folder only when every file in it is one its {MARKER} manifest \
             lists, unchanged, and has left this one as it is:{list}\n\
             move these out of the folder (or remove them) and run again, or choose another --out"
        ),
    ))
}

/// Whether the existing folder `dest` (resolved) is a mount point: listed
/// as one in `/proc/self/mountinfo` (bind mounts of the same file system
/// included), or on another device than its parent.
fn is_mount_point(dest: &Path) -> bool {
    /// A mount point as mountinfo writes it: space, tab, newline and
    /// backslash as octal escapes.
    fn unescaped(field: &str) -> String {
        let b = field.as_bytes();
        let mut out = Vec::with_capacity(b.len());
        let mut i = 0;
        while i < b.len() {
            let octal = b
                .get(i + 1..i + 4)
                .filter(|d| d.iter().all(|c| (b'0'..=b'7').contains(c)));
            match (b[i], octal) {
                (b'\\', Some(d)) => {
                    out.push((d[0] - b'0') * 64 + (d[1] - b'0') * 8 + (d[2] - b'0'));
                    i += 4;
                }
                (c, _) => {
                    out.push(c);
                    i += 1;
                }
            }
        }
        String::from_utf8_lossy(&out).into_owned()
    }
    if let Ok(info) = std::fs::read_to_string("/proc/self/mountinfo") {
        let listed = info
            .lines()
            .filter_map(|l| l.split(' ').nth(4))
            .any(|m| Path::new(&unescaped(m)) == dest);
        if listed {
            return true;
        }
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let parent = dest.parent().unwrap_or(dest);
        if let (Ok(a), Ok(b)) = (std::fs::metadata(dest), std::fs::metadata(parent)) {
            return a.dev() != b.dev() || a.ino() == b.ino();
        }
    }
    false
}

/// Refuses the existing folder `dest` (resolved) when the folder cannot be
/// renamed away, as replacing it needs: a mount point (a volume, a stick),
/// found by its device, or (where devices cannot be compared) a folder the
/// file system will not move. Checked before anything flies.
fn check_renamable(shown: &Path, dest: &Path, aside: &Path) -> Result<()> {
    if !dest.is_dir() {
        return Ok(());
    }
    let inside = |why: &str| {
        output_error(
            shown,
            format!(
                "{why}; skysail writes a run by renaming a new folder into place, which this \
                 location does not allow, and has left it as it is: name a folder inside it \
                 (for example --out {}), or another --out",
                shown.join("run").display()
            ),
        )
    };
    if is_mount_point(dest) {
        return Err(inside(
            "is a mount point (a file system or a folder is mounted there)",
        ));
    }
    // Elsewhere the folder is moved aside and back, under the lock.
    let probe = if test_hook::rename_fails() {
        Err(std::io::Error::from(std::io::ErrorKind::ResourceBusy))
    } else if cfg!(unix) {
        Ok(())
    } else {
        std::fs::rename(dest, aside).and_then(|()| std::fs::rename(aside, dest))
    };
    probe.map_err(|e| inside(&format!("cannot be renamed ({e})")))
}

/// Makes `dir` a skysail folder that stays in place (a study's folder
/// while single cases are flown into it): created with an empty manifest,
/// or marked when empty; refused when it holds anything of someone else's.
pub fn claim(dir: &Path) -> Result<()> {
    let dest = resolved(dir)?;
    check_replaceable(dir, &dest)?;
    std::fs::create_dir_all(&dest).map_err(|e| Error::io(dir, e))?;
    if Marker::of(&dest).is_none_or(|m| m.state != COMPLETE) {
        Marker::new(COMPLETE).write(&dest)?;
    }
    Ok(())
}

/// Whether process `pid` is a running skysail (other than this one). On
/// systems without `/proc`, no process is known to run.
fn running_skysail(pid: u32) -> bool {
    if pid == std::process::id() {
        return false;
    }
    std::fs::read_link(format!("/proc/{pid}/exe")).is_ok_and(|exe| {
        exe.file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with("skysail"))
    })
}

/// The folders a killed run left beside `dest` (named `name`), each with
/// whether it is a set-aside previous folder (`.NAME.old-PID`): those
/// first, then staging folders (`.NAME.staging-PID`). Only names of that
/// form with a whole-number PID are skysail's; `.NAME.old-backup` is not.
fn leftovers(parent: &Path, name: &str) -> Vec<(bool, u32, PathBuf)> {
    let mut found: Vec<(u8, u32, PathBuf)> = std::fs::read_dir(parent)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            let (order, pid) = if let Some(pid) = leftover_pid(&n, name, "old") {
                (0, pid)
            } else if let Some(pid) = leftover_pid(&n, name, "staging") {
                (1, pid)
            } else {
                return None;
            };
            let meta = std::fs::symlink_metadata(e.path()).ok()?;
            meta.is_dir().then(|| (order, pid, e.path()))
        })
        .collect();
    found.sort();
    found
        .into_iter()
        .map(|(o, pid, p)| (o == 0, pid, p))
        .collect()
}

impl Staged {
    /// Checks and locks `dest`, restores or clears what killed runs left
    /// beside it, and creates a fresh staging folder; fails before anything
    /// is flown when the location cannot be used. `dest` may not exist, or
    /// be an empty folder or one that skysail wrote (it holds exactly what
    /// its manifest lists); any other folder is refused and left as it is.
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
        // belongs to a run that was killed (the lock is held from the
        // staging folder's creation to the old folder's removal).
        for (is_old, pid, left) in leftovers(&parent, &name) {
            let shown_left = left.display();
            if running_skysail(pid) {
                crate::error::note(&format!(
                    "left {shown_left} as it is: process {pid}, a running skysail, may still use it"
                ));
                continue;
            }
            let ours = replaceable(&left)?;
            if is_old && !dest.exists() {
                if !ours || Marker::of(&left).is_none_or(|m| m.state != COMPLETE) {
                    crate::error::note(&format!(
                        "left {shown_left} as it is: it is named like a folder skysail set aside, but its files are not the ones its manifest lists"
                    ));
                    continue;
                }
                // Killed between its two renames: the previous folder is
                // the only complete one. Put it back.
                std::fs::rename(&left, &dest).map_err(|e| Error::io(&left, e))?;
                crate::error::note(&format!(
                    "restored {} from {shown_left}, where a run killed while replacing it had set it aside",
                    shown.display()
                ));
                continue;
            }
            if !ours {
                crate::error::note(&format!(
                    "left {shown_left} as it is: it is named like a skysail leftover but holds files its {MARKER} manifest does not list"
                ));
                continue;
            }
            // A study or optimisation killed while committing left its
            // finished cases or evaluations in the staging folder: move
            // them back first.
            for sub in KEPT {
                let (kept, home) = (left.join(sub), dest.join(sub));
                if !is_old && kept.is_dir() && !home.exists() && dest.is_dir() {
                    std::fs::rename(&kept, &home).map_err(|err| Error::io(&kept, err))?;
                    crate::error::note(&format!(
                        "moved the finished {sub} in {shown_left} back into {}",
                        shown.display()
                    ));
                }
            }
            std::fs::remove_dir_all(&left).map_err(|err| Error::io(&left, err))?;
            crate::error::note(&format!("removed {shown_left}, left by an interrupted run"));
        }
        // The folder may have been restored above: check it again.
        check_replaceable(shown, &dest)?;
        let aside = parent.join(format!(".{name}.old-{}", std::process::id()));
        check_renamable(shown, &dest, &aside)?;
        // A staging folder of this process id left unmarked above stays
        // too: creating it then fails, naming it.
        let staging = parent.join(format!(".{name}.staging-{}", std::process::id()));
        std::fs::create_dir(&staging).map_err(|e| Error::io(&staging, e))?;
        // The marker first; it also proves the location writable now, not
        // after the flight.
        Marker::new(STAGING).write(&staging)?;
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

    /// Replaces the destination with the staging folder, its manifest
    /// written first.
    pub fn commit(mut self) -> Result<()> {
        let old = self.staging.with_file_name(format!(
            ".{}.old-{}",
            self.dest.file_name().unwrap_or_default().to_string_lossy(),
            std::process::id()
        ));
        write_manifest(&self.staging)?;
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

/// Writes the complete manifest of `dir` into its marker: every file
/// below it with its size and SHA-256, and every folder, except subfolders
/// with markers of their own (cases, evaluations: their own units) and
/// lock files.
fn write_manifest(dir: &Path) -> Result<()> {
    fn collect(root: &Path, rel: &str, m: &mut Marker) -> Result<()> {
        let here = if rel.is_empty() {
            root.to_path_buf()
        } else {
            root.join(rel)
        };
        for e in std::fs::read_dir(&here).map_err(|e| Error::io(&here, e))? {
            let e = e.map_err(|err| Error::io(&here, err))?;
            let name = e.file_name().to_string_lossy().into_owned();
            let r = rel_join(rel, &name);
            let kind = e.file_type().map_err(|err| Error::io(e.path(), err))?;
            if rel.is_empty() && name == MARKER {
                continue;
            }
            if kind.is_dir() {
                if std::fs::symlink_metadata(e.path().join(MARKER)).is_ok() {
                    continue;
                }
                m.folders.push(r.clone());
                collect(root, &r, m)?;
            } else if kind.is_file() {
                if is_lock_name(&name) && e.metadata().is_ok_and(|md| md.len() == 0) {
                    continue;
                }
                let sum = sha256_file(&e.path()).map_err(|err| Error::io(e.path(), err))?;
                m.files.insert(r, sum);
            }
        }
        Ok(())
    }
    let mut m = Marker::new(COMPLETE);
    collect(dir, "", &mut m)?;
    m.folders.sort();
    m.write(dir)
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
        let prefix = format!(".{name}.");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(".tmp");
        // Created with the mode any new file gets (0666 less the umask),
        // not the private mode of a temporary file.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let tmp = builder.tempfile_in(dir)?;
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
/// previous folder aside and before moving the new one into place; with
/// `SKYSAIL_TEST_RENAME_FAILS=1` an existing destination reads as one that
/// cannot be renamed.
mod test_hook {
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// `SKYSAIL_TEST_RENAME_FAILS=1`: the destination cannot be renamed
    /// (as a mount point cannot), for the check before flying.
    pub fn rename_fails() -> bool {
        std::env::var_os("SKYSAIL_TEST_RENAME_FAILS").is_some()
    }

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
