//! Large output buffers backed by transparent huge pages where the kernel offers them on request.
//!
//! The topology and operator arrays of a million-face mesh are tens of megabytes, each written once
//! right after it is allocated. With 4 KiB pages every first touch is a page fault, a large share of
//! building a topology (docs/performance.md); a 2 MiB page takes one fault where 512 small ones did.
//! Linux's common default (`transparent_hugepage=madvise`) grants huge pages only to ranges that ask.

/// Buffers below this size keep ordinary pages: too few faults to matter.
const MIN_BYTES: usize = 4 << 20;

/// Asks the kernel to back the 2 MiB-aligned interior of `buffer` with huge pages. Call it before the
/// buffer's pages are first written (right after a fresh, untouched allocation) for the faults it
/// saves; on memory already touched it is harmless. A no-op off Linux or when the kernel declines.
pub(crate) fn advise_huge_pages<T>(buffer: &[T]) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let bytes = std::mem::size_of_val(buffer);
        if bytes < MIN_BYTES {
            return;
        }
        let start = buffer.as_ptr() as usize;
        let (first, last) = (start.next_multiple_of(HUGE), (start + bytes) / HUGE * HUGE);
        if last > first {
            // SAFETY: the range lies inside `buffer`'s allocation, and MADV_HUGEPAGE is advice that
            // never changes the memory's contents; failure (EINVAL where THP is off) is ignored.
            unsafe {
                libc::madvise(
                    first as *mut libc::c_void,
                    last - first,
                    libc::MADV_HUGEPAGE,
                );
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = buffer;
}
