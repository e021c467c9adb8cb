//! Where counts come from: a robot's origin id, and what an import of another robot's
//! counts carries besides the totals. Below the ledger, the records and the
//! snapshots, which all name them.

use crate::counts::SequenceCounts;
use crate::rotations::RotationCounts;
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

/// What an import carries besides the transitions' totals: the trials of action
/// sequences other than a transition's first candidate (part of the totals) and of
/// rotations. Empty when the exporter sent totals only (the runtime import service,
/// a fleet bridge, an export of a daemon's model endpoint).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ImportDetail {
    /// Per (transition, action sequence), of the transitions' counts.
    pub sequences: SequenceCounts,
    /// Per rotation, pose classes by name.
    pub rotations: RotationCounts,
}

impl ImportDetail {
    /// True when it carries nothing.
    pub fn is_empty(&self) -> bool {
        self.sequences.is_empty() && self.rotations.is_empty()
    }

    /// Adds every count of `other`.
    pub fn add_all(&mut self, other: &ImportDetail) {
        for (t, actions, tally) in other.sequences.iter() {
            self.sequences.add(t, actions, tally);
        }
        for (r, tally) in other.rotations.iter() {
            self.rotations.add(r.clone(), tally);
        }
    }
}
