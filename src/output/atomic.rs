//! Whole-file writes that are never seen half done: the bytes go to a temporary file in the
//! same folder, are synced to disk, and the file is renamed over the target (atomic on POSIX
//! file systems), then the folder is synced so the rename itself survives a crash.

use crate::error::RunError;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary file [`write_atomic`] uses for `path` (`NAME.tmp` beside it).
pub fn temporary_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    path.with_file_name(name)
}

/// Replaces `path` by `bytes` atomically: a reader (or a run killed at any instant) sees either
/// the old file or the new one, never a torn one. Every I/O error names the file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    let tmp = temporary_path(path);
    let mut file = File::create(&tmp).map_err(|e| RunError::output(&tmp, e))?;
    file.write_all(bytes)
        .and_then(|()| file.sync_all())
        .map_err(|e| RunError::output(&tmp, e))?;
    drop(file);
    std::fs::rename(&tmp, path).map_err(|e| RunError::output(path, e))?;
    sync_parent(path)
}

/// Syncs the folder holding `path`, so that a rename or a new file in it is durable.
pub fn sync_parent(path: &Path) -> Result<(), RunError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    #[cfg(unix)]
    {
        File::open(dir)
            .and_then(|d| d.sync_all())
            .map_err(|e| RunError::output(dir, e))?;
    }
    #[cfg(not(unix))]
    let _ = dir;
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
        assert!(err.contains("state.json.tmp"), "{err}");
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
}
