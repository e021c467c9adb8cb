//! Everything learned, as counts, in step with the log: this robot's own trials,
//! other robots' imported trials by origin, and human demonstrations.

use crate::counts::{Choices, Counts};
use crate::record::Record;
use inhand_policies::Observed;
use std::collections::BTreeMap;
use std::fmt;

/// A robot's 128-bit id: which robot's log a count came from, for exports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct Origin(pub u128);

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:032x}", self.0)
    }
}

impl std::str::FromStr for Origin {
    type Err = std::num::ParseIntError;
    /// 32 hex digits, as [`Origin`]'s `Display` writes them.
    fn from_str(text: &str) -> Result<Origin, Self::Err> {
        u128::from_str_radix(text.trim(), 16).map(Origin)
    }
}

/// What another robot's imports added.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Imported {
    /// The highest sequence number of that robot's log imported so far.
    pub last: u64,
    /// The counts imported from it, in total.
    pub counts: Counts,
}

/// Everything learned, as counts.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Ledger {
    /// The last sequence number applied.
    pub last_seq: u64,
    /// Counts of this robot's own outcome events, shared with every published
    /// generation that holds them (applying an outcome copies them only then).
    pub own: std::sync::Arc<Counts>,
    /// Imports, by origin.
    pub imports: BTreeMap<Origin, Imported>,
    /// Human demonstrations, as choice counts.
    pub demonstrations: Choices,
}

impl Ledger {
    /// Every trial count the model holds: own plus imported, as core values.
    pub fn observed(&self) -> Vec<Observed> {
        let mut all = (*self.own).clone();
        for imported in self.imports.values() {
            all.add_all(&imported.counts);
        }
        all.observed()
    }

    /// Applies one record (in sequence order).
    pub fn apply(&mut self, record: &Record) {
        self.last_seq = record.seq();
        match record {
            Record::Outcome { outcome, .. } => std::sync::Arc::make_mut(&mut self.own).add_outcome(outcome),
            Record::Import {
                origin, last, counts, ..
            } => {
                let imported = self.imports.entry(*origin).or_default();
                imported.last = imported.last.max(*last);
                imported.counts.add_all(counts);
            }
            Record::Demonstration { demonstration, .. } => {
                self.demonstrations.add_demonstration(demonstration)
            }
        }
    }
}
