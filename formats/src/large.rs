//! Large buffers that the kernel may back with huge pages.
//!
//! Loading a baked 1M-vertex asset fills about 80 MB of file bytes and as much again of decoded
//! vertex streams, all fresh memory: faulting it in 4 KiB at a time was 40 % of the load on a
//! 2-core VM. On Linux, whose transparent huge pages are commonly in `madvise` mode, advising a
//! large buffer lets the kernel back it with 2 MiB pages instead (the read measured 107 → 67 ms).

/// Buffers below this size keep the allocator's ordinary pages.
const ADVISE_FROM_BYTES: usize = 4 << 20;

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
    if bytes < ADVISE_FROM_BYTES {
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
