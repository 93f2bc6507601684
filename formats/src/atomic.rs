//! Whole-file writes that a concurrent reader never sees half done.

use crate::FormatError;
use std::io::Write;
use std::path::Path;
use std::sync::{RwLock, RwLockWriteGuard};

/// Held for reading by every write from its temporary file's creation to its rename, so that
/// [`hold_writes`] can wait for the writes in flight and keep new ones from starting.
static WRITES: RwLock<()> = RwLock::new(());

/// Waits until no write is between creating its temporary file and renaming it, then keeps new
/// writes waiting until the guard is dropped. For a process that is about to exit (Ctrl-C):
/// afterwards no temporary file of its writes is on disk or can appear.
pub fn hold_writes() -> RwLockWriteGuard<'static, ()> {
    WRITES
        .write()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Writes `bytes` to a temporary file beside `path`, flushes it, then renames it over `path`.
/// On failure the temporary file is removed and `path` is left as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FormatError> {
    replace(path, &[bytes], true)
}

/// As [`write_atomic`], of the file that `pieces` make one after the other.
pub(crate) fn write_atomic_pieces(path: &Path, pieces: &[&[u8]]) -> Result<(), FormatError> {
    replace(path, pieces, true)
}

/// As [`write_atomic`] without waiting for the data to reach the disk: a reader never sees half
/// a file, but after a crash the file may hold garbage. For caches whose readers check what
/// they read.
pub fn write_atomic_unsynced(path: &Path, bytes: &[u8]) -> Result<(), FormatError> {
    replace(path, &[bytes], false)
}

fn replace(path: &Path, pieces: &[&[u8]], durable: bool) -> Result<(), FormatError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| FormatError::invalid(path, "output path has no file name"))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let _writing = WRITES
        .read()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        for piece in pieces {
            file.write_all(piece)?;
        }
        if durable {
            file.sync_all()?;
        }
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        FormatError::io(path, e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.bin");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn writes_wait_while_they_are_held() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.bin");
        let held = hold_writes();
        let writer = {
            let path = path.clone();
            std::thread::spawn(move || write_atomic(&path, b"later").unwrap())
        };
        std::thread::sleep(std::time::Duration::from_millis(100));
        // Neither the output nor a temporary file: the write has not started.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        drop(held);
        writer.join().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"later");
    }

    #[test]
    fn a_missing_directory_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no/such/dir/out.bin");
        let err = write_atomic(&path, b"x").unwrap_err().to_string();
        assert!(err.contains("out.bin"), "{err}");
    }
}
