//! Memory of the Lanczos basis: on million-DOF models the basis is GBs, and on this kind of
//! machine the first touch of fresh memory costs seconds per GB, so the first run's basis is
//! allocated and faulted in by several threads on a background thread while the ordering and
//! the factorisation run. The algorithm (`eigen.rs`) only asks for zeroed arrays.

use std::time::Instant;

use faer::Mat;

/// A zero n x c matrix whose pages were faulted in by several threads (the Lanczos basis is
/// GBs on million-DOF models; see `flexcut_fe::mem`).
pub(crate) fn zeros_prefaulted(n: usize, c: usize) -> Mat<f64> {
    let mut a = Mat::<f64>::with_capacity(n, c);
    // SAFETY: within capacity; every element is written below before anything reads it
    unsafe { a.set_dims(n, c) };
    if n > 0 && c > 0 {
        // the columns with the padding between them are one run of the allocation
        let span = (c - 1) * a.col_stride() as usize + n;
        // SAFETY: c columns of n elements, col_stride apart, inside the allocation
        let buf = unsafe { std::slice::from_raw_parts_mut(a.as_ptr_mut() as *mut std::mem::MaybeUninit<f64>, span) };
        flexcut_fe::mem::zero_fill(buf);
    }
    a
}

/// The two basis arrays (V and M V, n x cap, zeroed) of the first run, allocated and faulted
/// in on a background thread while the ordering and the factorisation run (faulting in 1.7 GB
/// took 10-13 s on the 1M-DOF benchmark when the run allocated it itself).
pub(crate) type BasisHandle = std::thread::JoinHandle<(Mat<f64>, Mat<f64>)>;

/// Systems at least this large get their first Lanczos basis allocated ahead (see
/// [`BasisHandle`]); below it the allocation is quick.
pub(crate) const AHEAD_MIN_N: usize = 50_000;

/// Starts allocating the two basis arrays (n x cap) on a background thread.
pub(crate) fn allocate_ahead(n: usize, cap: usize) -> BasisHandle {
    std::thread::spawn(move || {
        let t = Instant::now();
        let b = (zeros_prefaulted(n, cap), zeros_prefaulted(n, cap));
        flexcut_trace::trace!("lanczos: basis ({n} x {cap}, twice) faulted in ahead in {:.2} s", t.elapsed().as_secs_f64());
        b
    })
}

/// The two zeroed basis arrays of n x cap: the ones allocated ahead if they fit, else new ones.
pub(crate) fn take(ahead: Option<BasisHandle>, n: usize, cap: usize) -> (Mat<f64>, Mat<f64>) {
    match ahead.map(|h| h.join()) {
        Some(Ok((v, mv))) if v.nrows() == n && v.ncols() == cap && mv.nrows() == n && mv.ncols() == cap => (v, mv),
        _ => (zeros_prefaulted(n, cap), zeros_prefaulted(n, cap)),
    }
}
