//! A counting global allocator. A thread marks what it is doing: the request thread's
//! own work (dispatching, validating, planning, writing answers, handing requests on,
//! counting), and inside that iceoryx2's calls (receive, loan, send, notify).
//! Allocations are counted per zone, so `inhand stats` shows that the request thread's
//! code allocates nothing (`hot_path_allocations`) and what the transport costs
//! (`transport_allocations`). The worker's allocation-free searches count as the
//! former. Outside the zones it costs one thread-local read per allocation.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

static HOT: AtomicU64 = AtomicU64::new(0);
static TRANSPORT: AtomicU64 = AtomicU64::new(0);

const NONE: u8 = 0;
const IN_TRANSPORT: u8 = 1;
const IN_HOT_PATH: u8 = 2;

thread_local! {
    static ZONE: Cell<u8> = const { Cell::new(NONE) };
}

/// The allocator `inhandd` installs (`#[global_allocator]`).
pub struct CountingAllocator;

// SAFETY: forwards to the system allocator; counting has no effect on the memory.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

fn count() {
    // `try_with`: during thread teardown the flag may be gone.
    match ZONE.try_with(Cell::get).unwrap_or(NONE) {
        IN_HOT_PATH => HOT.fetch_add(1, Ordering::Relaxed),
        IN_TRANSPORT => TRANSPORT.fetch_add(1, Ordering::Relaxed),
        _ => 0,
    };
}

/// While alive, the current thread's allocations count as the hot path's: the
/// request thread over a whole pass of its loop, a worker over an allocation-free
/// search. Restores the zone it found when dropped.
pub struct HotPath(u8);

impl HotPath {
    /// Enters the hot-path zone.
    pub fn enter() -> HotPath {
        HotPath(ZONE.with(|z| z.replace(IN_HOT_PATH)))
    }
}

impl Drop for HotPath {
    fn drop(&mut self) {
        ZONE.with(|z| z.set(self.0));
    }
}

/// While alive, the current thread is inside an iceoryx2 call (transport zone).
/// Restores the zone it found when dropped.
pub struct Transport(u8);

impl Transport {
    /// Enters the transport zone.
    pub fn enter() -> Transport {
        Transport(ZONE.with(|z| z.replace(IN_TRANSPORT)))
    }
}

impl Drop for Transport {
    fn drop(&mut self) {
        ZONE.with(|z| z.set(self.0));
    }
}

/// The zone the current thread is in, to restore inside a [`Transport`] call's
/// callback ([`Zone::set`]).
pub fn current() -> u8 {
    ZONE.with(Cell::get)
}

/// While alive, the current thread is back in zone `z` (one [`current`] gave).
pub struct Zone(u8);

impl Zone {
    /// Enters zone `z`.
    pub fn set(z: u8) -> Zone {
        Zone(ZONE.with(|c| c.replace(z)))
    }
}

impl Drop for Zone {
    fn drop(&mut self) {
        ZONE.with(|z| z.set(self.0));
    }
}

/// Allocations counted on the hot path (expected 0).
pub fn handling_allocations() -> u64 {
    HOT.load(Ordering::Relaxed)
}

/// Allocations counted inside iceoryx2's calls on the request thread.
pub fn transport_allocations() -> u64 {
    TRANSPORT.load(Ordering::Relaxed)
}
