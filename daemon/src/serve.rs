//! The request thread: one server port per endpoint (generated from the contract's
//! endpoint list), the loop that answers them, and its housekeeping.
//!
//! A query is answered where it lies: the request is copied out of shared memory, the
//! response zeroed in place, the handler writes it, it is sent, and a counter and a
//! latency are recorded. No allocation, no lock of ours, nothing logged above trace.

use crate::config::{DaemonConfig, ServingMode};
use crate::error::{DaemonError, transport};
use crate::events::{EventQueue, IntoPending, Offered};
use crate::generation::Generation;
use crate::handlers::{Answer, DaemonInfo, Judge, Workspace};
use crate::stats::Stats;
use arc_swap::ArcSwap;
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use inhand_schemas::services::{self, Ipc, ServiceSettings};
use inhand_schemas::{
    Endpoint, Rejection, ResponseHeader, WireRequest as _, WireResponse as _, kind, status, zeroed,
};
use inhand_state::Origin;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// A request being answered, of endpoint `E`.
pub(crate) type Active<E> = ActiveRequest<Ipc, <E as Endpoint>::Request, u128, <E as Endpoint>::Response, ()>;
/// The server port of endpoint `E`.
pub(crate) type Port<E> = Server<Ipc, <E as Endpoint>::Request, u128, <E as Endpoint>::Response, ()>;

/// Opens (or creates) endpoint `E`'s service with the daemon's settings and its server.
fn server<E: Endpoint>(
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
        .create()
        .map_err(transport(E::SUFFIX))
}

/// The ports of every endpoint and the request loop's poll over them, generated from
/// [`inhand_schemas::for_each_endpoint!`].
macro_rules! daemon_ports {
    (queries { $($q:ident $Q:ident $qt:ty),* $(,)? } events { $($e:ident $E:ident $et:ty),* $(,)? }) => {
        /// The server port of every endpoint.
        pub(crate) struct Ports {
            $($q: Port<$qt>,)*
            $($e: Port<$et>,)*
        }

        impl Ports {
            /// Opens every endpoint's service and server.
            pub(crate) fn open(node: &Node<Ipc>, prefix: &str, settings: ServiceSettings) -> Result<Ports, DaemonError> {
                Ok(Ports {
                    $($q: server::<$qt>(node, prefix, settings)?,)*
                    $($e: server::<$et>(node, prefix, settings)?,)*
                })
            }
        }

        impl RequestLoop {
            /// One pass over every endpoint and the learner's acks.
            fn poll_services(&mut self) -> Polled {
                let depth = self.events.depth();
                let RequestLoop { ports, shared, stats, notify_clients, work, config, started, sources, events, .. } = self;
                let info = DaemonInfo {
                    started: *started,
                    mode: config.mode.code(),
                    queue_depth: depth,
                    queue_capacity: config.queue_capacity as u32,
                    events_folded: sources.folded.load(Ordering::Relaxed),
                    last_sequence: sources.last_seq.load(Ordering::Relaxed),
                    catalog_fingerprint: sources.catalog_fingerprint,
                    origin: sources.origin,
                };
                let mut queries = 0;
                $(queries += answer_queries::<$qt>(&ports.$q, shared, work, &info, stats, notify_clients);)*
                let mut events_handled = 0;
                $(events_handled += judge_events::<$et>(&ports.$e, shared, events, stats, notify_clients);)*
                Polled { queries, events: events_handled + self.answer_acks() }
            }
        }
    };
}
inhand_schemas::for_each_endpoint!(daemon_ports);

/// What one pass over the endpoints handled.
#[derive(Debug, Clone, Copy)]
struct Polled {
    /// Queries answered.
    queries: usize,
    /// Event requests judged and acknowledged events answered.
    events: usize,
}

/// Where the stats and model answers read what the learner updates.
pub(crate) struct InfoSources {
    /// Events folded so far.
    pub(crate) folded: Arc<AtomicU64>,
    /// The last sequence number logged.
    pub(crate) last_seq: Arc<AtomicU64>,
    /// Fingerprint of the taxonomy and objects served.
    pub(crate) catalog_fingerprint: u64,
    /// This robot's origin id.
    pub(crate) origin: Origin,
}

/// Everything the request thread owns.
pub(crate) struct RequestLoop {
    pub(crate) config: DaemonConfig,
    /// Owns the ports' node; not used on the request path.
    pub(crate) _node: Node<Ipc>,
    pub(crate) ports: Ports,
    pub(crate) wake: Listener<Ipc>,
    pub(crate) notify_clients: Notifier<Ipc>,
    pub(crate) shared: Arc<ArcSwap<Generation>>,
    pub(crate) events: EventQueue,
    pub(crate) work: Workspace,
    pub(crate) stats: Stats,
    pub(crate) started: Instant,
    pub(crate) sources: InfoSources,
    /// Bumped every pass, for the systemd watchdog.
    pub(crate) heartbeat: Arc<crate::systemd::Heartbeat>,
}

impl RequestLoop {
    /// Serves until `shutdown`: polls every endpoint, spins or sleeps as the mode
    /// says and logs a summary now and then. Dead clients are reclaimed by the
    /// maintenance thread, never here.
    ///
    /// `adaptive` spins for its window after the last query. After an event it spins
    /// only when the log does not sync (`durability = "os"`): there the answer comes
    /// as soon as the batch is folded, sooner than this VM wakes a sleeping thread;
    /// with `fsync` it waits for the disk, the learner wakes this thread when it
    /// acknowledges, and spinning meanwhile takes the CPU the disk's journal, the
    /// learner and the clients need. Measured with 8 clients (alternating runs): with
    /// `fsync` 10.7-13.0k events/s and ack p99 2.6-3.2 ms when it spun through events,
    /// 12.9-13.8k and 1.0-1.4 ms without; with `os` spinning was as fast or faster
    /// (18.2-24.6k against 16.9-22.9k).
    pub(crate) fn serve(&mut self, shutdown: &crate::Shutdown) {
        let mut last_spun_for = Instant::now();
        let spin_after_events = self.config.durability == inhand_state::Durability::Os;
        let mut last_summary = Instant::now();
        while !shutdown.is_triggered() {
            self.heartbeat.beat();
            let polled = self.poll_once();
            let now = Instant::now();
            if polled.queries > 0 || (spin_after_events && polled.events > 0) {
                last_spun_for = now;
            }
            if let Some(every) = self.config.summary_interval
                && now.duration_since(last_summary) >= every
            {
                last_summary = now;
                self.log_summary();
            }
            if polled.queries + polled.events > 0 {
                continue;
            }
            let spin = match self.config.mode {
                ServingMode::Spin => true,
                ServingMode::Event => false,
                ServingMode::Adaptive => now.duration_since(last_spun_for) < self.config.spin_window,
            };
            if spin {
                std::hint::spin_loop();
            } else {
                // Sleep until a client (or the learner) notifies, at most idle_wake so
                // housekeeping and shutdown are noticed.
                let _ = self.wake.timed_wait(|_| {}, self.config.idle_wake);
            }
        }
    }

    fn log_summary(&self) {
        let (requests, errors) = self.stats.totals();
        let plan = self.stats.percentiles(kind::PLAN as usize);
        tracing::info!(
            generation = self.shared.load().number,
            requests,
            errors,
            events_folded = self.sources.folded.load(Ordering::Relaxed),
            queue_depth = self.events.depth(),
            plan_p50_ns = plan.p50_ns,
            plan_p99_ns = plan.p99_ns,
            "summary"
        );
    }

    /// One pass over every service and the learner's acks.
    /// Allocations are counted (see `alloc`): none expected while handling.
    fn poll_once(&mut self) -> Polled {
        let _serving = crate::alloc::Serving::enter();
        self.poll_services()
    }

    /// Answers the event requests the learner has acknowledged.
    fn answer_acks(&mut self) -> usize {
        let mut n = 0;
        while let Some((ack, pending)) = self.events.next_ack() {
            let depth = self.events.depth();
            let kind = pending
                .request
                .respond(ack.generation, depth, Rejection::status(ack.status));
            self.stats
                .record(kind, ack.status, pending.started.elapsed().as_nanos() as u64);
            notify(&self.notify_clients, pending.listener);
            n += 1;
        }
        n
    }

    /// After the event queue is closed: answers every accepted event as the learner
    /// folds it, until the learner has finished.
    pub(crate) fn drain_acks_until_learner_ends(&mut self) {
        while let Some(next) = self.events.drain_one() {
            if let Some((ack, pending)) = next {
                let kind = pending
                    .request
                    .respond(ack.generation, 0, Rejection::status(ack.status));
                self.stats
                    .record(kind, ack.status, pending.started.elapsed().as_nanos() as u64);
                notify(&self.notify_clients, pending.listener);
            }
        }
    }
}

/// Answers every waiting request of query endpoint `E`: copies the request out of
/// shared memory, zeroes the response in place, lets the handler fill it, sends it and
/// wakes the client.
///
/// # Real-time
/// The handler runs in the counted handling zone; nothing here allocates (iceoryx2's
/// own receive and loan are counted as transport).
fn answer_queries<E: Answer>(
    port: &Port<E>,
    shared: &ArcSwap<Generation>,
    work: &mut Workspace,
    info: &DaemonInfo,
    stats: &mut Stats,
    notifier: &Notifier<Ipc>,
) -> usize {
    let mut n = 0;
    while let Ok(Some(active)) = port.receive() {
        let started = Instant::now();
        let request = *active.payload();
        let listener = *active.user_header();
        let generation = shared.load();
        let Ok(mut response) = active.loan_uninit() else {
            continue;
        };
        let out = zeroed(response.payload_mut());
        let handling = crate::alloc::Handling::enter();
        *out.header_mut() = ResponseHeader::ok(request.header().sequence, generation.number);
        let kind = E::answer(&request, &generation, work, info, stats, out);
        let status = out.header().status;
        drop(handling);
        // SAFETY: `zeroed` initialised every byte and the handlers write plain values.
        let _ = unsafe { response.assume_init() }.send();
        drop(generation);
        stats.record(kind, status, started.elapsed().as_nanos() as u64);
        notify(notifier, listener);
        n += 1;
    }
    n
}

/// Judges every waiting request of event endpoint `E`: a valid event goes to the
/// learner and is answered when acknowledged; a refused one, or one the queue cannot
/// take, is answered at once.
///
/// # Real-time
/// No allocation: the pending table and the channel are bounded and made at set-up.
fn judge_events<E: Judge + IntoPending>(
    port: &Port<E>,
    shared: &ArcSwap<Generation>,
    events: &mut EventQueue,
    stats: &mut Stats,
    notifier: &Notifier<Ipc>,
) -> usize {
    let mut n = 0;
    while let Ok(Some(active)) = port.receive() {
        let started = Instant::now();
        let request = *active.payload();
        let listener = *active.user_header();
        let handling = crate::alloc::Handling::enter();
        let generation = shared.load();
        let number = generation.number;
        let judged = E::judge(&request, &generation);
        drop(generation);
        let offered = match judged {
            Err(rejection) => Offered::Refused(active, rejection),
            Ok(event) => events.offer::<E>(event, active, listener, started),
        };
        drop(handling);
        n += 1;
        if let Offered::Refused(active, verdict) = offered {
            respond_event::<E>(active, number, events.depth(), verdict);
            stats.record(E::KIND, verdict.status, started.elapsed().as_nanos() as u64);
            notify(notifier, listener);
        }
    }
    n
}

/// Answers an event request with `verdict`: OK with what it counted, or the refusal
/// and the field it names.
pub(crate) fn respond_event<E: Judge>(
    active: Active<E>,
    generation: u64,
    queue_depth: u32,
    verdict: Rejection,
) {
    let request = *active.payload();
    if let Ok(mut response) = active.loan_uninit() {
        let out = zeroed(response.payload_mut());
        *out.header_mut() = ResponseHeader::ok(request.header().sequence, generation);
        verdict.write(out.header_mut());
        E::write_response(
            queue_depth,
            (verdict.status == status::OK).then_some(&request),
            out,
        );
        // SAFETY: `zeroed` initialised every byte and the writer writes plain values.
        let _ = unsafe { response.assume_init() }.send();
    }
}

/// Notifies the client listener `listener` (0: the client polls).
pub(crate) fn notify(notifier: &Notifier<Ipc>, listener: u128) {
    if listener == 0 {
        return;
    }
    notifier.for_each_listener(|monofier, details| {
        if details.listener_id.value() == listener {
            let _ = monofier.notify();
            CallbackProgression::Stop
        } else {
            CallbackProgression::Continue
        }
    });
}
