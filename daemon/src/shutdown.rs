//! The trigger that stops the daemon, handed to [`crate::run`] (mini-redis style), so
//! signal handlers and tests stop it the same way.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The trigger that stops [`crate::run`]: cloned into signal handlers or tests.
#[derive(Debug, Clone, Default)]
pub struct Shutdown(Arc<AtomicBool>);

impl Shutdown {
    /// A trigger not yet pulled.
    pub fn new() -> Shutdown {
        Shutdown::default()
    }

    /// Asks the daemon to stop.
    pub fn trigger(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// True once triggered.
    pub fn is_triggered(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }

    /// The flag itself, for `signal_hook::flag::register`.
    pub fn flag(&self) -> Arc<AtomicBool> {
        self.0.clone()
    }
}
