//! Large buffers that the kernel may back with huge pages.
//!
//! Loading a baked 1M-vertex asset fills about 80 MB of file bytes and as much again of decoded
//! vertex streams, all fresh memory: faulting it in 4 KiB at a time was 40 % of the load on a
//! 2-core VM. On Linux, whose transparent huge pages are commonly in `madvise` mode, advising a
//! large buffer lets the kernel back it with 2 MiB pages instead (the read measured 107 → 67 ms).
//!
//! Only up to [`ADVISE_UP_TO_BYTES`]: above about 100 MB the same VM's huge pages were first
//! touched at a quarter of the speed of its ordinary ones, as if the kernel ran out of huge pages
//! it had lately used and handed out memory the hypervisor had taken back (a VM that reports its
//! free memory to the host reports the huge-page-sized blocks). Reading a file into an advised
//! buffer, against an ordinary one: 64 MB 10–12 ms against 26–31 ms; 128 MB 18–240 ms against
//! 43–49 ms; 354 MB 447–484 ms against 93–96 ms; 890 MB 0.46–1.14 s against 0.24–0.29 s.

/// Buffers below this size keep the allocator's ordinary pages.
const ADVISE_FROM_BYTES: usize = 4 << 20;

/// Buffers above this size keep them too (see above).
const ADVISE_UP_TO_BYTES: usize = 96 << 20;

/// Files from this size are read on two cores.
const READ_IN_HALVES_FROM_BYTES: usize = 16 << 20;

/// The first `len` bytes of `file` (an error if it has fewer), in a buffer advised for huge
/// pages. Copying a cached file out of the kernel is CPU work, most of a large asset's read, so
/// a large file's second half is read on a second core.
pub(crate) fn read_exactly(file: &std::fs::File, len: usize) -> std::io::Result<Vec<u8>> {
    // Zeroed memory from the allocator is fresh pages, not yet touched: the advice still
    // applies to them.
    let mut bytes = vec![0u8; len];
    advise_huge_pages(&mut bytes);
    let (first, second) = bytes.split_at_mut(len / 2);
    let offset = first.len() as u64;
    let (there, here) = crate::parallel::join(
        len >= READ_IN_HALVES_FROM_BYTES,
        || read_exact_at(file, second, offset),
        || read_exact_at(file, first, 0),
    );
    here.and(there)?;
    Ok(bytes)
}

#[cfg(unix)]
fn read_exact_at(file: &std::fs::File, out: &mut [u8], offset: u64) -> std::io::Result<()> {
    std::os::unix::fs::FileExt::read_exact_at(file, out, offset)
}

#[cfg(windows)]
fn read_exact_at(file: &std::fs::File, mut out: &mut [u8], mut offset: u64) -> std::io::Result<()> {
    use std::os::windows::fs::FileExt;
    while !out.is_empty() {
        match file.seek_read(out, offset)? {
            0 => return Err(std::io::ErrorKind::UnexpectedEof.into()),
            n => {
                out = &mut out[n..];
                offset += n as u64;
            }
        }
    }
    Ok(())
}

#[cfg(not(any(unix, windows)))]
fn read_exact_at(file: &std::fs::File, out: &mut [u8], offset: u64) -> std::io::Result<()> {
    use std::io::{Read, Seek};
    let mut file = file;
    file.seek(std::io::SeekFrom::Start(offset))?;
    file.read_exact(out)
}

/// `Vec::with_capacity(capacity)`, advised for huge pages where that helps.
pub(crate) fn vec_with_capacity<T>(capacity: usize) -> Vec<T> {
    let mut v = Vec::with_capacity(capacity);
    advise_huge_pages(&mut v);
    v
}

#[cfg(target_os = "linux")]
fn advise_huge_pages<T>(v: &mut Vec<T>) {
    const HUGE_PAGE: usize = 2 << 20;
    let bytes = v.capacity() * std::mem::size_of::<T>();
    if !(ADVISE_FROM_BYTES..=ADVISE_UP_TO_BYTES).contains(&bytes) {
        return;
    }
    let start = v.as_mut_ptr() as usize;
    let (from, to) = (
        start.next_multiple_of(HUGE_PAGE),
        (start + bytes) / HUGE_PAGE * HUGE_PAGE,
    );
    if to > from {
        // SAFETY: a hint about whole pages inside the allocation this Vec owns; it changes how
        // the kernel backs them, never what they hold, and a refusal (no THP) is harmless.
        unsafe { libc::madvise(from as *mut libc::c_void, to - from, libc::MADV_HUGEPAGE) };
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge_pages<T>(_: &mut Vec<T>) {}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bytes that differ from place to place, so that a half read into the wrong place shows.
    fn numbered(len: usize) -> Vec<u8> {
        (0..len).map(|i| (i * 7 + i / 4096) as u8).collect()
    }

    #[test]
    fn a_file_is_read_exactly_in_one_piece_or_two() {
        let dir = tempfile::tempdir().unwrap();
        for len in [0, 1, 4097, READ_IN_HALVES_FROM_BYTES + 3] {
            let path = dir.path().join(format!("{len}.bin"));
            let bytes = numbered(len);
            std::fs::write(&path, &bytes).unwrap();
            let file = std::fs::File::open(&path).unwrap();
            assert!(read_exactly(&file, len).unwrap() == bytes, "{len} bytes");
            // A prefix is a prefix; more than the file holds is an end-of-file error.
            assert!(read_exactly(&file, len / 2).unwrap() == bytes[..len / 2]);
            let past = read_exactly(&file, len + 1).unwrap_err();
            assert_eq!(
                past.kind(),
                std::io::ErrorKind::UnexpectedEof,
                "{len} bytes"
            );
        }
    }
}
