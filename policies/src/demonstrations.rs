//! Demonstrated choices N_ij(g_i, g_f, o_m) of section 4.5: how often a human, in
//! grasp i on the way to task grasp f, chose grasp j next. Kept apart from the
//! transition model because they teach the policy, not the success probabilities.

use crate::objects::ObjectId;
use crate::taxonomy::GraspId;

/// Counts of demonstrated choices of one object, per (task, state, action), 0-based.
///
/// The table is allocated on the first observation, so objects nobody demonstrated
/// cost nothing.
///
/// ```
/// use inhand_policies::DemonstrationCounts;
/// let mut counts = DemonstrationCounts::new(33);
/// counts.add(7, 14, 5, 2); // twice 8 -> 6 on the way to 15, 0-based
/// assert_eq!((counts.count(7, 14, 5), counts.total(7, 14), counts.transitions()), (2, 2, 2));
/// assert_eq!(counts.entries().collect::<Vec<_>>(), vec![(7, 14, 5, 2)]);
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DemonstrationCounts {
    n: usize,
    /// Per (task, state, action), `(task * n + state) * n + action`; empty until used.
    counts: Vec<u64>,
    /// Per (task, state); empty until used.
    totals: Vec<u64>,
    transitions: u64,
}

impl DemonstrationCounts {
    /// No observations, for `n` states.
    pub fn new(n: usize) -> DemonstrationCounts {
        DemonstrationCounts {
            n,
            counts: Vec::new(),
            totals: Vec::new(),
            transitions: 0,
        }
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.n
    }

    /// Choices of `action` in `state` on the way to `task` (0-based indices).
    ///
    /// # Real-time
    /// O(1), no allocation.
    pub fn count(&self, state: usize, task: usize, action: usize) -> u64 {
        let n = self.n;
        if state >= n || task >= n || action >= n {
            return 0;
        }
        self.counts
            .get((task * n + state) * n + action)
            .copied()
            .unwrap_or(0)
    }

    /// All choices observed in `state` on the way to `task`.
    ///
    /// # Real-time
    /// O(1), no allocation.
    pub fn total(&self, state: usize, task: usize) -> u64 {
        if state >= self.n || task >= self.n {
            return 0;
        }
        self.totals.get(task * self.n + state).copied().unwrap_or(0)
    }

    /// Adds `count` choices of `action` in `state` toward `task`; out-of-range indices
    /// are ignored (callers validate ids first).
    pub fn add(&mut self, state: usize, task: usize, action: usize, count: u64) {
        let n = self.n;
        if state >= n || task >= n || action >= n || count == 0 {
            return;
        }
        if self.counts.is_empty() {
            self.counts = vec![0; n * n * n];
            self.totals = vec![0; n * n];
        }
        let k = (task * n + state) * n + action;
        self.counts[k] = self.counts[k].saturating_add(count);
        self.totals[task * n + state] = self.totals[task * n + state].saturating_add(count);
        self.transitions = self.transitions.saturating_add(count);
    }

    /// Every demonstrated choice counted.
    pub fn transitions(&self) -> u64 {
        self.transitions
    }

    /// The non-zero counts as `(state, task, action, count)`, 0-based, in table order.
    pub fn entries(&self) -> impl Iterator<Item = (usize, usize, usize, u64)> + '_ {
        let n = self.n;
        self.counts
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .map(move |(k, &c)| ((k / n) % n, k / (n * n), k % n, c))
    }

    /// The non-zero counts as [`DemonstratedCount`]s of `object` (what
    /// [`crate::Planner::add_demonstrated`] takes back).
    pub fn counted(&self, object: ObjectId) -> impl Iterator<Item = DemonstratedCount> + '_ {
        self.entries()
            .map(move |(state, task, action, count)| DemonstratedCount {
                object,
                state: GraspId::from_index(state),
                task: GraspId::from_index(task),
                action: GraspId::from_index(action),
                count,
            })
    }
}

/// A count of demonstrated choices, as the daemon's snapshots keep them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct DemonstratedCount {
    /// The object class.
    pub object: ObjectId,
    /// The grasp the human was in.
    pub state: GraspId,
    /// The grasp the sequence ended in.
    pub task: GraspId,
    /// The grasp chosen next.
    pub action: GraspId,
    /// How often.
    pub count: u64,
}

/// Why a demonstration was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum DemonstrationError {
    /// The object class is not in the catalog.
    #[error("object {0} is not a known object class")]
    Object(ObjectId),
    /// Fewer than two grasps (no transition) or more than a plan can hold.
    #[error("a demonstration has 2 to {max} grasps, this one has {len}")]
    Length {
        /// Grasps given.
        len: usize,
        /// The most allowed.
        max: usize,
    },
    /// A grasp is not in the taxonomy.
    #[error("grasp {grasp}, number {} of the sequence, is not in the taxonomy", .index + 1)]
    Grasp {
        /// Position in the sequence (0-based).
        index: usize,
        /// The grasp given.
        grasp: GraspId,
    },
    /// A grasp repeats the one before it: staying is not a transition.
    #[error("grasp {grasp}, number {} of the sequence, repeats the grasp before it: staying is not a transition", .index + 1)]
    Repeated {
        /// Position in the sequence (0-based).
        index: usize,
        /// The grasp given.
        grasp: GraspId,
    },
    /// The task grasp (the last) appears earlier: the sequence reached its task there.
    #[error("grasp {grasp}, number {} of the sequence, is the task grasp (the last), reached before the end", .index + 1)]
    TaskBeforeEnd {
        /// Position in the sequence (0-based).
        index: usize,
        /// The grasp given.
        grasp: GraspId,
    },
    /// A count names a state, task or action outside the taxonomy, or a state that is
    /// its own task.
    #[error("a demonstrated count names grasps outside the taxonomy or a state equal to its task")]
    Count,
}

/// The shape rules of a demonstrated sequence, for any taxonomy: 2 to
/// [`crate::MAX_PLAN_LEN`] grasps, each accepted by `is_grasp`, none repeating the one
/// before it, the last (the task) not appearing earlier.
///
/// # Real-time
/// No allocation.
///
/// ```
/// use inhand_policies::{DemonstrationError, GraspId, check_sequence};
/// let in_taxonomy = |g: GraspId| (1..=33).contains(&g.0);
/// assert_eq!(check_sequence(&[GraspId(8), GraspId(6), GraspId(15)], in_taxonomy), Ok(()));
/// assert_eq!(
///     check_sequence(&[GraspId(8), GraspId(6), GraspId(6), GraspId(15)], in_taxonomy),
///     Err(DemonstrationError::Repeated { index: 2, grasp: GraspId(6) })
/// );
/// ```
pub fn check_sequence(
    sequence: &[GraspId],
    is_grasp: impl Fn(GraspId) -> bool,
) -> Result<(), DemonstrationError> {
    let max = crate::MAX_PLAN_LEN;
    if !(2..=max).contains(&sequence.len()) {
        return Err(DemonstrationError::Length {
            len: sequence.len(),
            max,
        });
    }
    let task = sequence[sequence.len() - 1];
    for (index, &grasp) in sequence.iter().enumerate() {
        if !is_grasp(grasp) {
            return Err(DemonstrationError::Grasp { index, grasp });
        }
        if index > 0 && sequence[index - 1] == grasp {
            return Err(DemonstrationError::Repeated { index, grasp });
        }
        if grasp == task && index + 1 < sequence.len() {
            return Err(DemonstrationError::TaskBeforeEnd { index, grasp });
        }
    }
    Ok(())
}
