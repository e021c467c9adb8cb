//! Publishing: folding what the learner committed into the planner generations are
//! made of, re-solving what that can change, publishing the generation, and answering
//! the requests that wait for it. The planner is under one lock ([`Publishing`]),
//! and either of two threads publishes:
//! - the learner, for a batch that waits for its answer (`report`, demonstrations,
//!   rotations, imports) when the publisher thread is idle: it folds and re-solves the
//!   batch while the disk syncs it ([`Ahead`]) and publishes once it is durable, so a
//!   closed loop's outcome never hops to another thread;
//! - the publisher thread, for what the learner hands on instead (an outcome stream's
//!   batches, which the learner answered once logged and counted, or work queued while
//!   the lock was taken): everything queued goes into one re-solve, once the streams
//!   pause ([`QUIET`]), a batch that waits for its answer comes, or the first batch
//!   waiting has waited `learner.max_unpublished_ms`.
//!
//! So the learner's cycle (gather, log, sync, acknowledge) never waits behind a
//! stream's re-solve, and a re-solve costs one pass for many batches. Work is taken
//! from the queue only under the lock, in the log's order, and only once durable, so
//! every generation is the model a replay of the log up to its sequence number gives,
//! solved exactly.

use crate::events::{Ack, ImportVerdict};
use crate::generation::{Generation, LedgerView};
use arc_swap::ArcSwap;
use crossbeam_channel::{Receiver, Sender};
use inhand_policies::{
    Demonstration, GraspId, ObjectId, Observed, Outcome, Planner, PosedModels, RotationOutcome,
};
use inhand_schemas::status;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// How long a stream may pause before the batches it left waiting are published.
const QUIET: Duration = Duration::from_micros(100);

/// How long no work must come before the publisher computes the published
/// generation's fingerprint (about 50 us: under load the next batch is only
/// microseconds away, and a stats call that needs it sooner computes it then).
const IDLE: Duration = Duration::from_millis(1);

/// The objects of `bits` and every object that pools with one of them: a trial moves
/// its class-mates' probabilities too (objects past 63 are not in a mask; the wire
/// contract has at most 64).
fn with_pool_mates(bits: u64, model: &inhand_policies::TransitionModel) -> u64 {
    (0..64u32)
        .filter(|m| bits >> m & 1 == 1)
        .flat_map(|m| model.pool_members(ObjectId(m)).iter().copied())
        .filter(|&m| m < 64)
        .fold(bits, |out, m| out | 1 << m)
}

/// What a published generation changed, for its announcement.
#[derive(Debug, Clone, Copy, Default)]
pub struct Changed {
    /// Bit i: object class i.
    pub objects: u64,
    /// Events it adds.
    pub events: u64,
    /// Imports it adds.
    pub imports: u64,
}

impl Changed {
    fn add(&mut self, other: Changed) {
        self.objects |= other.objects;
        self.events += other.events;
        self.imports += other.imports;
    }
}

/// A batch the learner logged, made durable and counted, for the publisher.
#[derive(Debug, Default)]
pub struct Committed {
    /// Its trials, in order, each with the candidate sequence it counted for.
    pub outcomes: Vec<(Outcome, usize)>,
    /// Its demonstrations, in order.
    pub demonstrations: Vec<Demonstration>,
    /// Its rotation trials, in order.
    pub rotations: Vec<RotationOutcome>,
    /// Requests answered once a generation includes the batch (empty: the learner
    /// answered them already).
    pub tickets: Vec<u64>,
    /// What its publish announces.
    pub change: Changed,
    /// The ledger after it.
    pub ledger: LedgerView,
    /// When the learner answered it (`None`: it waits for its publish).
    pub answered_at: Option<Instant>,
}

/// An import the learner logged: the counts it adds and where its verdict goes.
#[derive(Debug)]
pub struct Imported {
    /// The counts, added to the model as logged.
    pub observed: Vec<Observed>,
    /// The ledger after it.
    pub ledger: LedgerView,
    /// Where the verdict goes, once published.
    pub reply: Sender<ImportVerdict>,
    /// Transitions whose counts grew.
    pub transitions: u32,
    /// The last sequence of that origin now imported.
    pub last: u64,
}

/// What the learner hands the publisher, in the log's order.
#[derive(Debug)]
pub enum Work {
    /// A batch of events.
    Committed(Committed),
    /// An import.
    Imported(Imported),
}

/// The publishes and how long they took, and how long acknowledged stream batches
/// waited for theirs.
#[derive(Debug, Default)]
pub struct PublisherTime {
    /// Generations published.
    pub publishes: AtomicU64,
    /// Of those, published by the learner (the publisher thread was idle).
    pub inline: AtomicU64,
    /// Their time (fold, re-solve, publish, answer), ns.
    pub busy_ns: AtomicU64,
    /// How long acknowledged batches waited for the publish that included them, us:
    /// the first of each waiting run, recorded at that publish.
    pub unpublished: std::sync::Mutex<Option<hdrhistogram::Histogram<u64>>>,
}

impl PublisherTime {
    /// Records how long the first of the published batches waited since its
    /// acknowledgement.
    fn record_unpublished(&self, waited: Duration) {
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

/// The publisher's state and where its generations go.
pub struct Publisher {
    /// Published generations; the planner and posed models of the current one are
    /// where folding starts.
    pub shared: Arc<ArcSwap<Generation>>,
    /// Events folded into a published generation so far.
    pub folded: Arc<AtomicU64>,
    /// Its publishes.
    pub time: Arc<PublisherTime>,
    /// How long an answered stream batch may wait for its publish while more come.
    pub max_unpublished: Duration,
    /// Wakes the policy-table publisher after each new generation (`None`: tables
    /// not published).
    pub tables: Option<Sender<()>>,
    /// Announces each new generation on `P/model-updates` (`None` in unit tests).
    pub updates: Option<crate::updates::UpdateSender>,
}

/// What was folded since the last publish.
#[derive(Default)]
struct Pending {
    /// Trials folded, whose re-solve is due.
    outcomes: Vec<Outcome>,
    /// Requests answered after the publish.
    tickets: Vec<u64>,
    /// Imports answered after the publish.
    imports: Vec<(Sender<ImportVerdict>, u32, u64)>,
    change: Changed,
    /// The ledger after the newest of them (`None`: nothing is pending).
    ledger: Option<LedgerView>,
    /// When the first of the answered batches waiting was answered.
    since: Option<Instant>,
}

impl Pending {
    /// Whether something waits for its answer: then the publish is now.
    fn urgent(&self) -> bool {
        !self.tickets.is_empty() || !self.imports.is_empty()
    }
}

/// The planner the publisher folds into, and the generation it replaced last (kept
/// one publish longer, so the request thread never drops the last reference to one
/// on its path).
struct Folding {
    planner: Planner,
    posed: PosedModels,
    retired: Option<Arc<Generation>>,
    touched: Vec<u64>,
    fingerprint_due: bool,
}

/// What the learner and the publisher thread share: the queue of committed work and,
/// under one lock, the planner it is folded into. Work is taken from the queue only
/// under the lock, so it is folded in the log's order whichever thread takes it.
/// The learner publishes a batch that waits for its answer itself when the lock is
/// free (no hop to another thread on a `report`'s way); the publisher thread takes
/// what the learner leaves (while it held the lock, or answered already: a stream's).
pub struct Publishing {
    state: std::sync::Mutex<Desk>,
    work: Receiver<Work>,
    acks: Sender<Ack>,
}

/// The state under [`Publishing`]'s lock.
struct Desk {
    publisher: Publisher,
    folding: Folding,
    pending: Pending,
}

/// How [`Desk::take`] left the queue.
#[derive(PartialEq)]
enum Queue {
    /// Empty, for now.
    Open,
    /// Empty, and every sender gone.
    Closed,
}

impl Publishing {
    /// The desk over `publisher`'s current generation, taking work from `work`, sending
    /// answers to `acks`.
    pub fn new(publisher: Publisher, work: Receiver<Work>, acks: Sender<Ack>) -> Publishing {
        let current = publisher.shared.load_full();
        let folding = Folding {
            planner: current.planner.clone(),
            posed: current.posed.clone(),
            retired: None,
            touched: Vec::new(),
            fingerprint_due: false,
        };
        Publishing {
            state: std::sync::Mutex::new(Desk {
                publisher,
                folding,
                pending: Pending::default(),
            }),
            work,
            acks,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Desk> {
        // A panic while publishing leaves a planner that is still a whole state.
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Called by the learner after handing on work that waits for its answer: unless
    /// the publisher thread is at work (then it takes this too, right after), takes
    /// everything queued and publishes it on the calling thread. Returns whether it
    /// published.
    pub fn publish_if_idle(&self, wake: &mut impl FnMut()) -> bool {
        let Ok(mut desk) = self.state.try_lock() else {
            return false;
        };
        desk.take(&self.work);
        if !desk.pending.urgent() {
            return false;
        }
        desk.publish(&self.acks, wake);
        desk.publisher.time.inline.fetch_add(1, Ordering::Relaxed);
        true
    }

    /// The desk, if no other thread has it and nothing is queued or pending: the
    /// learner folds and re-solves a batch that waits for its answer while the disk
    /// syncs it, then publishes it ([`Ahead::publish`]) or, if it is not made durable,
    /// puts the planner back ([`Ahead::undo`]). Nothing is published before either.
    pub fn ahead(&self) -> Option<Ahead<'_>> {
        let desk = self.state.try_lock().ok()?;
        (desk.pending.ledger.is_none() && self.work.is_empty()).then_some(Ahead {
            desk,
            acks: &self.acks,
        })
    }

    /// The model with everything committed so far (taken from the queue first): where
    /// the learner goes back to when a batch cannot be made durable.
    pub fn committed_planner(&self) -> Planner {
        let mut desk = self.lock();
        desk.take(&self.work);
        desk.folding.planner.clone()
    }

    /// The publisher thread: runs until every sender of the work queue is gone and what
    /// they sent is published. `wake` is called after answers are sent, so a sleeping
    /// request thread sends them promptly.
    pub fn run(&self, mut wake: impl FnMut()) {
        loop {
            let (waiting_until, fingerprint_due, pending) = {
                let desk = self.lock();
                let d = &desk.pending;
                let until = d.since.map(|since| since + desk.publisher.max_unpublished);
                (until, desk.folding.fingerprint_due, d.ledger.is_some())
            };
            let mut select = crossbeam_channel::Select::new();
            select.recv(&self.work);
            let ready = match waiting_until {
                // Answered batches wait: until the stream pauses or the first of them
                // has waited `max_unpublished`.
                Some(until) => {
                    let deadline = until.min(Instant::now() + QUIET);
                    select.ready_deadline(deadline).is_ok()
                }
                None if pending => false,
                None if fingerprint_due => select.ready_timeout(IDLE).is_ok(),
                None => {
                    select.ready();
                    true
                }
            };
            let mut desk = self.lock();
            if desk.take(&self.work) == Queue::Closed {
                desk.publish(&self.acks, &mut wake);
                return;
            }
            if desk.pending.urgent() || (!ready && desk.pending.ledger.is_some()) {
                desk.publish(&self.acks, &mut wake);
            } else if !ready && desk.folding.fingerprint_due {
                desk.publisher.shared.load().fingerprint();
                desk.folding.fingerprint_due = false;
            }
        }
    }
}

/// A batch folded and re-solved before its commit, with the desk held: see
/// [`Publishing::ahead`].
pub struct Ahead<'a> {
    desk: std::sync::MutexGuard<'a, Desk>,
    acks: &'a Sender<Ack>,
}

impl Ahead<'_> {
    /// Folds `batch` into the desk's planner and re-solves what it can change.
    pub fn fold(&mut self, batch: &Committed) {
        let began = Instant::now();
        let Desk { folding, .. } = &mut *self.desk;
        fold_events(folding, batch);
        resolve_and_follow(
            &mut folding.planner,
            &mut folding.posed,
            batch.outcomes.iter().map(|&(o, _)| o),
            &mut folding.touched,
        );
        let time = &self.desk.publisher.time;
        time.busy_ns
            .fetch_add(began.elapsed().as_nanos() as u64, Ordering::Relaxed);
    }

    /// Publishes the folded batch, now committed (`batch` with its ledger), and sends
    /// its answers.
    pub fn publish(mut self, batch: Committed, wake: &mut impl FnMut()) {
        let desk = &mut *self.desk;
        desk.pending.tickets.extend_from_slice(&batch.tickets);
        desk.pending.change.add(batch.change);
        desk.pending.ledger = Some(batch.ledger);
        desk.publish(self.acks, wake);
        desk.publisher.time.inline.fetch_add(1, Ordering::Relaxed);
    }

    /// The batch was not made durable: the planner goes back to the published
    /// generation's (nothing was pending when the desk was taken).
    pub fn undo(mut self) {
        let current = self.desk.publisher.shared.load_full();
        self.desk.folding.planner = current.planner.clone();
        self.desk.folding.posed = current.posed.clone();
    }
}

impl Desk {
    /// Folds everything queued into the planner (the re-solve of its trials waits for
    /// the publish) and adds it to what is pending.
    fn take(&mut self, work: &Receiver<Work>) -> Queue {
        loop {
            match work.try_recv() {
                Ok(item) => fold(&mut self.folding, &mut self.pending, item),
                Err(crossbeam_channel::TryRecvError::Empty) => return Queue::Open,
                Err(crossbeam_channel::TryRecvError::Disconnected) => return Queue::Closed,
            }
        }
    }

    /// [`Publisher::publish`] of what is pending.
    fn publish(&mut self, acks: &Sender<Ack>, wake: &mut impl FnMut()) {
        let Desk {
            publisher,
            folding,
            pending,
        } = self;
        publisher.publish(folding, pending, acks, wake);
    }
}

impl Publisher {
    /// Re-solves what the pending trials can change, publishes the generation of the
    /// newest ledger pending, and sends the answers waiting for it.
    fn publish(
        &mut self,
        f: &mut Folding,
        pending: &mut Pending,
        acks: &Sender<Ack>,
        wake: &mut impl FnMut(),
    ) {
        let Some(ledger) = pending.ledger.take() else {
            return;
        };
        let began = Instant::now();
        resolve_and_follow(
            &mut f.planner,
            &mut f.posed,
            pending.outcomes.iter().copied(),
            &mut f.touched,
        );
        let number = Generation::number_for(ledger.last_seq);
        let generation = Arc::new(Generation::of_view(
            number,
            f.planner.clone(),
            f.posed.clone(),
            &ledger,
        ));
        drop(f.retired.replace(self.shared.swap(generation.clone())));
        let change = pending.change;
        let folded = self.folded.fetch_add(change.events, Ordering::Relaxed) + change.events;
        if let Some(updates) = &mut self.updates {
            updates.send(crate::updates::ModelChange {
                changed: with_pool_mates(change.objects, f.planner.model()),
                generation,
                events: change.events,
                imports: change.imports,
                events_folded: folded,
            });
        }
        if let Some(tables) = &self.tables {
            // Full: the publisher has a wake pending and publishes the newest then.
            let _ = tables.try_send(());
        }
        for &ticket in &pending.tickets {
            // The request thread drains acks until the learner ends.
            let _ = acks.send(Ack {
                ticket,
                generation: number,
                status: status::OK,
            });
        }
        for (reply, transitions, last) in pending.imports.drain(..) {
            let _ = reply.send(ImportVerdict::Added {
                generation: number,
                transitions,
                last,
            });
        }
        if !pending.tickets.is_empty() {
            wake();
        }
        if let Some(since) = pending.since {
            self.time.record_unpublished(since.elapsed());
        }
        tracing::debug!(
            generation = number,
            events = change.events,
            "published a new generation"
        );
        pending.outcomes.clear();
        pending.tickets.clear();
        pending.change = Changed::default();
        pending.since = None;
        f.fingerprint_due = true;
        self.time.publishes.fetch_add(1, Ordering::Relaxed);
        self.time
            .busy_ns
            .fetch_add(began.elapsed().as_nanos() as u64, Ordering::Relaxed);
    }
}

/// Folds one item of work into the publisher's planner (the re-solve of its trials
/// waits for the publish) and adds it to what is pending.
fn fold(f: &mut Folding, pending: &mut Pending, work: Work) {
    match work {
        Work::Committed(batch) => {
            fold_events(f, &batch);
            pending.outcomes.extend(batch.outcomes.iter().map(|&(o, _)| o));
            pending.tickets.extend_from_slice(&batch.tickets);
            pending.change.add(batch.change);
            pending.ledger = Some(batch.ledger);
            if let Some(at) = batch.answered_at {
                pending.since.get_or_insert(at);
            }
        }
        Work::Imported(import) => {
            // An import may add counts to any class: its objects are solved again
            // whole here, the pending trials' rows at the publish.
            if let Err((index, error)) = f.planner.add_observed(&import.observed) {
                tracing::error!(%error, index, "a logged import did not fold");
            }
            f.posed.rebuild(&f.planner);
            pending
                .imports
                .push((import.reply, import.transitions, import.last));
            pending.change.add(Changed {
                objects: u64::MAX >> (64 - f.planner.objects().object_count().clamp(1, 64)),
                events: 0,
                imports: 1,
            });
            pending.ledger = Some(import.ledger);
        }
    }
}

/// Folds a batch's trials, demonstrations and rotations (not re-solved).
fn fold_events(f: &mut Folding, batch: &Committed) {
    // Logged, so counted by the learner already with the same model: folding cannot
    // fail here.
    if let Err((index, error)) = f.planner.fold_counted(&batch.outcomes) {
        tracing::error!(%error, index, "a logged outcome did not fold");
    }
    for d in &batch.demonstrations {
        if let Err(error) = f.planner.demonstrate(d.object(), d.sequence()) {
            tracing::error!(%error, "a logged demonstration was not counted");
        }
    }
    for &r in &batch.rotations {
        if let Err(error) = f.posed.fold_rotation(r) {
            tracing::error!(%error, "a logged rotation was not folded");
        }
    }
}

/// Re-solves, once per object, the grasp tasks the trials `outcomes` can change, and
/// follows them in the posed models: each (object, grasp tried from) once, for the
/// transitions tried (`touched` the buffer: object, from and to packed in one integer,
/// so that sorting thousands of a stream's trials is an integer sort).
fn resolve_and_follow(
    planner: &mut Planner,
    posed: &mut PosedModels,
    outcomes: impl Iterator<Item = Outcome> + Clone,
    touched: &mut Vec<u64>,
) {
    planner.resolve_outcomes(outcomes.clone());
    touched.clear();
    // A trial moves its transition for every object of its pool.
    for o in outcomes {
        let cell = u64::from(o.from.get()) << 8 | u64::from(o.to.get());
        match planner.model().pool_members(o.object) {
            [] | [_] => touched.push(u64::from(o.object.0) << 16 | cell),
            members => touched.extend(members.iter().map(|&m| u64::from(m) << 16 | cell)),
        }
    }
    touched.sort_unstable();
    touched.dedup();
    let grasp = |bits: u64| GraspId::new(bits as u8).ok();
    for run in touched.chunk_by(|a, b| a >> 8 == b >> 8) {
        let Some(from) = grasp(run[0] >> 8) else {
            continue;
        };
        let object = ObjectId((run[0] >> 16) as u32);
        posed.follow_outcomes(planner, object, from, run.iter().filter_map(|&t| grasp(t)));
    }
}

#[cfg(test)]
mod tests;
