//! Safe output: files written atomically (temporary file in the same folder, then rename), and output folders
//! that are never overwritten without `--force`.
//!
//! A run that fails, or is interrupted, leaves earlier results as they were: nothing is renamed into place
//! until it is complete.

use std::io::Write;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// A problem writing results.
#[derive(Debug, Error)]
pub enum OutputError {
    /// The output exists and `--force` was not given.
    #[error("{path} already exists and holds results\n\nhint: pass `--force` to overwrite it, or choose another output")]
    Exists {
        /// The output path.
        path: String,
    },
    /// A write, rename or folder creation failed.
    #[error("cannot write {path}")]
    Write {
        /// The path being written.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

/// Adds to a failed write's OS message what it means for the user (disk full, not writable), keeping its
/// kind for callers that look at it. Other errors are returned as they are.
pub fn explain_write_error(source: std::io::Error) -> std::io::Error {
    use std::io::ErrorKind;
    let hint = match source.kind() {
        ErrorKind::StorageFull | ErrorKind::FileTooLarge => {
            Some("the disk is full or a file-size limit was reached; earlier results are kept")
        }
        ErrorKind::PermissionDenied | ErrorKind::ReadOnlyFilesystem => {
            Some("the folder is not writable; choose another output")
        }
        _ => None,
    };
    match hint {
        Some(h) => std::io::Error::new(source.kind(), format!("{source} ({h})")),
        None => source,
    }
}

fn write_error(path: &Path, source: std::io::Error) -> OutputError {
    OutputError::Write {
        path: path.display().to_string(),
        source: explain_write_error(source),
    }
}

/// Fails when `dir` exists but is not a folder (the OS would only say "File exists").
fn check_is_folder(dir: &Path) -> Result<(), OutputError> {
    let mut d = Some(dir);
    while let Some(p) = d {
        if p.exists() {
            if p.is_dir() {
                return Ok(());
            }
            return Err(write_error(
                p,
                std::io::Error::new(
                    std::io::ErrorKind::NotADirectory,
                    "it is a file, not a folder; results need a folder here",
                ),
            ));
        }
        d = p.parent();
    }
    Ok(())
}

/// Whether existing outputs may be replaced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Overwrite {
    /// Refuse to replace existing results (the default).
    #[default]
    Refuse,
    /// Replace them (`--force`).
    Force,
}

/// Creates `dir` for new results.
///
/// # Errors
/// [`OutputError::Exists`] if `dir` exists and is not empty and `overwrite` is [`Overwrite::Refuse`];
/// [`OutputError::Write`] if it cannot be created.
pub fn prepare_dir(dir: &Path, overwrite: Overwrite) -> Result<(), OutputError> {
    if dir.exists() {
        let non_empty = std::fs::read_dir(dir)
            .map_err(|e| write_error(dir, e))?
            .next()
            .is_some();
        if !dir.is_dir() || (non_empty && overwrite == Overwrite::Refuse) {
            return Err(OutputError::Exists {
                path: dir.display().to_string(),
            });
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| write_error(dir, e))
}

/// Whether process `pid` may still be running. Linux answers through `/proc`; where there is no `/proc`,
/// every process is assumed alive, so staging that a live run may own is never removed.
fn process_may_be_running(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.join("self").exists() || proc.join(pid.to_string()).exists()
}

/// The staging entries of `dir` named `{prefix}{pid}{suffix}` whose gaitcap process is gone (killed, or
/// interrupted by Ctrl-C before it could clean up). The current process's own entries are not stale.
fn stale_entries(dir: &Path, prefix: &str, suffix: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    entries
        .filter_map(Result::ok)
        .filter(|e| {
            let name = e.file_name();
            let name = name.to_string_lossy();
            name.strip_prefix(prefix)
                .and_then(|rest| rest.strip_suffix(suffix))
                .and_then(|pid| pid.parse::<u32>().ok())
                .is_some_and(|pid| pid != std::process::id() && !process_may_be_running(pid))
        })
        .map(|e| e.path())
        .collect()
}

/// Removes a file or folder, ignoring errors (it is stale staging, not results).
fn remove_quietly(path: &Path) {
    let _ = if path.is_dir() {
        std::fs::remove_dir_all(path)
    } else {
        std::fs::remove_file(path)
    };
}

/// `text` (an error message) with this process's staging and temporary names replaced by the names they
/// stand for: `out/.plain.123.partial/walk.bvh` becomes `out/plain/walk.bvh`, `.walk.csv.123.tmp` becomes
/// `walk.csv`, `out/.gaitcap-staging.123/walk.bvh` becomes `out/walk.bvh`. Writes go to those names
/// ([`StagedDir`], [`write_atomic`], [`StagedFiles`]), so the OS errors name them; the user knows only the
/// output they asked for.
pub fn without_staging_names(text: &str) -> String {
    let pid = std::process::id();
    let mut out = text
        .replace(&format!("/.gaitcap-staging.{pid}/"), "/")
        .replace(&format!("\\.gaitcap-staging.{pid}\\"), "\\");
    // Longest suffix first: an overlay video's temporary file ends in `.tmp.mp4`.
    for suffix in [
        format!(".{pid}.partial"),
        format!(".{pid}.old"),
        format!(".{pid}.tmp.mp4"),
        format!(".{pid}.tmp"),
    ] {
        let mut result = String::with_capacity(out.len());
        let mut rest = out.as_str();
        while let Some(at) = rest.find(&suffix) {
            let before = &rest[..at];
            // The name runs back to a path separator or to where the path starts in the message (a name
            // with a space in it is left as it is: it cannot be told from the words before it).
            let start = before
                .rfind(|c: char| {
                    matches!(c, '/' | '\\' | '`' | '\'' | '"' | '(') || c.is_whitespace()
                })
                .map_or(0, |i| i + 1);
            match before[start..].strip_prefix('.').filter(|n| !n.is_empty()) {
                Some(name) => {
                    result.push_str(&before[..start]);
                    result.push_str(name);
                }
                None => {
                    result.push_str(before);
                    result.push_str(&suffix);
                }
            }
            rest = &rest[at + suffix.len()..];
        }
        result.push_str(rest);
        out = result;
    }
    out
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes `path` atomically: the content goes to a temporary file beside it, is flushed to disk, and is then
/// renamed over `path`. On any error the temporary file is removed and `path` is untouched.
///
/// # Errors
/// If the folder is not writable, the disk is full, or `write` fails.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<(), OutputError>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let tmp = temp_path(path);
    if let (Some(dir), Some(name)) = (path.parent(), path.file_name()) {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        let prefix = format!(".{}.", name.to_string_lossy());
        stale_entries(dir, &prefix, ".tmp")
            .iter()
            .for_each(|p| remove_quietly(p));
    }
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        write(&mut w)?;
        let file = w
            .into_inner()
            .map_err(std::io::IntoInnerError::into_error)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(write_error(path, e));
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically.
///
/// # Errors
/// As [`write_atomic`].
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// Builds a set of outputs in a staging folder beside `dir`, then swaps it into place, so a failed or
/// interrupted run never leaves a half-written folder and never damages earlier results.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    overwrite: Overwrite,
}

impl StagedDir {
    /// Starts a staged output folder for `target`.
    ///
    /// # Errors
    /// [`OutputError::Exists`] if `target` holds results and `overwrite` is [`Overwrite::Refuse`]; a write
    /// error if the staging folder cannot be made.
    pub fn new(target: &Path, overwrite: Overwrite) -> Result<Self, OutputError> {
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        // Staging left by a killed run: a stale `.old` holds the previous results if the kill came between
        // the two renames of `commit`, so it is put back when the target is missing.
        let prefix = format!(".{name}.");
        for old in stale_entries(&parent, &prefix, ".old") {
            if target.exists() {
                remove_quietly(&old);
            } else {
                std::fs::rename(&old, target).map_err(|e| write_error(target, e))?;
            }
        }
        stale_entries(&parent, &prefix, ".partial")
            .iter()
            .for_each(|p| remove_quietly(p));
        if target.exists() {
            let non_empty = !target.is_dir()
                || std::fs::read_dir(target)
                    .map_err(|e| write_error(target, e))?
                    .next()
                    .is_some();
            if non_empty && overwrite == Overwrite::Refuse {
                return Err(OutputError::Exists {
                    path: target.display().to_string(),
                });
            }
        }
        check_is_folder(&parent)?;
        std::fs::create_dir_all(&parent).map_err(|e| write_error(&parent, e))?;
        let staging = parent.join(format!(".{name}.{}.partial", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(|e| write_error(&staging, e))?;
        }
        std::fs::create_dir_all(&staging).map_err(|e| write_error(&staging, e))?;
        Ok(Self {
            target: target.to_path_buf(),
            staging,
            overwrite,
        })
    }

    /// The folder to write into while staging.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Moves the staged folder into place (replacing an earlier one only when forced).
    ///
    /// # Errors
    /// If the rename fails; the staged results are then left in the staging folder, named in the message.
    pub fn commit(self) -> Result<PathBuf, OutputError> {
        let target = self.target.clone();
        if target.exists() {
            if self.overwrite == Overwrite::Refuse
                && std::fs::read_dir(&target)
                    .map(|mut d| d.next().is_some())
                    .unwrap_or(true)
            {
                return Err(OutputError::Exists {
                    path: target.display().to_string(),
                });
            }
            let old = self.staging.with_extension("old");
            std::fs::rename(&target, &old).map_err(|e| write_error(&target, e))?;
            if let Err(e) = std::fs::rename(&self.staging, &target) {
                let _ = std::fs::rename(&old, &target);
                return Err(write_error(&target, e));
            }
            remove_quietly(&old);
        } else {
            std::fs::rename(&self.staging, &target).map_err(|e| write_error(&target, e))?;
        }
        let staging = self.staging.clone();
        std::mem::forget(self);
        debug_assert!(!staging.exists());
        Ok(target)
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        // Not committed: discard the partial results.
        let _ = std::fs::remove_dir_all(&self.staging);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_outputs_not_their_staging() {
        let pid = std::process::id();
        let msg = format!(
            "cannot write out/.plain.{pid}.partial/walk.bvh: No space left on device; \
             cannot write ./.walk.csv.{pid}.tmp; cannot write C:\\runs\\.ab.{pid}.partial\\x.usda; \
             cannot write v/.o.mp4.{pid}.tmp.mp4; cannot write out/.gaitcap-staging.{pid}/walk.glb"
        );
        assert_eq!(
            without_staging_names(&msg),
            "cannot write out/plain/walk.bvh: No space left on device; cannot write ./walk.csv; \
             cannot write C:\\runs\\ab\\x.usda; cannot write v/o.mp4; cannot write out/walk.glb"
        );
        // Another process's staging, or a name that only looks like one, is left as it is.
        let other = format!(
            "out/.plain.{}.partial and .{pid}.partial, `a .{pid}.tmp`",
            pid + 1
        );
        assert_eq!(without_staging_names(&other), other);
    }

    #[test]
    fn atomic_write_leaves_the_old_file_on_error() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        write_bytes_atomic(&p, b"old").unwrap();
        let e = write_atomic(&p, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("simulated disk full"))
        })
        .unwrap_err();
        // The cause is the error's source, printed once after it.
        let cause = std::error::Error::source(&e).map(ToString::to_string);
        assert!(
            cause.unwrap_or_default().contains("simulated disk full"),
            "{e}"
        );
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temp left"
        );
    }

    #[test]
    fn staged_dir_refuses_existing_results_and_discards_on_drop() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let s = StagedDir::new(&out, Overwrite::Refuse).unwrap();
        std::fs::write(s.path().join("x"), b"1").unwrap();
        s.commit().unwrap();
        assert!(matches!(
            StagedDir::new(&out, Overwrite::Refuse),
            Err(OutputError::Exists { .. })
        ));
        {
            let s = StagedDir::new(&out, Overwrite::Force).unwrap();
            std::fs::write(s.path().join("y"), b"2").unwrap();
            // dropped without commit: like an interrupted run
        }
        assert!(out.join("x").exists() && !out.join("y").exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let s = StagedDir::new(&out, Overwrite::Force).unwrap();
        std::fs::write(s.path().join("y"), b"2").unwrap();
        s.commit().unwrap();
        assert!(!out.join("x").exists() && out.join("y").exists());
    }
}

/// A set of files written into a hidden staging folder inside `dir`, then renamed into `dir` one by one once
/// all of them are complete. Files of the same names already in `dir` are refused unless forced; other
/// files in `dir` are left alone (so exports can go beside an existing `capture.json`).
#[derive(Debug)]
pub struct StagedFiles {
    dir: PathBuf,
    staging: PathBuf,
    overwrite: Overwrite,
}

impl StagedFiles {
    /// Starts staging files for `dir` (created if missing).
    ///
    /// # Errors
    /// If `dir` or the staging folder cannot be created.
    pub fn new(dir: &Path, overwrite: Overwrite) -> Result<Self, OutputError> {
        check_is_folder(dir)?;
        std::fs::create_dir_all(dir).map_err(|e| write_error(dir, e))?;
        stale_entries(dir, ".gaitcap-staging.", "")
            .iter()
            .for_each(|p| remove_quietly(p));
        let staging = dir.join(format!(".gaitcap-staging.{}", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging).map_err(|e| write_error(&staging, e))?;
        }
        std::fs::create_dir(&staging).map_err(|e| write_error(&staging, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            staging,
            overwrite,
        })
    }

    /// The folder to write the files into.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Moves every staged file into place.
    ///
    /// # Errors
    /// [`OutputError::Exists`] (before anything is moved) if a file of the same name exists and overwriting
    /// is refused; a write error if a rename fails.
    pub fn commit(self) -> Result<Vec<PathBuf>, OutputError> {
        let mut staged: Vec<PathBuf> = Vec::new();
        let mut stack = vec![self.staging.clone()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).map_err(|e| write_error(&d, e))? {
                let p = e.map_err(|e| write_error(&d, e))?.path();
                if p.is_dir() {
                    stack.push(p);
                } else {
                    staged.push(p);
                }
            }
        }
        staged.sort();
        let target = |p: &Path| self.dir.join(p.strip_prefix(&self.staging).unwrap_or(p));
        if self.overwrite == Overwrite::Refuse {
            if let Some(p) = staged.iter().map(|p| target(p)).find(|t| t.exists()) {
                return Err(OutputError::Exists {
                    path: p.display().to_string(),
                });
            }
        }
        let mut written = Vec::with_capacity(staged.len());
        for p in &staged {
            let t = target(p);
            if let Some(parent) = t.parent() {
                std::fs::create_dir_all(parent).map_err(|e| write_error(parent, e))?;
            }
            std::fs::rename(p, &t).map_err(|e| write_error(&t, e))?;
            written.push(t);
        }
        Ok(written)
    }
}

impl Drop for StagedFiles {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.staging);
    }
}

#[cfg(test)]
mod staged_files_tests {
    use super::*;

    /// A process id that is not running: a child that has exited and been reaped.
    fn dead_pid() -> u32 {
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id();
        child.wait().unwrap();
        assert!(!process_may_be_running(pid) || !Path::new("/proc/self").exists());
        pid
    }

    #[test]
    fn staging_of_killed_runs_is_cleaned_and_an_interrupted_swap_is_undone() {
        if !Path::new("/proc/self").exists() {
            eprintln!("no /proc: stale staging is kept by design; nothing to check");
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let dead = dead_pid();
        let out = dir.path().join("out");
        // A killed run's staging, a killed run's temp file, and a live one that must stay.
        std::fs::create_dir(dir.path().join(format!(".out.{dead}.partial"))).unwrap();
        std::fs::write(dir.path().join(format!(".a.json.{dead}.tmp")), b"half").unwrap();
        let foreign_live = dir.path().join(".out.1.partial");
        std::fs::create_dir(&foreign_live).unwrap();
        // Killed between the renames of commit: the old results wait in `.old`, the target is gone.
        let old = dir.path().join(format!(".out.{dead}.old"));
        std::fs::create_dir(&old).unwrap();
        std::fs::write(old.join("capture.json"), b"previous").unwrap();
        let s = StagedDir::new(&out, Overwrite::Refuse);
        assert!(
            matches!(s, Err(OutputError::Exists { .. })),
            "restored results are refused like any others: {s:?}"
        );
        assert_eq!(
            std::fs::read(out.join("capture.json")).unwrap(),
            b"previous"
        );
        assert!(!old.exists() && !dir.path().join(format!(".out.{dead}.partial")).exists());
        assert!(foreign_live.exists(), "pid 1 is alive: its staging stays");
        write_bytes_atomic(&dir.path().join("a.json"), b"new").unwrap();
        assert!(!dir.path().join(format!(".a.json.{dead}.tmp")).exists());
        let d = dir.path().join("d");
        std::fs::create_dir(&d).unwrap();
        std::fs::create_dir(d.join(format!(".gaitcap-staging.{dead}"))).unwrap();
        drop(StagedFiles::new(&d, Overwrite::Refuse).unwrap());
        assert_eq!(
            std::fs::read_dir(&d).unwrap().count(),
            0,
            "stale staging removed"
        );
    }

    #[test]
    fn files_land_beside_others_and_are_not_overwritten_unless_forced() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("capture.json"), b"keep").unwrap();
        let s = StagedFiles::new(dir.path(), Overwrite::Refuse).unwrap();
        std::fs::write(s.path().join("walk.bvh"), b"1").unwrap();
        std::fs::create_dir(s.path().join("contours")).unwrap();
        std::fs::write(s.path().join("contours/0.svg"), b"1").unwrap();
        assert_eq!(s.commit().unwrap().len(), 2);
        let s = StagedFiles::new(dir.path(), Overwrite::Refuse).unwrap();
        std::fs::write(s.path().join("walk.bvh"), b"2").unwrap();
        assert!(matches!(s.commit(), Err(OutputError::Exists { .. })));
        assert_eq!(std::fs::read(dir.path().join("walk.bvh")).unwrap(), b"1");
        let s = StagedFiles::new(dir.path(), Overwrite::Force).unwrap();
        std::fs::write(s.path().join("walk.bvh"), b"2").unwrap();
        s.commit().unwrap();
        assert_eq!(std::fs::read(dir.path().join("walk.bvh")).unwrap(), b"2");
        assert_eq!(
            std::fs::read(dir.path().join("capture.json")).unwrap(),
            b"keep"
        );
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 3, "no staging folder left: {names:?}");
    }
}
