//! A generation: one immutable state of the planner that queries are answered from.
//! The learner makes a new one per batch of events and publishes it by atomic swap
//! (a "snapshot" is only the file of learned counts, in `inhand-state`).

use inhand_policies::Planner;
use inhand_state::{Counts, Ledger};

/// An immutable planner state queries are answered from.
#[derive(Debug)]
pub struct Generation {
    /// Starts at 1; +1 per published fold batch.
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
