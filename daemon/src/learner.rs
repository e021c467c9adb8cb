//! The learner thread: writes each batch of events (robot outcomes and human
//! demonstrations) to the log (one write and, in fsync mode, one fdatasync: group
//! commit, gathering a little longer when other clients are reporting too), folds
//! them and re-solves the objects they touch while the sync thread makes the batch
//! durable, then publishes a new generation and acknowledges them. Snapshots of the
//! learned counts are written every `snapshot_every` events and when it stops.
//!
//! An outcome stream's batches are the exception: such a batch is acknowledged once
//! logged and counted, and its re-solve and publish wait (a re-solve costs about as
//! much for one batch as for several: a stream touches every object) until the stream
//! pauses, a batch of any other event comes (published before it is acknowledged,
//! with everything waiting), or the first one waiting has waited `max_unpublished`.

use crate::events::{Ack, Event, EventKind, ImportJob, ImportVerdict};
use crate::generation::Generation;
use crate::log_limit::RepeatLimiter;
use crate::syncer::{SyncData, Syncer};
use arc_swap::ArcSwap;
use crossbeam_channel::{Receiver, Sender};
use inhand_policies::{ActionSequence, GraspId, ObjectId, Outcome, Planner, PosedModels};
use inhand_schemas::{ImportFault, Rejection, status};
use inhand_state::{ImportError, ImportPlan, Ledger, LogWriter, NamedRotation, Origin, Record};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// Longest group-commit window (see [`Learner::run`]).
const GATHER: std::time::Duration = std::time::Duration::from_micros(100);

/// How long a stream may pause before the batches it left waiting are published (see
/// [`Learner::defers`]).
const QUIET: std::time::Duration = std::time::Duration::from_micros(100);

/// How long no event must come before the learner computes the published
/// generation's fingerprint (see [`Learner::run`]).
const IDLE: std::time::Duration = std::time::Duration::from_millis(1);

/// State the learner owns or shares with the request thread.
pub struct Learner {
    /// Published generations.
    pub shared: Arc<ArcSwap<Generation>>,
    /// Events folded so far.
    pub folded: Arc<AtomicU64>,
    /// The learner's own time over the committed batches.
    pub time: Arc<LearnerTime>,
    /// Most events per batch.
    pub max_batch: usize,
    /// How long a stream's acknowledged batches may wait for their publish while more
    /// events are queued (zero: never; `learner.max_unpublished_ms`).
    pub max_unpublished: std::time::Duration,
    /// The log.
    pub log: LogWriter,
    /// The learned counts, in step with the published planner.
    pub ledger: Ledger,
    /// Where snapshots go.
    pub state_dir: PathBuf,
    /// Written into snapshots.
    pub catalog_fingerprint: u64,
    /// Events between snapshots.
    pub snapshot_every: u64,
    /// Events in the log that no snapshot covers yet (replayed at start).
    pub unsnapshotted: u64,
    /// The last sequence number logged, for the stats.
    pub last_seq: Arc<AtomicU64>,
    /// This robot's origin id (imports of it are refused before they get here).
    pub origin: Origin,
    /// When each origin was last imported during this run, ns since the epoch.
    pub imported_at: BTreeMap<Origin, u64>,
    /// How a batch is synced in `fsync` mode ([`std::fs::File::sync_data`]; a fault
    /// in tests).
    pub sync_data: SyncData,
    /// Wakes the policy-table publisher after each new generation (`None`: tables
    /// not published).
    pub tables: Option<Sender<()>>,
    /// Announces each new generation on `P/model-updates` (`None` in unit tests).
    pub updates: Option<crate::updates::UpdateSender>,
}

/// The batches the learner committed and the time it spent on them, from the batch
/// gathered to its acknowledgements sent: what a publish of the policy tables on
/// another thread must not slow by more than 10% (`cargo bench --bench durability`).
#[derive(Debug, Default)]
pub struct LearnerTime {
    /// Batches committed.
    pub batches: AtomicU64,
    /// Their time, ns.
    pub busy_ns: AtomicU64,
    /// Batches acknowledged before their publish (a stream's backlog).
    pub deferred: AtomicU64,
    /// How long acknowledged batches waited for the publish that included them, us:
    /// the first of each waiting run, recorded at that publish.
    pub unpublished: std::sync::Mutex<Option<hdrhistogram::Histogram<u64>>>,
}

impl LearnerTime {
    /// Records how long the first of the published batches waited since its
    /// acknowledgement.
    fn record_unpublished(&self, waited: std::time::Duration) {
        if let Ok(mut histogram) = self.unpublished.lock() {
            if histogram.is_none() {
                *histogram = hdrhistogram::Histogram::new_with_bounds(1, 60_000_000, 2).ok();
            }
            if let Some(h) = histogram.as_mut() {
                h.saturating_record(waited.as_micros() as u64);
            }
        }
    }

    /// Of the waits recorded: how many, their p99 and their maximum, us.
    pub fn unpublished_us(&self) -> (u64, u64, u64) {
        match self.unpublished.lock().ok().as_deref() {
            Some(Some(h)) => (h.len(), h.value_at_quantile(0.99), h.max()),
            _ => (0, 0, 0),
        }
    }
}

/// What the learner publishes generations with: the planner it folds into, the
/// current number, and the generation replaced last (kept one publish longer, so the
/// request thread never drops the last reference to one on its path).
/// What a published generation changed, for its announcement.
#[derive(Debug, Clone, Copy, Default)]
struct Changed {
    /// Bit i: object class i.
    objects: u64,
    events: u64,
    imports: u64,
}

struct Publishing {
    planner: Planner,
    posed: PosedModels,
    generation: u64,
    retired: Option<Arc<Generation>>,
    unpublished: Unpublished,
}

/// Batches committed and acknowledged whose re-solve and publish wait behind a
/// stream's backlog (see [`Learner::defers`]).
#[derive(Default)]
struct Unpublished {
    /// Their trials, for the re-solve.
    outcomes: Vec<Outcome>,
    /// What the publish will announce for them.
    change: Changed,
    /// When the first of them was acknowledged (`None`: nothing waits).
    since: Option<std::time::Instant>,
    /// The model as the last of them left it: what a failed batch goes back to.
    committed: Option<(Planner, PosedModels)>,
}

impl Unpublished {
    /// Adds a committed batch, acknowledged before its publish.
    fn add(&mut self, batch: &Batch, planner: &Planner, posed: &PosedModels) {
        self.outcomes.extend(batch.reported.iter().map(|r| r.0));
        self.change.objects |= objects_of(&batch.events);
        self.change.events += batch.events.len() as u64;
        self.since.get_or_insert_with(std::time::Instant::now);
        self.committed = Some((planner.clone(), posed.clone()));
    }
}

/// Bit i: the batch holds an event of object class i.
fn objects_of(events: &[Event]) -> u64 {
    events.iter().fold(0u64, |bits, e| {
        bits | 1
            << match e.kind {
                EventKind::Outcome(o) => o.outcome.object.0,
                EventKind::Demonstration(d) => d.object().0,
                EventKind::Rotation(r) => r.object.0,
            }
    })
}

/// One batch of events on its way through the stages, and its working buffers (made
/// once, at `max_batch`).
struct Batch {
    events: Vec<Event>,
    records: Vec<Record>,
    /// The batch's grasp trials, in order, with the actions they name.
    reported: Vec<(Outcome, Option<ActionSequence>)>,
    /// The candidate sequence each trial counted for.
    candidates: Vec<usize>,
    /// (object, grasp tried from) of the trials: the augmented models' rows to follow.
    touched: Vec<(ObjectId, GraspId)>,
    /// The generation current when it was gathered.
    generation: u64,
}

/// What paces the loop: group commit's expectations and the idle fingerprint.
#[derive(Debug, Default)]
struct Pace {
    /// Events were waiting when the last batch was acknowledged.
    concurrent: bool,
    /// Events expected in the next batch.
    expected: usize,
    /// The last batch's write, sync and fold.
    last_commit: std::time::Duration,
    /// The published generation's fingerprint is still to be computed.
    fingerprint_due: bool,
}

/// Where the stages send their verdicts.
struct Outlets<'a, W: FnMut()> {
    acks: &'a Sender<Ack>,
    wake: W,
    storage_errors: RepeatLimiter,
}

impl Learner {
    /// Runs until every sender of `events` is dropped and the queue is empty, so what
    /// was accepted is always logged, folded and acknowledged; then writes a final
    /// snapshot. Imports are taken between batches (until their senders are gone).
    /// `wake` is called after acks are sent so a sleeping request thread answers them
    /// promptly.
    ///
    /// The loop only sequences the stages, each a function with one job: receive a
    /// batch, fold its trials into the model (first: a trial without actions counts
    /// for the sequence the model names, which its record keeps), log it, start its
    /// sync, fold and re-solve the rest while the disk syncs, commit, publish,
    /// acknowledge.
    pub fn run(
        mut self,
        events: Receiver<Event>,
        imports: Receiver<ImportJob>,
        acks: Sender<Ack>,
        wake: impl FnMut(),
    ) {
        let mut publishing = Publishing {
            planner: self.shared.load().planner.clone(),
            posed: self.shared.load().posed.clone(),
            generation: self.shared.load().number,
            retired: None,
            unpublished: Unpublished::default(),
        };
        let mut batch = Batch {
            events: Vec::with_capacity(self.max_batch),
            records: Vec::with_capacity(self.max_batch),
            reported: Vec::with_capacity(self.max_batch),
            candidates: Vec::with_capacity(self.max_batch),
            touched: Vec::with_capacity(self.max_batch),
            generation: 0,
        };
        let mut out = Outlets {
            acks: &acks,
            wake,
            storage_errors: RepeatLimiter::new(std::time::Duration::from_secs(10)),
        };
        let mut since_snapshot = self.unsnapshotted;
        let mut imports = Some(imports);
        let mut pace = Pace::default();
        let syncer = self.start_syncer();
        loop {
            match self.receive(&events, &mut imports, &mut pace, &mut publishing, &mut batch) {
                Received::Stop => break,
                Received::Imported(added) => {
                    since_snapshot += u64::from(added);
                    continue;
                }
                Received::Batch => {}
            }
            let began = std::time::Instant::now();
            self.fold_trials(&mut publishing, &mut batch);
            self.record(&publishing, &mut batch);
            let appending = std::time::Instant::now();
            let Some(written) = self.write_log(&batch, &mut out) else {
                // Refused, so not counted: back to the model before it.
                self.reset_model(&mut publishing);
                self.publish_unpublished(&mut publishing);
                continue;
            };
            let target = self.log.sync_target();
            if let (Some(syncer), Some(file)) = (&syncer, &target) {
                syncer.start(file.clone());
            }
            let defer = self.defers(&batch);
            fold_and_resolve(&mut publishing, &mut batch, defer);
            let synced = match (&syncer, &target) {
                (_, None) => Ok(()),
                (Some(syncer), Some(_)) => syncer.finish(),
                (None, Some(file)) => (self.sync_data)(file),
            };
            pace.last_commit = appending.elapsed();
            if !self.commit(written, synced, &mut publishing, &batch, &mut out) {
                self.publish_unpublished(&mut publishing);
                continue;
            }
            if defer {
                // Logged and counted; the generation it names comes with a later batch.
                let (planner, posed) = (&publishing.planner, &publishing.posed);
                publishing.unpublished.add(&batch, planner, posed);
                let generation = Generation::number_for(self.ledger.last_seq);
                self.acknowledge(generation, &batch, &mut out);
                self.time.deferred.fetch_add(1, Ordering::Relaxed);
                // Answered first: the re-solve delays the next batches, not this one.
                if publishing
                    .unpublished
                    .since
                    .is_some_and(|since| since.elapsed() >= self.max_unpublished)
                {
                    self.publish_unpublished(&mut publishing);
                }
            } else {
                self.publish_batch(&mut publishing, &batch);
                self.acknowledge(publishing.generation, &batch, &mut out);
            }
            self.time.batches.fetch_add(1, Ordering::Relaxed);
            self.time
                .busy_ns
                .fetch_add(began.elapsed().as_nanos() as u64, Ordering::Relaxed);
            pace.concurrent = !events.is_empty();
            pace.expected = batch.events.len() + events.len();
            // Off the way to the acknowledgements, and only once the learner is idle
            // (see `receive`): under load a generation is soon replaced, and a stats
            // or model call that asks for one the learner skipped has it computed
            // then (once, off the request thread).
            pace.fingerprint_due = true;
            since_snapshot += batch.events.len() as u64;
            if since_snapshot >= self.snapshot_every {
                since_snapshot = 0;
                self.snapshot();
            }
        }
        self.publish_unpublished(&mut publishing);
        if since_snapshot > 0 {
            self.snapshot();
        }
    }

    /// Whether `batch` is acknowledged before its publish: a stream's only. What waits
    /// is published right after the acknowledgement of the batch that finds the first
    /// one waiting `max_unpublished` or longer, with the next batch of any other
    /// event, or once the stream pauses ([`QUIET`]), whichever comes first.
    fn defers(&self, batch: &Batch) -> bool {
        !self.max_unpublished.is_zero() && batch.events.iter().all(|e| e.publish_later)
    }

    /// Back to the model as the last committed batch left it (a batch that could not
    /// be logged or made durable is not counted).
    fn reset_model(&self, p: &mut Publishing) {
        match &p.unpublished.committed {
            Some((planner, posed)) => {
                p.planner = planner.clone();
                p.posed = posed.clone();
            }
            None => {
                p.planner = self.shared.load().planner.clone();
                p.posed = self.shared.load().posed.clone();
            }
        }
    }

    /// Re-solves and publishes what acknowledged batches left waiting, if any.
    fn publish_unpublished(&mut self, p: &mut Publishing) {
        let Some(since) = p.unpublished.since else {
            return;
        };
        let mut touched = Vec::new();
        resolve_and_follow(
            &mut p.planner,
            &mut p.posed,
            p.unpublished.outcomes.iter().copied(),
            &mut touched,
        );
        let change = p.unpublished.change;
        p.unpublished = Unpublished::default();
        self.time.record_unpublished(since.elapsed());
        self.publish(p, change);
        self.folded.fetch_add(change.events, Ordering::Relaxed);
    }

    /// In fsync mode the sync runs beside the fold (inline if no thread can start).
    fn start_syncer(&self) -> Option<Syncer> {
        if !self.log.syncs() {
            return None;
        }
        Syncer::spawn(self.sync_data)
            .inspect_err(
                |error| tracing::warn!(%error, "could not start the sync thread; syncing on the learner"),
            )
            .ok()
    }

    /// Receive: waits for the next event (computing the published generation's
    /// fingerprint once no event has come for [`IDLE`], merging imports between
    /// batches), then gathers the batch.
    fn receive(
        &mut self,
        events: &Receiver<Event>,
        imports: &mut Option<Receiver<ImportJob>>,
        pace: &mut Pace,
        publishing: &mut Publishing,
        batch: &mut Batch,
    ) -> Received {
        // Acknowledged batches wait for their publish until the stream pauses for
        // QUIET or the first of them has waited `max_unpublished`.
        let mut waiting = None;
        if let Some(since) = publishing.unpublished.since {
            let deadline = (since + self.max_unpublished).min(std::time::Instant::now() + QUIET);
            match events.recv_deadline(deadline) {
                Ok(e) => waiting = Some(e),
                Err(crossbeam_channel::RecvTimeoutError::Timeout) => {
                    self.publish_unpublished(publishing);
                    pace.fingerprint_due = true;
                }
                Err(crossbeam_channel::RecvTimeoutError::Disconnected) => return Received::Stop,
            }
        }
        // The fingerprint (about 50 us) is computed once no event has come for IDLE:
        // under load the next batch's clients are only microseconds away.
        let waiting = if waiting.is_some() {
            waiting
        } else if pace.fingerprint_due {
            match events.recv_timeout(IDLE) {
                Ok(e) => Some(e),
                Err(crossbeam_channel::RecvTimeoutError::Timeout) => {
                    self.shared.load().fingerprint();
                    pace.fingerprint_due = false;
                    None
                }
                Err(crossbeam_channel::RecvTimeoutError::Disconnected) => return Received::Stop,
            }
        } else {
            None
        };
        let first = match waiting {
            Some(e) => e,
            None => match imports {
                Some(jobs) => crossbeam_channel::select! {
                    recv(events) -> e => match e {
                        Ok(e) => e,
                        Err(_) => return Received::Stop,
                    },
                    recv(jobs) -> job => {
                        return match job {
                            Ok(job) => {
                                let verdict = self.import(&job, publishing);
                                let _ = job.reply.send(verdict);
                                Received::Imported(matches!(verdict, ImportVerdict::Added { .. }))
                            }
                            Err(_) => {
                                *imports = None;
                                Received::Imported(false)
                            }
                        };
                    }
                },
                None => match events.recv() {
                    Ok(e) => e,
                    Err(_) => return Received::Stop,
                },
            },
        };
        batch.generation = publishing.generation;
        batch.events.clear();
        batch.events.push(first);
        self.gather(events, pace, batch);
        Received::Batch
    }

    /// Gathers what else is queued, and (group commit) the clients just acknowledged.
    ///
    /// When events were already waiting as the last batch was acknowledged, other
    /// clients are reporting too, and the ones just acknowledged are about to send
    /// their next event. With syncing, waiting for them (up to the last batch's write,
    /// sync and fold, at most [`GATHER`]) lets one sync carry both halves instead of
    /// each half waiting for the other's sync. A lone client never waits: nothing is
    /// queued when its event is acked. It stops early once every client it expects is
    /// in: those waiting at the last acknowledgement and those it acknowledged.
    fn gather(&self, events: &Receiver<Event>, pace: &Pace, batch: &mut Batch) {
        while batch.events.len() < self.max_batch {
            match events.try_recv() {
                Ok(e) => batch.events.push(e),
                Err(_) => break,
            }
        }
        if pace.concurrent && self.log.syncs() {
            let deadline = std::time::Instant::now() + pace.last_commit.min(GATHER);
            while batch.events.len() < self.max_batch.min(pace.expected) {
                match events.recv_deadline(deadline) {
                    Ok(e) => batch.events.push(e),
                    Err(_) => break,
                }
            }
        }
        // A request's events stay in one batch (a stream batch may end past
        // `max_batch`), so each request is logged and acknowledged, or refused, whole.
        // The request thread sends them back to back.
        while batch.events.last().is_some_and(|e| !e.last) {
            match events.recv_timeout(std::time::Duration::from_secs(1)) {
                Ok(e) => batch.events.push(e),
                Err(_) => break,
            }
        }
    }

    /// Fold the trials: into the learner's planner, in order, first, because one
    /// without actions counts for the sequence the model names at that moment, and the
    /// log records which one that was. Nothing is published before the commit, and a
    /// failed one resets the learner's planner.
    fn fold_trials(&self, publishing: &mut Publishing, batch: &mut Batch) {
        batch.reported.clear();
        batch
            .reported
            .extend(batch.events.iter().filter_map(|e| match e.kind {
                EventKind::Outcome(r) => Some((r.outcome, r.actions)),
                EventKind::Demonstration(_) | EventKind::Rotation(_) => None,
            }));
        if let Err((index, error)) = publishing
            .planner
            .fold_reported(&batch.reported, &mut batch.candidates)
        {
            // Validated by the request thread, so this cannot happen.
            tracing::error!(%error, index, "a reported outcome did not fold");
        }
    }

    /// The batch's log records, each with the sequence number it takes and, for a
    /// trial, the action sequence it counted for.
    fn record(&self, publishing: &Publishing, batch: &mut Batch) {
        batch.records.clear();
        let mut trial = 0;
        for (i, e) in batch.events.iter().enumerate() {
            let seq = self.ledger.last_seq + 1 + i as u64;
            batch.records.push(match e.kind {
                EventKind::Outcome(r) => {
                    let o = r.outcome;
                    let candidate = batch.candidates.get(trial).copied().unwrap_or(0);
                    trial += 1;
                    let actions = publishing
                        .planner
                        .model()
                        .actions()
                        .candidates(o.from.index(), o.to.index());
                    match actions.get(candidate) {
                        Some(actions) if candidate > 0 => Record::SequenceOutcome {
                            seq,
                            outcome: o,
                            actions: *actions,
                        },
                        _ => Record::Outcome { seq, outcome: o },
                    }
                }
                EventKind::Demonstration(demonstration) => Record::Demonstration { seq, demonstration },
                EventKind::Rotation(r) => {
                    // Checked against these pose classes by the request thread, so
                    // both have names; a number would be set aside on replay.
                    let rotation = NamedRotation::of(publishing.posed.poses(), r.object, r.rotation)
                        .unwrap_or_else(|| NamedRotation {
                            object: r.object,
                            grasp: r.rotation.grasp,
                            from: format!("#{}", r.rotation.from + 1),
                            to: format!("#{}", r.rotation.to + 1),
                        });
                    Record::RotationOutcome {
                        seq,
                        rotation,
                        success: r.success,
                    }
                }
            });
        }
    }

    /// Log: one write of the batch's records; a failed write refuses the batch.
    fn write_log<W: FnMut()>(
        &mut self,
        batch: &Batch,
        out: &mut Outlets<'_, W>,
    ) -> Option<inhand_state::Written> {
        match self.log.write(&batch.records) {
            Ok(written) => Some(written),
            Err(error) => {
                refuse(
                    &batch.events,
                    batch.generation,
                    &error,
                    &mut out.storage_errors,
                    out.acks,
                );
                (out.wake)();
                None
            }
        }
    }

    /// Commit: the log takes the batch once it is durable, and the ledger follows;
    /// a batch that is not durable is refused and the learner's planner reset to the
    /// published one. Returns whether it was taken.
    fn commit<W: FnMut()>(
        &mut self,
        written: inhand_state::Written,
        synced: std::io::Result<()>,
        publishing: &mut Publishing,
        batch: &Batch,
        out: &mut Outlets<'_, W>,
    ) -> bool {
        if let Err(error) = self.log.commit(written, synced) {
            // Not durable, so not taken: the events are refused, the model as it was
            // before this batch.
            self.reset_model(publishing);
            refuse(
                &batch.events,
                batch.generation,
                &error,
                &mut out.storage_errors,
                out.acks,
            );
            (out.wake)();
            return false;
        }
        for r in &batch.records {
            self.ledger.apply(r);
        }
        self.last_seq.store(self.ledger.last_seq, Ordering::Relaxed);
        true
    }

    /// Publish: the batch's generation, announcing the objects it changed.
    /// What acknowledged batches left waiting is published with it.
    fn publish_batch(&mut self, publishing: &mut Publishing, batch: &Batch) {
        let waiting = std::mem::take(&mut publishing.unpublished);
        let change = Changed {
            objects: objects_of(&batch.events) | waiting.change.objects,
            events: batch.events.len() as u64 + waiting.change.events,
            imports: 0,
        };
        if let Some(since) = waiting.since {
            self.time.record_unpublished(since.elapsed());
        }
        self.publish(publishing, change);
        self.folded.fetch_add(change.events, Ordering::Relaxed);
        tracing::debug!(
            generation = publishing.generation,
            events = batch.events.len(),
            "published a new generation"
        );
    }

    /// Acknowledge: every event of the batch, with the generation that includes it
    /// (published, or to be published within `max_unpublished` for a stream's).
    fn acknowledge<W: FnMut()>(&self, generation: u64, batch: &Batch, out: &mut Outlets<'_, W>) {
        // One acknowledgement per request: its last event's.
        for e in batch.events.iter().filter(|e| e.last) {
            // The request thread drains acks until the learner ends.
            let _ = out.acks.send(Ack {
                ticket: e.ticket,
                generation,
                status: status::OK,
            });
        }
        (out.wake)();
    }

    /// Publishes the planner as the generation of the ledger's last sequence number.
    fn publish(&mut self, p: &mut Publishing, change: Changed) {
        p.generation = Generation::number_for(self.ledger.last_seq);
        let previous = self.shared.swap(Arc::new(Generation::new(
            p.generation,
            p.planner.clone(),
            p.posed.clone(),
            &self.ledger,
            &self.imported_at,
        )));
        drop(p.retired.replace(previous));
        if let Some(updates) = &mut self.updates {
            updates.send(crate::updates::ModelChange {
                generation: self.shared.load_full(),
                changed: change.objects,
                events: change.events,
                imports: change.imports,
                events_folded: self.folded.load(Ordering::Relaxed) + change.events,
            });
        }
        if let Some(tables) = &self.tables {
            // Full: the publisher has a wake pending and publishes the newest then.
            let _ = tables.try_send(());
        }
    }

    /// Merges another robot's export: what it adds to what was imported from that
    /// robot before is logged (one record, synced as events are), folded and published
    /// before the verdict; an export already in adds nothing.
    fn import(&mut self, job: &ImportJob, p: &mut Publishing) -> ImportVerdict {
        // Its re-solve covers only what it changes: publish what waits first.
        self.publish_unpublished(p);
        let export = &job.export;
        let refused = |rejection: Rejection| ImportVerdict::Refused {
            generation: p.generation,
            rejection,
        };
        let record = match inhand_state::plan_import(&self.ledger, self.origin, export) {
            Ok(ImportPlan::AlreadyImported { last } | ImportPlan::NothingNew { last }) => {
                return ImportVerdict::Already {
                    generation: p.generation,
                    last,
                };
            }
            Ok(ImportPlan::Apply(record)) => record,
            Err(ImportError::Fewer { object, from, to, .. } | ImportError::Missing { object, from, to }) => {
                tracing::warn!(origin = %export.origin, last = export.last, "refused an import with fewer counts than imported before");
                return refused(ImportFault::Fewer { object, from, to }.into());
            }
            Err(error) => {
                tracing::warn!(%error, origin = %export.origin, "refused an import");
                return refused(ImportFault::Own(export.origin.0).into());
            }
        };
        if let Err(error) = self.log.append(std::slice::from_ref(&record)) {
            tracing::error!(%error, origin = %export.origin, "could not log an import; refused it");
            return refused(Rejection::status(status::STORAGE_FAILED));
        }
        self.ledger.apply(&record);
        self.last_seq.store(self.ledger.last_seq, Ordering::Relaxed);
        let Record::Import { counts, .. } = &record else {
            return refused(Rejection::status(status::STORAGE_FAILED));
        };
        if let Err((index, error)) = p.planner.add_observed(&counts.observed()) {
            tracing::error!(%error, index, "a logged import did not fold");
        }
        p.posed.rebuild(&p.planner);
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64);
        self.imported_at.insert(export.origin, now);
        // An import may add counts to any class.
        let change = Changed {
            objects: (1u64 << p.planner.objects().len()) - 1,
            events: 0,
            imports: 1,
        };
        self.publish(p, change);
        tracing::info!(
            origin = %export.origin,
            first = export.first,
            last = export.last,
            transitions = counts.len(),
            generation = p.generation,
            "imported learned counts"
        );
        ImportVerdict::Added {
            generation: p.generation,
            transitions: counts.len() as u32,
            last: export.last,
        }
    }

    fn snapshot(&mut self) {
        let snapshot = inhand_state::Snapshot {
            catalog_fingerprint: self.catalog_fingerprint,
            ledger: self.ledger.clone(),
        };
        match snapshot.write(&self.state_dir).and_then(|path| {
            self.log.rotate(self.ledger.last_seq)?;
            Ok(path)
        }) {
            Ok(path) => {
                tracing::info!(path = %path.display(), seq = self.ledger.last_seq, "wrote a snapshot")
            }
            // The log still holds everything: a failed snapshot costs replay time only.
            Err(error) => tracing::warn!(%error, "could not write a snapshot"),
        }
    }
}

/// What [`Learner::receive`] got.
enum Received {
    /// A batch to commit.
    Batch,
    /// An import was merged (true: it added counts), or the import channel closed.
    Imported(bool),
    /// Every event sender is gone and the queue is empty.
    Stop,
}

/// Fold and re-solve: the batch's demonstrations and rotations, then (unless it is
/// `defer`red) the re-solve of its trials and of those still waiting and the augmented
/// models' rows out of each grasp tried, into the learner's planner only, while the
/// disk syncs (nothing is published or acknowledged before the commit, and a failed
/// one resets it).
fn fold_and_resolve(publishing: &mut Publishing, batch: &mut Batch, defer: bool) {
    for e in &batch.events {
        // Validated by the request thread, so counting cannot fail.
        if let EventKind::Demonstration(d) = e.kind
            && let Err(error) = publishing.planner.demonstrate(d.object(), d.sequence())
        {
            tracing::error!(%error, "a logged demonstration was not counted");
        }
    }
    for e in &batch.events {
        if let EventKind::Rotation(r) = e.kind
            && let Err(error) = publishing.posed.fold_rotation(r)
        {
            tracing::error!(%error, "a logged rotation was not folded");
        }
    }
    if !defer {
        let outcomes =
            (publishing.unpublished.outcomes.iter().copied()).chain(batch.reported.iter().map(|r| r.0));
        resolve_and_follow(
            &mut publishing.planner,
            &mut publishing.posed,
            outcomes,
            &mut batch.touched,
        );
    }
}

/// Re-solves, once per object, the grasp tasks the trials `outcomes` can change, and
/// follows them in the posed models (each (object, grasp tried from) once, `touched`
/// the buffer).
fn resolve_and_follow(
    planner: &mut Planner,
    posed: &mut PosedModels,
    outcomes: impl Iterator<Item = Outcome> + Clone,
    touched: &mut Vec<(ObjectId, GraspId)>,
) {
    planner.resolve_outcomes(outcomes.clone());
    touched.clear();
    touched.extend(outcomes.map(|o| (o.object, o.from)));
    touched.sort_unstable_by_key(|&(o, g)| (o.0, g.get()));
    touched.dedup();
    for &(object, from) in touched.iter() {
        posed.follow_outcome(planner, object, from);
    }
}

/// Refuses a batch that could not be logged: "storage failed" for each event. A full
/// disk fails every batch a retrying client sends: one line per interval, with how
/// many failed in between.
fn refuse(
    batch: &[Event],
    generation: u64,
    error: &inhand_state::StoreError,
    storage_errors: &mut RepeatLimiter,
    acks: &Sender<Ack>,
) {
    if let Some(repeats) = storage_errors.allow() {
        tracing::error!(%error, events = batch.len(), repeats, "could not log events; refused them (repeats: failures since the last line)");
    }
    for e in batch.iter().filter(|e| e.last) {
        let _ = acks.send(Ack {
            ticket: e.ticket,
            generation,
            status: status::STORAGE_FAILED,
        });
    }
}

#[cfg(test)]
mod tests;
