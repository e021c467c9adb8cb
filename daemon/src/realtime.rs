//! Real-time scheduling of the request thread, as a real-time stack runs it:
//! `serving.priority` (SCHED_FIFO) for the request thread alone, and
//! `serving.lock_memory` (mlockall of the daemon's current and future pages, every
//! mapped page touched first, the shared tables among them). Both are applied once
//! every other thread has started (a thread inherits its creator's policy, and the
//! mapping of every service exists), and refused with a sentence naming the right
//! the process lacks.

use crate::error::DaemonError;

/// Linux capability bits ([`capabilities`]).
const CAP_IPC_LOCK: u32 = 14;
const CAP_SYS_NICE: u32 = 23;

/// The effective capabilities of this process (`CapEff` of `/proc/self/status`; 0
/// when it cannot be read).
fn capabilities() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("CapEff:"))
                .and_then(|hex| u64::from_str_radix(hex.trim(), 16).ok())
        })
        .unwrap_or(0)
}

fn has(capability: u32) -> bool {
    capabilities() & (1 << capability) != 0
}

/// A resource limit's soft value (`None`: unlimited).
fn soft_limit(resource: libc::__rlimit_resource_t) -> Option<u64> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes one `rlimit` into the struct it is given.
    let read = unsafe { libc::getrlimit(resource, &mut limit) } == 0;
    (read && limit.rlim_cur != libc::RLIM_INFINITY).then_some(limit.rlim_cur)
}

/// Runs the calling thread (the request thread) SCHED_FIFO at `priority` (1-99).
pub(crate) fn set_priority(priority: u8) -> Result<(), DaemonError> {
    let param = libc::sched_param {
        sched_priority: i32::from(priority),
    };
    // SAFETY: sets the calling thread's policy from a valid `sched_param`.
    let status = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if status == 0 {
        tracing::info!(priority, "the request thread runs SCHED_FIFO");
        return Ok(());
    }
    let rtprio = soft_limit(libc::RLIMIT_RTPRIO);
    Err(DaemonError::Priority {
        priority,
        error: std::io::Error::from_raw_os_error(status).to_string(),
        sys_nice: has(CAP_SYS_NICE),
        rtprio: rtprio.map_or("unlimited".into(), |l| l.to_string()),
    })
}

/// Locks every page of the daemon in memory, now and future (`mlockall(MCL_CURRENT |
/// MCL_FUTURE)`, which touches every mapped page first: the shared-memory tables and
/// ports the services mapped). Refused, before anything is locked, when the process
/// could lock only part: with a limit, a later allocation beyond it would fail.
pub(crate) fn lock_memory() -> Result<(), DaemonError> {
    let limit = soft_limit(libc::RLIMIT_MEMLOCK);
    if let Some(bytes) = limit
        && !has(CAP_IPC_LOCK)
    {
        return Err(DaemonError::LockMemory {
            why: format!(
                "RLIMIT_MEMLOCK is {} KiB and this process has no CAP_IPC_LOCK, so its future allocations would fail once the limit is locked",
                bytes / 1024
            ),
        });
    }
    // SAFETY: mlockall takes flags only.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        return Err(DaemonError::LockMemory {
            why: format!("mlockall: {}", std::io::Error::last_os_error()),
        });
    }
    tracing::info!("the daemon's memory is locked (current and future pages)");
    Ok(())
}
