//! A counting global allocator: per-thread live and peak heap bytes, so that a harness can
//! assert how much memory one input made a reader allocate.
//!
//! Install it in the test binary:
//! `#[global_allocator] static A: carina_fuzz::alloc::Counting = carina_fuzz::alloc::Counting;`
//! Without it installed, [`peak_since`] reports 0 (the memory property is then not checked,
//! and [`installed`] says so).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

/// The counting allocator (delegates to [`System`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Counting;

fn add(delta: isize) {
    // `try_with`: a thread being torn down has no counters any more; skip it.
    let _ = LIVE.try_with(|l| {
        let v = l.get() + delta;
        l.set(v);
        let _ = PEAK.try_with(|p| {
            if v > p.get() {
                p.set(v);
            }
        });
    });
}

// SAFETY: every method delegates to `System` with the caller's layout unchanged and only
// updates two thread-local counters (const-initialised `Cell`s, no allocation, no destructor).
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded contract of `GlobalAlloc::alloc`.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            add(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded contract of `GlobalAlloc::dealloc`.
        unsafe { System.dealloc(ptr, layout) };
        add(-(layout.size() as isize));
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded contract of `GlobalAlloc::alloc_zeroed`.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            add(layout.size() as isize);
        }
        p
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: forwarded contract of `GlobalAlloc::realloc`.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            add(new_size as isize - layout.size() as isize);
        }
        p
    }
}

/// Starts a measurement on this thread: resets the peak to the current live bytes and returns
/// them (pass the value to [`peak_since`]).
pub fn mark() -> isize {
    let live = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(live));
    live
}

/// Peak bytes allocated on this thread above `mark` since [`mark`] returned it.
pub fn peak_since(mark: isize) -> usize {
    (PEAK.with(Cell::get) - mark).max(0) as usize
}

/// Whether [`Counting`] is the global allocator of this process (a 1 KiB probe is counted).
pub fn installed() -> bool {
    let m = mark();
    let v = std::hint::black_box(vec![0u8; 1024]);
    let seen = peak_since(m) >= 1024;
    drop(v);
    seen
}
