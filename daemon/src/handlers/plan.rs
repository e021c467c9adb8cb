//! `P/plan`: plans, replans, alternatives and demonstrated walks, from the
//! generation's solved policies.

use crate::answer::{Answer, Asked, Reply, Workspace};
use crate::generation::Generation;
use inhand_schemas::endpoint::plan;
use inhand_schemas::{PlanEndpoint, Policy, Rejection, WirePlanRequest, WirePlanResponse, kind};
use std::convert::Infallible;

/// Answers a plan request from a generation into `out` (header already set); returns
/// the kind to count it as.
///
/// # Real-time
/// No allocation: the workspace was made at set-up.
pub fn answer_plan(
    request: &WirePlanRequest,
    generation: &Generation,
    work: &mut Workspace,
    out: &mut WirePlanResponse,
) -> u32 {
    let kind = if request.alternatives > 0 {
        kind::ALTERNATIVES
    } else {
        kind::PLAN
    };
    let q = match plan::decode(request) {
        Ok(q) => q,
        Err(r) => {
            r.write(&mut out.header);
            return kind;
        }
    };
    let planner = &generation.planner;
    let core = q.request();
    let answer = match (q.alternatives, q.policy) {
        (0, Policy::Model) => planner.plan(&core, &mut work.scratch).map(|p| {
            work.alternatives[0] = p;
            1
        }),
        (0, Policy::Demonstrated) => planner.plan_demonstrated(&core, &mut work.scratch).map(|p| {
            work.alternatives[0] = p;
            1
        }),
        (k, _) => planner.alternatives(&core, k, &mut work.scratch, &mut work.alternatives),
    };
    match answer {
        Ok(found) => plan::write_plans(&work.alternatives[..found], out),
        Err(e) => Rejection::from(e).write(&mut out.header),
    }
    kind
}

impl Answer for PlanEndpoint {
    type Later = Infallible;
    fn answer(r: &WirePlanRequest, cx: &mut Asked<'_>, out: &mut WirePlanResponse) -> Reply<Infallible> {
        Reply::Answered(answer_plan(r, cx.generation, cx.work, out))
    }
}
