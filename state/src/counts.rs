//! What the robot learned, as counts: trials per transition ([`Counts`]) and human
//! choices per (state, task, action) ([`Choices`]), keyed by named ids, so no caller
//! computes an index by hand. Both encode as lists of entries and are checked when
//! decoded: a file cannot put a success without an attempt, or a stay, into them.

use inhand_policies::{
    ActionSequence, DemonstratedCount, Demonstration, GraspId, ObjectId, Observed, Outcome,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// A transition of one object class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Transition {
    /// The object class.
    pub object: ObjectId,
    /// Grasp before.
    pub from: GraspId,
    /// Grasp aimed at.
    pub to: GraspId,
}

/// Attempts of a transition and how many succeeded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tally {
    /// Attempts.
    pub attempts: u64,
    /// Successes (at most `attempts`).
    pub successes: u64,
}

impl Tally {
    /// The tally of one trial.
    pub fn of(success: bool) -> Tally {
        Tally {
            attempts: 1,
            successes: u64::from(success),
        }
    }
}

/// Trial counts per transition.
///
/// ```
/// use inhand_policies::{ObjectId, grasp_id};
/// use inhand_state::{Counts, Tally, Transition};
/// let mut counts = Counts::default();
/// let can = Transition { object: ObjectId(8), from: grasp_id!(9), to: grasp_id!(8) };
/// counts.add(can, Tally::of(true));
/// counts.add(can, Tally::of(false));
/// assert_eq!(counts.get(can), Tally { attempts: 2, successes: 1 });
/// ```
///
/// One map per object class and grasp tried from, each behind its own `Arc`: a clone
/// (what every published generation of the daemon holds) shares them, and adding to
/// one copies only that class's list of rows and that row's map (at most 32
/// transitions) when a clone still holds them, not the class's map (a copy of a whole class per batch cost the daemon's learner
/// about a tenth of its time).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(into = "Vec<CountEntry>", try_from = "Vec<CountEntry>")]
pub struct Counts(Vec<Arc<Vec<Arc<Row>>>>);

/// The tallies of one object class's transitions out of one grasp.
type Row = BTreeMap<(GraspId, GraspId), Tally>;

impl PartialEq for Counts {
    fn eq(&self, other: &Counts) -> bool {
        self.iter().eq(other.iter())
    }
}

impl Eq for Counts {}

/// One entry of [`Counts`] as it is encoded. Its own type, not the core's
/// [`Observed`] of the same fields: postcard encodes fields in order, so the snapshot
/// format must not change when a planner type is reordered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
struct CountEntry {
    object: ObjectId,
    from: GraspId,
    to: GraspId,
    attempts: u64,
    successes: u64,
}

impl Counts {
    /// Adds a tally to a transition (saturating).
    pub fn add(&mut self, transition: Transition, tally: Tally) {
        let (m, f) = (transition.object.index(), transition.from.index());
        if self.0.len() <= m {
            self.0.resize_with(m + 1, Default::default);
        }
        let rows = Arc::make_mut(&mut self.0[m]);
        if rows.len() <= f {
            rows.resize_with(f + 1, Default::default);
        }
        let e = Arc::make_mut(&mut rows[f])
            .entry((transition.from, transition.to))
            .or_default();
        e.attempts = e.attempts.saturating_add(tally.attempts);
        e.successes = e.successes.saturating_add(tally.successes);
    }

    /// Adds one outcome.
    pub fn add_outcome(&mut self, outcome: &Outcome) {
        let transition = Transition {
            object: outcome.object,
            from: outcome.from,
            to: outcome.to,
        };
        self.add(transition, Tally::of(outcome.success));
    }

    /// Adds every count of `other`.
    pub fn add_all(&mut self, other: &Counts) {
        for (t, tally) in other.iter() {
            self.add(t, tally);
        }
    }

    /// The tally of a transition (zero if never tried).
    pub fn get(&self, transition: Transition) -> Tally {
        self.row(transition)
            .and_then(|m| m.get(&(transition.from, transition.to)))
            .copied()
            .unwrap_or_default()
    }

    /// True when the transition has a tally (even one of zero attempts).
    pub fn contains(&self, transition: Transition) -> bool {
        self.row(transition)
            .is_some_and(|m| m.contains_key(&(transition.from, transition.to)))
    }

    /// The map of the transition's object class and grasp tried from, if any.
    fn row(&self, transition: Transition) -> Option<&Row> {
        let rows = self.0.get(transition.object.index())?;
        rows.get(transition.from.index()).map(|m| &**m)
    }

    /// Every transition tried, in order (object, then grasp before, then after).
    pub fn iter(&self) -> impl Iterator<Item = (Transition, Tally)> + '_ {
        self.0.iter().enumerate().flat_map(|(m, rows)| {
            rows.iter().flat_map(move |map| {
                map.iter().map(move |(&(from, to), &c)| {
                    let object = ObjectId(m as u32);
                    (Transition { object, from, to }, c)
                })
            })
        })
    }

    /// Transitions with a tally.
    pub fn len(&self) -> usize {
        self.0.iter().flat_map(|rows| rows.iter()).map(|m| m.len()).sum()
    }

    /// True when nothing was counted.
    pub fn is_empty(&self) -> bool {
        self.0.iter().flat_map(|rows| rows.iter()).all(|m| m.is_empty())
    }

    /// The counts as the core's observations (what a planner adds).
    pub fn observed(&self) -> Vec<Observed> {
        self.iter()
            .map(|(t, c)| Observed {
                object: t.object,
                from: t.from,
                to: t.to,
                attempts: c.attempts,
                successes: c.successes,
            })
            .collect()
    }
}

impl From<Counts> for Vec<CountEntry> {
    fn from(counts: Counts) -> Vec<CountEntry> {
        counts
            .iter()
            .map(|(t, c)| CountEntry {
                object: t.object,
                from: t.from,
                to: t.to,
                attempts: c.attempts,
                successes: c.successes,
            })
            .collect()
    }
}

impl TryFrom<Vec<CountEntry>> for Counts {
    type Error = &'static str;
    fn try_from(entries: Vec<CountEntry>) -> Result<Counts, &'static str> {
        let mut counts = Counts::default();
        for e in entries {
            if e.from == e.to || e.successes > e.attempts {
                return Err("counts out of range");
            }
            let t = Transition {
                object: e.object,
                from: e.from,
                to: e.to,
            };
            if counts.contains(t) {
                return Err("a transition counted twice");
            }
            counts.add(
                t,
                Tally {
                    attempts: e.attempts,
                    successes: e.successes,
                },
            );
        }
        Ok(counts)
    }
}

/// A demonstrated choice: in `state`, on the way to `task`, a person went to `action`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Choice {
    /// The object class.
    pub object: ObjectId,
    /// The grasp the person was in.
    pub state: GraspId,
    /// The grasp the sequence ended in.
    pub task: GraspId,
    /// The grasp chosen next.
    pub action: GraspId,
}

/// How often each choice was demonstrated.
///
/// ```
/// use inhand_policies::{Demonstration, ObjectId, grasp_id};
/// use inhand_state::{Choice, Choices};
/// let mut choices = Choices::default();
/// let pen = ObjectId(2);
/// choices.add_demonstration(&Demonstration::new(pen, &[grasp_id!(8), grasp_id!(6), grasp_id!(15)]).unwrap());
/// let first = Choice { object: pen, state: grasp_id!(8), task: grasp_id!(15), action: grasp_id!(6) };
/// assert_eq!((choices.get(first), choices.total()), (1, 2));
/// ```
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "Vec<ChoiceEntry>", try_from = "Vec<ChoiceEntry>")]
pub struct Choices(BTreeMap<Choice, u64>);

/// One entry of [`Choices`] as it is encoded; its own type for the same reason as
/// [`CountEntry`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
struct ChoiceEntry {
    object: ObjectId,
    state: GraspId,
    task: GraspId,
    action: GraspId,
    count: u64,
}

impl Choices {
    /// Adds `count` to a choice (saturating).
    pub fn add(&mut self, choice: Choice, count: u64) {
        let e = self.0.entry(choice).or_insert(0);
        *e = e.saturating_add(count);
    }

    /// Counts every transition of a demonstration as one choice toward its task.
    pub fn add_demonstration(&mut self, demonstration: &Demonstration) {
        let task = demonstration.task();
        for pair in demonstration.sequence().windows(2) {
            let choice = Choice {
                object: demonstration.object(),
                state: pair[0],
                task,
                action: pair[1],
            };
            self.add(choice, 1);
        }
    }

    /// How often a choice was demonstrated.
    pub fn get(&self, choice: Choice) -> u64 {
        self.0.get(&choice).copied().unwrap_or(0)
    }

    /// Every choice demonstrated, in order.
    pub fn iter(&self) -> impl Iterator<Item = (Choice, u64)> + '_ {
        self.0.iter().map(|(c, n)| (*c, *n))
    }

    /// All demonstrated transitions counted.
    pub fn total(&self) -> u64 {
        self.0.values().sum()
    }

    /// The choices as the core's demonstrated counts (what a planner adds).
    pub fn demonstrated(&self) -> Vec<DemonstratedCount> {
        self.iter()
            .map(|(c, count)| DemonstratedCount {
                object: c.object,
                state: c.state,
                task: c.task,
                action: c.action,
                count,
            })
            .collect()
    }
}

impl From<Choices> for Vec<ChoiceEntry> {
    fn from(choices: Choices) -> Vec<ChoiceEntry> {
        choices
            .iter()
            .map(|(c, count)| ChoiceEntry {
                object: c.object,
                state: c.state,
                task: c.task,
                action: c.action,
                count,
            })
            .collect()
    }
}

impl TryFrom<Vec<ChoiceEntry>> for Choices {
    type Error = &'static str;
    fn try_from(entries: Vec<ChoiceEntry>) -> Result<Choices, &'static str> {
        let mut choices = Choices::default();
        for e in entries {
            if e.state == e.task || e.state == e.action {
                return Err("demonstration counts out of range");
            }
            let c = Choice {
                object: e.object,
                state: e.state,
                task: e.task,
                action: e.action,
            };
            if choices.0.insert(c, e.count).is_some() {
                return Err("a choice counted twice");
            }
        }
        Ok(choices)
    }
}

/// Trial counts of the action sequences executed where a transition has several
/// (thesis 4.1.3): only trials of a sequence other than a transition's first
/// candidate are here, by the sequence's action codes, so a hand whose candidates are
/// re-derived still finds them; the transition's totals in [`Counts`] include them.
///
/// ```
/// use inhand_policies::{ActionLibrary, ObjectId, grasp_id};
/// use inhand_state::{SequenceCounts, Tally, Transition};
/// let fingers = ActionLibrary::shipped().parse_sequence("finger-gait-ring,finger-gait-little").unwrap();
/// let t = Transition { object: ObjectId(3), from: grasp_id!(8), to: grasp_id!(6) };
/// let mut counts = SequenceCounts::default();
/// counts.add(t, fingers, Tally::of(true));
/// assert_eq!(counts.iter().next(), Some((t, fingers, Tally { attempts: 1, successes: 1 })));
/// ```
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "Vec<SequenceEntry>", try_from = "Vec<SequenceEntry>")]
pub struct SequenceCounts(Arc<BTreeMap<(Transition, ActionSequence), Tally>>);

/// One entry of [`SequenceCounts`] as it is encoded.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
struct SequenceEntry {
    object: ObjectId,
    from: GraspId,
    to: GraspId,
    actions: Vec<u8>,
    attempts: u64,
    successes: u64,
}

impl SequenceCounts {
    /// Adds a tally of one sequence of a transition (saturating).
    pub fn add(&mut self, transition: Transition, actions: ActionSequence, tally: Tally) {
        let e = Arc::make_mut(&mut self.0)
            .entry((transition, actions))
            .or_default();
        e.attempts = e.attempts.saturating_add(tally.attempts);
        e.successes = e.successes.saturating_add(tally.successes);
    }

    /// The tally of one sequence of a transition (zero if never tried).
    pub fn get(&self, transition: Transition, actions: ActionSequence) -> Tally {
        self.0.get(&(transition, actions)).copied().unwrap_or_default()
    }

    /// Every sequence tried, in order.
    pub fn iter(&self) -> impl Iterator<Item = (Transition, ActionSequence, Tally)> + '_ {
        self.0.iter().map(|(&(t, s), &c)| (t, s, c))
    }

    /// True when nothing was counted.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl From<SequenceCounts> for Vec<SequenceEntry> {
    fn from(counts: SequenceCounts) -> Vec<SequenceEntry> {
        counts
            .iter()
            .map(|(t, s, c)| SequenceEntry {
                object: t.object,
                from: t.from,
                to: t.to,
                actions: s.codes().to_vec(),
                attempts: c.attempts,
                successes: c.successes,
            })
            .collect()
    }
}

impl TryFrom<Vec<SequenceEntry>> for SequenceCounts {
    type Error = &'static str;
    fn try_from(entries: Vec<SequenceEntry>) -> Result<SequenceCounts, &'static str> {
        let mut counts = SequenceCounts::default();
        for e in entries {
            let actions = ActionSequence::new(&e.actions)
                .filter(|s| !s.is_empty())
                .ok_or("an action sequence out of range")?;
            if e.from == e.to || e.successes > e.attempts {
                return Err("counts out of range");
            }
            let t = Transition {
                object: e.object,
                from: e.from,
                to: e.to,
            };
            if counts.0.contains_key(&(t, actions)) {
                return Err("a sequence counted twice");
            }
            counts.add(
                t,
                actions,
                Tally {
                    attempts: e.attempts,
                    successes: e.successes,
                },
            );
        }
        Ok(counts)
    }
}
