//! How a [`crate::Client`] connects and waits: its options, apart from the client and
//! its ports, which both read them.

use std::time::Duration;

/// Default time a call waits for its answer.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(2);

/// Default time opening a port waits for a free client slot (twice the daemon's
/// default `serving.cleanup_interval_ms`, 1 s).
pub const DEFAULT_SLOT_WAIT: Duration = Duration::from_secs(2);

/// How a client waits for answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaitMode {
    /// Ask the daemon at connect: spin against a spinning daemon, else notify it and
    /// sleep on our own listener after a short spin.
    Auto,
    /// Busy-poll for the answer, never notify (lowest latency against `spin`).
    Spin,
    /// Notify the daemon after sending and sleep until it notifies back.
    Sleep,
    /// Notify the daemon after sending, then look for the answer every 100 us: no
    /// listener of our own, so one event service fewer to open (what a one-shot
    /// command wants; a loop making many calls wants `Auto`).
    Poll,
}

/// Settings of a connection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClientOptions {
    /// How long one call may wait for its answer.
    pub timeout: Duration,
    /// How to wait.
    pub wait: WaitMode,
    /// In `Sleep`/`Auto` modes, spin this long before sleeping on the listener.
    pub spin_before_sleep: Duration,
    /// Whether every port is opened at connect (the default) or on first use.
    pub ports: PortOpening,
    /// How long opening a port waits for a free client slot: after clients are
    /// killed, the daemon's maintenance frees their slots within its
    /// `serving.cleanup_interval_ms`.
    pub slot_wait: Duration,
}

impl Default for ClientOptions {
    fn default() -> Self {
        ClientOptions {
            timeout: DEFAULT_TIMEOUT,
            wait: WaitMode::Auto,
            spin_before_sleep: Duration::from_micros(50),
            ports: PortOpening::AtConnect,
            slot_wait: DEFAULT_SLOT_WAIT,
        }
    }
}

/// When a [`crate::Client`] opens its ports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PortOpening {
    /// Every query and event endpoint at connect, so no call opens a service (what a
    /// controller's loop wants: its first plan costs what every later one costs).
    #[default]
    AtConnect,
    /// Only the stats endpoint at connect, every other on its first call: what a
    /// one-shot command wants (`inhand plan` opens two services, not eleven).
    OnFirstUse,
}
