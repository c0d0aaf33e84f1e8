//! The one way rprkin commits files: the [`OutputWriter`].
//!
//! A run writes every output into a staging folder inside the output folder
//! (`.rprkin-staging-PID-N`), then commits them at one point:
//!
//! 1. it writes a journal (`.commit`, the outputs' names) into the staging
//!    folder and syncs it;
//! 2. it moves each output into place by renames, in the order staged, an
//!    earlier output of the same name first moved aside into the staging folder;
//! 3. it removes the staging folder (and the earlier outputs with it).
//!
//! A failed rename puts back what was moved. A run killed before step 1 leaves
//! only its staging folder, which the next run into that folder removes (its
//! process is gone); a run killed during step 2 leaves a journal, and the next
//! run finishes the renames before it starts. Either way the folder then holds
//! one complete set: the earlier one, or the new one. A lock file
//! (`.rprkin.lock`, holding the process id) makes a second run into the same
//! folder fail with [`AppError::InUse`] instead of interleaving.
//!
//! The writer replaces only what rprkin wrote: a frames folder holding only
//! `frame_NNNN.png` files, and files whose first bytes are a PNG, GIF or MCAP
//! signature (or a URDF's `<robot`) as their name says. Anything else in the
//! way is an [`AppError::Foreign`] error, found before anything is written.

use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::{AppError, Result};

const LOCK: &str = ".rprkin.lock";
const STAGING_PREFIX: &str = ".rprkin-staging-";
const JOURNAL: &str = ".commit";
const ASIDE: &str = ".old";

/// What an output is, so that the writer knows what it may replace.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// A folder of `frame_NNNN.png` files.
    Frames,
    /// A single file, recognised by its extension (`.png`, `.gif`, `.mcap`, `.urdf`).
    File,
}

/// Outputs staged by a writer and committed together (see the module docs).
#[derive(Debug)]
pub struct OutputWriter {
    dir: PathBuf,
    staging: PathBuf,
    staged: Vec<String>,
    created_dir: bool,
    locked: bool,
}

/// Whether process `pid` is running (Linux: `/proc/PID`; elsewhere assumed alive).
fn alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
}

/// The process id in a staging folder's name, `.rprkin-staging-PID-N`.
fn staging_pid(name: &str) -> Option<u32> {
    name.strip_prefix(STAGING_PREFIX)?
        .split('-')
        .next()?
        .parse()
        .ok()
}

impl OutputWriter {
    /// A writer of outputs into the folder `dir` (created if missing): takes
    /// the folder's lock, finishes or removes what killed runs left, and makes
    /// its staging folder.
    ///
    /// # Errors
    /// [`AppError::InvalidOption`] when `dir` is empty or a file;
    /// [`AppError::InUse`] when another run holds the folder; [`AppError::Io`].
    pub fn new(dir: &Path) -> Result<Self> {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        if dir.as_os_str().is_empty() {
            return Err(AppError::option("out", "\"\"", "must name a folder"));
        }
        if dir.exists() && !dir.is_dir() {
            return Err(AppError::option(
                "out",
                dir.display(),
                "is a file, not a folder",
            ));
        }
        let created_dir = !dir.exists();
        std::fs::create_dir_all(dir).map_err(|e| AppError::io(dir, e))?;
        let mut writer = OutputWriter {
            dir: dir.to_path_buf(),
            staging: dir.join(format!(
                "{STAGING_PREFIX}{}-{}",
                std::process::id(),
                COUNTER.fetch_add(1, Ordering::Relaxed)
            )),
            staged: Vec::new(),
            created_dir,
            locked: false,
        };
        writer.lock()?;
        writer.locked = true;
        recover(&writer.dir)?;
        std::fs::create_dir(&writer.staging).map_err(|e| AppError::io(&writer.staging, e))?;
        Ok(writer)
    }

    /// A writer for the single file `path` (in its folder, the current one
    /// for a bare name), and the file's name to [`stage`](OutputWriter::stage).
    ///
    /// # Errors
    /// [`AppError::InvalidOption`] when `path` names no file; as [`new`](OutputWriter::new).
    pub fn for_file(path: &Path) -> Result<(Self, String)> {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| AppError::option("out", path.display(), "must name a file"))?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        Ok((OutputWriter::new(dir)?, name))
    }

    /// Takes the folder's lock, or fails naming the live process that holds it.
    ///
    /// The lock file appears with its process id already in it (written to a
    /// private file, then hard-linked into place, which fails if a lock
    /// exists), so a reader never sees an empty lock of a live run.
    fn lock(&self) -> Result<()> {
        let path = self.dir.join(LOCK);
        let mine = self.dir.join(format!("{LOCK}.{}", std::process::id()));
        std::fs::write(&mine, std::process::id().to_string())
            .map_err(|e| AppError::io(&mine, e))?;
        let result = self.link_lock(&mine, &path);
        let _ = std::fs::remove_file(&mine);
        result
    }

    fn link_lock(&self, mine: &Path, path: &Path) -> Result<()> {
        for _ in 0..3 {
            match std::fs::hard_link(mine, path) {
                Ok(()) => return Ok(()),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(path)
                        .ok()
                        .and_then(|s| s.trim().parse::<u32>().ok());
                    match holder {
                        Some(pid) if alive(pid) => {
                            return Err(AppError::InUse {
                                dir: self.dir.clone(),
                                pid,
                            });
                        }
                        // A killed run's lock: take it over.
                        _ => {
                            let _ = std::fs::remove_file(path);
                        }
                    }
                }
                // No hard links here: an exclusive create, then the id.
                Err(_) => {
                    return File::create_new(path)
                        .and_then(|mut f| f.write_all(std::process::id().to_string().as_bytes()))
                        .map_err(|e| match e.kind() {
                            std::io::ErrorKind::AlreadyExists => AppError::InUse {
                                dir: self.dir.clone(),
                                pid: 0,
                            },
                            _ => AppError::io(path, e),
                        });
                }
            }
        }
        Err(AppError::InUse {
            dir: self.dir.clone(),
            pid: 0,
        })
    }

    /// The staging path of the output `name` (a file or folder directly in
    /// the output folder); write it there and [`commit`](OutputWriter::commit)
    /// moves it to `dir/name`.
    ///
    /// # Errors
    /// [`AppError::Foreign`] when `dir/name` exists and is not an output of
    /// this kind that rprkin wrote.
    pub fn stage(&mut self, name: &str, kind: OutputKind) -> Result<PathBuf> {
        check_replaceable(&self.dir.join(name), kind)?;
        if !self.staged.iter().any(|s| s == name) {
            self.staged.push(name.to_owned());
        }
        Ok(self.staging.join(name))
    }

    /// Leaves the output `name` out of the commit (it was staged only as a step).
    pub fn discard(&mut self, name: &str) {
        self.staged.retain(|s| s != name);
    }

    /// Moves every staged output into the output folder and returns their
    /// final paths (see the module docs).
    ///
    /// # Errors
    /// [`AppError::Io`] naming the output that could not be moved; what was
    /// moved before it is put back.
    pub fn commit(self) -> Result<Vec<PathBuf>> {
        let journal = self.staging.join(JOURNAL);
        let mut f = File::create(&journal).map_err(|e| AppError::io(&journal, e))?;
        f.write_all(self.staged.join("\n").as_bytes())
            .and_then(|()| f.sync_all())
            .map_err(|e| AppError::io(&journal, e))?;
        let mut done: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
        for name in &self.staged {
            match move_into_place(&self.staging, &self.dir, name) {
                Ok(step) => done.push(step),
                Err(e) => {
                    let _ = std::fs::remove_file(&journal);
                    roll_back(&done);
                    return Err(e);
                }
            }
        }
        Ok(done.into_iter().map(|(dst, _)| dst).collect())
    }
}

/// Moves `staging/name` to `dir/name`, an earlier `dir/name` first moved
/// aside into `staging/.old/`; returns the final path and where the earlier one went.
fn move_into_place(staging: &Path, dir: &Path, name: &str) -> Result<(PathBuf, Option<PathBuf>)> {
    let (src, dst) = (staging.join(name), dir.join(name));
    let old = staging.join(ASIDE);
    let aside = old.join(name);
    let moved_aside = if std::fs::symlink_metadata(&dst).is_ok() {
        std::fs::create_dir_all(&old).map_err(|e| AppError::io(&old, e))?;
        std::fs::rename(&dst, &aside).map_err(|e| AppError::io(&dst, e))?;
        Some(aside)
    } else {
        None
    };
    if let Err(e) = std::fs::rename(&src, &dst) {
        if let Some(a) = &moved_aside {
            let _ = std::fs::rename(a, &dst);
        }
        return Err(AppError::io(&dst, e));
    }
    Ok((dst, moved_aside))
}

/// Puts back what a failed commit moved: each new output out, the earlier one in.
fn roll_back(done: &[(PathBuf, Option<PathBuf>)]) {
    for (dst, aside) in done.iter().rev() {
        let _ = remove_any(dst);
        if let Some(a) = aside {
            let _ = std::fs::rename(a, dst);
        }
    }
}

fn remove_any(path: &Path) -> std::io::Result<()> {
    if path.is_dir() {
        std::fs::remove_dir_all(path)
    } else {
        std::fs::remove_file(path)
    }
}

/// Finishes the commits and removes the staging folders that killed runs left in `dir`.
fn recover(dir: &Path) -> Result<()> {
    let entries = std::fs::read_dir(dir).map_err(|e| AppError::io(dir, e))?;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = staging_pid(&name) else {
            continue;
        };
        if pid == std::process::id() || alive(pid) {
            continue;
        }
        let staging = entry.path();
        if let Ok(journal) = std::fs::read_to_string(staging.join(JOURNAL)) {
            for output in journal.lines().filter(|l| !l.is_empty()) {
                let (src, dst) = (staging.join(output), dir.join(output));
                let aside = staging.join(ASIDE).join(output);
                if !src.exists() {
                    continue; // already in place
                }
                if std::fs::symlink_metadata(&dst).is_ok() && !aside.exists() {
                    std::fs::create_dir_all(staging.join(ASIDE))
                        .and_then(|()| std::fs::rename(&dst, &aside))
                        .map_err(|e| AppError::io(&dst, e))?;
                }
                std::fs::rename(&src, &dst).map_err(|e| AppError::io(&dst, e))?;
            }
        }
        std::fs::remove_dir_all(&staging).map_err(|e| AppError::io(&staging, e))?;
    }
    Ok(())
}

/// Whether `name` is a frame file rprkin writes: `frame_` digits `.png`.
fn is_frame_name(name: &str) -> bool {
    name.strip_prefix("frame_")
        .and_then(|r| r.strip_suffix(".png"))
        .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
}

/// The signature a file rprkin writes starts with, by its extension.
fn signature(path: &Path) -> Option<&'static [u8]> {
    match path.extension()?.to_str()? {
        "png" => Some(b"\x89PNG\r\n\x1a\n"),
        "gif" => Some(b"GIF8"),
        "mcap" => Some(b"\x89MCAP"),
        _ => None,
    }
}

/// Refuses to replace what rprkin did not write (see the module docs).
fn check_replaceable(path: &Path, kind: OutputKind) -> Result<()> {
    let foreign = |reason: String| AppError::Foreign {
        path: path.to_path_buf(),
        reason,
    };
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return Ok(());
    };
    match kind {
        OutputKind::Frames => {
            if !meta.is_dir() {
                return Err(foreign("is a file, not a folder of frames".into()));
            }
            let entries = std::fs::read_dir(path).map_err(|e| AppError::io(path, e))?;
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if !(is_frame_name(&name) && e.path().is_file()) {
                    return Err(foreign(format!("holds \"{name}\"")));
                }
            }
            Ok(())
        }
        OutputKind::File => {
            if !meta.is_file() {
                return Err(foreign("is not a regular file".into()));
            }
            let mut head = [0u8; 512];
            let n = std::io::Read::read(
                &mut File::open(path).map_err(|e| AppError::io(path, e))?,
                &mut head,
            )
            .map_err(|e| AppError::io(path, e))?;
            let head = &head[..n];
            let ours = match signature(path) {
                Some(sig) => head.starts_with(sig),
                None => {
                    path.extension().is_some_and(|e| e == "urdf")
                        && String::from_utf8_lossy(head).contains("<robot")
                }
            };
            if ours {
                Ok(())
            } else {
                Err(foreign(
                    "exists and is not a file of the kind its name says".into(),
                ))
            }
        }
    }
}

impl Drop for OutputWriter {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.staging);
        if self.locked {
            let _ = std::fs::remove_file(self.dir.join(LOCK));
        }
        if self.created_dir {
            // Fails, harmlessly, when anything else is in it (a committed output).
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_names_and_staging_names_parse() {
        assert!(is_frame_name("frame_0007.png"));
        assert!(!is_frame_name("frame_.png") && !is_frame_name("notes.txt"));
        assert_eq!(staging_pid(".rprkin-staging-123-4"), Some(123));
        assert_eq!(staging_pid("frames"), None);
    }
}
