//! The service manager's notification protocol (`sd_notify`): `READY=1` once the
//! daemon serves, `STOPPING=1` when it stops taking requests, and `WATCHDOG=1` while
//! the request thread is alive, when the unit sets `WatchdogSec=`.
//!
//! Without `$NOTIFY_SOCKET` (not started by systemd with `Type=notify`) every call
//! here does nothing. Notifications are a datagram each (`sd-notify`), sent from the
//! bootstrap thread and a watchdog thread, never from the request thread: that thread
//! only bumps a [`Heartbeat`], and the watchdog thread pings the manager only when it
//! saw the heartbeat move since its last look, so a wedged request loop is restarted.

use sd_notify::NotifyState;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

/// The request loop's pass counter, read by the watchdog thread.
#[derive(Debug, Default)]
pub(crate) struct Heartbeat(AtomicU64);

impl Heartbeat {
    /// One pass of the request loop.
    ///
    /// # Real-time
    /// One relaxed atomic add: no system call, no allocation.
    #[inline]
    pub(crate) fn beat(&self) {
        self.0.fetch_add(1, Ordering::Relaxed);
    }

    fn count(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }
}

/// Tells the manager the daemon serves (with a status line `systemctl status` shows).
pub(crate) fn ready(status: &str) {
    notify(&[NotifyState::Ready, NotifyState::Status(status)]);
}

/// Tells the manager the daemon is stopping.
pub(crate) fn stopping() {
    notify(&[
        NotifyState::Stopping,
        NotifyState::Status("stopping: folding accepted events"),
    ]);
}

fn notify(states: &[NotifyState<'_>]) {
    if std::env::var_os("NOTIFY_SOCKET").is_none() {
        return;
    }
    if let Err(e) = sd_notify::notify(false, states) {
        tracing::warn!(error = %e, "cannot notify the service manager");
    }
}

/// The watchdog interval the manager asked for (`$WATCHDOG_USEC`, for this process
/// when `$WATCHDOG_PID` names one), if any.
/// As systemd's `sd_watchdog_enabled`: a `$WATCHDOG_PID` naming another process
/// means the watchdog is not ours (sd-notify's own check also refuses an unset pid).
fn watchdog_interval() -> Option<Duration> {
    std::env::var_os("NOTIFY_SOCKET")?;
    let usec: u64 = std::env::var("WATCHDOG_USEC").ok()?.trim().parse().ok()?;
    if let Ok(pid) = std::env::var("WATCHDOG_PID")
        && pid.trim().parse::<u32>().ok() != Some(std::process::id())
    {
        return None;
    }
    (usec > 0).then(|| Duration::from_micros(usec))
}

/// Starts the watchdog thread when a watchdog is configured: every half interval it
/// sends `WATCHDOG=1` if `heartbeat` moved since its last look. It ends when `stop` is
/// set. `None` when no watchdog is configured. An idle request loop passes once per
/// `idle_wake`, so a watchdog interval under twice that is warned about.
pub(crate) fn spawn_watchdog(
    heartbeat: Arc<Heartbeat>,
    stop: Arc<AtomicBool>,
    idle_wake: Duration,
) -> std::io::Result<Option<std::thread::JoinHandle<()>>> {
    let Some(interval) = watchdog_interval() else {
        return Ok(None);
    };
    let every = interval / 2;
    tracing::info!(
        interval_ms = interval.as_millis() as u64,
        "systemd watchdog enabled"
    );
    if every <= idle_wake {
        tracing::warn!(
            interval_ms = interval.as_millis() as u64,
            idle_wake_ms = idle_wake.as_millis() as u64,
            "WatchdogSec= is under twice [serving] idle_wake_ms: an idle daemon may miss pings"
        );
    }
    std::thread::Builder::new()
        .name("inhand-watchdog".into())
        .spawn(move || {
            let mut seen = heartbeat.count();
            // Sleep in short steps so shutdown is noticed.
            let step = every.min(Duration::from_millis(50));
            let mut waited = Duration::ZERO;
            while !stop.load(Ordering::Relaxed) {
                std::thread::sleep(step);
                waited += step;
                if waited < every {
                    continue;
                }
                waited = Duration::ZERO;
                let now = heartbeat.count();
                if now != seen {
                    seen = now;
                    notify(&[NotifyState::Watchdog]);
                } else {
                    tracing::warn!("the request loop made no pass in half a watchdog interval");
                }
            }
        })
        .map(Some)
}
