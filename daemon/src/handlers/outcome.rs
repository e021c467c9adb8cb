//! `P/outcome`: a trial of the robot, judged by the planner's checks (a grasp
//! transition, or an in-hand rotation between two pose classes of one grasp), then
//! folded by the learner.

use crate::answer::Judge;
use crate::events::EventKind;
use crate::generation::Generation;
use inhand_policies::{FoldError, PosedState};
use inhand_schemas::endpoint::outcome;
use inhand_schemas::{OutcomeEndpoint, Rejection};

impl Judge for OutcomeEndpoint {
    fn judge(r: &Self::Request, g: &Generation) -> Result<EventKind, Rejection> {
        let reported = outcome::decode(r)?;
        let o = reported.outcome;
        if let Some(rotation) = reported.rotation() {
            g.posed.check_rotation(&rotation)?;
            // The actions its plan step names, if the executor says which it ran.
            let named = g.posed.get(o.object).map(|(m, _)| {
                let cell = |pose| m.index(PosedState { grasp: o.from, pose });
                m.actions_of(cell(rotation.rotation.from), cell(rotation.rotation.to))
            });
            if reported.actions.is_some_and(|a| Some(a) != named) {
                return Err(FoldError::Sequence {
                    from: o.from,
                    to: o.to,
                }
                .into());
            }
            return Ok(EventKind::Rotation(rotation));
        }
        reported.check(g.planner.catalog_size())?;
        g.planner.check_outcome(o)?;
        if let Some((pose, _)) = reported.poses
            && pose >= g.posed.poses().of(o.object).len()
        {
            return Err(FoldError::FromPose(pose).into());
        }
        if let Some(actions) = &reported.actions {
            // The candidates are the hand's, the same in every generation.
            if g.planner
                .model()
                .actions()
                .find(o.from.index(), o.to.index(), actions)
                .is_none()
            {
                return Err(FoldError::Sequence {
                    from: o.from,
                    to: o.to,
                }
                .into());
            }
        }
        Ok(EventKind::Outcome(reported))
    }

    fn write_response(queue_depth: u32, _: Option<&Self::Request>, out: &mut Self::Response) {
        outcome::write_response(queue_depth, out);
    }
}
