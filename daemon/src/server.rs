//! The request thread: ports, the serving loop, and shutdown.

use crate::config::{DaemonConfig, ServingMode};
use crate::learner::{Ack, Event, EventKind, Learner};
use crate::stats::Stats;
use arc_swap::ArcSwap;
use crossbeam_channel::{Receiver, Sender, TrySendError};
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;
use inhand_policies::{
    ExpertTable, ObjectCatalog, Plan, PlanRequest as CoreRequest, Planner, RankedCandidate, Taxonomy,
};
use inhand_schemas::services::{self, Endpoint, Ipc, Wake};
use inhand_schemas::{
    ClassifyEndpoint, DemonstrationEndpoint, DemonstrationsEndpoint, GRASPS, MAX_ALTERNATIVES,
    MAX_CANDIDATES, MAX_OBJECTS, ModelEndpoint, OutcomeEndpoint, PlanEndpoint, RankEndpoint, ResponseHeader,
    StatsEndpoint, decode, encode, field, kind, status, zeroed,
};
use inhand_schemas::{Request as _, Response as _};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// An immutable planner state queries are answered from.
#[derive(Debug)]
pub struct Snapshot {
    /// Starts at 1; +1 per published fold batch.
    pub generation: u64,
    /// Taxonomy, objects, model and solved policies of this generation.
    pub planner: Planner,
    /// The model's fingerprint, computed once when the snapshot is made.
    pub fingerprint: u64,
    /// This robot's own counts (what an export carries).
    pub own: inhand_state::Counts,
    /// The last sequence number logged.
    pub last_seq: u64,
}

impl Snapshot {
    /// Wraps a planner as generation `generation`, with the ledger it was built from.
    pub fn new(generation: u64, planner: Planner, ledger: &inhand_state::Ledger) -> Snapshot {
        let fingerprint = planner.model().fingerprint();
        Snapshot {
            generation,
            planner,
            fingerprint,
            own: ledger.own.clone(),
            last_seq: ledger.last_seq,
        }
    }
}

/// The trigger that stops [`run`]: cloned into signal handlers or tests.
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

/// Why the daemon could not start or run.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// The state directory could not be opened or recovered.
    #[error(transparent)]
    Store(#[from] inhand_state::StoreError),
    /// The prior file could not be read or parsed.
    #[error("prior file {path}: {message}")]
    Prior {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// An export could not be imported.
    #[error("--import {path}: {message}")]
    Import {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// The planner could not be built from the configuration.
    #[error("planner: {0}")]
    Planner(#[from] inhand_policies::PlannerBuildError),
    /// The request thread could not be pinned to the configured CPU.
    #[error("serving.cpu = {0}: cannot pin the request thread to that CPU (this machine has {1})")]
    Cpu(usize, usize),
    /// iceoryx2 failed.
    #[error("transport: {what}: {detail}")]
    Transport {
        /// What was being done.
        what: &'static str,
        /// The transport's error.
        detail: String,
    },
}

fn transport(what: &'static str) -> impl FnOnce(String) -> DaemonError {
    move |detail| DaemonError::Transport { what, detail }
}

/// What a run did, returned at clean shutdown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunSummary {
    /// Requests answered.
    pub requests: u64,
    /// Of those, not OK.
    pub errors: u64,
    /// Outcome events folded.
    pub events_folded: u64,
    /// The last generation.
    pub generation: u64,
}

type Active<E> = ActiveRequest<Ipc, <E as Endpoint>::Request, u128, <E as Endpoint>::Response, ()>;
type Port<E> = Server<Ipc, <E as Endpoint>::Request, u128, <E as Endpoint>::Response, ()>;

/// An event request waiting for the learner's ack.
enum PendingRequest {
    Outcome(Active<OutcomeEndpoint>),
    Demonstration(Active<DemonstrationEndpoint>),
}

struct Pending {
    ticket: u64,
    request: PendingRequest,
    listener: u128,
    started: Instant,
}

/// The responses of event endpoints: a header and the queue depth, plus what an
/// accepted event of the kind reports.
trait EventResponse: inhand_schemas::Response {
    type Request;
    fn fill(&mut self, queue_depth: u32, accepted: Option<&Self::Request>);
}

impl EventResponse for inhand_schemas::OutcomeResponse {
    type Request = inhand_schemas::OutcomeRequest;
    fn fill(&mut self, queue_depth: u32, _: Option<&Self::Request>) {
        self.queue_depth = queue_depth;
    }
}

impl EventResponse for inhand_schemas::DemonstrationResponse {
    type Request = inhand_schemas::DemonstrationRequest;
    fn fill(&mut self, queue_depth: u32, accepted: Option<&Self::Request>) {
        self.queue_depth = queue_depth;
        // Validated when accepted: 2..=MAX_PLAN_GRASPS grasps.
        self.transitions = accepted.map_or(0, |r| r.grasp_count.saturating_sub(1));
    }
}

/// Endpoints whose requests are events for the learner.
trait EventEndpoint: Endpoint<Response: EventResponse<Request = Self::Request>> + Sized {
    fn decode(request: &Self::Request, planner: &Planner) -> Result<EventKind, decode::Rejection>;
    fn pending(active: Active<Self>) -> PendingRequest;
}

impl EventEndpoint for OutcomeEndpoint {
    fn decode(request: &Self::Request, planner: &Planner) -> Result<EventKind, decode::Rejection> {
        decode::outcome(request, planner).map(EventKind::Outcome)
    }
    fn pending(active: Active<Self>) -> PendingRequest {
        PendingRequest::Outcome(active)
    }
}

impl EventEndpoint for DemonstrationEndpoint {
    fn decode(request: &Self::Request, planner: &Planner) -> Result<EventKind, decode::Rejection> {
        decode::demonstration(request, planner).map(EventKind::Demonstration)
    }
    fn pending(active: Active<Self>) -> PendingRequest {
        PendingRequest::Demonstration(active)
    }
}

/// Answers an event request with `verdict`: OK (status 0) with what it counted, or
/// the refusal and the field it names.
fn respond_event<E: Endpoint<Response: EventResponse<Request = E::Request>>>(
    active: Active<E>,
    generation: u64,
    queue_depth: u32,
    verdict: decode::Rejection,
) {
    let request = *active.payload();
    if let Ok(mut response) = active.loan_uninit() {
        let out = zeroed(response.payload_mut());
        *out.header_mut() = header(request.header().sequence, generation);
        reject(out.header_mut(), verdict);
        out.fill(queue_depth, (verdict.status == status::OK).then_some(&request));
        // SAFETY: `zeroed` initialised every byte and `fill` writes plain values.
        let _ = unsafe { response.assume_init() }.send();
    }
}

/// Everything the request thread owns.
struct RequestLoop {
    config: DaemonConfig,
    node: Node<Ipc>,
    plan: Port<PlanEndpoint>,
    rank: Port<RankEndpoint>,
    classify: Port<ClassifyEndpoint>,
    outcome: Port<OutcomeEndpoint>,
    demonstration: Port<DemonstrationEndpoint>,
    demonstrations: Port<DemonstrationsEndpoint>,
    stats_port: Port<StatsEndpoint>,
    model: Port<ModelEndpoint>,
    wake: Listener<Ipc>,
    notify_clients: Notifier<Ipc>,
    shared: Arc<ArcSwap<Snapshot>>,
    folded: Arc<AtomicU64>,
    last_seq: Arc<AtomicU64>,
    events: Option<Sender<Event>>,
    acks: Receiver<Ack>,
    pending: Vec<Pending>,
    next_ticket: u64,
    scratch: inhand_policies::Scratch,
    alternatives: [Plan; MAX_ALTERNATIVES],
    ranked: [RankedCandidate; MAX_CANDIDATES],
    stats: Stats,
    started: Instant,
    catalog_fingerprint: u64,
    origin: inhand_state::Origin,
}

fn build_planner(config: &DaemonConfig) -> Result<Planner, DaemonError> {
    let taxonomy = Taxonomy::shipped();
    let objects = ObjectCatalog::shipped(&taxonomy);
    let table = match &config.prior_file {
        None => ExpertTable::shipped(),
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| DaemonError::Prior {
                path: path.clone(),
                message: e.to_string(),
            })?;
            ExpertTable::parse(&text).map_err(|e| DaemonError::Prior {
                path: path.clone(),
                message: e.to_string(),
            })?
        }
    };
    Ok(Planner::new(taxonomy, objects, table, config.planner)?)
}

/// Runs the daemon until `shutdown` is triggered: builds the planner and every
/// service, serves requests in the configured mode, and on shutdown stops taking
/// requests, lets the learner fold and acknowledge what it accepted, and returns.
///
/// # Arguments
/// * `config` - a validated configuration ([`DaemonConfig::from_toml`]).
/// * `shutdown` - pulled by a signal handler or a test.
pub fn run(config: &DaemonConfig, shutdown: &Shutdown) -> Result<RunSummary, DaemonError> {
    let state = inhand_state::StateDir::open(&config.state_dir)?;
    if let Some(cpu) = config.cpu {
        let cores = core_affinity::get_core_ids().unwrap_or_default();
        if !cores.iter().any(|c| c.id == cpu)
            || !core_affinity::set_for_current(core_affinity::CoreId { id: cpu })
        {
            return Err(DaemonError::Cpu(cpu, cores.len()));
        }
    }
    let mut planner = build_planner(config)?;
    if planner.objects().len() > MAX_OBJECTS || planner.taxonomy().len() != GRASPS {
        return Err(DaemonError::Transport {
            what: "contract",
            detail: format!("the wire contract carries {GRASPS} grasps and at most {MAX_OBJECTS} objects"),
        });
    }
    let catalog_fingerprint = planner.catalog_fingerprint();
    let mode = if config.salvage {
        inhand_state::RecoverMode::Salvage
    } else {
        inhand_state::RecoverMode::Repair
    };
    let (mut ledger, recovery) = inhand_state::recover(state.path(), catalog_fingerprint, mode)?;
    report_recovery(&recovery, &ledger);
    planner
        .add_observed(&ledger.observed())
        .map_err(|(index, e)| DaemonError::Transport {
            what: "restoring learned counts",
            detail: format!("entry {index}: {e}"),
        })?;
    planner
        .add_demonstrated(&ledger.demonstrations.demonstrated())
        .map_err(|(index, e)| DaemonError::Transport {
            what: "restoring demonstration counts",
            detail: format!("entry {index}: {e}"),
        })?;
    let log_start = inhand_state::LogWriter::newest_segment(state.path())?.unwrap_or(ledger.last_seq + 1);
    let mut log = inhand_state::LogWriter::open(state.path(), log_start, config.durability)?;
    let mut imported = 0;
    for path in &config.imports {
        imported += import(path, &mut planner, &mut ledger, &mut log, state.origin)?;
    }
    let shared = Arc::new(ArcSwap::from_pointee(Snapshot::new(1, planner, &ledger)));
    let folded = Arc::new(AtomicU64::new(0));
    let last_seq = Arc::new(AtomicU64::new(ledger.last_seq));
    let (event_tx, event_rx) = crossbeam_channel::bounded::<Event>(config.queue_capacity);
    let pending_capacity = config.services.max_clients * config.services.max_active_requests_per_client;
    let (ack_tx, ack_rx) = crossbeam_channel::bounded::<Ack>(config.queue_capacity + pending_capacity);

    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(|e| transport("creating the node")(format!("{e:?}")))?;
    // A daemon that crashed left its node behind: reclaim it before opening services.
    let _ = node.try_cleanup_dead_nodes();
    let prefix = config.service_prefix.as_str();
    let settings = config.services;
    let open = |what: &'static str, e: services::ServiceOpenError| transport(what)(e.to_string());
    macro_rules! server {
        ($endpoint:ty, $what:literal) => {
            services::open_or_create::<$endpoint>(&node, prefix, settings)
                .map_err(|e| open($what, e))?
                .server_builder()
                .create()
                .map_err(|e| transport($what)(format!("{e:?}")))?
        };
    }
    let plan = server!(PlanEndpoint, "plan service");
    let rank = server!(RankEndpoint, "rank service");
    let classify = server!(ClassifyEndpoint, "classify service");
    let outcome = server!(OutcomeEndpoint, "outcome service");
    let demonstration = server!(DemonstrationEndpoint, "demonstration service");
    let demonstrations = server!(DemonstrationsEndpoint, "demonstrations service");
    let stats_port = server!(StatsEndpoint, "stats service");
    let model = server!(ModelEndpoint, "model service");
    let wake_server =
        services::wake_service(&node, prefix, Wake::Server, settings).map_err(|e| open("wake-server", e))?;
    let wake = wake_server
        .listener_builder()
        .create()
        .map_err(|e| transport("wake listener")(format!("{e:?}")))?;
    let notify_clients = services::wake_service(&node, prefix, Wake::Client, settings)
        .map_err(|e| open("wake-client", e))?
        .notifier_builder()
        .create()
        .map_err(|e| transport("client notifier")(format!("{e:?}")))?;

    // The learner wakes the request thread through the same event service clients use.
    let learner = {
        let learner = Learner {
            shared: shared.clone(),
            folded: folded.clone(),
            max_batch: config.max_batch,
            log,
            ledger,
            state_dir: state.path().to_path_buf(),
            catalog_fingerprint,
            snapshot_every: config.snapshot_every,
            unsnapshotted: recovery.replayed + imported,
            last_seq: last_seq.clone(),
        };
        let prefix = prefix.to_string();
        std::thread::Builder::new()
            .name("inhand-learner".into())
            .spawn(move || {
                let notifier = NodeBuilder::new()
                    .signal_handling_mode(SignalHandlingMode::Disabled)
                    .create::<Ipc>()
                    .ok()
                    .and_then(|node| {
                        let notifier = services::wake_service(&node, &prefix, Wake::Server, settings)
                            .ok()?
                            .notifier_builder()
                            .create()
                            .ok()?;
                        Some((node, notifier))
                    });
                learner.run(event_rx, ack_tx, || {
                    if let Some((_, n)) = &notifier {
                        let _ = n.notify();
                    }
                });
            })
            .map_err(|e| transport("starting the learner thread")(e.to_string()))?
    };

    let lock = state;
    let mut state = RequestLoop {
        config: config.clone(),
        node,
        plan,
        rank,
        classify,
        outcome,
        demonstration,
        demonstrations,
        stats_port,
        model,
        wake,
        notify_clients,
        shared,
        folded,
        last_seq,
        events: Some(event_tx),
        acks: ack_rx,
        pending: Vec::with_capacity(pending_capacity),
        next_ticket: 1,
        scratch: inhand_policies::Scratch::new(GRASPS, inhand_policies::MAX_HORIZON),
        alternatives: [Plan::UNREACHABLE; MAX_ALTERNATIVES],
        ranked: [RankedCandidate::EMPTY; MAX_CANDIDATES],
        stats: Stats::new(),
        started: Instant::now(),
        catalog_fingerprint,
        origin: lock.origin,
    };
    tracing::info!(
        prefix,
        mode = ?config.mode,
        horizon = config.planner.horizon,
        prior_weight = config.planner.prior_weight,
        state_dir = %config.state_dir.display(),
        "serving"
    );
    state.serve(shutdown);
    // Stop taking requests; the learner folds what it accepted, we answer those.
    drop(state.events.take());
    state.drain_acks_until_learner_ends();
    let _ = learner.join();
    drop(lock);
    let (requests, errors) = state.stats.totals();
    let summary = RunSummary {
        requests,
        errors,
        events_folded: state.folded.load(Ordering::Relaxed),
        generation: state.shared.load().generation,
    };
    tracing::info!(?summary, "stopped");
    Ok(summary)
}

impl RequestLoop {
    fn serve(&mut self, shutdown: &Shutdown) {
        let mut last_request = Instant::now();
        let mut last_cleanup = Instant::now();
        let mut last_summary = Instant::now();
        while !shutdown.is_triggered() {
            let answered = self.poll_once();
            let now = Instant::now();
            if answered > 0 {
                last_request = now;
            }
            if now.duration_since(last_cleanup) >= self.config.cleanup_interval {
                last_cleanup = now;
                // Crashed controllers must not hold client slots.
                let state = self.node.try_cleanup_dead_nodes();
                tracing::trace!(?state, "dead node cleanup");
            }
            if let Some(every) = self.config.summary_interval
                && now.duration_since(last_summary) >= every
            {
                last_summary = now;
                self.log_summary();
            }
            if answered > 0 {
                continue;
            }
            let spin = match self.config.mode {
                ServingMode::Spin => true,
                ServingMode::Event => false,
                ServingMode::Adaptive => now.duration_since(last_request) < self.config.spin_window,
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
            generation = self.shared.load().generation,
            requests,
            errors,
            events_folded = self.folded.load(Ordering::Relaxed),
            queue_depth = self.events.as_ref().map_or(0, |s| s.len()),
            plan_p50_ns = plan.p50_ns,
            plan_p99_ns = plan.p99_ns,
            "summary"
        );
    }

    /// One pass over every service and the learner's acks; returns answers sent.
    /// Allocations are counted (see `alloc`): none expected while handling.
    fn poll_once(&mut self) -> usize {
        let _serving = crate::alloc::Serving::enter();
        self.poll_services()
    }

    fn poll_services(&mut self) -> usize {
        let depth = self.queue_depth();
        let RequestLoop {
            plan,
            rank,
            classify,
            stats_port,
            model,
            demonstrations,
            shared,
            stats,
            notify_clients,
            scratch,
            alternatives,
            ranked,
            config,
            started,
            catalog_fingerprint,
            folded,
            last_seq,
            origin,
            ..
        } = self;
        let info = Info {
            started: *started,
            mode: config.mode.code(),
            queue_depth: depth,
            queue_capacity: config.queue_capacity as u32,
            events_folded: folded.load(Ordering::Relaxed),
            last_sequence: last_seq.load(Ordering::Relaxed),
            catalog_fingerprint: *catalog_fingerprint,
            origin: *origin,
        };
        let mut answered = 0;
        answered += serve::<PlanEndpoint>(plan, shared, stats, notify_clients, |r, snap, _, out| {
            answer_plan(r, snap, scratch, alternatives, out)
        });
        answered += serve::<RankEndpoint>(rank, shared, stats, notify_clients, |r, snap, _, out| {
            answer_rank(r, snap, ranked, out)
        });
        answered += serve::<ClassifyEndpoint>(classify, shared, stats, notify_clients, |r, snap, _, out| {
            answer_classify(r, snap, out)
        });
        answered += serve::<StatsEndpoint>(stats_port, shared, stats, notify_clients, |r, snap, st, out| {
            answer_stats(r, snap, st, &info, out)
        });
        answered += serve::<ModelEndpoint>(model, shared, stats, notify_clients, |r, snap, _, out| {
            answer_model(r, snap, &info, out)
        });
        answered += serve::<DemonstrationsEndpoint>(
            demonstrations,
            shared,
            stats,
            notify_clients,
            |r, snap, _, out| answer_demonstrations(r, snap, out),
        );
        answered += self.serve_events::<OutcomeEndpoint>(|s| &s.outcome);
        answered += self.serve_events::<DemonstrationEndpoint>(|s| &s.demonstration);
        answered += self.answer_acks();
        answered
    }

    fn finish(&mut self, kind: u32, status: u32, started: Instant, listener: u128) {
        self.stats
            .record(kind, status, started.elapsed().as_nanos() as u64);
        notify(&self.notify_clients, listener);
    }

    /// Valid events of endpoint `E` go to the learner and are answered when folded; a
    /// full queue or a full pending table answers BUSY_RETRY at once.
    ///
    /// # Real-time
    /// No allocation: the pending table and the channel are bounded and pre-sized.
    fn serve_events<E: EventEndpoint>(&mut self, port: impl Fn(&RequestLoop) -> &Port<E>) -> usize {
        let mut n = 0;
        while let Ok(Some(active)) = port(self).receive() {
            let started = Instant::now();
            let request = *active.payload();
            let listener = *active.user_header();
            let handling = crate::alloc::Handling::enter();
            let snapshot = self.shared.load();
            let generation = snapshot.generation;
            let decoded = E::decode(&request, &snapshot.planner);
            drop(snapshot);
            let shutting_down = decode::Rejection::status(status::SHUTTING_DOWN);
            let immediate = match decoded {
                Err(r) => r,
                Ok(kind) => match &self.events {
                    None => shutting_down,
                    Some(_) if self.pending.len() == self.pending.capacity() => {
                        decode::Rejection::status(status::BUSY_RETRY)
                    }
                    Some(events) => {
                        let ticket = self.next_ticket;
                        match events.try_send(Event { ticket, kind }) {
                            Ok(()) => {
                                self.next_ticket += 1;
                                self.pending.push(Pending {
                                    ticket,
                                    request: E::pending(active),
                                    listener,
                                    started,
                                });
                                n += 1;
                                continue;
                            }
                            Err(TrySendError::Full(_)) => decode::Rejection::status(status::BUSY_RETRY),
                            Err(TrySendError::Disconnected(_)) => shutting_down,
                        }
                    }
                },
            };
            drop(handling);
            let depth = self.queue_depth();
            respond_event::<E>(active, generation, depth, immediate);
            self.finish(E::KIND, immediate.status, started, listener);
            n += 1;
        }
        n
    }

    fn queue_depth(&self) -> u32 {
        self.events.as_ref().map_or(0, |s| s.len() as u32)
    }

    /// Answers outcome requests the learner has folded.
    fn answer_acks(&mut self) -> usize {
        let mut n = 0;
        while let Ok(ack) = self.acks.try_recv() {
            n += self.answer_ack(ack);
        }
        n
    }

    /// Answers the pending request of one ack; returns 1 if there was one.
    fn answer_ack(&mut self, ack: Ack) -> usize {
        let Some(i) = self.pending.iter().position(|p| p.ticket == ack.ticket) else {
            return 0;
        };
        let depth = self.queue_depth();
        let p = self.pending.swap_remove(i);
        let verdict = decode::Rejection::status(ack.status);
        let kind = match p.request {
            PendingRequest::Outcome(active) => {
                respond_event::<OutcomeEndpoint>(active, ack.generation, depth, verdict);
                kind::OUTCOME
            }
            PendingRequest::Demonstration(active) => {
                respond_event::<DemonstrationEndpoint>(active, ack.generation, depth, verdict);
                kind::DEMONSTRATION
            }
        };
        self.finish(kind, ack.status, p.started, p.listener);
        1
    }

    /// After the event sender is dropped: answer every accepted event as the learner
    /// folds it, until the learner has finished and dropped its ack sender.
    fn drain_acks_until_learner_ends(&mut self) {
        loop {
            match self.acks.recv_timeout(Duration::from_millis(20)) {
                Ok(ack) => {
                    self.answer_ack(ack);
                }
                Err(crossbeam_channel::RecvTimeoutError::Timeout) => {}
                Err(crossbeam_channel::RecvTimeoutError::Disconnected) => {
                    if !self.pending.is_empty() {
                        tracing::error!(
                            pending = self.pending.len(),
                            "the learner ended before acknowledging"
                        );
                    }
                    return;
                }
            }
        }
    }
}

/// What the stats answer reports besides counters.
struct Info {
    started: Instant,
    mode: u32,
    queue_depth: u32,
    queue_capacity: u32,
    events_folded: u64,
    last_sequence: u64,
    catalog_fingerprint: u64,
    origin: inhand_state::Origin,
}

/// Notifies the client listener `listener` (0: the client polls).
fn notify(notifier: &Notifier<Ipc>, listener: u128) {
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

/// Answers every waiting request of endpoint `E`: copies the request out of shared
/// memory, zeroes the response in place, lets `handle` fill it (returning the kind to
/// count it as), sends it, records the processing time and wakes the client.
///
/// # Real-time
/// `handle` runs in the counted handling zone; nothing here allocates (iceoryx2's own
/// receive and loan are counted as transport).
fn serve<E: Endpoint>(
    port: &Port<E>,
    shared: &ArcSwap<Snapshot>,
    stats: &mut Stats,
    notifier: &Notifier<Ipc>,
    mut handle: impl FnMut(&E::Request, &Snapshot, &Stats, &mut E::Response) -> u32,
) -> usize {
    let mut n = 0;
    while let Ok(Some(active)) = port.receive() {
        let started = Instant::now();
        let request = *active.payload();
        let listener = *active.user_header();
        let snapshot = shared.load();
        let Ok(mut response) = active.loan_uninit() else {
            continue;
        };
        let out = zeroed(response.payload_mut());
        let handling = crate::alloc::Handling::enter();
        *out.header_mut() = header(request.header().sequence, snapshot.generation);
        let kind = handle(&request, &snapshot, stats, out);
        let status = out.header().status;
        drop(handling);
        // SAFETY: `zeroed` initialised every byte and the handlers write plain values.
        let _ = unsafe { response.assume_init() }.send();
        drop(snapshot);
        stats.record(kind, status, started.elapsed().as_nanos() as u64);
        notify(notifier, listener);
        n += 1;
    }
    n
}

/// Answers a plan request from a snapshot into `out` (header already set); returns
/// the kind to count it as. Shared by the daemon and the benchmark's socket server.
///
/// # Real-time
/// No allocation: the scratch and the alternatives buffer were made at set-up.
pub fn answer_plan(
    request: &inhand_schemas::PlanRequest,
    snapshot: &Snapshot,
    scratch: &mut inhand_policies::Scratch,
    alternatives: &mut [Plan; MAX_ALTERNATIVES],
    out: &mut inhand_schemas::PlanResponse,
) -> u32 {
    let kind = if request.alternatives > 0 {
        kind::ALTERNATIVES
    } else {
        kind::PLAN
    };
    let q = match decode::plan(request, &snapshot.planner) {
        Ok(q) => q,
        Err(r) => {
            reject(&mut out.header, r);
            return kind;
        }
    };
    let core = CoreRequest {
        object: q.object,
        from: q.from,
        to: q.to,
        excluded: &q.excluded[..q.excluded_count],
        avoided: &q.avoided[..q.avoided_count],
        horizon: q.horizon,
    };
    if q.alternatives == 0 {
        let plan = if q.demonstrated {
            snapshot.planner.plan_demonstrated(&core, scratch)
        } else {
            snapshot.planner.plan(&core, scratch)
        };
        match plan {
            Ok(plan) => {
                encode::write_plan(&plan, &mut out.plans[0]);
                out.plan_count = 1;
            }
            Err(e) => reject(&mut out.header, plan_rejection(e)),
        }
    } else {
        match snapshot
            .planner
            .alternatives(&core, q.alternatives, scratch, alternatives)
        {
            Ok(found) => {
                for (plan, slot) in alternatives[..found].iter().zip(out.plans.iter_mut()) {
                    encode::write_plan(plan, slot);
                }
                out.plan_count = found as u32;
            }
            Err(e) => reject(&mut out.header, plan_rejection(e)),
        }
    }
    kind
}

/// Answers a ranking request (see [`answer_plan`]).
///
/// # Real-time
/// No allocation: candidates and results in fixed arrays.
pub fn answer_rank(
    request: &inhand_schemas::RankRequest,
    snapshot: &Snapshot,
    ranked: &mut [RankedCandidate; MAX_CANDIDATES],
    out: &mut inhand_schemas::RankResponse,
) -> u32 {
    match decode::rank(request, &snapshot.planner) {
        Err(r) => reject(&mut out.header, r),
        Ok(q) => match snapshot.planner.rank(
            &inhand_policies::RankRequest {
                object: q.object,
                task: q.task,
                candidates: &q.candidates[..q.count],
                method: q.method,
            },
            ranked,
        ) {
            Ok(count) => {
                for (r, slot) in ranked[..count].iter().zip(out.ranked.iter_mut()) {
                    encode::write_ranked(r, slot);
                }
                out.count = count as u32;
            }
            Err(e) => reject(&mut out.header, rank_rejection(e)),
        },
    }
    kind::RANK
}

/// Answers a classification request (see [`answer_plan`]).
///
/// # Real-time
/// No allocation: a fixed posterior array.
pub fn answer_classify(
    request: &inhand_schemas::ClassifyRequest,
    snapshot: &Snapshot,
    out: &mut inhand_schemas::ClassifyResponse,
) -> u32 {
    match decode::classify(request) {
        Err(r) => reject(&mut out.header, r),
        Ok((d, l)) => match snapshot.planner.objects().classify(d, l) {
            Ok(c) => {
                out.class = u32::from(c.class.0);
                out.class_count = c.count as u32;
                let count = c.count.min(MAX_OBJECTS);
                out.posterior[..count].copy_from_slice(&c.posterior[..count]);
            }
            Err(_) => reject(&mut out.header, decode::Rejection::invalid(field::DIAMETER, 0)),
        },
    }
    kind::CLASSIFY
}

fn answer_stats(
    request: &inhand_schemas::InfoRequest,
    snapshot: &Snapshot,
    stats: &Stats,
    info: &Info,
    out: &mut inhand_schemas::StatsResponse,
) -> u32 {
    if let Err(r) = decode::header(&request.header) {
        reject(&mut out.header, r);
        return kind::STATS;
    }
    out.uptime_ns = info.started.elapsed().as_nanos() as u64;
    out.pid = std::process::id();
    out.serving_mode = info.mode;
    out.requests = *stats.requests();
    for (k, slot) in out.latency.iter_mut().enumerate() {
        *slot = stats.percentiles(k);
    }
    out.events_folded = info.events_folded;
    out.last_sequence = info.last_sequence;
    out.queue_depth = info.queue_depth;
    out.queue_capacity = info.queue_capacity;
    out.model_fingerprint = snapshot.fingerprint;
    out.catalog_fingerprint = info.catalog_fingerprint;
    out.horizon = snapshot.planner.horizon() as u32;
    out.object_count = snapshot.planner.objects().len() as u32;
    out.prior_weight = snapshot.planner.model().prior_weight();
    out.hot_path_allocations = crate::alloc::handling_allocations();
    out.transport_allocations = crate::alloc::transport_allocations();
    kind::STATS
}

fn answer_demonstrations(
    request: &inhand_schemas::DemonstrationsRequest,
    snapshot: &Snapshot,
    out: &mut inhand_schemas::DemonstrationsResponse,
) -> u32 {
    let planner = &snapshot.planner;
    match decode::demonstrations(request, planner) {
        Err(r) => reject(&mut out.header, r),
        Ok(object) => {
            out.object = u32::from(object.0);
            out.grasp_count = GRASPS as u32;
            out.policy_prior_weight = planner.config().policy_prior_weight;
            if let Some(counts) = planner.demonstrations(object) {
                out.transitions = counts.transitions();
                for (state, task, action, count) in counts.entries() {
                    if let Some(cell) = out.counts.get_mut((task * GRASPS + state) * GRASPS + action) {
                        *cell = u32::try_from(count).unwrap_or(u32::MAX);
                    }
                }
            }
        }
    }
    kind::DEMONSTRATIONS
}

fn answer_model(
    request: &inhand_schemas::InfoRequest,
    snapshot: &Snapshot,
    info: &Info,
    out: &mut inhand_schemas::ModelResponse,
) -> u32 {
    match decode::header(&request.header) {
        Err(r) => reject(&mut out.header, r),
        Ok(()) => write_model(snapshot, info, out),
    }
    kind::MODEL
}

fn write_model(snapshot: &Snapshot, info: &Info, out: &mut inhand_schemas::ModelResponse) {
    let catalog_fingerprint = info.catalog_fingerprint;
    out.origin_hi = (info.origin.0 >> 64) as u64;
    out.origin_lo = info.origin.0 as u64;
    out.last_sequence = snapshot.last_seq;
    let size = inhand_policies::CatalogSize {
        grasps: GRASPS,
        objects: MAX_OBJECTS,
    };
    for (t, tally) in snapshot.own.iter() {
        if let Some(cell) = size.transition_cell(t.object, t.from, t.to) {
            out.own_attempts[cell] = u32::try_from(tally.attempts).unwrap_or(u32::MAX);
            out.own_successes[cell] = u32::try_from(tally.successes).unwrap_or(u32::MAX);
        }
    }
    let planner = &snapshot.planner;
    let model = planner.model();
    out.object_count = planner.objects().len() as u32;
    out.grasp_count = GRASPS as u32;
    out.horizon = planner.horizon() as u32;
    out.prior_weight = model.prior_weight();
    out.catalog_fingerprint = catalog_fingerprint;
    out.model_fingerprint = snapshot.fingerprint;
    let probabilities = planner.config().probabilities;
    out.simple_p = probabilities.simple;
    out.complex_p = probabilities.complex;
    for a in inhand_policies::GraspId::all() {
        for b in inhand_policies::GraspId::all() {
            out.prior[a.index() * GRASPS + b.index()] = match planner.prior_table().get(a, b) {
                inhand_policies::Category::Impossible => inhand_schemas::category::IMPOSSIBLE,
                inhand_policies::Category::Complex => inhand_schemas::category::COMPLEX,
                inhand_policies::Category::Simple => inhand_schemas::category::SIMPLE,
            };
        }
    }
    for m in 0..planner.objects().len() {
        let object = inhand_policies::ObjectId(m as u8);
        for a in inhand_policies::GraspId::all() {
            for b in inhand_policies::GraspId::all() {
                let Some(cell) = size.transition_cell(object, a, b) else {
                    continue;
                };
                out.p[cell] = model.probability(object, a, b);
                let (attempts, successes) = model.observed(object, a, b);
                out.attempts[cell] = u32::try_from(attempts).unwrap_or(u32::MAX);
                out.successes[cell] = u32::try_from(successes).unwrap_or(u32::MAX);
            }
        }
    }
}

/// Imports another robot's export into the state (logged durably like an event) and
/// the planner. Returns 1 if counts were added, 0 if the export was already in.
fn import(
    path: &std::path::Path,
    planner: &mut Planner,
    ledger: &mut inhand_state::Ledger,
    log: &mut inhand_state::LogWriter,
    own_origin: inhand_state::Origin,
) -> Result<u64, DaemonError> {
    let refuse = |message: String| DaemonError::Import {
        path: path.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| refuse(e.to_string()))?;
    let document: inhand_state::ModelDocument =
        serde_json::from_str(&text).map_err(|e| refuse(format!("not a JSON export: {e}")))?;
    let export = document
        .export(planner.taxonomy(), planner.objects())
        .map_err(|e| refuse(e.to_string()))?;
    match inhand_state::plan_import(ledger, own_origin, &export).map_err(|e| refuse(e.to_string()))? {
        inhand_state::ImportPlan::AlreadyImported { last } => {
            tracing::warn!(file = %path.display(), origin = %export.origin, last, "already imported: nothing added");
            Ok(0)
        }
        inhand_state::ImportPlan::Apply(record) => {
            log.append(std::slice::from_ref(&record))?;
            ledger.apply(&record);
            if let inhand_state::Record::Import { counts, .. } = &record {
                let observed = counts.observed();
                planner
                    .add_observed(&observed)
                    .map_err(|(i, e)| refuse(format!("entry {i}: {e}")))?;
                tracing::info!(
                    file = %path.display(),
                    origin = %export.origin,
                    first = export.first,
                    last = export.last,
                    transitions = observed.len(),
                    "imported learned counts"
                );
            }
            Ok(1)
        }
    }
}

fn report_recovery(recovery: &inhand_state::Recovery, ledger: &inhand_state::Ledger) {
    for skipped in &recovery.skipped_snapshots {
        tracing::warn!(snapshot = %skipped, "skipped a damaged snapshot; falling back to the previous one");
    }
    if let Some((path, bytes)) = &recovery.torn {
        tracing::warn!(file = %path.display(), bytes, "truncated a torn last record (an event that was never acknowledged)");
    }
    for path in &recovery.salvaged {
        tracing::warn!(file = %path.display(), "--salvage: moved a damaged log segment aside");
    }
    tracing::info!(
        snapshot = recovery
            .snapshot
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "none".into()),
        replayed = recovery.replayed,
        last_seq = ledger.last_seq,
        "recovered the learned model"
    );
}

/// A response header for `sequence` at `generation`, status OK.
pub fn header(sequence: u64, generation: u64) -> ResponseHeader {
    ResponseHeader {
        sequence,
        generation,
        status: status::OK,
        bad_field: field::NONE,
        bad_index: 0,
        _reserved: 0,
    }
}

fn reject(h: &mut ResponseHeader, r: decode::Rejection) {
    h.status = r.status;
    h.bad_field = r.field;
    h.bad_index = r.index;
}

fn plan_rejection(e: inhand_policies::PlanError) -> decode::Rejection {
    use inhand_policies::PlanError as E;
    let (f, i) = match e {
        E::Object(_) => (field::OBJECT, 0),
        E::From(_) => (field::FROM, 0),
        E::To(_) => (field::TO, 0),
        E::Excluded { index, .. } | E::ExcludedStay { index, .. } => (field::EXCLUDED, index),
        E::Avoided { index, .. } | E::TaskAvoided { index, .. } => (field::AVOIDED, index),
        E::TooManyExcluded(_) => (field::EXCLUDED_COUNT, 0),
        E::TooManyAvoided(_) => (field::AVOIDED_COUNT, 0),
        E::Horizon(_) => (field::HORIZON, 0),
        E::Alternatives(_) => (field::ALTERNATIVES, 0),
        E::Scratch => (field::NONE, 0),
    };
    decode::Rejection::invalid(f, i)
}

fn rank_rejection(e: inhand_policies::RankError) -> decode::Rejection {
    use inhand_policies::RankError;
    match e {
        RankError::Object(_) => decode::Rejection::invalid(field::OBJECT, 0),
        RankError::Task(_) => decode::Rejection::invalid(field::TO, 0),
        RankError::CandidateGrasp { index, .. } => decode::Rejection::invalid(field::CANDIDATE_GRASP, index),
        RankError::Quality { index, .. } => decode::Rejection::invalid(field::CANDIDATE_QUALITY, index),
        RankError::Parameter { .. } => decode::Rejection::invalid(field::PARAMETER, 0),
        RankError::TooMany(_) | RankError::Empty => decode::Rejection::invalid(field::CANDIDATE_COUNT, 0),
    }
}
