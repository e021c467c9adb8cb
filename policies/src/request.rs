//! A plan query and the one place that judges it: [`PlanRequest::check`], used by the
//! planner before it plans and by clients to name what a daemon refused in the same
//! words.

use crate::model::CatalogSize;
use crate::objects::ObjectId;
use crate::solver::{MAX_ALTERNATIVES, MAX_HORIZON};
use crate::taxonomy::GraspId;

/// Most excluded transitions one request may carry.
pub const MAX_EXCLUDED: usize = 16;
/// Most avoided grasps one request may carry.
pub const MAX_AVOIDED: usize = 16;

/// A plan query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanRequest<'a> {
    /// Object class.
    pub object: ObjectId,
    /// Current grasp.
    pub from: GraspId,
    /// Task grasp.
    pub to: GraspId,
    /// Directed transitions not to use (found infeasible by the low level).
    pub excluded: &'a [(GraspId, GraspId)],
    /// Grasps not to pass through (the start may be one: the hand is already there).
    pub avoided: &'a [GraspId],
    /// Most transitions; `None` for the planner's horizon.
    pub horizon: Option<usize>,
}

impl<'a> PlanRequest<'a> {
    /// A request without constraints.
    pub fn new(object: ObjectId, from: GraspId, to: GraspId) -> PlanRequest<'a> {
        PlanRequest {
            object,
            from,
            to,
            excluded: &[],
            avoided: &[],
            horizon: None,
        }
    }

    /// Checks the request against a catalog's size: what a planner refuses, in the
    /// order it looks (object, grasps, horizon, counts, then each exclusion and each
    /// avoided grasp). `alternatives` is the number of sequences asked for (0 for the
    /// plan alone).
    ///
    /// # Real-time
    /// No allocation.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let size = CatalogSize { grasps: 33, objects: 9 };
    /// let avoided = [grasp_id!(15)];
    /// let request = PlanRequest { avoided: &avoided, ..PlanRequest::new(ObjectId(2), grasp_id!(8), grasp_id!(15)) };
    /// let error = request.check(size, 0).unwrap_err();
    /// assert_eq!(error, PlanError::TaskAvoided { index: 0, grasp: grasp_id!(15) });
    /// assert_eq!(error.to_string(), "avoided grasp 15 is the task grasp: a plan cannot avoid the grasp it must reach");
    /// ```
    pub fn check(&self, size: CatalogSize, alternatives: usize) -> Result<(), PlanError> {
        let in_taxonomy = |g: GraspId| g.index() < size.grasps;
        if self.object.index() >= size.objects {
            return Err(PlanError::Object(self.object));
        }
        if !in_taxonomy(self.from) {
            return Err(PlanError::From(self.from));
        }
        if !in_taxonomy(self.to) {
            return Err(PlanError::To(self.to));
        }
        if let Some(h) = self.horizon
            && !(1..=MAX_HORIZON).contains(&h)
        {
            return Err(PlanError::Horizon(h));
        }
        if alternatives > MAX_ALTERNATIVES {
            return Err(PlanError::Alternatives(alternatives));
        }
        if self.excluded.len() > MAX_EXCLUDED {
            return Err(PlanError::TooManyExcluded(self.excluded.len()));
        }
        if self.avoided.len() > MAX_AVOIDED {
            return Err(PlanError::TooManyAvoided(self.avoided.len()));
        }
        for (index, &(from, to)) in self.excluded.iter().enumerate() {
            if !in_taxonomy(from) || !in_taxonomy(to) {
                return Err(PlanError::Excluded { index, from, to });
            }
            if from == to {
                return Err(PlanError::ExcludedStay { index, grasp: from });
            }
        }
        for (index, &grasp) in self.avoided.iter().enumerate() {
            if !in_taxonomy(grasp) {
                return Err(PlanError::Avoided { index, grasp });
            }
            if grasp == self.to && self.from != self.to {
                return Err(PlanError::TaskAvoided { index, grasp });
            }
        }
        Ok(())
    }
}

/// Why a plan query was refused: the field, the value given and the reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PlanError {
    /// The object class index is unknown.
    #[error("object {0} is not a known object")]
    Object(ObjectId),
    /// The start grasp is outside the taxonomy.
    #[error("from grasp {0} is not in the taxonomy")]
    From(GraspId),
    /// The task grasp is outside the taxonomy.
    #[error("to grasp {0} is not in the taxonomy")]
    To(GraspId),
    /// Horizon outside 1..=MAX_HORIZON.
    #[error("horizon {0} is outside 1..={max}", max = MAX_HORIZON)]
    Horizon(usize),
    /// Alternatives outside 1..=MAX_ALTERNATIVES.
    #[error("{0} alternatives asked; between 1 and {max} allowed", max = MAX_ALTERNATIVES)]
    Alternatives(usize),
    /// More excluded transitions than [`MAX_EXCLUDED`].
    #[error("{0} excluded transitions; at most {max} per request", max = MAX_EXCLUDED)]
    TooManyExcluded(usize),
    /// More avoided grasps than [`MAX_AVOIDED`].
    #[error("{0} avoided grasps; at most {max} per request", max = MAX_AVOIDED)]
    TooManyAvoided(usize),
    /// An excluded transition names a grasp outside the taxonomy.
    #[error("excluded transition {from}-{to} (number {} of the excluded) names a grasp outside the taxonomy", .index + 1)]
    Excluded {
        /// Position in the request.
        index: usize,
        /// Its start grasp.
        from: GraspId,
        /// Its end grasp.
        to: GraspId,
    },
    /// An excluded transition goes from a grasp to itself.
    #[error("excluded transition {grasp}-{grasp} (number {} of the excluded) goes from a grasp to itself: staying is not a transition", .index + 1)]
    ExcludedStay {
        /// Position in the request.
        index: usize,
        /// The grasp.
        grasp: GraspId,
    },
    /// An avoided grasp is outside the taxonomy.
    #[error("avoided grasp {grasp} (number {} of the avoided) is not in the taxonomy", .index + 1)]
    Avoided {
        /// Position in the request.
        index: usize,
        /// The grasp given.
        grasp: GraspId,
    },
    /// The task grasp is also in the avoid list.
    #[error("avoided grasp {grasp} is the task grasp: a plan cannot avoid the grasp it must reach")]
    TaskAvoided {
        /// Position in the request.
        index: usize,
        /// The task grasp.
        grasp: GraspId,
    },
    /// The scratch space was made for a model of another size.
    #[error("scratch space was made for another model size")]
    Scratch,
}
