//! `P/demonstration`: a human demonstration's grasp sequence, judged by the planner,
//! then counted by the learner into the demonstrated policy.

use crate::answer::Judge;
use crate::events::EventKind;
use crate::generation::Generation;
use inhand_schemas::endpoint::demonstration;
use inhand_schemas::{DemonstrationEndpoint, Rejection};

impl Judge for DemonstrationEndpoint {
    fn judge(r: &Self::Request, g: &Generation) -> Result<EventKind, Rejection> {
        let d = demonstration::decode(r)?;
        let d = g.planner.check_demonstration(d.object, d.sequence())?;
        Ok(EventKind::Demonstration(d))
    }

    fn write_response(queue_depth: u32, taken: Option<&Self::Request>, out: &mut Self::Response) {
        demonstration::write_response(queue_depth, taken, out);
    }
}
