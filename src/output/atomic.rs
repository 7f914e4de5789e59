//! Whole-file writes that are never seen half done: the bytes go to a temporary file in the
//! same folder, are synced to disk, and the file is renamed over the target (atomic on POSIX
//! file systems), then the folder is synced so the rename itself survives a crash. Every file
//! actinet writes whole (run outputs, checkpoints, sweep plans and manifests, analyses, VTK,
//! figures' SVG and CSV, reports) goes through here.

use crate::error::RunError;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A write that failed: the file concerned (the target, its temporary file or its folder) and
/// the I/O error.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct WriteError {
    /// The file or folder the error concerns.
    pub path: PathBuf,
    /// What the system said.
    pub source: std::io::Error,
}

impl From<WriteError> for RunError {
    fn from(e: WriteError) -> RunError {
        RunError::output(e.path, e.source)
    }
}

/// The temporary file [`write_atomic`] uses for `path` (`NAME.tmp` beside it).
pub fn temporary_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Replaces `path` by `bytes` atomically: a reader (or a run killed at any instant) sees either
/// the old file or the new one, never a torn one. Every I/O error names the file. For files
/// that only one process writes (a run's own outputs, its checkpoints).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    replace(path, &temporary_path(path), |w| w.write_all(bytes)).map_err(RunError::from)
}

/// Replaces `path` atomically by what `body` writes (through a buffer), like [`write_atomic`],
/// but through a temporary file of this process's own (`NAME.tmp.PID`), so that processes
/// rewriting the same file at once (a sweep's manifest while `actinet sweep --collect` looks at
/// it) never write into each other's temporary file.
pub fn write_atomic_with(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    let mut tmp = temporary_path(path).into_os_string();
    tmp.push(format!(".{}", std::process::id()));
    replace(path, Path::new(&tmp), body)
}

fn replace(
    path: &Path,
    tmp: &Path,
    body: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    let failed = |p: &Path| {
        let path = p.to_path_buf();
        move |source| WriteError { path, source }
    };
    // a temporary file that cannot be made is the target's error (its folder is missing,
    // read-only, ...): the user knows the target, not the temporary name
    let mut w = BufWriter::new(File::create(tmp).map_err(failed(path))?);
    // a write or a rename that fails leaves no temporary file behind
    let clean = |e| {
        let _ = std::fs::remove_file(tmp);
        e
    };
    body(&mut w)
        .and_then(|()| w.flush())
        .and_then(|()| w.get_ref().sync_all())
        .map_err(|e| clean(failed(tmp)(e)))?;
    drop(w);
    std::fs::rename(tmp, path).map_err(|e| clean(failed(path)(e)))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    // syncing the folder makes the rename durable; it is a no-op where folders cannot be opened
    #[cfg(unix)]
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(failed(dir))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("actinet-atomic-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// The target holds the old bytes until the rename and the new ones after it; the
    /// temporary file is gone afterwards. A leftover temporary file of an earlier killed write
    /// (torn, here) does not matter: it is overwritten and the target never sees it.
    #[test]
    fn replaces_whole_files_only() {
        let d = scratch("replace");
        let target = d.join("state.json");
        write_atomic(&target, b"old contents").unwrap();
        std::fs::write(temporary_path(&target), b"torn").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"old contents");
        write_atomic(&target, b"new").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        assert!(!temporary_path(&target).exists());
        std::fs::remove_dir_all(&d).unwrap();
    }

    /// A write that cannot happen (the folder does not exist) is an error naming the file and
    /// leaves no target behind.
    #[test]
    fn reports_errors_with_the_path() {
        let d = scratch("missing");
        let target = d.join("no/such/folder/state.json");
        let err = write_atomic(&target, b"x").unwrap_err().to_string();
        assert!(
            err.ends_with("folder/state.json: No such file or directory (os error 2)"),
            "{err}"
        );
        assert!(!target.exists());
        std::fs::remove_dir_all(&d).unwrap();
    }

    /// Linux: a full disk (/dev/full refuses every write with ENOSPC) is an error, not a
    /// silently short file.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_full_disk_is_an_error() {
        let d = scratch("full");
        let target = d.join("state.json");
        std::os::unix::fs::symlink("/dev/full", temporary_path(&target)).unwrap();
        let err = write_atomic(&target, b"some bytes")
            .unwrap_err()
            .to_string();
        assert!(err.contains("No space left"), "{err}");
        assert!(!target.exists());
        std::fs::remove_dir_all(&d).unwrap();
    }

    /// The streamed variant writes what its body writes, through a temporary file named after
    /// the process, and a body's error is the write's error, naming that temporary file.
    #[test]
    fn streams_through_a_temporary_file_of_its_own() {
        let d = scratch("stream");
        let target = d.join("manifest.csv");
        write_atomic_with(&target, |w| {
            writeln!(w, "a,b").and_then(|()| write!(w, "1,2"))
        })
        .unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "a,b\n1,2");
        let err = write_atomic_with(&target, |_| Err(std::io::Error::other("disk on fire")))
            .unwrap_err()
            .to_string();
        let tmp = format!("manifest.csv.tmp.{}", std::process::id());
        assert!(
            err.starts_with("cannot write ") && err.contains(&tmp),
            "{err}"
        );
        assert!(err.ends_with("disk on fire"), "{err}");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "a,b\n1,2");
        assert!(!d.join(tmp).exists(), "the temporary file is left behind");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
