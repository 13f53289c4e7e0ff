//! Large zeroed buffers, first touched by several threads at once.
//!
//! Why: on the virtual machines flexcut is benchmarked on (README.md, performance), the first
//! write to a fresh page traps to the hypervisor, and those faults, not the arithmetic, set
//! the time of a million-DOF eigen solve: 5-9 s per GB from one thread. Faults from several
//! threads overlap in the hypervisor even on 2 vCPUs (measured with a C probe on this
//! machine: 2 GB in 7-13 s from 1 thread, 1.3-2.9 s from 2, 0.8-2.4 s from 8; 6 GB in 9-20 s
//! from 2 threads, 8-9 s from 8). On bare metal the extra threads cost a few ms.

use std::mem::MaybeUninit;

/// Resident memory of this process [MB] (0 where /proc is not available); for profiles.
pub fn resident_mb() -> f64 {
    std::fs::read_to_string("/proc/self/statm").ok().and_then(|s| s.split_whitespace().nth(1).and_then(|v| v.parse::<f64>().ok())).map(|pages| pages * 4096.0 / 1e6).unwrap_or(0.0)
}

/// Threads that fault in a fresh buffer; more than the cores on purpose (see the module doc).
pub const TOUCH_THREADS: usize = 8;

/// Buffers below this size are zeroed by the calling thread.
const PARALLEL_MIN_BYTES: usize = 64 << 20;

/// Writes zeros to every element, from [`TOUCH_THREADS`] threads for large buffers.
pub fn zero_fill(buf: &mut [MaybeUninit<f64>]) {
    let zero = |part: &mut [MaybeUninit<f64>]| {
        part.iter_mut().for_each(|v| {
            v.write(0.0);
        })
    };
    if std::mem::size_of_val(buf) < PARALLEL_MIN_BYTES {
        zero(buf);
        return;
    }
    let chunk = buf.len().div_ceil(TOUCH_THREADS);
    std::thread::scope(|s| {
        for part in buf.chunks_mut(chunk) {
            s.spawn(move || zero(part));
        }
    });
}

/// A zeroed `Vec<f64>` of `len` elements, or None when the memory cannot be reserved.
pub fn try_zeroed_vec(len: usize) -> Option<Vec<f64>> {
    let mut v: Vec<f64> = Vec::new();
    v.try_reserve_exact(len).ok()?;
    zero_fill(&mut v.spare_capacity_mut()[..len]);
    // SAFETY: the first `len` elements were just initialised
    unsafe { v.set_len(len) };
    Some(v)
}

/// A zeroed `Vec<f64>`; panics like `vec![0.0; len]` when out of memory.
pub fn zeroed_vec(len: usize) -> Vec<f64> {
    try_zeroed_vec(len).unwrap_or_else(|| panic!("out of memory for {len} f64 values"))
}

/// A zeroed `Vec<f64>` of `len` elements whose pages are not touched yet (the allocator's
/// zeroed allocation: fresh anonymous pages read as zero), or None when out of memory.
/// Pair with [`populate_in_background`] to fault the pages in while the buffer is being used.
pub fn try_lazy_zeroed_vec(len: usize) -> Option<Vec<f64>> {
    if len == 0 {
        return Some(Vec::new());
    }
    let layout = std::alloc::Layout::array::<f64>(len).ok()?;
    // SAFETY: non-zero size; the memory is zeroed, and 0.0 is the all-zero bit pattern
    unsafe {
        let ptr = std::alloc::alloc_zeroed(layout) as *mut f64;
        if ptr.is_null() {
            return None;
        }
        Some(Vec::from_raw_parts(ptr, len, len))
    }
}

/// Background threads faulting in a buffer's pages; dropping the guard stops and joins them.
pub struct Populate {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    handles: Vec<std::thread::JoinHandle<()>>,
}

impl Populate {
    /// Waits until every page has been faulted in.
    pub fn join(mut self) {
        for h in self.handles.drain(..) {
            let _ = h.join();
        }
    }
}

impl Drop for Populate {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        for h in self.handles.drain(..) {
            let _ = h.join();
        }
    }
}

/// Faults in the pages of `[ptr, ptr + bytes)` from [`TOUCH_THREADS`] background threads, in
/// increasing address order, while the caller goes on using the buffer.
///
/// Sound to run while the caller reads and writes the buffer: Linux's MADV_POPULATE_WRITE
/// maps pages that are not present yet exactly as a write fault would, without accessing
/// memory, and leaves present pages alone, so no value changes. On kernels without it
/// (before 5.14) the threads stop at once and the caller's own accesses fault as usual.
///
/// # Safety
/// The range must stay allocated until the returned guard is dropped or joined.
pub unsafe fn populate_in_background(ptr: *mut u8, bytes: usize) -> Populate {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let stop = Arc::new(AtomicBool::new(false));
    let mut handles = Vec::new();
    #[cfg(target_os = "linux")]
    {
        const PAGE: usize = 4096;
        const CHUNK: usize = 16 << 20;
        let start = (ptr as usize).div_ceil(PAGE) * PAGE;
        let end = (ptr as usize + bytes) / PAGE * PAGE;
        if end > start && end - start >= PARALLEL_MIN_BYTES {
            let next = Arc::new(AtomicUsize::new(start));
            for _ in 0..TOUCH_THREADS {
                let (stop, next) = (stop.clone(), next.clone());
                handles.push(std::thread::spawn(move || {
                    while !stop.load(Ordering::Relaxed) {
                        let a = next.fetch_add(CHUNK, Ordering::Relaxed);
                        if a >= end {
                            break;
                        }
                        let len = CHUNK.min(end - a);
                        // SAFETY: page-aligned range inside the caller's live allocation
                        let r = unsafe { libc::madvise(a as *mut libc::c_void, len, libc::MADV_POPULATE_WRITE) };
                        if r != 0 {
                            stop.store(true, Ordering::Relaxed);
                        }
                    }
                }));
            }
        }
    }
    let _ = (ptr, bytes);
    Populate { stop, handles }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeroed_vec_is_zero_small_and_large() {
        for len in [0usize, 1, 1000, (PARALLEL_MIN_BYTES / 8) + 13] {
            let v = zeroed_vec(len);
            assert_eq!(v.len(), len);
            assert!(v.iter().all(|&x| x == 0.0));
        }
    }

    #[test]
    fn background_population_keeps_the_values_written_meanwhile() {
        let len = (PARALLEL_MIN_BYTES / 8) * 3;
        let mut v = try_lazy_zeroed_vec(len).unwrap();
        // SAFETY: v outlives the guard (joined below)
        let guard = unsafe { populate_in_background(v.as_mut_ptr() as *mut u8, len * 8) };
        for i in (0..len).step_by(97) {
            v[i] = i as f64;
        }
        guard.join();
        for i in 0..len {
            let want = if i % 97 == 0 { i as f64 } else { 0.0 };
            assert_eq!(v[i], want, "element {i}");
        }
    }
}
