//! The transport and the limits a daemon sets on its services: the bottom of the
//! contract, so the endpoint modules (which say how many clients and requests in
//! flight each allows) need nothing of the module that opens services.

use iceoryx2::prelude::ipc;

/// The transport: inter-process iceoryx2 services.
pub type Ipc = ipc::Service;

/// The service prefix used when none is given.
pub const DEFAULT_PREFIX: &str = "inhand";

/// Limits of a daemon's services, chosen by the daemon's configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServiceSettings {
    /// Client ports per service (one per connected controller or command).
    pub max_clients: usize,
    /// Requests one client may have in flight per service.
    pub max_active_requests_per_client: usize,
}

impl Default for ServiceSettings {
    fn default() -> Self {
        ServiceSettings {
            max_clients: 32,
            max_active_requests_per_client: 4,
        }
    }
}

/// The event services of the request-with-events pattern, one per daemon thread that
/// sleeps when idle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wake {
    /// Clients notify the daemon's request thread after sending a request (unless the
    /// daemon spins).
    Server,
    /// The daemon notifies a client's listener after answering.
    Client,
    /// Clients notify the daemon's worker thread after sending it a request, whatever
    /// the serving mode: that thread never spins.
    Worker,
    /// Clients notify the daemon's maintenance thread after sending it a request.
    Maintenance,
}

impl Wake {
    /// Its service name after the prefix: `P/<suffix>`.
    pub fn suffix(self) -> &'static str {
        match self {
            Wake::Server => "wake-server",
            Wake::Client => "wake-client",
            Wake::Worker => "wake-worker",
            Wake::Maintenance => "wake-maintenance",
        }
    }
}
