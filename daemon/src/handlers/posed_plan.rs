//! `P/posed-plan`: a plan over grasps and poses, walked from a solved task of the
//! object's augmented model. The request thread answers from the tasks the worker
//! prepared for it; a task not prepared (its first query, a model the learner has
//! changed since, or a replan that avoids something) goes to the worker with the
//! request thread's least recently used table, which comes back solved and is kept.

use crate::answer::{Answer, Asked, Later, LaterSpace, Reply, Workspace};
use crate::generation::Generation;
use inhand_policies::{PlanError, PosedModel, PosedState, PosedTask, TaskKey};
use inhand_schemas::endpoint::posed_plan::{self, PosedQuery};
use inhand_schemas::{Endpoint, Policy, PosedPlanEndpoint, Rejection, WirePosedPlanRequest, WirePosedPlanResponse};
use std::sync::Arc;

/// The model, the start state and the key of a decoded request.
struct Resolved<'g> {
    model: &'g PosedModel,
    start: PosedState,
    key: Option<TaskKey>,
}

/// Checks a decoded request against the generation's planner and its object's model.
///
/// # Real-time
/// No allocation.
fn resolve<'g>(q: &PosedQuery, generation: &'g Generation) -> Result<Resolved<'g>, Rejection> {
    let core = q.request();
    let planner = &generation.planner;
    let object = core.grasps.object;
    let Some((model, version)) = generation.posed.get(object) else {
        return Err(Rejection::from(PlanError::Object(object)));
    };
    core.check(planner.catalog_size(), model.poses().len())?;
    Ok(Resolved {
        model,
        start: core.start(model.poses().default_pose()),
        key: TaskKey::of(model, version, &core, planner.horizon()),
    })
}

/// Walks `task` for the request (the model's policy or the demonstrated one) and
/// writes the plan.
///
/// # Real-time
/// No allocation.
fn write_walk(
    q: &PosedQuery,
    resolved: &Resolved<'_>,
    task: &PosedTask,
    generation: &Generation,
    out: &mut WirePosedPlanResponse,
) -> Result<(), Rejection> {
    let (model, start) = (resolved.model, resolved.start);
    let core = q.request();
    let walk = match q.policy() {
        Policy::Model => task.walk(model, start),
        Policy::Demonstrated => {
            let object = core.grasps.object;
            let Some(demonstrations) = generation.planner.demonstrations(object) else {
                return Err(Rejection::from(PlanError::Object(object)));
            };
            let weight = generation.planner.config().policy_prior_weight;
            task.walk_demonstrated(model, start, &core.avoid(), demonstrations, weight)
        }
    };
    out.pose_classes = model.poses().len() as u32;
    out.from_pose = start.pose as u32 + 1;
    posed_plan::write_posed_plan(&walk, model, &mut out.plan);
    Ok(())
}

fn refuse(rejection: Rejection, out: &mut WirePosedPlanResponse) {
    out.pose_classes = 0;
    out.from_pose = 0;
    rejection.write(&mut out.header);
}

/// A posed plan for the worker: the request, its response so far (the header), the
/// generation it is answered on, and the request thread's table to solve into.
pub(crate) struct SolveLater {
    generation: Arc<Generation>,
    request: WirePosedPlanRequest,
    out: WirePosedPlanResponse,
    table: Option<Box<PosedTask>>,
}

/// The worker's answer, and the table with the task it now holds.
pub(crate) struct Solved {
    out: WirePosedPlanResponse,
    table: Option<(Option<TaskKey>, Box<PosedTask>)>,
}

impl Later<PosedPlanEndpoint> for SolveLater {
    type Done = Solved;

    fn finish(mut self, space: &mut LaterSpace) -> Solved {
        let generation = &*self.generation;
        let mut kept = None;
        let answered = posed_plan::decode(&self.request).and_then(|q| {
            let resolved = resolve(&q, generation)?;
            let core = q.request();
            let task: &mut PosedTask = self.table.as_deref_mut().unwrap_or(&mut space.replan);
            let to = core.grasps.to;
            let horizon = core.horizon_or(generation.planner.horizon());
            resolved.model.solve_into(to, core.to_pose, horizon, &core.avoid(), task)?;
            kept = resolved.key;
            write_walk(&q, &resolved, task, generation, &mut self.out)
        });
        if let Err(rejection) = answered {
            refuse(rejection, &mut self.out);
        }
        Solved {
            out: self.out,
            table: self.table.map(|table| (kept, table)),
        }
    }

    fn deliver(done: Solved, work: &mut Workspace, out: &mut WirePosedPlanResponse) {
        *out = done.out;
        if let Some((key, table)) = done.table {
            work.prepared.give_back(key, table);
        }
    }
}

impl Answer for PosedPlanEndpoint {
    type Later = SolveLater;

    /// # Real-time
    /// No allocation: a prepared task is looked up and walked; anything else is
    /// handed on with a table that only moves.
    fn answer(r: &Self::Request, cx: &mut Asked<'_>, out: &mut Self::Response) -> Reply<SolveLater> {
        let generation = &**cx.generation;
        // Ok(None): walked from a prepared task; Ok(Some(keyed)): to be solved.
        let answered = posed_plan::decode(r).and_then(|q| {
            let resolved = resolve(&q, generation)?;
            match resolved.key.and_then(|key| cx.work.prepared.get(&key)) {
                Some(task) => write_walk(&q, &resolved, task, generation, out).map(|()| None),
                None => Ok(Some(resolved.key.is_some())),
            }
        });
        match answered {
            Ok(None) => Reply::Answered(Self::KIND),
            Err(rejection) => {
                refuse(rejection, out);
                Reply::Answered(Self::KIND)
            }
            // A replan's table is the worker's own: it is never kept.
            Ok(Some(keyed)) => Reply::Later(SolveLater {
                generation: Arc::clone(cx.generation),
                request: *r,
                out: *out,
                table: if keyed { cx.work.prepared.lend() } else { None },
            }),
        }
    }
}
