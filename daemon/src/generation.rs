//! A generation: one immutable state of the planner that queries are answered from.
//! The learner makes a new one per batch of events and publishes it by atomic swap
//! (a "snapshot" is only the file of learned counts, in `inhand-state`).

use inhand_policies::Planner;
use inhand_state::{Counts, Ledger};

/// An immutable planner state queries are answered from.
#[derive(Debug)]
pub struct Generation {
    /// The durable sequence number it includes, plus one ([`Generation::number_for`]):
    /// so it grows with every published batch and across restarts, and an answer's
    /// generation names the same model after any restart.
    pub number: u64,
    /// Taxonomy, objects, model and solved policies of this generation.
    pub planner: Planner,
    /// The model's fingerprint, computed once when the generation is made.
    pub fingerprint: u64,
    /// This robot's own counts (what an export carries).
    pub own: Counts,
    /// The last sequence number logged.
    pub last_seq: u64,
}

impl Generation {
    /// The number of the generation that includes every event up to `last_seq`: 1 for
    /// the prior alone, then one past the last sequence number folded. Sequence
    /// numbers are durable and never reused (not even by `--salvage`), so numbers only
    /// grow, within a run and across restarts.
    pub fn number_for(last_seq: u64) -> u64 {
        last_seq + 1
    }

    /// Wraps a planner as generation `number`, with the ledger it was built from.
    pub fn new(number: u64, planner: Planner, ledger: &Ledger) -> Generation {
        let fingerprint = planner.model().fingerprint();
        Generation {
            number,
            planner,
            fingerprint,
            own: ledger.own.clone(),
            last_seq: ledger.last_seq,
        }
    }
}
