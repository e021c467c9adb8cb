//! Every service's name and settings, and the one place that opens them, used by the
//! daemon ([`open_or_create`], which applies the settings) and clients ([`open`], which
//! checks the settings the protocol relies on).
//!
//! A daemon with prefix `P` serves `P/plan`, `P/rank`, `P/classify`, `P/outcome`,
//! `P/demonstration`, `P/demonstrations`, `P/stats` and `P/model`, plus two event services for the request-with-events
//! pattern: clients notify `P/wake-server` after sending; the daemon notifies the
//! listener named in the request's user header (a `u128` listener id, 0 = none) on
//! `P/wake-client` after answering.

use crate::endpoint::Endpoint;
use iceoryx2::node::Node;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, request_response};

/// The transport: inter-process iceoryx2 services.
pub type Ipc = ipc::Service;

/// A request/response service of this contract: requests carry a `u128` user header
/// (the client's listener id, or 0).
pub type Service<Req, Resp> = request_response::PortFactory<Ipc, Req, u128, Resp, ()>;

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

/// Why a service could not be opened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ServiceOpenError {
    /// The prefix does not make a valid service name.
    #[error("the service prefix is not a valid iceoryx2 service name (letters, digits and -_./)")]
    InvalidName,
    /// No such service: no daemon serves this prefix.
    #[error("no daemon serves this prefix")]
    DoesNotExist,
    /// A service of that name exists with other payload types or settings (another
    /// version of inhand, or another program using the prefix).
    #[error("the service exists with other payload types or settings (another inhand version?)")]
    Incompatible,
    /// The service exists but cannot be opened now (full, permissions, being created).
    #[error("the service exists but cannot be opened now (full or no permission)")]
    Unavailable,
}

/// The full service name `prefix/suffix`.
pub fn service_name(prefix: &str, suffix: &str) -> Result<ServiceName, ServiceOpenError> {
    let name = format!("{prefix}/{suffix}");
    ServiceName::new(&name).map_err(|_| ServiceOpenError::InvalidName)
}

/// Checks a prefix: non-empty, at most 200 bytes, letters, digits and `-_./`.
pub fn validate_prefix(prefix: &str) -> Result<(), ServiceOpenError> {
    let ok = !prefix.is_empty()
        && prefix.len() <= 200
        && prefix
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | '/'));
    if ok {
        Ok(())
    } else {
        Err(ServiceOpenError::InvalidName)
    }
}

fn nodes(settings: ServiceSettings) -> usize {
    // Every client is a node; the daemon has its server node and its learner node.
    settings.max_clients + 4
}

/// Daemon side: opens or creates an endpoint with the daemon's settings. Fire-and-forget
/// requests are off, so every request's response is awaited and none overwrites another.
pub fn open_or_create<E: Endpoint>(
    node: &Node<Ipc>,
    prefix: &str,
    settings: ServiceSettings,
) -> Result<Service<E::Request, E::Response>, ServiceOpenError> {
    validate_prefix(prefix)?;
    node.service_builder(&service_name(prefix, E::SUFFIX)?)
        .request_response::<E::Request, E::Response>()
        .request_user_header::<u128>()
        .enable_fire_and_forget_requests(false)
        .max_clients(settings.max_clients)
        .max_servers(1)
        .max_nodes(nodes(settings))
        .max_active_requests_per_client(E::active_requests(settings))
        .max_loaned_requests(E::active_requests(settings))
        .max_response_buffer_size(1)
        .open_or_create()
        .map_err(|e| {
            use iceoryx2::service::builder::request_response::RequestResponseOpenOrCreateError as E;
            match e {
                E::RequestResponseOpenError(o) => open_error(o),
                E::RequestResponseCreateError(_) => ServiceOpenError::Unavailable,
                _ => ServiceOpenError::Unavailable,
            }
        })
}

fn open_error(e: iceoryx2::service::builder::request_response::RequestResponseOpenError) -> ServiceOpenError {
    use iceoryx2::service::builder::request_response::RequestResponseOpenError as O;
    match e {
        O::DoesNotExist => ServiceOpenError::DoesNotExist,
        O::IncompatibleRequestOrResponseType
        | O::IncompatibleAttributes
        | O::IncompatibleMessagingPattern
        | O::IncompatibleOverflowBehaviorForRequests
        | O::IncompatibleOverflowBehaviorForResponses
        | O::IncompatibleBehaviorForFireAndForgetRequests
        | O::DoesNotSupportRequestedAmountOfActiveRequestsPerClient
        | O::DoesNotSupportRequestedResponseBufferSize => ServiceOpenError::Incompatible,
        _ => ServiceOpenError::Unavailable,
    }
}

/// Client side: opens an existing endpoint, checking what the protocol relies on
/// (payload types by name, size and alignment; fire-and-forget off; one response per
/// request; at least `active` requests in flight).
pub fn open<E: Endpoint>(
    node: &Node<Ipc>,
    prefix: &str,
    active: usize,
) -> Result<Service<E::Request, E::Response>, ServiceOpenError> {
    validate_prefix(prefix)?;
    node.service_builder(&service_name(prefix, E::SUFFIX)?)
        .request_response::<E::Request, E::Response>()
        .request_user_header::<u128>()
        .enable_fire_and_forget_requests(false)
        .max_active_requests_per_client(active)
        .open()
        .map_err(open_error)
}

/// Which of the two event services.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wake {
    /// Clients notify the daemon after sending a request.
    Server,
    /// The daemon notifies a client's listener after answering.
    Client,
}

impl Wake {
    fn suffix(self) -> &'static str {
        match self {
            Wake::Server => "wake-server",
            Wake::Client => "wake-client",
        }
    }
}

/// Daemon side: opens or creates one of the two event services with the daemon's limits.
pub fn wake_service(
    node: &Node<Ipc>,
    prefix: &str,
    wake: Wake,
    settings: ServiceSettings,
) -> Result<event::PortFactory<Ipc>, ServiceOpenError> {
    validate_prefix(prefix)?;
    node.service_builder(&service_name(prefix, wake.suffix())?)
        .event()
        .max_nodes(nodes(settings))
        .max_listeners(settings.max_clients + 2)
        .max_notifiers(settings.max_clients + 2)
        .open_or_create()
        .map_err(|_| ServiceOpenError::Unavailable)
}

/// Client side: opens one of the daemon's event services.
pub fn open_wake(
    node: &Node<Ipc>,
    prefix: &str,
    wake: Wake,
) -> Result<event::PortFactory<Ipc>, ServiceOpenError> {
    validate_prefix(prefix)?;
    node.service_builder(&service_name(prefix, wake.suffix())?)
        .event()
        .open()
        .map_err(|e| match e {
            iceoryx2::service::builder::event::EventOpenError::DoesNotExist => ServiceOpenError::DoesNotExist,
            _ => ServiceOpenError::Unavailable,
        })
}
