//! The learner thread: writes each batch of events (robot outcomes and human
//! demonstrations) to the log (one write and, in fsync mode, one fdatasync: group
//! commit, gathering a little longer when other clients are reporting too), counts
//! it into its model and hands it to the publisher thread ([`crate::publisher`]),
//! which re-solves and publishes it and answers the requests that wait for that.
//! Snapshots of the learned counts are written every `snapshot_every` events and when
//! it stops.
//!
//! The learner never re-solves: its model only names the candidate sequence a trial
//! without actions counts for (which the log records) and goes back to the last
//! committed state when a batch cannot be made durable. So its cycle is the log's,
//! and an outcome stream's batches are answered as soon as they are logged and
//! counted.

use crate::events::{Ack, Event, EventKind, ImportJob, ImportVerdict};
use crate::generation::{Generation, LedgerView};
use crate::log_limit::RepeatLimiter;
use crate::publisher::{Changed, Committed, Imported, Publishing, Work};
use crate::syncer::{SyncData, Syncer};
use arc_swap::ArcSwap;
use crossbeam_channel::{Receiver, Sender};
use inhand_policies::{ActionSequence, Outcome, Planner, PoseCatalog};
use inhand_schemas::{ImportFault, Rejection, WireImportedOrigin, status};
use inhand_state::{ImportError, ImportPlan, Ledger, LogWriter, NamedRotation, Origin, Record};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// Longest group-commit window (see [`Learner::run`]).
const GATHER: std::time::Duration = std::time::Duration::from_micros(100);

/// State the learner owns or shares with the request thread.
pub struct Learner {
    /// Published generations: the learner starts from the current one's model and
    /// names it in refusals.
    pub shared: Arc<ArcSwap<Generation>>,
    /// The learner's own time over the committed batches.
    pub time: Arc<LearnerTime>,
    /// Most events per batch.
    pub max_batch: usize,
    /// How long a stream's acknowledged batches may wait for their publish while more
    /// events come (zero: a stream's batches are answered after their publish, as
    /// others are; `learner.max_unpublished_ms`).
    pub max_unpublished: std::time::Duration,
    /// The log.
    pub log: LogWriter,
    /// The learned counts, in step with the learner's model (the publisher follows).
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
}

/// The batches the learner committed and the time it spent on them, from the batch
/// gathered to its answers or hand-off (a publish it made itself included): what a publish of the policy tables on
/// another thread must not slow by more than 10% (`cargo bench --bench durability`).
#[derive(Debug, Default)]
pub struct LearnerTime {
    /// Batches committed.
    pub batches: AtomicU64,
    /// Their time, ns.
    pub busy_ns: AtomicU64,
    /// Batches acknowledged before their publish (a stream's).
    pub deferred: AtomicU64,
}

/// The learner's model: counted, never solved (the publisher solves).
struct Counting {
    /// The model with every batch committed so far and the one in hand (a refused
    /// batch goes back to [`Publishing::committed_planner`]).
    planner: Planner,
    /// The pose classes (rotation records name their poses).
    poses: PoseCatalog,
    /// The robots imported from, as generations carry them (made again on import).
    imports: Arc<[WireImportedOrigin]>,
}

/// Bit i: the batch holds an event of object i (the wire contract has at most 64).
fn objects_of(events: &[Event]) -> u64 {
    events.iter().fold(0u64, |bits, e| {
        let object = match e.kind {
            EventKind::Outcome(o) => o.outcome.object.0,
            EventKind::Demonstration(d) => d.object().0,
            EventKind::Rotation(r) => r.object.0,
        };
        bits | 1u64.checked_shl(object).unwrap_or(0)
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
    /// The last batch's write and sync.
    last_commit: std::time::Duration,
}

/// Where the stages send their verdicts.
struct Outlets<'a, W: FnMut()> {
    acks: &'a Sender<Ack>,
    wake: W,
    storage_errors: RepeatLimiter,
}

impl Learner {
    /// Runs until every sender of `events` is dropped and the queue is empty, so what
    /// was accepted is always logged, counted and handed on (`work`, dropped at the
    /// end: the publisher thread then publishes what is left and stops); then writes a
    /// final snapshot. A batch that waits for its answer is re-solved and published on
    /// this thread when the publisher thread is idle ([`Publishing::ahead`],
    /// [`Publishing::publish_if_idle`]). Imports are taken between batches (until their
    /// senders are gone). `wake` is called after acks are sent so a sleeping request
    /// thread answers them promptly.
    ///
    /// The loop only sequences the stages, each a function with one job: receive a
    /// batch, count its trials into the model (first: a trial without actions counts
    /// for the sequence the model names, which its record keeps), log it, sync it,
    /// commit, hand it to the publisher, acknowledge a stream's batch.
    pub fn run(
        mut self,
        events: Receiver<Event>,
        imports: Receiver<ImportJob>,
        acks: Sender<Ack>,
        work: Sender<Work>,
        publishing: &Publishing,
        wake: impl FnMut(),
    ) {
        let current = self.shared.load_full();
        let mut counting = Counting {
            planner: current.planner.clone(),
            poses: current.posed.poses().clone(),
            imports: crate::generation::imported_origins(&self.ledger, &self.imported_at),
        };
        drop(current);
        let mut batch = Batch {
            events: Vec::with_capacity(self.max_batch),
            records: Vec::with_capacity(self.max_batch),
            reported: Vec::with_capacity(self.max_batch),
            candidates: Vec::with_capacity(self.max_batch),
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
            match self.receive(
                &events,
                &mut imports,
                &pace,
                &mut counting,
                (&work, publishing),
                &mut batch,
            ) {
                Received::Stop => break,
                Received::Imported(added) => {
                    since_snapshot += u64::from(added);
                    continue;
                }
                Received::Batch => {}
            }
            let began = std::time::Instant::now();
            self.count(&mut counting, &mut batch);
            self.record(&counting, &mut batch);
            let appending = std::time::Instant::now();
            let Some(written) = self.write_log(&batch, &mut out) else {
                // Refused, so not counted: back to the model before it.
                counting.planner = publishing.committed_planner();
                continue;
            };
            let target = self.log.sync_target();
            if let (Some(syncer), Some(file)) = (&syncer, &target) {
                syncer.start(file.clone());
            }
            let defer = self.defers(&batch);
            // Made while the disk syncs; handed over only once the batch is durable.
            let mut committed = handoff(&batch, defer);
            // A batch that waits for its answer is folded and re-solved meanwhile, if
            // the publisher is idle (published only once committed).
            let mut ahead = if defer { None } else { publishing.ahead() };
            if let Some(ahead) = &mut ahead {
                ahead.fold(&committed);
            }
            let synced = match (&syncer, &target) {
                (_, None) => Ok(()),
                (Some(syncer), Some(_)) => syncer.finish(),
                (None, Some(file)) => (self.sync_data)(file),
            };
            pace.last_commit = appending.elapsed();
            if !self.commit(written, synced, &batch, &mut out) {
                // Not durable, so not taken: the model as it was before this batch.
                if let Some(ahead) = ahead {
                    ahead.undo();
                }
                counting.planner = publishing.committed_planner();
                continue;
            }
            committed.ledger = LedgerView::after_events(&self.ledger, &counting.imports);
            if defer {
                // Logged and counted; the generation it names is published soon after.
                committed.answered_at = Some(std::time::Instant::now());
                self.time.deferred.fetch_add(1, Ordering::Relaxed);
                self.acknowledge(Generation::number_for(self.ledger.last_seq), &batch, &mut out);
            }
            match ahead {
                Some(ahead) => ahead.publish(committed, &mut out.wake),
                None => {
                    // The publisher ends only after the learner, so this cannot fail.
                    let _ = work.send(Work::Committed(committed));
                    if !defer {
                        publishing.publish_if_idle(&mut out.wake);
                    }
                }
            }
            self.time.batches.fetch_add(1, Ordering::Relaxed);
            self.time
                .busy_ns
                .fetch_add(began.elapsed().as_nanos() as u64, Ordering::Relaxed);
            pace.concurrent = !events.is_empty();
            pace.expected = batch.events.len() + events.len();
            since_snapshot += batch.events.len() as u64;
            if since_snapshot >= self.snapshot_every {
                since_snapshot = 0;
                self.snapshot();
            }
        }
        if since_snapshot > 0 {
            self.snapshot();
        }
    }

    /// Whether `batch` is acknowledged before its publish: a stream's only, unless
    /// `max_unpublished` is zero.
    fn defers(&self, batch: &Batch) -> bool {
        !self.max_unpublished.is_zero() && batch.events.iter().all(|e| e.publish_later)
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

    /// Receive: waits for the next event (merging imports between batches), then
    /// gathers the batch.
    fn receive(
        &mut self,
        events: &Receiver<Event>,
        imports: &mut Option<Receiver<ImportJob>>,
        pace: &Pace,
        counting: &mut Counting,
        (work, publishing): (&Sender<Work>, &Publishing),
        batch: &mut Batch,
    ) -> Received {
        let first = match imports {
            Some(jobs) => crossbeam_channel::select! {
                recv(events) -> e => match e {
                    Ok(e) => e,
                    Err(_) => return Received::Stop,
                },
                recv(jobs) -> job => {
                    return match job {
                        Ok(job) => {
                            let added = self.import(job, counting, work);
                            // Its verdict waits for the publish.
                            publishing.publish_if_idle(&mut || {});
                            Received::Imported(added)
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
        };
        batch.generation = self.shared.load().number;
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

    /// Count: the trials into the learner's model, in order, first, because one without
    /// actions counts for the sequence the model names at that moment, and the log
    /// records which one that was; then the demonstrations. A batch that is not
    /// committed puts the model back ([`Counting::committed`]).
    fn count(&self, counting: &mut Counting, batch: &mut Batch) {
        batch.reported.clear();
        batch
            .reported
            .extend(batch.events.iter().filter_map(|e| match e.kind {
                EventKind::Outcome(r) => Some((r.outcome, r.actions)),
                EventKind::Demonstration(_) | EventKind::Rotation(_) => None,
            }));
        if let Err((index, error)) = counting
            .planner
            .fold_reported(&batch.reported, &mut batch.candidates)
        {
            // Validated by the request thread, so this cannot happen.
            tracing::error!(%error, index, "a reported outcome did not fold");
        }
        for e in &batch.events {
            if let EventKind::Demonstration(d) = e.kind
                && let Err(error) = counting.planner.demonstrate(d.object(), d.sequence())
            {
                tracing::error!(%error, "a logged demonstration was not counted");
            }
        }
    }

    /// The batch's log records, each with the sequence number it takes and, for a
    /// trial, the action sequence it counted for.
    fn record(&self, counting: &Counting, batch: &mut Batch) {
        batch.records.clear();
        let mut trial = 0;
        for (i, e) in batch.events.iter().enumerate() {
            let seq = self.ledger.last_seq + 1 + i as u64;
            batch.records.push(match e.kind {
                EventKind::Outcome(r) => {
                    let o = r.outcome;
                    let candidate = batch.candidates.get(trial).copied().unwrap_or(0);
                    trial += 1;
                    let actions = counting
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
                    let rotation =
                        NamedRotation::of(&counting.poses, r.object, r.rotation).unwrap_or_else(|| {
                            NamedRotation {
                                object: r.object,
                                grasp: r.rotation.grasp,
                                from: format!("#{}", r.rotation.from + 1),
                                to: format!("#{}", r.rotation.to + 1),
                            }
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
    /// a batch that is not durable is refused (the caller puts the models back).
    /// Returns whether it was taken.
    fn commit<W: FnMut()>(
        &mut self,
        written: inhand_state::Written,
        synced: std::io::Result<()>,
        batch: &Batch,
        out: &mut Outlets<'_, W>,
    ) -> bool {
        if let Err(error) = self.log.commit(written, synced) {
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

    /// Acknowledge a stream's batch: every request of it, with the generation that
    /// will include it (published within `max_unpublished` and one re-solve).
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

    /// Merges another robot's export: what it adds to what was imported from that
    /// robot before is logged (one record, synced as events are), counted and handed
    /// to the publisher, which sends the verdict once it is published; an export
    /// already in adds nothing. Returns whether counts were added.
    fn import(&mut self, job: ImportJob, counting: &mut Counting, work: &Sender<Work>) -> bool {
        let export = &job.export;
        let generation = self.shared.load().number;
        let refused = |rejection: Rejection| ImportVerdict::Refused {
            generation,
            rejection,
        };
        let verdict = match inhand_state::plan_import(&self.ledger, self.origin, export) {
            Ok(ImportPlan::AlreadyImported { last } | ImportPlan::NothingNew { last }) => {
                ImportVerdict::Already { generation, last }
            }
            Ok(ImportPlan::Apply(record)) => match self.apply_import(record, counting) {
                Ok(imported) => {
                    tracing::info!(
                        origin = %export.origin,
                        first = export.first,
                        last = export.last,
                        transitions = imported.0.len(),
                        generation = Generation::number_for(self.ledger.last_seq),
                        "imported learned counts"
                    );
                    let _ = work.send(Work::Imported(Imported {
                        transitions: imported.0.len() as u32,
                        observed: imported.0,
                        ledger: imported.1,
                        reply: job.reply,
                        last: export.last,
                    }));
                    return true;
                }
                Err(rejection) => refused(rejection),
            },
            Err(ImportError::Fewer { object, from, to, .. } | ImportError::Missing { object, from, to }) => {
                tracing::warn!(origin = %export.origin, last = export.last, "refused an import with fewer counts than imported before");
                refused(ImportFault::Fewer { object, from, to }.into())
            }
            Err(error) => {
                tracing::warn!(%error, origin = %export.origin, "refused an import");
                refused(ImportFault::Own(export.origin.0).into())
            }
        };
        let _ = job.reply.send(verdict);
        false
    }

    /// Logs an import's record and counts it: the counts it adds and the ledger after.
    fn apply_import(
        &mut self,
        record: Record,
        counting: &mut Counting,
    ) -> Result<(Vec<inhand_policies::Observed>, LedgerView), Rejection> {
        let Record::Import { counts, origin, .. } = &record else {
            return Err(Rejection::status(status::STORAGE_FAILED));
        };
        if let Err(error) = self.log.append(std::slice::from_ref(&record)) {
            tracing::error!(%error, %origin, "could not log an import; refused it");
            return Err(Rejection::status(status::STORAGE_FAILED));
        }
        let observed = counts.observed();
        let origin = *origin;
        self.ledger.apply(&record);
        self.last_seq.store(self.ledger.last_seq, Ordering::Relaxed);
        if let Err((index, error)) = counting.planner.add_observed(&observed) {
            tracing::error!(%error, index, "a logged import did not fold");
        }
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64);
        self.imported_at.insert(origin, now);
        counting.imports = crate::generation::imported_origins(&self.ledger, &self.imported_at);
        Ok((
            observed,
            LedgerView::after_events(&self.ledger, &counting.imports),
        ))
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

/// What the publisher gets of a batch (its ledger view is set once committed):
/// trials with their candidates, demonstrations, rotations, and the requests it
/// answers after the publish (none for a batch answered before it, `defer`).
fn handoff(batch: &Batch, defer: bool) -> Committed {
    let mut committed = Committed {
        outcomes: batch
            .reported
            .iter()
            .zip(&batch.candidates)
            .map(|(r, &candidate)| (r.0, candidate))
            .collect(),
        change: Changed {
            objects: objects_of(&batch.events),
            events: batch.events.len() as u64,
            imports: 0,
        },
        ..Committed::default()
    };
    for e in &batch.events {
        match e.kind {
            EventKind::Outcome(_) => {}
            EventKind::Demonstration(d) => committed.demonstrations.push(d),
            EventKind::Rotation(r) => committed.rotations.push(r),
        }
        if e.last && !defer {
            committed.tickets.push(e.ticket);
        }
    }
    committed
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
