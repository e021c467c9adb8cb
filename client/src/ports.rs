//! The client port of every endpoint, generated from the contract's endpoint list, and
//! the two event ports of the request-with-events pattern.

use crate::error::ConnectError;
use iceoryx2::node::Node;
use iceoryx2::port::client::Client as ClientPort;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use inhand_schemas::services::{self, Ipc, ServiceOpenError, Wake};
use inhand_schemas::{
    Call, ClassifyCloudEndpoint, Endpoint, FleetEndpoint, ImportEndpoint, PosedAlternativesEndpoint,
};

/// The client port of endpoint `E`.
pub type Port<E> = ClientPort<Ipc, <E as Endpoint>::Request, u128, <E as Endpoint>::Response, ()>;

/// Requests each client keeps in flight per service (one: calls are blocking).
const ACTIVE: usize = 1;

/// Endpoints a [`crate::Client`] can call: every endpoint of the contract.
pub trait Reach: Call + Sized {
    /// This endpoint's port among the client's (`None`: not opened yet).
    fn port(ports: &Ports) -> Option<&Port<Self>>;
    /// Opens this endpoint's port if it is opened on first use only.
    fn open_on_first_use(_ports: &mut Ports, _node: &Node<Ipc>, _prefix: &str) -> Result<(), ConnectError> {
        Ok(())
    }
    /// Wakes the thread that serves this endpoint after a request was sent; false when
    /// it is the request thread, woken (or not) by the serving mode.
    fn wake_server(_ports: &Ports) -> bool {
        false
    }
}

/// The fleet is served by a bridge, not the daemon: opened on first use, and absent
/// when no bridge runs.
impl Reach for FleetEndpoint {
    fn port(ports: &Ports) -> Option<&Port<Self>> {
        ports.fleet.as_ref()
    }
    fn open_on_first_use(ports: &mut Ports, node: &Node<Ipc>, prefix: &str) -> Result<(), ConnectError> {
        if ports.fleet.is_none() {
            ports.fleet = Some(client::<FleetEndpoint>(node, prefix)?);
        }
        Ok(())
    }
}

/// Imports are opened on first use: each client port of that service maps a
/// 272 KiB request, and only a fleet bridge sends them.
impl Reach for ImportEndpoint {
    fn port(ports: &Ports) -> Option<&Port<Self>> {
        ports.import.as_ref()
    }
    fn open_on_first_use(ports: &mut Ports, node: &Node<Ipc>, prefix: &str) -> Result<(), ConnectError> {
        if ports.import.is_none() {
            ports.import = Some(client::<ImportEndpoint>(node, prefix)?);
        }
        Ok(())
    }
}

/// Opens the worker's wake-up notifier, once for every endpoint it serves.
fn worker_wake(ports: &mut Ports, node: &Node<Ipc>, prefix: &str) -> Result<(), ConnectError> {
    if ports.worker_wake.is_none() {
        ports.worker_wake = Some(
            services::open_wake(node, prefix, Wake::Worker)
                .map_err(|e| open_error(prefix, e))?
                .notifier_builder()
                .create()
                .map_err(|_| ConnectError::Transport("cannot create a notifier"))?,
        );
    }
    Ok(())
}

/// Notifies the daemon's worker thread.
fn wake_worker(ports: &Ports) -> bool {
    ports
        .worker_wake
        .as_ref()
        .is_some_and(|wake| wake.notify().is_ok())
}

/// Posed alternatives are served by the daemon's worker thread: opened on first use,
/// so a client that never asks maps none of its 11 KiB responses.
impl Reach for PosedAlternativesEndpoint {
    fn port(ports: &Ports) -> Option<&Port<Self>> {
        ports.posed_alternatives.as_ref()
    }
    fn open_on_first_use(ports: &mut Ports, node: &Node<Ipc>, prefix: &str) -> Result<(), ConnectError> {
        worker_wake(ports, node, prefix)?;
        if ports.posed_alternatives.is_none() {
            ports.posed_alternatives = Some(client::<PosedAlternativesEndpoint>(node, prefix)?);
        }
        Ok(())
    }
    fn wake_server(ports: &Ports) -> bool {
        wake_worker(ports)
    }
}

/// Cloud classification is served by the daemon's worker thread: opened on first use,
/// so a controller that never sends a cloud maps none of its 768 KiB requests.
impl Reach for ClassifyCloudEndpoint {
    fn port(ports: &Ports) -> Option<&Port<Self>> {
        ports.classify_cloud.as_ref()
    }
    fn open_on_first_use(ports: &mut Ports, node: &Node<Ipc>, prefix: &str) -> Result<(), ConnectError> {
        worker_wake(ports, node, prefix)?;
        if ports.classify_cloud.is_none() {
            ports.classify_cloud = Some(client::<ClassifyCloudEndpoint>(node, prefix)?);
        }
        Ok(())
    }
    fn wake_server(ports: &Ports) -> bool {
        wake_worker(ports)
    }
}

fn open_error(prefix: &str, e: ServiceOpenError) -> ConnectError {
    match e {
        ServiceOpenError::DoesNotExist => ConnectError::NoDaemon {
            prefix: prefix.to_string(),
        },
        ServiceOpenError::Incompatible => ConnectError::Incompatible {
            prefix: prefix.to_string(),
            what: "payload types or service settings differ (another inhand version?)",
        },
        ServiceOpenError::InvalidName => ConnectError::InvalidPrefix {
            prefix: prefix.to_string(),
        },
        ServiceOpenError::PermissionDenied => ConnectError::PermissionDenied {
            prefix: prefix.to_string(),
            owner: services::iceoryx2_owner(),
        },
        ServiceOpenError::Unavailable => {
            ConnectError::Transport("a service exists but cannot be opened (full?)")
        }
    }
}

fn client<E: Endpoint>(node: &Node<Ipc>, prefix: &str) -> Result<Port<E>, ConnectError> {
    services::open::<E>(node, prefix, ACTIVE)
        .map_err(|e| open_error(prefix, e))?
        .client_builder()
        .create()
        .map_err(|_| ConnectError::Transport("no free client slot (max_clients reached?)"))
}

macro_rules! client_ports {
    (queries { $($q:ident $Q:ident $qt:ty),* $(,)? } events { $($e:ident $E:ident $et:ty),* $(,)? }) => {
        /// The ports of one connection: one client port per endpoint, the notifier that
        /// wakes the daemon, and this client's own listener.
        pub struct Ports {
            $($q: Port<$qt>,)*
            $($e: Port<$et>,)*
            import: Option<Port<ImportEndpoint>>,
            fleet: Option<Port<FleetEndpoint>>,
            posed_alternatives: Option<Port<PosedAlternativesEndpoint>>,
            classify_cloud: Option<Port<ClassifyCloudEndpoint>>,
            worker_wake: Option<Notifier<Ipc>>,
            pub(crate) wake_daemon: Notifier<Ipc>,
            pub(crate) wake_me: Listener<Ipc>,
        }

        impl Ports {
            /// Opens every endpoint of the daemon at `prefix`.
            pub(crate) fn open(node: &Node<Ipc>, prefix: &str) -> Result<Ports, ConnectError> {
                Ok(Ports {
                    $($q: client::<$qt>(node, prefix)?,)*
                    $($e: client::<$et>(node, prefix)?,)*
                    import: None,
                    fleet: None,
                    posed_alternatives: None,
                    classify_cloud: None,
                    worker_wake: None,
                    wake_daemon: services::open_wake(node, prefix, Wake::Server)
                        .map_err(|e| open_error(prefix, e))?
                        .notifier_builder()
                        .create()
                        .map_err(|_| ConnectError::Transport("cannot create a notifier"))?,
                    wake_me: services::open_wake(node, prefix, Wake::Client)
                        .map_err(|e| open_error(prefix, e))?
                        .listener_builder()
                        .create()
                        .map_err(|_| ConnectError::Transport("cannot create a listener"))?,
                })
            }
        }

        $(impl Reach for $qt {
            fn port(ports: &Ports) -> Option<&Port<Self>> {
                Some(&ports.$q)
            }
        })*
        $(impl Reach for $et {
            fn port(ports: &Ports) -> Option<&Port<Self>> {
                Some(&ports.$e)
            }
        })*
    };
}
inhand_schemas::for_each_endpoint!(client_ports);
