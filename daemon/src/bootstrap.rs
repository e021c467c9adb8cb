//! Start and stop: open the state directory, build the planner, recover what was
//! learned, import other robots' exports, open the ports, start the learner, serve,
//! and on shutdown let the learner fold and acknowledge what it accepted.

use crate::answer::{DaemonInfo, LaneSetup, Workspace};
use crate::config::DaemonConfig;
use crate::error::{DaemonError, transport};
use crate::events::{Ack, Event, ImportJob};
use crate::generation::Generation;
use crate::lanes::{Lane, MaintenanceEndpoints, WorkerEndpoints};
use crate::pending::PendingTable;
use crate::queue::EventQueue;
use crate::request::{Core, Ports, RequestLoop};
use crate::shutdown::Shutdown;
use crate::stats::{LaneCounters, Stats};
use arc_swap::ArcSwap;
use iceoryx2::node::Node;
use inhand_policies::{ExpertTable, HandProfile, ObjectCatalog, Planner, Taxonomy};
use inhand_schemas::services::{self, Ipc, Wake};
use inhand_state::{ImportPlan, Ledger, LogWriter, ModelDocument, Origin, RecoverMode, Recovery, StateDir};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// What a run did, returned at clean shutdown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunSummary {
    /// Requests answered.
    pub requests: u64,
    /// Of those, not OK.
    pub errors: u64,
    /// Events folded.
    pub events_folded: u64,
    /// The last generation.
    pub generation: u64,
    /// Batches the learner committed.
    pub learner_batches: u64,
    /// The learner's time on them, ns: from a batch gathered to its answers or
    /// hand-off, the publishes it made itself included.
    pub learner_busy_ns: u64,
    /// Generations published.
    pub publishes: u64,
    /// Of those, published by the learner (the publisher thread was idle).
    pub inline_publishes: u64,
    /// Their time, ns: re-solve, publish and the answers waiting for them, on
    /// either thread.
    pub publisher_busy_ns: u64,
    /// Of those batches, the ones acknowledged before their publish (a stream's).
    pub learner_deferred: u64,
    /// How long those waited for their publish, us: p99 and maximum of each waiting
    /// run's first batch.
    pub unpublished_p99_us: u64,
    /// See `unpublished_p99_us`.
    pub unpublished_max_us: u64,
}

/// Runs the daemon until `shutdown` is triggered: builds the planner and every
/// service, serves requests in the configured mode, and on shutdown stops taking
/// requests, lets the learner fold and acknowledge what it accepted, and returns.
///
/// # Arguments
/// * `config` - a validated configuration ([`DaemonConfig::from_toml`]).
/// * `shutdown` - pulled by a signal handler or a test.
pub fn run(config: &DaemonConfig, shutdown: &Shutdown) -> Result<RunSummary, DaemonError> {
    let prefix = config.service_prefix.as_str();
    // A daemon that crashed left its node behind, killed clients theirs: the first
    // reclaim pass removes them (a dead daemon's server among them) before the
    // services are opened; from then on it runs away from the request thread.
    let maintenance =
        crate::maintenance::Maintenance::start(config.cleanup_interval, config.services.max_clients)
            .map_err(transport("starting the maintenance threads"))?;
    let reclaimed = maintenance.wait_first_pass(std::time::Duration::from_secs(10));
    tracing::debug!(
        cleaned = reclaimed.map(|r| r.cleaned),
        failed = reclaimed.map(|r| r.failed),
        removed = reclaimed.map(|r| r.removed),
        "reclaimed dead nodes at start"
    );
    let node = services::create_node(&services::daemon_node_name(std::process::id())).map_err(|e| {
        DaemonError::Transport {
            what: "creating the node",
            detail: e.to_string(),
        }
    })?;
    // Refuse a prefix another daemon serves before touching any state.
    wait_until_unserved(&node, prefix)?;
    let state = StateDir::open(&config.state_dir)?;
    if let Some(cpu) = config.cpu {
        pin(cpu)?;
    }
    let restored = restore_state(config, &state)?;
    let mut running = start(config, node, &state, restored)?;
    // Every thread and mapping exists now: the priority is the request thread's
    // alone, and locking touches every page the services mapped.
    if let Err(e) = realtime(config) {
        running.stop();
        maintenance.stop();
        return Err(e);
    }
    tracing::info!(
        prefix,
        mode = %config.mode,
        horizon = config.planner.horizon,
        prior_weight = config.planner.prior_weight,
        state_dir = %config.state_dir.display(),
        "serving"
    );
    crate::systemd::ready(&format!("serving prefix {prefix} in {} mode", config.mode));
    running.serving.serve(shutdown);
    crate::systemd::stopping();
    let summary = running.stop();
    maintenance.stop();
    drop(state);
    tracing::info!(
        requests = summary.requests,
        errors = summary.errors,
        events_folded = summary.events_folded,
        generation = summary.generation,
        learner_batches = summary.learner_batches,
        learner_busy_ms = summary.learner_busy_ns / 1_000_000,
        publishes = summary.publishes,
        publisher_busy_ms = summary.publisher_busy_ns / 1_000_000,
        learner_deferred = summary.learner_deferred,
        unpublished_p99_us = summary.unpublished_p99_us,
        "stopped"
    );
    Ok(summary)
}

/// Applies `serving.lock_memory` and `serving.priority` to this (the request) thread.
fn realtime(config: &DaemonConfig) -> Result<(), DaemonError> {
    if config.lock_memory {
        crate::realtime::lock_memory()?;
    }
    if let Some(priority) = config.priority {
        crate::realtime::set_priority(priority)?;
    }
    Ok(())
}

/// What the state directory gave: the planner with what it learned, the ledger, the
/// log to append to and the augmented models.
struct Restored {
    planner: Planner,
    ledger: Ledger,
    log: LogWriter,
    posed: inhand_policies::PosedModels,
    /// Events no snapshot covers yet (replayed at start, or imported).
    unsnapshotted: u64,
}

/// Builds the planner, recovers what was learned, imports `--import`s and builds the
/// augmented models.
fn restore_state(config: &DaemonConfig, state: &StateDir) -> Result<Restored, DaemonError> {
    let (mut planner, hand) = build_planner(config)?;
    inhand_schemas::endpoint::model::check_catalog(&planner)?;
    let catalog_fingerprint = planner.catalog_fingerprint();
    let mode = if config.salvage {
        RecoverMode::Salvage
    } else {
        RecoverMode::Repair
    };
    let (mut ledger, recovery) = inhand_state::recover(state.path(), catalog_fingerprint, mode)?;
    report_recovery(&recovery, &ledger);
    restore(&mut planner, &ledger)?;
    let log_start = LogWriter::newest_segment(state.path())?.unwrap_or(ledger.last_seq + 1);
    let mut log = LogWriter::open(state.path(), log_start, config.durability)?;
    let mut imported = 0;
    for path in &config.imports {
        imported += import(path, &mut planner, &mut ledger, &mut log, state.origin)?;
    }
    let poses = crate::generation::pose_catalog(&planner, config.poses_file.as_deref())?;
    let mut posed = inhand_policies::PosedModels::build(&planner, poses, hand);
    crate::generation::restore_rotations(&mut posed, &ledger.rotations());
    tracing::debug!(
        bytes = posed.heap_bytes(),
        largest = posed.max_states(),
        "built the augmented models"
    );
    Ok(Restored {
        planner,
        ledger,
        log,
        posed,
        unsnapshotted: recovery.replayed + imported,
    })
}

/// The daemon's threads once started, and the request loop on this one.
struct Running {
    serving: RequestLoop,
    stop_side_threads: Arc<std::sync::atomic::AtomicBool>,
    lanes: Vec<std::thread::JoinHandle<()>>,
    watchdog: Option<std::thread::JoinHandle<()>>,
    learner: std::thread::JoinHandle<()>,
    tables: Option<std::thread::JoinHandle<()>>,
    updates: std::thread::JoinHandle<()>,
    learner_time: Arc<crate::learner::LearnerTime>,
    publisher_time: Arc<crate::publisher::PublisherTime>,
}

/// Publishes the first generation, opens the request thread's ports and starts the
/// learner, the publishers, the worker and maintenance threads and the watchdog.
fn start(
    config: &DaemonConfig,
    node: Node<Ipc>,
    state: &StateDir,
    restored: Restored,
) -> Result<Running, DaemonError> {
    let prefix = config.service_prefix.as_str();
    let settings = config.services;
    let Restored {
        planner,
        ledger,
        log,
        posed,
        unsnapshotted,
    } = restored;
    let catalog_fingerprint = planner.catalog_fingerprint();
    let catalog_size = planner.catalog_size();
    let max_states = posed.max_states();
    let shared = Arc::new(ArcSwap::from_pointee(Generation::new(
        Generation::number_for(ledger.last_seq),
        planner,
        posed,
        &ledger,
        &Default::default(),
    )));
    let folded = Arc::new(AtomicU64::new(0));
    let last_seq = Arc::new(AtomicU64::new(ledger.last_seq));
    let (event_tx, event_rx) = crossbeam_channel::bounded::<Event>(config.queue_capacity);
    // Every client of every request-thread endpoint may have requests in flight.
    let pending_capacity = config.services.max_clients * config.services.max_active_requests_per_client * 4;
    let (ack_tx, ack_rx) = crossbeam_channel::bounded::<Ack>(config.queue_capacity + pending_capacity);
    let ports = Ports::open(&node, prefix, settings)?;
    let wake = crate::ports::open_listener(&node, prefix, Wake::Server, settings)?;
    let notify_clients = crate::ports::open_notifier(&node, prefix, Wake::Client, settings)?;
    let wake_worker = crate::ports::open_notifier(&node, prefix, Wake::Worker, settings)?;
    let (tables, tables_wake) = publish_tables(config, &shared, catalog_size, catalog_fingerprint)?.unzip();
    let (updates_thread, updates) =
        crate::updates::spawn(prefix.to_string(), settings, shared.load().number)?;
    let (learner, publisher) = crate::learning::parts(
        config,
        state,
        &shared,
        (log, ledger, unsnapshotted),
        catalog_fingerprint,
        (tables_wake, updates),
        (&folded, &last_seq),
    );
    let (learner_time, publisher_time) = (learner.time.clone(), publisher.time.clone());
    // Imports go to the learner between batches.
    let (import_tx, import_rx) = crossbeam_channel::bounded::<ImportJob>(8);
    let learner = crate::learning::spawn(
        (learner, publisher),
        event_rx,
        import_rx,
        ack_tx,
        prefix.to_string(),
        settings,
    )?;
    let stop_side_threads = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let setup = LaneSetup {
        shared: shared.clone(),
        imports: import_tx,
        own_origin: state.origin,
        catalog_fingerprint,
        size: catalog_size,
    };
    let (handoff, handon) = crate::handoff::channels(pending_capacity);
    let summary = Arc::new(crate::request::Summary::default());
    let (lanes, counters) = start_lanes(config, setup, handon, max_states, &summary, &stop_side_threads)?;
    let heartbeat = Arc::new(crate::systemd::Heartbeat::default());
    let watchdog =
        crate::systemd::spawn_watchdog(heartbeat.clone(), stop_side_threads.clone(), config.idle_wake)
            .map_err(transport("starting the watchdog thread"))?;
    let work = Workspace::with_posed_tasks(config.posed_tasks, max_states);
    let serving = RequestLoop {
        config: config.clone(),
        heartbeat,
        _node: node,
        ports,
        wake,
        core: Core {
            shared,
            events: EventQueue::new(event_tx, ack_rx),
            pending: PendingTable::with_capacity(pending_capacity),
            handoff,
            handed_on: 0,
            wake_worker,
            notify_clients,
            work,
            stats: Stats::new(),
            lanes: counters,
            summary,
            info: DaemonInfo {
                started: Instant::now(),
                mode: config.mode.code(),
                queue_capacity: config.queue_capacity as u32,
                catalog_fingerprint,
                folded,
                last_seq,
            },
            judged: Vec::with_capacity(crate::answer::MAX_EVENTS_PER_REQUEST),
        },
    };
    Ok(Running {
        serving,
        stop_side_threads,
        lanes,
        watchdog,
        learner,
        tables,
        updates: updates_thread,
        learner_time,
        publisher_time,
    })
}

/// The worker and maintenance threads and their counters.
type StartedLanes = (Vec<std::thread::JoinHandle<()>>, Vec<Arc<LaneCounters>>);

/// Starts the worker and the maintenance thread; returns them and their counters.
fn start_lanes(
    config: &DaemonConfig,
    setup: LaneSetup,
    handon: crate::handoff::Handon,
    max_states: usize,
    summary: &Arc<crate::request::Summary>,
    stop: &Arc<std::sync::atomic::AtomicBool>,
) -> Result<StartedLanes, DaemonError> {
    let counters = [
        Arc::new(LaneCounters::default()),
        Arc::new(LaneCounters::default()),
    ];
    let lane = |name, wake, counters: &Arc<LaneCounters>| Lane {
        name,
        wake,
        prefix: config.service_prefix.clone(),
        settings: config.services,
        setup: setup.clone(),
        counters: counters.clone(),
        handon: None,
        summary: None,
        nice: 0,
    };
    let worker = Lane {
        handon: Some((handon, max_states)),
        ..lane("inhand-worker", Wake::Worker, &counters[0])
    }
    .spawn::<WorkerEndpoints>(stop.clone())?;
    let maintenance = Lane {
        summary: config.summary_interval.map(|every| (summary.clone(), every)),
        nice: crate::lanes::MAINTENANCE_NICE,
        ..lane("inhand-maintain", Wake::Maintenance, &counters[1])
    }
    .spawn::<MaintenanceEndpoints>(stop.clone())?;
    Ok((vec![worker, maintenance], counters.to_vec()))
}

/// The policy-table publisher's thread and the sender that wakes it.
type TablesThread = (std::thread::JoinHandle<()>, crossbeam_channel::Sender<()>);

/// Starts the policy-table publisher when the configuration asks for it; returns it
/// and the sender that wakes it.
fn publish_tables(
    config: &DaemonConfig,
    shared: &Arc<ArcSwap<Generation>>,
    catalog_size: inhand_policies::CatalogSize,
    catalog_fingerprint: u64,
) -> Result<Option<TablesThread>, DaemonError> {
    if !config.policy_tables {
        return Ok(None);
    }
    let layout =
        inhand_schemas::PoliciesLayout::new(catalog_size, config.planner.horizon).ok_or_else(|| {
            DaemonError::Transport {
                what: "policy tables",
                detail: "the catalog is larger than the contract's tables allow".into(),
            }
        })?;
    let publisher = crate::policy_tables::TablePublisher {
        prefix: config.service_prefix.clone(),
        settings: config.services,
        shared: shared.clone(),
        layout,
        catalog_fingerprint,
    };
    Ok(Some(publisher.spawn()?))
}

impl Running {
    /// Stops taking requests and stops every thread: the worker's hand-offs are
    /// answered, the worker and maintenance threads answer what they hold (an import
    /// gets its verdict), then events are closed and the learner folds and
    /// acknowledges what it accepted.
    fn stop(mut self) -> RunSummary {
        self.serving.finish_handed_on(std::time::Duration::from_secs(5));
        self.stop_side_threads.store(true, Ordering::Relaxed);
        for lane in self.lanes {
            let _ = lane.join();
        }
        if let Some(thread) = self.watchdog {
            let _ = thread.join();
        }
        self.serving.core.events.close();
        self.serving.drain_acks_until_learner_ends();
        let _ = self.learner.join();
        // The learner's end dropped the publisher's wake sender, which ends it.
        if let Some(thread) = self.tables {
            let _ = thread.join();
        }
        let _ = self.updates.join();
        let core = &self.serving.core;
        let (requests, errors) = core.stats.totals();
        let unpublished = self.publisher_time.unpublished_us();
        RunSummary {
            requests,
            errors,
            events_folded: core.info.folded.load(Ordering::Relaxed),
            generation: core.shared.load().number,
            learner_batches: self.learner_time.batches.load(Ordering::Relaxed),
            learner_busy_ns: self.learner_time.busy_ns.load(Ordering::Relaxed),
            publishes: self.publisher_time.publishes.load(Ordering::Relaxed),
            inline_publishes: self.publisher_time.inline.load(Ordering::Relaxed),
            publisher_busy_ns: self.publisher_time.busy_ns.load(Ordering::Relaxed),
            learner_deferred: self.learner_time.deferred.load(Ordering::Relaxed),
            unpublished_p99_us: unpublished.1,
            unpublished_max_us: unpublished.2,
        }
    }
}

/// Refuses a prefix a live daemon serves. A server left by a daemon that died (not
/// cleaned up yet: another process may be cleaning it right now) is waited for, at
/// most 5 s, while iceoryx2's cleanup runs.
fn wait_until_unserved(node: &iceoryx2::node::Node<services::Ipc>, prefix: &str) -> Result<(), DaemonError> {
    let deadline = Instant::now() + std::time::Duration::from_secs(5);
    loop {
        let refuse = |pid| DaemonError::PrefixServed {
            prefix: prefix.to_string(),
            pid,
        };
        match services::served_by(node, prefix) {
            services::Served::No => return Ok(()),
            services::Served::By(pid) => return Err(refuse(pid)),
            services::Served::Unnamed if Instant::now() > deadline => return Err(refuse(0)),
            services::Served::Unnamed => {
                let _ = node.try_cleanup_dead_nodes();
                std::thread::sleep(std::time::Duration::from_millis(50));
            }
        }
    }
}

/// Pins the request thread (this one) to `cpu`.
fn pin(cpu: usize) -> Result<(), DaemonError> {
    let cores = core_affinity::get_core_ids().unwrap_or_default();
    if !cores.iter().any(|c| c.id == cpu)
        || !core_affinity::set_for_current(core_affinity::CoreId { id: cpu })
    {
        return Err(DaemonError::Cpu {
            cpu,
            cores: cores.len(),
        });
    }
    Ok(())
}

/// The shipped taxonomy and objects as the configured hand holds them, and the
/// configured prior; and the hand (the Shadow hand's rule when none is configured).
fn build_planner(config: &DaemonConfig) -> Result<(Planner, HandProfile), DaemonError> {
    let taxonomy = Taxonomy::shipped();
    let mut objects = ObjectCatalog::shipped(&taxonomy);
    let mut profile = None;
    if let Some(name) = &config.hand {
        let failed = |message: String| DaemonError::Hand {
            hand: name.clone(),
            message,
        };
        let hand = if HandProfile::names_a_file(name) {
            let text = std::fs::read_to_string(name).map_err(|e| failed(e.to_string()))?;
            HandProfile::parse(&text, &taxonomy)
        } else {
            HandProfile::shipped(name, &taxonomy)
        }
        .map_err(|e| failed(e.to_string()))?;
        tracing::info!(
            hand = hand.name(),
            grasps = hand.grasps().count(),
            "planning for a hand"
        );
        objects = objects.for_hand(&hand);
        profile = Some(hand);
    }
    let table = match &config.prior_file {
        None => profile
            .as_ref()
            .map_or_else(ExpertTable::shipped, |hand| hand.default_table(&taxonomy)),
        Some(path) => {
            let prior = |message: String| DaemonError::Prior {
                path: path.clone(),
                message,
            };
            let text = std::fs::read_to_string(path).map_err(|e| prior(e.to_string()))?;
            ExpertTable::parse(&text).map_err(|e| prior(e.to_string()))?
        }
    };
    let planner = Planner::new(taxonomy, objects, table, config.planner)?;
    Ok(match profile {
        Some(hand) => (planner.with_hand(&hand), hand),
        None => {
            let hand = HandProfile::default_hand(planner.taxonomy());
            (planner, hand)
        }
    })
}

/// Adds what the state directory holds to a fresh planner: the registered objects
/// first (so every count finds its object), then the counts.
fn restore(planner: &mut Planner, ledger: &Ledger) -> Result<(), DaemonError> {
    inhand_state::replay_objects(&ledger.objects, planner, inhand_schemas::MAX_OBJECTS).map_err(|e| {
        DaemonError::Restore {
            what: "objects",
            index: match &e {
                inhand_state::ReplayObjectError::Refused { index, .. }
                | inhand_state::ReplayObjectError::Id { index, .. } => *index,
            },
            message: e.to_string(),
        }
    })?;
    planner
        .add_observed_sequences(&ledger.observed_by_sequence())
        .map_err(|(index, e)| DaemonError::Restore {
            what: "trial counts",
            index,
            message: e.to_string(),
        })?;
    planner
        .add_demonstrated(&ledger.demonstrations.demonstrated())
        .map_err(|(index, e)| DaemonError::Restore {
            what: "demonstration counts",
            index,
            message: e.to_string(),
        })
}

/// Imports another robot's export into the state (logged durably like an event) and
/// the planner. Returns 1 if counts were added, 0 if the export was already in.
fn import(
    path: &Path,
    planner: &mut Planner,
    ledger: &mut Ledger,
    log: &mut LogWriter,
    own_origin: Origin,
) -> Result<u64, DaemonError> {
    let refuse = |message: String| DaemonError::Import {
        path: path.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| refuse(e.to_string()))?;
    let document: ModelDocument = serde_json::from_str(&text).map_err(|e| {
        // An export of a build whose unit was the class lists classes as "objects".
        let value: Option<serde_json::Value> = serde_json::from_str(&text).ok();
        match value {
            Some(v) if v.get("objects").is_some() && v.get("classes").is_none() => refuse(
                "an export from before objects were the model's unit (its \"objects\" are classes): \
                 export it again with this build (that robot's state directory opens unchanged)"
                    .into(),
            ),
            _ => refuse(format!("not a JSON export: {e}")),
        }
    })?;
    let export = document
        .export(planner.taxonomy(), planner.objects())
        .map_err(|e| refuse(e.to_string()))?;
    match inhand_state::plan_import(ledger, own_origin, &export).map_err(|e| refuse(e.to_string()))? {
        ImportPlan::NothingNew { last } => {
            tracing::warn!(file = %path.display(), origin = %export.origin, last, "no counts beyond those imported: nothing added");
            Ok(0)
        }
        ImportPlan::AlreadyImported { last } => {
            tracing::warn!(file = %path.display(), origin = %export.origin, last, "already imported: nothing added");
            Ok(0)
        }
        ImportPlan::Apply(record) => {
            let inhand_state::Record::Import { counts, detail, .. } = &record else {
                return Ok(0);
            };
            // Checked on a copy before it is logged: a logged import every restart
            // replays must fold (its sequences are ones this hand offers).
            let split = inhand_state::split_by_sequence(counts, &detail.sequences);
            let mut trial = planner.clone();
            trial
                .add_observed_sequences(&split)
                .map_err(|(i, e)| refuse(format!("entry {i}: {e}")))?;
            log.append(std::slice::from_ref(&record))?;
            ledger.apply(&record);
            *planner = trial;
            tracing::info!(
                file = %path.display(),
                origin = %export.origin,
                first = export.first,
                last = export.last,
                transitions = counts.len(),
                sequences = detail.sequences.iter().count(),
                rotations = detail.rotations.len(),
                "imported learned counts"
            );
            Ok(1)
        }
    }
}

fn report_recovery(recovery: &Recovery, ledger: &Ledger) {
    for skipped in &recovery.skipped_snapshots {
        tracing::warn!(snapshot = %skipped, "skipped a damaged snapshot; falling back to the previous one");
    }
    if let Some((path, bytes)) = &recovery.torn {
        tracing::warn!(file = %path.display(), bytes, "truncated a torn last record (a write cut short, so never acknowledged)");
    }
    for path in &recovery.covered_damage {
        tracing::warn!(file = %path.display(), "moved aside a damaged older log segment; the snapshot covers all its events, so none is lost");
    }
    if let Some((lost, aside)) = &recovery.restarted_from_prior {
        let files: Vec<String> = aside.iter().map(|p| p.display().to_string()).collect();
        tracing::error!(
            lost_events = lost,
            moved_aside = %files.join(", "),
            "--salvage: NO USABLE SNAPSHOT AND NO FULL LOG. {lost} learned events are LOST; learning restarts from the expert prior. The damaged files were kept aside as *.damaged"
        );
    }
    for path in &recovery.salvaged {
        tracing::warn!(file = %path.display(), "--salvage: moved a damaged log segment aside");
    }
    if !recovery.salvaged.is_empty() {
        tracing::warn!(
            dropped_records = recovery.dropped,
            "--salvage: kept the records before the damage; dropped the damaged record and every record after it"
        );
    }
    for path in &recovery.upgraded {
        tracing::info!(file = %path.display(), "upgraded a log segment to format 2 (every record's header checksummed); no record changed");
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
