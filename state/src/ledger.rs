//! Everything learned, as counts, in step with the log: this robot's own trials,
//! other robots' imported trials by origin, and human demonstrations.

use crate::counts::{Choices, Counts, SequenceCounts, Tally, Transition};
use crate::objects::ObjectChange;
use crate::origin::{ImportDetail, Origin};
use crate::record::Record;
use crate::rotations::RotationCounts;
use inhand_policies::{ActionSequence, Observed};
use std::collections::BTreeMap;

/// What another robot's imports added.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Imported {
    /// The highest sequence number of that robot's log imported so far.
    pub last: u64,
    /// The counts imported from it, in total.
    pub counts: Counts,
    /// Its per-sequence and rotation counts imported, in total.
    pub detail: ImportDetail,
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
    /// Of `own`, the trials of action sequences other than a transition's first
    /// candidate.
    pub own_sequences: SequenceCounts,
    /// This robot's rotation trials (grasp kept, pose class changed).
    pub own_rotations: RotationCounts,
    /// The objects registered, renamed and retired, in log order (replayed before
    /// any count: [`crate::replay_objects`]).
    pub objects: Vec<ObjectChange>,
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

    /// [`Ledger::observed`] split by action sequence, for a planner to add with
    /// [`inhand_policies::Planner::add_observed_sequences`]: each transition's counts of
    /// sequences other than the first candidate, by their actions, then the rest of
    /// its counts (`None`: the first candidate).
    pub fn observed_by_sequence(&self) -> Vec<(Observed, Option<ActionSequence>)> {
        let mut totals = (*self.own).clone();
        let mut sequences = self.own_sequences.clone();
        for imported in self.imports.values() {
            totals.add_all(&imported.counts);
            for (t, actions, tally) in imported.detail.sequences.iter() {
                sequences.add(t, actions, tally);
            }
        }
        split_by_sequence(&totals, &sequences)
    }

    /// Every rotation trial the model holds: own plus imported.
    pub fn rotations(&self) -> RotationCounts {
        let mut all = self.own_rotations.clone();
        for imported in self.imports.values() {
            for (r, tally) in imported.detail.rotations.iter() {
                all.add(r.clone(), tally);
            }
        }
        all
    }

    /// Applies one record (in sequence order).
    pub fn apply(&mut self, record: &Record) {
        self.last_seq = record.seq();
        match record {
            Record::Outcome { outcome, .. } => std::sync::Arc::make_mut(&mut self.own).add_outcome(outcome),
            Record::SequenceOutcome { outcome, actions, .. } => {
                std::sync::Arc::make_mut(&mut self.own).add_outcome(outcome);
                let t = Transition {
                    object: outcome.object,
                    from: outcome.from,
                    to: outcome.to,
                };
                self.own_sequences.add(t, *actions, Tally::of(outcome.success));
            }
            Record::RotationOutcome {
                rotation, success, ..
            } => self.own_rotations.add(rotation.clone(), Tally::of(*success)),
            Record::Import {
                origin,
                last,
                counts,
                detail,
                ..
            } => {
                let imported = self.imports.entry(*origin).or_default();
                imported.last = imported.last.max(*last);
                imported.counts.add_all(counts);
                imported.detail.add_all(detail);
            }
            Record::Demonstration { demonstration, .. } => {
                self.demonstrations.add_demonstration(demonstration)
            }
            Record::Object { change, .. } => self.objects.push(change.clone()),
        }
    }
}

/// Transition totals split by action sequence, for a planner to add with
/// [`inhand_policies::Planner::add_observed_sequences`]: each transition's counts of
/// sequences other than the first candidate, by their actions, then the rest of its
/// counts (`None`: the first candidate).
pub fn split_by_sequence(
    totals: &Counts,
    sequences: &SequenceCounts,
) -> Vec<(Observed, Option<ActionSequence>)> {
    let mut out = Vec::new();
    let mut taken: BTreeMap<Transition, Tally> = BTreeMap::new();
    for (t, actions, tally) in sequences.iter() {
        let e = taken.entry(t).or_default();
        e.attempts += tally.attempts;
        e.successes += tally.successes;
        out.push((observed(t, tally), Some(actions)));
    }
    for (t, total) in totals.iter() {
        let other = taken.get(&t).copied().unwrap_or_default();
        let first = Tally {
            attempts: total.attempts.saturating_sub(other.attempts),
            successes: total.successes.saturating_sub(other.successes),
        };
        if first.attempts > 0 || other.attempts == 0 {
            out.push((observed(t, first), None));
        }
    }
    out
}

fn observed(t: Transition, tally: Tally) -> Observed {
    Observed {
        object: t.object,
        from: t.from,
        to: t.to,
        attempts: tally.attempts,
        successes: tally.successes,
    }
}
