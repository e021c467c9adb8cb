//! A plan query over the augmented model and the one place that judges it, offline and
//! in the daemon alike.

use super::model::{Avoid, PosedError, PosedState};
use crate::model::CatalogSize;
use crate::request::{MAX_AVOIDED, PlanRequest};
use crate::solver::MAX_HORIZON;

/// A posed plan query: the grasp request (object, grasps, transitions excluded and
/// grasps avoided in every pose, horizon), the poses of start and task, and posed
/// states to avoid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PosedRequest<'a> {
    /// Object, start and task grasps, exclusions, avoided grasps, horizon.
    pub grasps: PlanRequest<'a>,
    /// The start's pose class; `None` for the object class's default pose.
    pub from_pose: Option<usize>,
    /// The task's pose class; `None` for any pose.
    pub to_pose: Option<usize>,
    /// Posed states not to pass through.
    pub avoided_states: &'a [PosedState],
}

impl<'a> PosedRequest<'a> {
    /// A request from `from` in its pose to grasp `to` in `to_pose` (`None`: any).
    pub fn new(
        grasps: PlanRequest<'a>,
        from_pose: Option<usize>,
        to_pose: Option<usize>,
    ) -> PosedRequest<'a> {
        PosedRequest {
            grasps,
            from_pose,
            to_pose,
            avoided_states: &[],
        }
    }

    /// Checks the request against a catalog's size and the object's number of pose
    /// classes: the grasp request first ([`PlanRequest::check`]), then the horizon a
    /// task in any pose leaves (one step goes to its goal state), the poses, and each
    /// avoided state.
    ///
    /// # Real-time
    /// No allocation.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let size = CatalogSize { grasps: 33, objects: 9 };
    /// let request = PosedRequest::new(PlanRequest::new(ObjectId(2), grasp_id!(8), grasp_id!(15)), Some(6), None);
    /// let error = request.check(size, 6).unwrap_err();
    /// assert_eq!(error.to_string(), "from pose 7 is not one of this object's pose classes");
    /// ```
    pub fn check(&self, size: CatalogSize, poses: usize) -> Result<(), PosedError> {
        let g = &self.grasps;
        g.check(size, 0)?;
        if let Some(h) = g.horizon
            && self.to_pose.is_none()
            && poses > 1
            && h >= MAX_HORIZON
        {
            return Err(PosedError::Horizon(h));
        }
        if let Some(k) = self.from_pose.filter(|&k| k >= poses) {
            return Err(PosedError::FromPose(k));
        }
        if let Some(k) = self.to_pose.filter(|&k| k >= poses) {
            return Err(PosedError::ToPose(k));
        }
        if self.avoided_states.len() > MAX_AVOIDED {
            return Err(PosedError::TooManyAvoidedStates(self.avoided_states.len()));
        }
        for (index, s) in self.avoided_states.iter().enumerate() {
            if s.grasp.index() >= size.grasps || s.pose >= poses {
                return Err(PosedError::AvoidedState {
                    index,
                    grasp: s.grasp,
                    pose: s.pose,
                });
            }
            if s.grasp == g.to && self.to_pose == Some(s.pose) {
                return Err(PosedError::TaskStateAvoided {
                    index,
                    grasp: s.grasp,
                    pose: s.pose,
                });
            }
        }
        Ok(())
    }

    /// The start state, the default pose filled in.
    pub fn start(&self, default_pose: usize) -> PosedState {
        PosedState {
            grasp: self.grasps.from,
            pose: self.from_pose.unwrap_or(default_pose),
        }
    }

    /// What the replan must not use.
    pub fn avoid(&self) -> Avoid<'a> {
        Avoid {
            transitions: self.grasps.excluded,
            grasps: self.grasps.avoided,
            states: self.avoided_states,
        }
    }

    /// The horizon asked, or `default`.
    pub fn horizon_or(&self, default: usize) -> usize {
        self.grasps.horizon.unwrap_or(default)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objects::ObjectId;

    const SIZE: CatalogSize = CatalogSize {
        grasps: 33,
        objects: 9,
    };

    #[test]
    fn each_part_is_judged_in_order_and_named() {
        let base = PlanRequest::new(ObjectId(2), grasp_id!(8), grasp_id!(15));
        let ok = PosedRequest::new(base, Some(1), Some(2));
        assert_eq!(ok.check(SIZE, 6), Ok(()));
        let bad_object = PosedRequest::new(
            PlanRequest {
                object: ObjectId(9),
                ..base
            },
            Some(9),
            None,
        );
        assert!(matches!(bad_object.check(SIZE, 6), Err(PosedError::Plan(_))));
        assert_eq!(
            PosedRequest::new(base, None, Some(6)).check(SIZE, 6),
            Err(PosedError::ToPose(6))
        );
        let long = PosedRequest::new(
            PlanRequest {
                horizon: Some(32),
                ..base
            },
            None,
            None,
        );
        assert_eq!(long.check(SIZE, 6), Err(PosedError::Horizon(32)));
        assert_eq!(
            long.check(SIZE, 1),
            Ok(()),
            "one pose class: no goal state is added"
        );
        let avoided = [PosedState {
            grasp: grasp_id!(15),
            pose: 2,
        }];
        let task = PosedRequest {
            avoided_states: &avoided,
            ..ok
        };
        assert_eq!(
            task.check(SIZE, 6),
            Err(PosedError::TaskStateAvoided {
                index: 0,
                grasp: grasp_id!(15),
                pose: 2
            })
        );
        assert_eq!(
            task.check(SIZE, 6).unwrap_err().to_string(),
            "avoided state 15@3 is the task state: a plan cannot avoid the state it must reach"
        );
        let any = PosedRequest {
            to_pose: None,
            ..task
        };
        assert_eq!(
            any.check(SIZE, 6),
            Ok(()),
            "one pose of the task grasp may be avoided when any will do"
        );
        let outside = [PosedState {
            grasp: grasp_id!(3),
            pose: 6,
        }];
        let outside = PosedRequest {
            avoided_states: &outside,
            ..ok
        };
        assert_eq!(
            outside.check(SIZE, 6),
            Err(PosedError::AvoidedState {
                index: 0,
                grasp: grasp_id!(3),
                pose: 6
            })
        );
    }
}
