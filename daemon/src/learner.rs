//! The learner thread: folds outcome events in batches, re-solves the objects they
//! touch, publishes a new generation, then acknowledges the events it folded.

use crate::server::Snapshot;
use arc_swap::ArcSwap;
use crossbeam_channel::{Receiver, Sender};
use inhand_policies::{Outcome, Planner};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// One accepted event: the ticket the request thread answers it by.
#[derive(Debug, Clone, Copy)]
pub struct Event {
    /// Matches the request thread's pending entry.
    pub ticket: u64,
    /// The validated outcome.
    pub outcome: Outcome,
}

/// An event folded into `generation`.
#[derive(Debug, Clone, Copy)]
pub struct Ack {
    /// The event's ticket.
    pub ticket: u64,
    /// The first generation that includes it.
    pub generation: u64,
}

/// State the learner shares with the request thread.
pub struct Learner {
    /// Published snapshots.
    pub shared: Arc<ArcSwap<Snapshot>>,
    /// Events folded so far.
    pub folded: Arc<AtomicU64>,
    /// Most events per batch.
    pub max_batch: usize,
}

impl Learner {
    /// Runs until every sender of `events` is dropped and the queue is empty, so what
    /// was accepted is always folded and acknowledged. `wake` is called after acks are
    /// sent so a sleeping request thread answers them promptly.
    pub fn run(self, events: Receiver<Event>, acks: Sender<Ack>, mut wake: impl FnMut()) {
        let mut planner: Planner = self.shared.load().planner.clone();
        let mut generation = self.shared.load().generation;
        // The snapshot before the current one: kept until the next publish, so the
        // request thread never drops the last reference (and frees it) on its path.
        let mut retired: Option<Arc<Snapshot>> = None;
        let mut batch: Vec<Event> = Vec::with_capacity(self.max_batch);
        let mut outcomes: Vec<Outcome> = Vec::with_capacity(self.max_batch);
        while let Ok(first) = events.recv() {
            batch.clear();
            batch.push(first);
            while batch.len() < self.max_batch {
                match events.try_recv() {
                    Ok(e) => batch.push(e),
                    Err(_) => break,
                }
            }
            outcomes.clear();
            outcomes.extend(batch.iter().map(|e| e.outcome));
            // Outcomes were validated by the request thread, so folding cannot fail;
            // if it ever did, the events before the bad one are still folded.
            let folded = match planner.fold_outcomes(&outcomes) {
                Ok(()) => outcomes.len(),
                Err((index, error)) => {
                    tracing::error!(%error, index, "an accepted outcome did not fold");
                    index
                }
            };
            generation += 1;
            let snapshot = Arc::new(Snapshot::new(generation, planner.clone()));
            let previous = self.shared.swap(snapshot);
            drop(retired.replace(previous));
            self.folded.fetch_add(folded as u64, Ordering::Relaxed);
            tracing::debug!(generation, events = batch.len(), "published a new generation");
            for e in &batch {
                // The request thread drains acks until the learner ends; it never
                // stops listening first, so this does not block forever.
                let _ = acks.send(Ack {
                    ticket: e.ticket,
                    generation,
                });
            }
            wake();
        }
    }
}
