//! A counting global allocator. The request thread marks what it is doing: inside the
//! transport (iceoryx2's receive, loan and send) or handling a request (validation,
//! planning, writing the answer). Allocations are counted per zone, so `inhand stats`
//! shows that the handling code allocates nothing, and what the transport costs.
//! Outside the request thread it costs one thread-local read per allocation.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

static HANDLING: AtomicU64 = AtomicU64::new(0);
static TRANSPORT: AtomicU64 = AtomicU64::new(0);

const NONE: u8 = 0;
const IN_TRANSPORT: u8 = 1;
const IN_HANDLING: u8 = 2;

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
        IN_HANDLING => HANDLING.fetch_add(1, Ordering::Relaxed),
        IN_TRANSPORT => TRANSPORT.fetch_add(1, Ordering::Relaxed),
        _ => 0,
    };
}

/// While alive, the current thread counts as serving requests (transport zone).
pub struct Serving(());

impl Serving {
    /// Enters the transport zone.
    pub fn enter() -> Serving {
        ZONE.with(|z| z.set(IN_TRANSPORT));
        Serving(())
    }
}

impl Drop for Serving {
    fn drop(&mut self) {
        ZONE.with(|z| z.set(NONE));
    }
}

/// While alive, the current thread counts as handling one request.
pub struct Handling(u8);

impl Handling {
    /// Enters the handling zone.
    pub fn enter() -> Handling {
        Handling(ZONE.with(|z| z.replace(IN_HANDLING)))
    }
}

impl Drop for Handling {
    fn drop(&mut self) {
        ZONE.with(|z| z.set(self.0));
    }
}

/// Allocations counted while handling requests (expected 0).
pub fn handling_allocations() -> u64 {
    HANDLING.load(Ordering::Relaxed)
}

/// Allocations counted inside the transport calls of the request loop.
pub fn transport_allocations() -> u64 {
    TRANSPORT.load(Ordering::Relaxed)
}
