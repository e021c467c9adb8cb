//! The client port of every endpoint and what wakes the daemon thread serving it, both
//! generated from the contract's endpoint list: a request-thread or event endpoint's
//! port is opened at connect (with [`PortOpening::AtConnect`]) and its requests wake
//! the request thread unless the daemon spins; a worker or maintenance endpoint's is
//! opened on first use with the notifier of its thread; the bridge's fleet endpoint
//! is polled by the bridge and wakes nobody.

use crate::error::ConnectError;
use crate::options::{ClientOptions, PortOpening, WaitMode};
use iceoryx2::node::Node;
use iceoryx2::port::client::Client as ClientPort;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::service::port_factory::PortFactory as _;
use inhand_schemas::services::{self, Ipc, ServiceOpenError, Wake};
use inhand_schemas::{Call, Endpoint, StatsEndpoint};
use std::time::{Duration, Instant};

/// The client port of endpoint `E`.
pub type Port<E> = ClientPort<Ipc, <E as Endpoint>::Request, u128, <E as Endpoint>::Response, ()>;

/// Requests each client keeps in flight per service (one: calls are blocking).
const ACTIVE: usize = 1;

/// How often opening a port looks again for a free client slot.
const SLOT_RETRY: Duration = Duration::from_millis(10);

/// Endpoints a [`crate::Client`] can call: every endpoint of the contract.
pub trait Reach: Call + Sized {
    /// This endpoint's port among the client's (`None`: not opened yet).
    fn port(ports: &Ports) -> Option<&Port<Self>>;
    /// Opens this endpoint's port, and the notifier of the thread serving it, if they
    /// are not open yet.
    fn open_on_first_use(ports: &mut Ports, node: &Node<Ipc>, prefix: &str) -> Result<(), ConnectError>;
    /// Wakes the thread that serves this endpoint after a request was sent; false when
    /// it is the request thread, woken (or not) by the serving mode.
    fn wake_server(ports: &Ports) -> bool;
    /// Served by a thread whose answers take milliseconds (the worker, the maintenance
    /// thread, a bridge): a client sleeps until it is woken instead of spinning for
    /// them, whatever the daemon's serving mode, and leaves the CPU to that thread.
    const SLOW: bool;
}

/// Notifies the daemon's thread behind `notifier`, if it is open.
fn wake(notifier: &Option<Notifier<Ipc>>) -> bool {
    notifier.as_ref().is_some_and(|n| n.notify().is_ok())
}

/// Opens a notifier of the daemon's event service `which`, if it is not open yet.
fn open_notifier(
    slot: &mut Option<Notifier<Ipc>>,
    node: &Node<Ipc>,
    prefix: &str,
    which: Wake,
) -> Result<(), ConnectError> {
    if slot.is_none() {
        *slot = Some(
            services::open_wake(node, prefix, which)
                .map_err(|e| open_error(prefix, e))?
                .notifier_builder()
                .create()
                .map_err(|_| ConnectError::Transport("cannot create a notifier"))?,
        );
    }
    Ok(())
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
        ServiceOpenError::Full | ServiceOpenError::Unavailable => {
            ConnectError::Transport("a service exists but cannot be opened (being created or removed)")
        }
    }
}

/// Opens endpoint `E`'s client port. All of a service's client slots taken (or all
/// its node slots) is retried for up to `slot_wait`, since the daemon's maintenance
/// frees the slots of killed clients on its timer; then it is refused naming the
/// limit and the setting that raises it.
fn client<E: Endpoint>(node: &Node<Ipc>, prefix: &str, slot_wait: Duration) -> Result<Port<E>, ConnectError> {
    let deadline = Instant::now() + slot_wait;
    loop {
        let full = match services::open::<E>(node, prefix, ACTIVE) {
            Err(ServiceOpenError::Full) => None,
            Err(e) => return Err(open_error(prefix, e)),
            Ok(service) => match service.client_builder().create() {
                Ok(port) => return Ok(port),
                Err(
                    iceoryx2::service::port_factory::client::ClientCreateError::ExceedsMaxSupportedClients,
                ) => Some(service.static_config().max_clients()),
                Err(_) => return Err(ConnectError::Transport("cannot create a client port")),
            },
        };
        if Instant::now() >= deadline {
            return Err(ConnectError::NoClientSlot {
                prefix: prefix.to_string(),
                service: E::SUFFIX,
                max_clients: full,
                waited: slot_wait,
            });
        }
        std::thread::sleep(SLOT_RETRY);
    }
}

macro_rules! client_ports {
    (request { $($r:ident $R:ident $rt:ty),* $(,)? }
     events { $($e:ident $E:ident $et:ty),* $(,)? }
     worker { $($w:ident $W:ident $wt:ty),* $(,)? }
     maintenance { $($m:ident $M:ident $mt:ty),* $(,)? }
     bridge { $($b:ident $B:ident $bt:ty),* $(,)? }) => {
        /// The ports of one connection: one client port per endpoint (each opened at
        /// connect or on first use, see [`PortOpening`]), the notifiers that wake the
        /// daemon's threads, and this client's own listener.
        pub struct Ports {
            $($r: Option<Port<$rt>>,)*
            $($e: Option<Port<$et>>,)*
            $($w: Option<Port<$wt>>,)*
            $($m: Option<Port<$mt>>,)*
            $($b: Option<Port<$bt>>,)*
            wake_worker: Option<Notifier<Ipc>>,
            wake_maintenance: Option<Notifier<Ipc>>,
            pub(crate) wake_daemon: Notifier<Ipc>,
            pub(crate) wake_me: Option<Listener<Ipc>>,
            slot_wait: Duration,
        }

        impl Ports {
            /// Opens the daemon's event services at `prefix` and its stats endpoint
            /// (whose failure says whether a daemon serves the prefix), and, with
            /// [`PortOpening::AtConnect`], every request-thread and event endpoint;
            /// its own listener unless it waits in [`WaitMode::Poll`].
            pub(crate) fn open(node: &Node<Ipc>, prefix: &str, options: ClientOptions) -> Result<Ports, ConnectError> {
                // Stats first: a foreign program squatting the prefix is told apart
                // from no daemon by its payload types.
                let stats = client::<StatsEndpoint>(node, prefix, options.slot_wait)?;
                let mut wake_daemon = None;
                open_notifier(&mut wake_daemon, node, prefix, Wake::Server)?;
                let mut ports = Ports {
                    $($r: None,)*
                    $($e: None,)*
                    $($w: None,)*
                    $($m: None,)*
                    $($b: None,)*
                    wake_worker: None,
                    wake_maintenance: None,
                    wake_daemon: wake_daemon.ok_or(ConnectError::Transport("cannot create a notifier"))?,
                    wake_me: None,
                    slot_wait: options.slot_wait,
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
                ports.stats = Some(stats);
                if options.ports == PortOpening::AtConnect {
                    $(<$rt as Reach>::open_on_first_use(&mut ports, node, prefix)?;)*
                    $(<$et as Reach>::open_on_first_use(&mut ports, node, prefix)?;)*
                }
                Ok(ports)
            }
        }

        /// The request thread: woken (or not) by the serving mode.
        fn request_thread(_: &Ports) -> bool {
            false
        }
        /// Nothing of its own to open.
        fn nothing(_: &mut Ports, _: &Node<Ipc>, _: &str) -> Result<(), ConnectError> {
            Ok(())
        }
        fn worker(ports: &Ports) -> bool {
            wake(&ports.wake_worker)
        }
        fn worker_notifier(ports: &mut Ports, node: &Node<Ipc>, prefix: &str) -> Result<(), ConnectError> {
            open_notifier(&mut ports.wake_worker, node, prefix, Wake::Worker)
        }
        fn maintenance(ports: &Ports) -> bool {
            wake(&ports.wake_maintenance)
        }
        fn maintenance_notifier(ports: &mut Ports, node: &Node<Ipc>, prefix: &str) -> Result<(), ConnectError> {
            open_notifier(&mut ports.wake_maintenance, node, prefix, Wake::Maintenance)
        }
        /// The bridge polls its fleet endpoint: nothing to wake (and waking the
        /// daemon's request thread for it would be wasted).
        fn bridge(_: &Ports) -> bool {
            true
        }
        client_ports!(@reach request_thread, nothing, false, $($r $rt,)* $($e $et,)*);
        client_ports!(@reach worker, worker_notifier, true, $($w $wt,)*);
        client_ports!(@reach maintenance, maintenance_notifier, true, $($m $mt,)*);
        client_ports!(@reach bridge, nothing, true, $($b $bt,)*);
    };
    (@reach $wake:ident, $notifier:ident, $slow:expr, $($f:ident $t:ty,)*) => {
        $(impl Reach for $t {
            const SLOW: bool = $slow;
            fn port(ports: &Ports) -> Option<&Port<Self>> {
                ports.$f.as_ref()
            }
            fn open_on_first_use(ports: &mut Ports, node: &Node<Ipc>, prefix: &str) -> Result<(), ConnectError> {
                $notifier(ports, node, prefix)?;
                if ports.$f.is_none() {
                    ports.$f = Some(client::<$t>(node, prefix, ports.slot_wait)?);
                }
                Ok(())
            }
            fn wake_server(ports: &Ports) -> bool {
                $wake(ports)
            }
        })*
    };
}
inhand_schemas::for_each_endpoint!(client_ports);
