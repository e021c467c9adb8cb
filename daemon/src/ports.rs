//! What every daemon thread that serves endpoints shares: the server port of an
//! endpoint and how it is opened, answering a request in place, and waking the client
//! that waits for the answer.

use crate::alloc::{self, Transport, Zone};
use crate::error::{DaemonError, transport};
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::node::Node;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use inhand_schemas::services::{self, Ipc, ServiceSettings, Wake};
use inhand_schemas::{Endpoint, ResponseHeader, WireResponse as _, sample};

/// A request being answered, of endpoint `E`.
pub(crate) type Active<E> = ActiveRequest<Ipc, <E as Endpoint>::Request, u128, <E as Endpoint>::Response, ()>;
/// The server port of endpoint `E`.
pub(crate) type Port<E> = Server<Ipc, <E as Endpoint>::Request, u128, <E as Endpoint>::Response, ()>;

/// Opens (or creates) endpoint `E`'s service with the daemon's settings and its server.
pub(crate) fn open_server<E: Endpoint>(
    node: &Node<Ipc>,
    prefix: &str,
    settings: ServiceSettings,
) -> Result<Port<E>, DaemonError> {
    services::open_or_create::<E>(node, prefix, settings)
        .map_err(|e| DaemonError::Transport {
            what: E::SUFFIX,
            detail: e.to_string(),
        })?
        .server_builder()
        .set_request_degradation_handler(count_unconnected)
        .set_response_degradation_handler(count_unconnected)
        .create()
        .map_err(transport(E::SUFFIX))
}

/// Connections to clients a server port could not set up or found corrupted since
/// the daemon started (every slot of `serving.max_clients` taken, or a client killed
/// while it connected). Counted instead of iceoryx2's own warning (a Debug dump of the
/// port per attempt); the maintenance thread says it in one sentence per interval.
pub(crate) static UNCONNECTED: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// The servers' degradation handler: counts, and carries on serving the others.
fn count_unconnected(
    _cause: iceoryx2::port::DegradationCause,
    _info: &iceoryx2::port::DegradationInfo,
) -> iceoryx2::port::DegradationAction {
    UNCONNECTED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    iceoryx2::port::DegradationAction::Ignore
}

/// Opens the listener of the daemon's event service `which` (the thread sleeps on it).
pub(crate) fn open_listener(
    node: &Node<Ipc>,
    prefix: &str,
    which: Wake,
    settings: ServiceSettings,
) -> Result<iceoryx2::port::listener::Listener<Ipc>, DaemonError> {
    services::wake_service(node, prefix, which, settings)
        .map_err(|e| DaemonError::Transport {
            what: which.suffix(),
            detail: e.to_string(),
        })?
        .listener_builder()
        .create()
        .map_err(transport(which.suffix()))
}

/// Opens a notifier of the daemon's event service `which`.
pub(crate) fn open_notifier(
    node: &Node<Ipc>,
    prefix: &str,
    which: Wake,
    settings: ServiceSettings,
) -> Result<Notifier<Ipc>, DaemonError> {
    services::wake_service(node, prefix, which, settings)
        .map_err(|e| DaemonError::Transport {
            what: which.suffix(),
            detail: e.to_string(),
        })?
        .notifier_builder()
        .create()
        .map_err(transport(which.suffix()))
}

/// Answers `active` at `generation`: the response is zeroed in place, its header set
/// OK for request `sequence`, then `fill` writes the rest (counted in the caller's
/// allocation zone; iceoryx2's loan and send in the transport's) and it is sent.
/// Returns the status written.
///
/// # Real-time
/// No allocation of ours (iceoryx2's loan makes its own).
pub(crate) fn answer<E: Endpoint>(
    active: &Active<E>,
    sequence: u64,
    generation: u64,
    fill: impl FnOnce(&mut E::Response),
) -> u32 {
    let mut status = inhand_schemas::status::OK;
    let outer = alloc::current();
    let _transport = Transport::enter();
    let _ = sample::respond(active, |out: &mut E::Response| {
        let _ours = Zone::set(outer);
        *out.header_mut() = ResponseHeader::ok(sequence, generation);
        fill(out);
        status = out.header().status;
    });
    status
}

/// Answers `active` as [`answer`] does if `fill` returns true; otherwise sends
/// nothing (the request waits for another thread). Returns whether it answered, and
/// the status written.
///
/// # Real-time
/// No allocation of ours.
pub(crate) fn answer_if<E: Endpoint>(
    active: &Active<E>,
    sequence: u64,
    generation: u64,
    fill: impl FnOnce(&mut E::Response) -> bool,
) -> (bool, u32) {
    let mut status = inhand_schemas::status::OK;
    let outer = alloc::current();
    let _transport = Transport::enter();
    let sent = sample::respond_if(active, |out: &mut E::Response| {
        let _ours = Zone::set(outer);
        *out.header_mut() = ResponseHeader::ok(sequence, generation);
        let send = fill(out);
        status = out.header().status;
        send
    });
    (sent.unwrap_or(false), status)
}

/// The next request waiting on `port`, if any.
///
/// # Real-time
/// iceoryx2's receive (its allocations counted as the transport's).
pub(crate) fn receive<E: Endpoint>(port: &Port<E>) -> Option<Active<E>> {
    let _transport = Transport::enter();
    port.receive().ok().flatten()
}

/// Notifies the client listener `listener` (0: the client polls).
///
/// # Real-time
/// No allocation; iceoryx2 walks its listeners under its own lock.
pub(crate) fn notify(notifier: &Notifier<Ipc>, listener: u128) {
    if listener == 0 {
        return;
    }
    let _transport = Transport::enter();
    notifier.for_each_listener(|monofier, details| {
        if details.listener_id.value() == listener {
            let _ = monofier.notify();
            CallbackProgression::Stop
        } else {
            CallbackProgression::Continue
        }
    });
}
