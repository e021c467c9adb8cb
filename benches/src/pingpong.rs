//! Two threads pinned to two cores passing a flag: the floor of any cross-core round
//! trip, shared memory or not.

use crate::measure::measure;
use hdrhistogram::Histogram;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

pub fn measure_pingpong(warmup: u64, iterations: u64) -> Histogram<u64> {
    // Pinning happens on threads of its own, so the caller's affinity is untouched.
    std::thread::spawn(move || pingpong(warmup, iterations))
        .join()
        .expect("the ping thread")
}

fn pingpong(warmup: u64, iterations: u64) -> Histogram<u64> {
    let cores = core_affinity::get_core_ids().unwrap_or_default();
    let flag = Arc::new(AtomicU64::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    let (f, s) = (flag.clone(), stop.clone());
    let other = cores.get(1).copied();
    let ponger = std::thread::spawn(move || {
        if let Some(core) = other {
            core_affinity::set_for_current(core);
        }
        let mut seen = 0;
        while !s.load(Ordering::Relaxed) {
            let v = f.load(Ordering::Acquire);
            if v != seen && v % 2 == 1 {
                seen = v + 1;
                f.store(seen, Ordering::Release);
            }
            std::hint::spin_loop();
        }
    });
    if let Some(core) = cores.first() {
        core_affinity::set_for_current(*core);
    }
    let mut v = 0u64;
    let hist = measure(warmup, iterations, |_| {
        v += 1;
        flag.store(v, Ordering::Release);
        while flag.load(Ordering::Acquire) != v + 1 {
            std::hint::spin_loop();
        }
        v += 1;
    });
    stop.store(true, Ordering::Relaxed);
    let _ = ponger.join();
    hist
}
