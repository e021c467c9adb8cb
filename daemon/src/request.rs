//! The request thread: one server port per request-thread and event endpoint
//! (generated from the contract's endpoint list), the loop that answers them, and the
//! requests it holds while the learner or the worker works on them.
//!
//! It only answers: a query is copied out of shared memory, its response zeroed in
//! place and written by its handler, sent, and counted. What a handler cannot answer
//! in bounded time it hands to the worker ([`crate::answer::Later`]): the request
//! waits in the pending table and is answered when the worker's result comes back.
//! An event goes to the learner and waits in the same table for its acknowledgement.
//! Nothing here allocates (checked: `hot_path_allocations`), locks, logs or blocks.

use crate::alloc::HotPath;
use crate::answer::{Answer, Asked, DaemonInfo, Judge, Later, Reply, Workspace};
use crate::config::{DaemonConfig, ServingMode};
use crate::error::DaemonError;
use crate::events::EventKind;
use crate::generation::Generation;
use crate::handoff::{Done, Handoff, Job};
use crate::pending::{Pending, PendingTable};
use crate::ports::{self, Active, Port, notify, open_server};
use crate::queue::EventQueue;
use crate::stats::{LaneCounters, Stats};
use arc_swap::ArcSwap;
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use inhand_schemas::services::{Ipc, ServiceSettings};
use inhand_schemas::{Endpoint, Rejection, WireRequest as _, WireResponse as _, kind, status};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// What one pass over the endpoints handled.
#[derive(Debug, Clone, Copy, Default)]
struct Polled {
    /// Queries answered or handed on, and answers the worker sent back.
    queries: usize,
    /// Event requests judged and acknowledged events answered, whose clients wait for
    /// each answer.
    events: usize,
    /// The same for outcome streams, whose clients keep batches in flight: no reason
    /// to spin for the next one (spinning took the CPU the streams need: 350-420k
    /// acked events/s and ack p99 6.1-6.8 ms against `event` mode's 560-650k and
    /// 4.5-5.5 ms, 8 streams x 64, `os`, 2026-12-25).
    streamed: usize,
}

/// What the request thread publishes for the summary line, which the maintenance
/// thread logs (nothing is logged on the request thread).
#[derive(Debug, Default)]
pub(crate) struct Summary {
    pub(crate) requests: AtomicU64,
    pub(crate) errors: AtomicU64,
    pub(crate) events_folded: AtomicU64,
    pub(crate) queue_depth: AtomicU64,
    pub(crate) plan_p50_ns: AtomicU64,
    pub(crate) plan_p99_ns: AtomicU64,
}

/// Everything the request thread owns but its ports.
pub(crate) struct Core {
    pub(crate) shared: Arc<ArcSwap<Generation>>,
    pub(crate) events: EventQueue,
    pub(crate) pending: PendingTable<Waiting>,
    pub(crate) handoff: Handoff,
    /// Jobs handed to the worker and not answered yet.
    pub(crate) handed_on: usize,
    pub(crate) wake_worker: Notifier<Ipc>,
    pub(crate) notify_clients: Notifier<Ipc>,
    pub(crate) work: Workspace,
    pub(crate) stats: Stats,
    pub(crate) lanes: Vec<Arc<LaneCounters>>,
    pub(crate) summary: Arc<Summary>,
    pub(crate) info: DaemonInfo,
    /// The events of the request being judged (room for the most a request carries).
    pub(crate) judged: Vec<EventKind>,
}

impl Core {
    /// Counts an answer and wakes its client.
    fn answered(&mut self, kind: u32, status: u32, started: Instant, listener: u128) {
        self.stats
            .record(kind, status, started.elapsed().as_nanos() as u64);
        notify(&self.notify_clients, listener);
    }
}

/// Everything the request thread owns.
pub(crate) struct RequestLoop {
    pub(crate) config: DaemonConfig,
    /// Owns the ports' node; not used on the request path.
    pub(crate) _node: Node<Ipc>,
    pub(crate) ports: Ports,
    pub(crate) wake: Listener<Ipc>,
    pub(crate) core: Core,
    /// Bumped every pass, for the systemd watchdog.
    pub(crate) heartbeat: Arc<crate::systemd::Heartbeat>,
}

macro_rules! request_thread {
    (request { $($r:ident $R:ident $rt:ty),* $(,)? }
     events { $($e:ident $E:ident $et:ty),* $(,)? }
     worker { $($w:ident $W:ident $wt:ty),* $(,)? }
     maintenance { $($m:ident $M:ident $mt:ty),* $(,)? }
     bridge { $($b:ident $B:ident $bt:ty),* $(,)? }) => {
        /// The server port of every request-thread and event endpoint.
        pub(crate) struct Ports {
            $($r: Port<$rt>,)*
            $($e: Port<$et>,)*
        }

        impl Ports {
            /// Opens every request-thread and event endpoint's service and server.
            pub(crate) fn open(node: &Node<Ipc>, prefix: &str, settings: ServiceSettings) -> Result<Ports, DaemonError> {
                Ok(Ports {
                    $($r: open_server::<$rt>(node, prefix, settings)?,)*
                    $($e: open_server::<$et>(node, prefix, settings)?,)*
                })
            }
        }

        /// A request waiting in the pending table: a query at the worker, an event at
        /// the learner.
        pub(crate) enum Waiting {
            $(
                #[doc = concat!("A `", stringify!($r), "` request.")]
                $R(Active<$rt>),
            )*
            $(
                #[doc = concat!("A `", stringify!($e), "` request.")]
                $E(Active<$et>),
            )*
        }

        impl Waiting {
            /// Whether its answer may come before its publish (an outcome stream's).
            fn publish_later(&self) -> bool {
                match self {
                    $(Waiting::$E(_) => <$et as Judge>::PUBLISH_LATER,)*
                    $(Waiting::$R(_) => false,)*
                }
            }
        }

        impl RequestLoop {
            /// One pass over every endpoint, the learner's acks and the worker's answers.
            fn poll_services(&mut self) -> Polled {
                let RequestLoop { ports, core, .. } = self;
                let mut polled = Polled::default();
                $(polled.queries += answer_queries::<$rt>(&ports.$r, core, Waiting::$R, Job::$R);)*
                $(
                    let judged = judge_events::<$et>(&ports.$e, core, Waiting::$E);
                    if <$et as Judge>::PUBLISH_LATER {
                        polled.streamed += judged;
                    } else {
                        polled.events += judged;
                    }
                )*
                // Acks and hand-offs come back only for requests in the table.
                if core.pending.len() > 0 {
                    let (waited, streamed) = core.answer_acks();
                    polled.events += waited;
                    polled.streamed += streamed;
                    polled.queries += core.deliver_handed_on();
                }
                polled
            }
        }

        impl Core {
            /// Answers a waiting request with a bare verdict (an event's ack, or a
            /// refusal of a query that could not be handed on).
            fn answer_waiting(&mut self, pending: Pending<Waiting>, generation: u64, verdict: Rejection) {
                let depth = self.events.depth();
                let status = match pending.request {
                    $(Waiting::$E(active) => respond_event::<$et>(&active, generation, depth, verdict),)*
                    $(Waiting::$R(active) => refuse::<$rt>(&active, generation, verdict),)*
                };
                self.answered(pending.kind, status, pending.started, pending.listener);
            }

            /// Answers a request the worker has done.
            #[allow(unreachable_code)] // the arms of endpoints that never hand on
            fn deliver(&mut self, done: Done) {
                match done {
                    $(Done::$R(ticket, done) => {
                        let Some(pending) = self.pending.take(ticket) else {
                            return;
                        };
                        let Waiting::$R(active) = pending.request else {
                            return;
                        };
                        let request = *active.payload();
                        let work = &mut self.work;
                        let status = ports::answer::<$rt>(&active, request.header().sequence, 0, |out| {
                            <<$rt as Answer>::Later as Later<$rt>>::deliver(done, work, out)
                        });
                        self.answered(pending.kind, status, pending.started, pending.listener);
                    })*
                }
            }
        }
    };
}
inhand_schemas::for_each_endpoint!(request_thread);

/// Answers every waiting request of query endpoint `E`, or hands it to the worker.
///
/// # Real-time
/// No allocation of ours (iceoryx2's receive and loan are counted as transport).
fn answer_queries<E: Answer>(
    port: &Port<E>,
    core: &mut Core,
    wait: fn(Active<E>) -> Waiting,
    job: fn(u64, E::Later) -> Job,
) -> usize {
    let mut n = 0;
    while let Some(active) = ports::receive::<E>(port) {
        n += 1;
        let started = Instant::now();
        let request = *active.payload();
        let listener = *active.user_header();
        let guard = core.shared.load();
        let generation: &Arc<Generation> = &guard;
        let mut reply = None;
        let (sent, status) =
            ports::answer_if::<E>(&active, request.header().sequence, generation.number, |out| {
                let mut asked = Asked {
                    generation,
                    work: &mut core.work,
                    info: &core.info,
                    queue: &core.events,
                    stats: &core.stats,
                    lanes: &core.lanes,
                };
                let answered = E::answer(&request, &mut asked, out);
                let sent = matches!(answered, Reply::Answered(_));
                reply = Some(answered);
                sent
            });
        drop(guard);
        match reply {
            Some(Reply::Answered(kind)) if sent => core.answered(kind, status, started, listener),
            Some(Reply::Later(later)) => {
                core.hand_on::<E>(active, later, listener, started, wait, job, E::KIND)
            }
            // The loan or the send failed: the client times out and retries.
            _ => {}
        }
    }
    n
}

/// Judges every waiting request of event endpoint `E`: a valid event goes to the
/// learner and is answered when acknowledged; a refused one, or one the queue cannot
/// take, is answered at once.
///
/// # Real-time
/// No allocation: the pending table and the channel are bounded and made at set-up.
fn judge_events<E: Judge>(port: &Port<E>, core: &mut Core, wait: fn(Active<E>) -> Waiting) -> usize {
    let mut n = 0;
    while let Some(active) = ports::receive::<E>(port) {
        n += 1;
        let started = Instant::now();
        let request = *active.payload();
        let listener = *active.user_header();
        let guard = core.shared.load();
        let number = guard.number;
        let judged = E::judge_all(&request, &guard, &mut core.judged);
        drop(guard);
        let event = match judged {
            Err(rejection) => Err(rejection),
            Ok(()) if !core.pending.has_room() => Err(Rejection::status(status::BUSY_RETRY)),
            Ok(()) => Ok(()),
        };
        match event {
            Ok(()) => {}
            Err(verdict) => {
                let status = respond_event::<E>(&active, number, core.events.depth(), verdict);
                core.answered(E::KIND, status, started, listener);
                continue;
            }
        };
        let pending = Pending {
            request: wait(active),
            listener,
            started,
            kind: E::KIND,
        };
        if let Ok(ticket) = core.pending.insert(pending)
            && let Err(status) = core.events.offer(ticket, &core.judged, E::PUBLISH_LATER)
            && let Some(pending) = core.pending.take(ticket)
        {
            core.answer_waiting(pending, number, Rejection::status(status));
        }
    }
    n
}

impl Core {
    /// Keeps a query the worker is to finish and hands it on; answers it busy when the
    /// table or the worker's queue is full.
    ///
    /// # Real-time
    /// No allocation, no lock: bounded channel and table made at set-up; the worker
    /// sleeps on its iceoryx2 listener, never on the channel.
    #[allow(clippy::too_many_arguments)]
    fn hand_on<E: Answer>(
        &mut self,
        active: Active<E>,
        later: E::Later,
        listener: u128,
        started: Instant,
        wait: fn(Active<E>) -> Waiting,
        job: fn(u64, E::Later) -> Job,
        kind: u32,
    ) {
        let generation = self.shared.load().number;
        if !self.pending.has_room() || self.handoff.jobs.is_full() {
            let status = refuse::<E>(&active, generation, Rejection::status(status::BUSY_RETRY));
            self.answered(kind, status, started, listener);
            return;
        }
        let pending = Pending {
            request: wait(active),
            listener,
            started,
            kind,
        };
        let Ok(ticket) = self.pending.insert(pending) else {
            return;
        };
        if self.handoff.jobs.try_send(job(ticket, later)).is_err() {
            if let Some(pending) = self.pending.take(ticket) {
                self.answer_waiting(pending, generation, Rejection::status(status::SHUTTING_DOWN));
            }
            return;
        }
        self.handed_on += 1;
        let _transport = crate::alloc::Transport::enter();
        let _ = self.wake_worker.notify();
    }

    /// Answers the event requests the learner has acknowledged.
    fn answer_acks(&mut self) -> (usize, usize) {
        let (mut waited, mut streamed) = (0, 0);
        while let Some(ack) = self.events.next_ack() {
            if let Some(pending) = self.pending.take(ack.ticket) {
                if pending.request.publish_later() {
                    streamed += 1;
                } else {
                    waited += 1;
                }
                self.answer_waiting(pending, ack.generation, Rejection::status(ack.status));
            }
        }
        (waited, streamed)
    }

    /// Answers the queries the worker has done.
    fn deliver_handed_on(&mut self) -> usize {
        let mut n = 0;
        while let Ok(done) = self.handoff.done.try_recv() {
            self.handed_on = self.handed_on.saturating_sub(1);
            self.deliver(done);
            n += 1;
        }
        n
    }
}

/// Answers an event request with `verdict`: OK with what it counted, or the refusal
/// and the field it names. Returns the status written.
fn respond_event<E: Judge>(active: &Active<E>, generation: u64, queue_depth: u32, verdict: Rejection) -> u32 {
    let request = *active.payload();
    ports::answer::<E>(active, request.header().sequence, generation, |out| {
        verdict.write(out.header_mut());
        E::write_response(
            queue_depth,
            (verdict.status == status::OK).then_some(&request),
            out,
        );
    })
}

/// Answers a query with a bare verdict and nothing else.
fn refuse<E: Endpoint>(active: &Active<E>, generation: u64, verdict: Rejection) -> u32 {
    let sequence = active.payload().header().sequence;
    ports::answer::<E>(active, sequence, generation, |out| {
        verdict.write(out.header_mut())
    })
}

impl RequestLoop {
    /// Serves until `shutdown`: polls every endpoint, spins or sleeps as the mode
    /// says, and publishes the summary's figures now and then (the maintenance thread
    /// logs them). Dead clients are reclaimed by the maintenance threads, never here.
    ///
    /// `adaptive` spins for its window after the last query. After an event it spins
    /// only when the log does not sync (`durability = "os"`): there the answer comes
    /// as soon as the batch is folded, sooner than this VM wakes a sleeping thread;
    /// with `fsync` it waits for the disk, the learner wakes this thread when it
    /// acknowledges, and spinning meanwhile takes the CPU the disk's journal, the
    /// learner and the clients need. Measured with 8 clients (alternating runs): with
    /// `fsync` 10.7-13.0k events/s and ack p99 2.6-3.2 ms when it spun through events,
    /// 12.9-13.8k and 1.0-1.4 ms without; with `os` spinning was as fast or faster
    /// (18.2-24.6k against 16.9-22.9k). An outcome stream's batch never makes it
    /// spin: its client keeps batches in flight and does not wait for each answer.
    pub(crate) fn serve(&mut self, shutdown: &crate::Shutdown) {
        let mut last_spun_for = Instant::now();
        let spin_after_events = self.config.durability == inhand_state::Durability::Os;
        let mut last_summary = Instant::now();
        let summary_every = self
            .config
            .summary_interval
            .map(|every| every.min(Duration::from_secs(1)));
        while !shutdown.is_triggered() {
            self.heartbeat.beat();
            let polled = self.poll_once();
            let now = Instant::now();
            if polled.queries > 0 || (spin_after_events && polled.events > 0) {
                last_spun_for = now;
            }
            if let Some(every) = summary_every
                && now.duration_since(last_summary) >= every
            {
                last_summary = now;
                self.publish_summary();
            }
            if polled.queries + polled.events + polled.streamed > 0 {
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
                // Sleep until a client (or the learner, or the worker) notifies, at
                // most idle_wake so housekeeping and shutdown are noticed.
                let _ = self.wake.timed_wait(|_| {}, self.config.idle_wake);
            }
        }
    }

    /// The figures of the summary line, for the maintenance thread to log.
    ///
    /// # Real-time
    /// No allocation: atomics and one pass over the plan histogram.
    fn publish_summary(&self) {
        let _hot = HotPath::enter();
        let (requests, errors) = self.core.stats.totals();
        let plan = self.core.stats.percentiles(kind::PLAN as usize);
        let s = &self.core.summary;
        s.requests.store(requests, Ordering::Relaxed);
        s.errors.store(errors, Ordering::Relaxed);
        let folded = self.core.info.folded.load(Ordering::Relaxed);
        s.events_folded.store(folded, Ordering::Relaxed);
        s.queue_depth
            .store(u64::from(self.core.events.depth()), Ordering::Relaxed);
        s.plan_p50_ns.store(plan.p50_ns, Ordering::Relaxed);
        s.plan_p99_ns.store(plan.p99_ns, Ordering::Relaxed);
    }

    /// One pass over every service, the learner's acks and the worker's answers; the
    /// thread's allocations are counted (see `alloc`): none expected.
    fn poll_once(&mut self) -> Polled {
        let _hot = HotPath::enter();
        self.poll_services()
    }

    /// After the loop: answers the queries the worker still has, waiting for them at
    /// most `patience`.
    pub(crate) fn finish_handed_on(&mut self, patience: Duration) {
        let deadline = Instant::now() + patience;
        while self.core.handed_on > 0 && Instant::now() < deadline {
            if self.core.deliver_handed_on() == 0 {
                std::thread::sleep(Duration::from_micros(200));
            }
        }
    }

    /// After the event queue is closed: answers every accepted event as the learner
    /// folds it, until the learner has finished.
    pub(crate) fn drain_acks_until_learner_ends(&mut self) {
        loop {
            match self.core.events.drain_one() {
                Ok(Some(ack)) => {
                    if let Some(pending) = self.core.pending.take(ack.ticket) {
                        self.core
                            .answer_waiting(pending, ack.generation, Rejection::status(ack.status));
                    }
                }
                Ok(None) => {}
                Err(()) => break,
            }
        }
        if self.core.pending.len() > 0 {
            tracing::error!(
                pending = self.core.pending.len(),
                "requests left unanswered at the stop (the learner or the worker ended first)"
            );
        }
    }
}
