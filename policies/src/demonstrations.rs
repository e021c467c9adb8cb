//! Demonstrated choices N_ij(g_i, g_f, o_m) of section 4.5: how often a human, in
//! grasp i on the way to task grasp f, chose grasp j next. Kept apart from the
//! transition model because they teach the policy, not the success probabilities.

use crate::model::CatalogSize;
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
    /// Per (task, state, action) ([`CatalogSize::choice_cell`]); empty until used.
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

    /// The layout of `counts` ([`CatalogSize::choice_cell`]).
    fn layout(&self) -> CatalogSize {
        CatalogSize {
            grasps: self.n,
            objects: 1,
        }
    }

    /// Where (state, task, action) sits in `counts`.
    fn cell(&self, state: usize, task: usize, action: usize) -> Option<usize> {
        self.layout().choice_cell(state, task, action)
    }

    /// Choices of `action` in `state` on the way to `task` (0-based indices).
    ///
    /// # Real-time
    /// O(1), no allocation.
    pub fn count(&self, state: usize, task: usize, action: usize) -> u64 {
        self.cell(state, task, action)
            .and_then(|k| self.counts.get(k))
            .copied()
            .unwrap_or(0)
    }

    /// All choices observed in `state` on the way to `task`.
    ///
    /// # Real-time
    /// O(1), no allocation.
    pub fn total(&self, state: usize, task: usize) -> u64 {
        self.cell(state, task, 0)
            .and_then(|k| self.totals.get(k / self.n))
            .copied()
            .unwrap_or(0)
    }

    /// Adds `count` choices of `action` in `state` toward `task`; out-of-range indices
    /// are ignored (callers validate ids first).
    pub fn add(&mut self, state: usize, task: usize, action: usize, count: u64) {
        let n = self.n;
        let Some(k) = self.cell(state, task, action).filter(|_| count > 0) else {
            return;
        };
        if self.counts.is_empty() {
            self.counts = vec![0; n * n * n];
            self.totals = vec![0; n * n];
        }
        self.counts[k] = self.counts[k].saturating_add(count);
        // Totals per (task, state): the choice layout without its action.
        let total = k / n;
        self.totals[total] = self.totals[total].saturating_add(count);
        self.transitions = self.transitions.saturating_add(count);
    }

    /// Every demonstrated choice counted.
    pub fn transitions(&self) -> u64 {
        self.transitions
    }

    /// The non-zero counts as `(state, task, action, count)`, 0-based, in table order.
    pub fn entries(&self) -> impl Iterator<Item = (usize, usize, usize, u64)> + '_ {
        self.counts
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .filter_map(move |(k, &c)| {
                let (state, task, action) = self.layout().choice_at(k)?;
                Some((state, task, action, c))
            })
    }

    /// The non-zero counts as [`DemonstratedCount`]s of `object` (what
    /// [`crate::Planner::add_demonstrated`] takes back).
    pub fn counted(&self, object: ObjectId) -> impl Iterator<Item = DemonstratedCount> + '_ {
        self.entries().filter_map(move |(state, task, action, count)| {
            Some(DemonstratedCount {
                object,
                state: GraspId::from_index(state)?,
                task: GraspId::from_index(task)?,
                action: GraspId::from_index(action)?,
                count,
            })
        })
    }
}

/// One human demonstration: an object and the grasps a person went through, first to
/// last (the last is the task grasp). Fixed capacity and `Copy`, so it travels through
/// the daemon's event queue without allocating; made only by [`Demonstration::new`], so
/// its shape is always valid.
///
/// ```
/// use inhand_policies::*;
/// let pen = ObjectId(2);
/// let d = Demonstration::new(pen, &[grasp_id!(8), grasp_id!(6), grasp_id!(15)]).unwrap();
/// assert_eq!((d.object(), d.sequence().len(), d.task()), (pen, 3, grasp_id!(15)));
/// assert!(Demonstration::new(pen, &[grasp_id!(8)]).is_err());
/// ```
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct Demonstration {
    object: ObjectId,
    len: u8,
    grasps: [GraspId; crate::MAX_PLAN_LEN],
}

impl Demonstration {
    /// A demonstration of `object`, if `sequence` has the shape [`check_sequence`]
    /// asks for (whether the object is in a catalog is the planner's to say).
    ///
    /// # Real-time
    /// No allocation.
    pub fn new(object: ObjectId, sequence: &[GraspId]) -> Result<Demonstration, DemonstrationError> {
        check_sequence(sequence, |_| true)?;
        let mut grasps = [sequence[0]; crate::MAX_PLAN_LEN];
        grasps[..sequence.len()].copy_from_slice(sequence);
        Ok(Demonstration {
            object,
            len: sequence.len() as u8,
            grasps,
        })
    }

    /// The object class handled.
    pub fn object(&self) -> ObjectId {
        self.object
    }

    /// The grasps, first to last.
    pub fn sequence(&self) -> &[GraspId] {
        &self.grasps[..usize::from(self.len)]
    }

    /// The task grasp: the last one.
    pub fn task(&self) -> GraspId {
        self.grasps[usize::from(self.len) - 1]
    }

    /// Checks the demonstration against a catalog's size: what counting it would
    /// refuse.
    pub fn check(&self, size: crate::CatalogSize) -> Result<(), DemonstrationError> {
        if self.object.index() >= size.objects {
            return Err(DemonstrationError::Object(self.object));
        }
        check_sequence(self.sequence(), |g| g.index() < size.grasps)
    }
}

impl std::fmt::Debug for Demonstration {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Demonstration")
            .field("object", &self.object)
            .field("grasps", &self.sequence())
            .finish()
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
    #[error("object {0} is not a known object")]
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
    /// The object cannot be held in a grasp of the sequence (Fig. 4.6).
    #[error("grasp {grasp}, number {} of the sequence, is not a grasp this object can be held in (its class's compatible grasps, Fig. 4.6)", .index + 1)]
    NotHeld {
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
/// use inhand_policies::{DemonstrationError, GraspId, check_sequence, grasp_id};
/// let in_taxonomy = |g: GraspId| g.index() < 33;
/// assert_eq!(check_sequence(&[grasp_id!(8), grasp_id!(6), grasp_id!(15)], in_taxonomy), Ok(()));
/// assert_eq!(
///     check_sequence(&[grasp_id!(8), grasp_id!(6), grasp_id!(6), grasp_id!(15)], in_taxonomy),
///     Err(DemonstrationError::Repeated { index: 2, grasp: grasp_id!(6) })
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
