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
        let total: usize = pieces.iter().map(|p| p.len()).sum();
        let direct = durable && total >= DIRECT_FROM_BYTES && direct::write(&tmp, pieces)?;
        if !direct {
            let mut file = std::fs::File::create(&tmp)?;
            for piece in pieces {
                file.write_all(piece)?;
            }
            if durable {
                file.sync_all()?;
            }
        }
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        FormatError::io(path, e)
    })
}

/// Durable writes of at least this many bytes go past the page cache where the system allows
/// it (see [`direct`]); smaller ones are not worth a disk round trip of their own.
const DIRECT_FROM_BYTES: usize = 8 << 20;

/// Writing past the page cache (Linux's `O_DIRECT`). A durable write waits for the disk
/// anyway, and through the page cache it first takes a page of memory for every 4 KiB written:
/// the write stage of an 800 MB bake (10M vertices) took 2.3-2.7 s on this project's 2-core VM,
/// whose kernel sets up each fresh page on first use, and 0.66 s past the cache (80 MB: 0.13-0.28
/// s, 0.08-0.12 s). Nor does a large bake's output push other files out of the cache. The data
/// goes through an aligned buffer of a few MiB, the last block padded with zeros and the file
/// then cut to its length.
#[cfg(target_os = "linux")]
mod direct {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    use std::path::Path;

    /// The alignment `O_DIRECT` asks of the memory, the length and the file offset of each
    /// write: the logical block size, 512 B or 4 KiB on the disks of today.
    const BLOCK: usize = 4096;
    /// Blocks a write takes: 4 MiB.
    const BLOCKS_PER_WRITE: usize = 1024;

    #[derive(Clone, Copy)]
    #[repr(C, align(4096))]
    struct Block([u8; BLOCK]);

    /// Writes `pieces` one after the other into a new file `path`, durably; false (and no
    /// file) where the file system does not take writes past its cache (tmpfs, some network
    /// and FUSE file systems), for the caller to write it the usual way.
    pub(super) fn write(path: &Path, pieces: &[&[u8]]) -> std::io::Result<bool> {
        let refused = |e: &std::io::Error| e.raw_os_error() == Some(libc::EINVAL);
        let opened = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .custom_flags(libc::O_DIRECT)
            .open(path);
        let mut file = match opened {
            Ok(file) => file,
            Err(e) if refused(&e) => return Ok(false),
            Err(e) => return Err(e),
        };
        let mut blocks = vec![Block([0; BLOCK]); BLOCKS_PER_WRITE];
        // SAFETY: a Block is BLOCK bytes of u8 without padding (its size is its alignment), so
        // the blocks are one initialised byte slice, borrowed as such while `blocks` lives.
        let buffer: &mut [u8] = unsafe {
            std::slice::from_raw_parts_mut(blocks.as_mut_ptr().cast::<u8>(), blocks.len() * BLOCK)
        };
        let mut filled = 0;
        let mut written = 0u64;
        let outcome = (|| {
            for piece in pieces {
                let mut rest = *piece;
                while !rest.is_empty() {
                    let n = rest.len().min(buffer.len() - filled);
                    buffer[filled..filled + n].copy_from_slice(&rest[..n]);
                    (filled, rest) = (filled + n, &rest[n..]);
                    if filled == buffer.len() {
                        file.write_all(buffer)?;
                        (written, filled) = (written + filled as u64, 0);
                    }
                }
            }
            let tail = filled.next_multiple_of(BLOCK);
            buffer[filled..tail].fill(0);
            file.write_all(&buffer[..tail])?;
            file.set_len(written + filled as u64)?;
            file.sync_all()
        })();
        match outcome {
            Ok(()) => Ok(true),
            Err(e) => {
                drop(file);
                let _ = std::fs::remove_file(path);
                // A file system that opens for O_DIRECT but refuses the writes.
                if refused(&e) {
                    Ok(false)
                } else {
                    Err(e)
                }
            }
        }
    }
}

/// Elsewhere every write goes through the cache.
#[cfg(not(target_os = "linux"))]
mod direct {
    pub(super) fn write(_: &std::path::Path, _: &[&[u8]]) -> std::io::Result<bool> {
        Ok(false)
    }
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
    fn a_large_file_is_written_whole_past_the_cache_or_through_it() {
        // Pieces whose edges fall anywhere in the 4 KiB blocks and the 4 MiB writes, and a
        // length that is not a whole block, as a GLB's head, buffer and padding are.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("large.glb");
        let bytes: Vec<u8> = (0..(DIRECT_FROM_BYTES + 3 * 4096 + 7) as u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8)
            .collect();
        let (head, rest) = bytes.split_at(13);
        let (middle, tail) = rest.split_at(5 << 20);
        write_atomic_pieces(&path, &[head, middle, tail]).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), bytes);
        // Again over it, shorter: the cut to length leaves nothing of the first.
        write_atomic_pieces(&path, &[&bytes[..DIRECT_FROM_BYTES + 1]]).unwrap();
        assert_eq!(
            std::fs::read(&path).unwrap(),
            &bytes[..DIRECT_FROM_BYTES + 1]
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    #[cfg(target_os = "linux")]
    fn a_write_past_the_cache_is_the_bytes_or_declined() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("direct.bin");
        let bytes: Vec<u8> = (0..9000u32).map(|i| i as u8).collect();
        if direct::write(&path, &[&bytes[..100], &bytes[100..]]).unwrap() {
            assert_eq!(std::fs::read(&path).unwrap(), bytes);
        } else {
            assert!(!path.exists(), "a declined write leaves no file");
        }
    }

    #[test]
    fn a_missing_directory_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("no/such/dir/out.bin");
        let err = write_atomic(&path, b"x").unwrap_err().to_string();
        assert!(err.contains("out.bin"), "{err}");
    }
}
