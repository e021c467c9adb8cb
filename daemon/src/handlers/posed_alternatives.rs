//! `P/posed-alternatives`: the k best sequences of an object's augmented model under
//! the request's constraints (Yen's search, about 6 ms for 16 at 792 states), on the
//! worker thread, from storage made when it starts.

use crate::answer::{LaneSetup, Reply, Work};
use crate::generation::Generation;
use inhand_policies::{MAX_ALTERNATIVES, Plan, PlanError, PosedAlternativesScratch};
use inhand_schemas::endpoint::posed_alternatives;
use inhand_schemas::{Endpoint, PosedAlternativesEndpoint, Rejection};
use std::convert::Infallible;

/// Yen's search storage for every model size served and the plans it finds.
#[derive(Debug, Clone)]
pub struct AlternativesWork {
    scratch: PosedAlternativesScratch,
    plans: [Plan; MAX_ALTERNATIVES],
}

impl Work for PosedAlternativesEndpoint {
    type Space = AlternativesWork;
    type Waiting = Infallible;
    const NO_ALLOCATION: bool = true;

    fn space(setup: &LaneSetup) -> AlternativesWork {
        AlternativesWork {
            scratch: PosedAlternativesScratch::for_models(&setup.shared.load().posed),
            plans: [Plan::UNREACHABLE; MAX_ALTERNATIVES],
        }
    }

    /// # Real-time
    /// No allocation (storage made at set-up), but O(k x horizon) solves of the
    /// augmented model: milliseconds, so never on the request thread.
    fn work(
        request: &Self::Request,
        generation: &Generation,
        work: &mut AlternativesWork,
        out: &mut Self::Response,
    ) -> Reply<Infallible> {
        let answer = posed_alternatives::decode(request).and_then(|(q, k)| {
            let core = q.request();
            let planner = &generation.planner;
            let object = core.grasps.object;
            let Some((model, _)) = generation.posed.get(object) else {
                return Err(Rejection::from(PlanError::Object(object)));
            };
            let classes = model.poses().len();
            core.check(planner.catalog_size(), classes)?;
            let start = core.start(model.poses().default_pose());
            let found = model.alternatives_into(
                start,
                core.grasps.to,
                core.to_pose,
                core.horizon_or(planner.horizon()),
                &core.avoid(),
                &mut work.scratch,
                &mut work.plans[..k],
            )?;
            out.pose_classes = classes as u32;
            out.from_pose = start.pose as u32 + 1;
            posed_alternatives::write_posed_alternatives(&work.plans[..found], model, out);
            Ok(())
        });
        if let Err(r) = answer {
            out.pose_classes = 0;
            out.from_pose = 0;
            out.plan_count = 0;
            r.write(&mut out.header);
        }
        Reply::Answered(Self::KIND)
    }
}
