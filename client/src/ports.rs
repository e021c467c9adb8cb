//! The client port of every endpoint, generated from the contract's endpoint list, and
//! the two event ports of the request-with-events pattern.

use crate::client::{ClientOptions, WaitMode};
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
    /// Where this endpoint's port is kept.
    fn slot(ports: &mut Ports) -> &mut Option<Port<Self>>;
    /// Opens this endpoint's port (and whatever wakes the thread serving it) if it is
    /// not open yet.
    fn open_on_first_use(ports: &mut Ports, node: &Node<Ipc>, prefix: &str) -> Result<(), ConnectError> {
        let slot = Self::slot(ports);
        if slot.is_none() {
            *slot = Some(client::<Self>(node, prefix)?);
        }
        Ok(())
    }
    /// Wakes the thread that serves this endpoint after a request was sent; false when
    /// it is the request thread, woken (or not) by the serving mode.
    fn wake_server(_ports: &Ports) -> bool {
        false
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

/// Endpoints served by the daemon's worker thread (posed alternatives, cloud fits):
/// their port and the worker's notifier.
macro_rules! worker_endpoint {
    ($field:ident $E:ty) => {
        impl Reach for $E {
            fn port(ports: &Ports) -> Option<&Port<Self>> {
                ports.$field.as_ref()
            }
            fn slot(ports: &mut Ports) -> &mut Option<Port<Self>> {
                &mut ports.$field
            }
            fn open_on_first_use(
                ports: &mut Ports,
                node: &Node<Ipc>,
                prefix: &str,
            ) -> Result<(), ConnectError> {
                worker_wake(ports, node, prefix)?;
                if ports.$field.is_none() {
                    ports.$field = Some(client::<$E>(node, prefix)?);
                }
                Ok(())
            }
            fn wake_server(ports: &Ports) -> bool {
                wake_worker(ports)
            }
        }
    };
}
worker_endpoint!(posed_alternatives PosedAlternativesEndpoint);
worker_endpoint!(classify_cloud ClassifyCloudEndpoint);

/// Endpoints served by the request thread, or (the fleet) by a bridge, whose port
/// is only opened on first use, even with [`PortOpening::AtConnect`]: imports map a
/// 272 KiB request per client port and only a fleet bridge sends them; the fleet is
/// absent when no bridge runs.
macro_rules! plain_endpoint {
    ($field:ident $E:ty) => {
        impl Reach for $E {
            fn port(ports: &Ports) -> Option<&Port<Self>> {
                ports.$field.as_ref()
            }
            fn slot(ports: &mut Ports) -> &mut Option<Port<Self>> {
                &mut ports.$field
            }
        }
    };
}
plain_endpoint!(fleet FleetEndpoint);
plain_endpoint!(import ImportEndpoint);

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
        /// The ports of one connection: one client port per endpoint (each opened at
        /// connect or on first use, see [`PortOpening`]), the notifier that wakes the
        /// daemon, and this client's own listener.
        pub struct Ports {
            $($q: Option<Port<$qt>>,)*
            $($e: Option<Port<$et>>,)*
            import: Option<Port<ImportEndpoint>>,
            fleet: Option<Port<FleetEndpoint>>,
            posed_alternatives: Option<Port<PosedAlternativesEndpoint>>,
            classify_cloud: Option<Port<ClassifyCloudEndpoint>>,
            worker_wake: Option<Notifier<Ipc>>,
            pub(crate) wake_daemon: Notifier<Ipc>,
            pub(crate) wake_me: Option<Listener<Ipc>>,
        }

        impl Ports {
            /// Opens the daemon's event services at `prefix` and its stats endpoint
            /// (whose failure says whether a daemon serves the prefix), and, with
            /// [`PortOpening::AtConnect`], every query and event endpoint; its own
            /// listener unless it waits in [`WaitMode::Poll`].
            pub(crate) fn open(node: &Node<Ipc>, prefix: &str, options: ClientOptions) -> Result<Ports, ConnectError> {
                // Stats first: a foreign program squatting the prefix is told apart
                // from no daemon by its payload types.
                let stats = client::<inhand_schemas::StatsEndpoint>(node, prefix)?;
                let mut ports = Ports {
                    $($q: None,)*
                    $($e: None,)*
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
                    wake_me: None,
                };
                if options.wait != WaitMode::Poll {
                    ports.wake_me = Some(
                        services::open_wake(node, prefix, Wake::Client)
                            .map_err(|e| open_error(prefix, e))?
                            .listener_builder()
                            .create()
                            .map_err(|_| ConnectError::Transport("cannot create a listener"))?,
                    );
                }
                *<inhand_schemas::StatsEndpoint as Reach>::slot(&mut ports) = Some(stats);
                if options.ports == PortOpening::AtConnect {
                    $(<$qt as Reach>::open_on_first_use(&mut ports, node, prefix)?;)*
                    $(<$et as Reach>::open_on_first_use(&mut ports, node, prefix)?;)*
                }
                Ok(ports)
            }
        }

        $(impl Reach for $qt {
            fn port(ports: &Ports) -> Option<&Port<Self>> {
                ports.$q.as_ref()
            }
            fn slot(ports: &mut Ports) -> &mut Option<Port<Self>> {
                &mut ports.$q
            }
        })*
        $(impl Reach for $et {
            fn port(ports: &Ports) -> Option<&Port<Self>> {
                ports.$e.as_ref()
            }
            fn slot(ports: &mut Ports) -> &mut Option<Port<Self>> {
                &mut ports.$e
            }
        })*
    };
}
inhand_schemas::for_each_endpoint!(client_ports);
