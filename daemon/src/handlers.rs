//! The answers, free of the transport: each endpoint's request decoded, judged by the
//! planner and written into its response. The request loop calls them on requests in
//! shared memory; the benchmark's Unix-socket baseline calls the same functions on
//! requests read from a socket, so both measure the same work.

use crate::events::EventKind;
use crate::generation::Generation;
use crate::stats::Stats;
use inhand_policies::{
    FoldError, MAX_ALTERNATIVES, MAX_CANDIDATES, MAX_HORIZON, Plan, PlanError, PosedAlternativesScratch,
    PosedModels, PosedState, PosedTaskCache, RankedCandidate, Scratch,
};
use inhand_schemas::endpoint::{
    classify, classify_cloud, demonstration, demonstrations, model, outcome, plan, posed, posed_alternatives,
    rank, stats,
};
use inhand_schemas::{
    ClassifyEndpoint, DemonstrationEndpoint, DemonstrationsEndpoint, Endpoint, GRASPS, ImportsEndpoint,
    ModelEndpoint, OutcomeEndpoint, PlanEndpoint, Policy, PosedPlanEndpoint, RankEndpoint, Rejection,
    StatsEndpoint, WireClassifyCloudRequest, WireClassifyCloudResponse, WireClassifyRequest,
    WireClassifyResponse, WirePlanRequest, WirePlanResponse, WirePosedAlternativesRequest,
    WirePosedAlternativesResponse, WirePosedPlanRequest, WirePosedPlanResponse, WireRankRequest,
    WireRankResponse, kind,
};
use inhand_state::Origin;
use std::time::Instant;

/// The request thread's working memory, made once at set-up so no answer allocates.
#[derive(Debug, Clone)]
pub struct Workspace {
    scratch: Scratch,
    alternatives: [Plan; MAX_ALTERNATIVES],
    ranked: [RankedCandidate; MAX_CANDIDATES],
    /// Posed tasks solved on their first query, kept until replaced or stale.
    posed: PosedTaskCache,
}

impl Workspace {
    /// Working memory for the contract's grasps, horizons, alternatives and candidates,
    /// and room for 4 posed tasks of up to 792 states.
    pub fn new() -> Workspace {
        Workspace::with_posed_tasks(4, 33 * 24)
    }

    /// [`Workspace::new`] keeping up to `posed_tasks` posed tasks of models of up to
    /// `max_states` states (`serving.posed_tasks`).
    pub fn with_posed_tasks(posed_tasks: usize, max_states: usize) -> Workspace {
        Workspace {
            scratch: Scratch::new(GRASPS, MAX_HORIZON),
            alternatives: [Plan::UNREACHABLE; MAX_ALTERNATIVES],
            ranked: [RankedCandidate::EMPTY; MAX_CANDIDATES],
            posed: PosedTaskCache::new(posed_tasks, max_states),
        }
    }
}

impl Default for Workspace {
    fn default() -> Self {
        Workspace::new()
    }
}

/// What the stats and model answers report besides the generation and the counters.
pub(crate) struct DaemonInfo {
    pub(crate) started: Instant,
    pub(crate) mode: u32,
    pub(crate) queue_depth: u32,
    pub(crate) queue_capacity: u32,
    pub(crate) events_folded: u64,
    pub(crate) last_sequence: u64,
    pub(crate) catalog_fingerprint: u64,
    pub(crate) origin: Origin,
}

/// Query endpoints: answered at once from a generation.
pub(crate) trait Answer: Endpoint {
    /// Fills `out` (its header already set) and returns the kind to count it as.
    ///
    /// # Real-time
    /// No allocation.
    fn answer(
        request: &Self::Request,
        generation: &Generation,
        work: &mut Workspace,
        info: &DaemonInfo,
        stats: &Stats,
        out: &mut Self::Response,
    ) -> u32;
}

/// Event endpoints: judged at once, answered when the learner took them.
pub(crate) trait Judge: Endpoint {
    /// The event, if the planner accepts it.
    ///
    /// # Real-time
    /// No allocation.
    fn judge(request: &Self::Request, generation: &Generation) -> Result<EventKind, Rejection>;
    /// Writes what the answer reports besides its header.
    fn write_response(queue_depth: u32, taken: Option<&Self::Request>, out: &mut Self::Response);
}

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

/// Answers a posed plan request from a generation into `out` (header already set): the
/// task is looked up in the workspace's cache, or solved into it on its first query.
///
/// # Real-time
/// No allocation: a first query solves into storage made at set-up (at most 0.87 ms
/// at 792 states, BENCHMARKS.md); a lookup walks the solved task.
pub fn answer_posed_plan(
    request: &WirePosedPlanRequest,
    generation: &Generation,
    work: &mut Workspace,
    out: &mut WirePosedPlanResponse,
) -> u32 {
    let answer = posed::decode(request).and_then(|q| {
        let core = q.request();
        let planner = &generation.planner;
        let object = core.grasps.object;
        let Some((model, version)) = generation.posed.get(object) else {
            return Err(Rejection::from(PlanError::Object(object)));
        };
        let classes = model.poses().len();
        core.check(planner.catalog_size(), classes)?;
        let start = core.start(model.poses().default_pose());
        let task = work.posed.task(model, version, &core, planner.horizon())?;
        let walk = match q.policy() {
            Policy::Model => task.walk(model, start),
            Policy::Demonstrated => {
                let Some(demonstrations) = planner.demonstrations(object) else {
                    return Err(Rejection::from(PlanError::Object(object)));
                };
                let weight = planner.config().policy_prior_weight;
                task.walk_demonstrated(model, start, &core.avoid(), demonstrations, weight)
            }
        };
        out.pose_classes = classes as u32;
        out.from_pose = start.pose as u32 + 1;
        posed::write_posed_plan(&walk, model, &mut out.plan);
        Ok(())
    });
    if let Err(r) = answer {
        out.pose_classes = 0;
        out.from_pose = 0;
        r.write(&mut out.header);
    }
    kind::POSED_PLAN
}

/// Working memory of the alternatives thread: Yen's search storage for every model
/// size served and the plans it finds, made once at set-up.
#[derive(Debug, Clone)]
pub struct AlternativesWork {
    scratch: PosedAlternativesScratch,
    plans: [Plan; MAX_ALTERNATIVES],
}

impl AlternativesWork {
    /// Room for queries on every model of `models` (allocates: set-up only).
    pub fn for_models(models: &PosedModels) -> AlternativesWork {
        AlternativesWork {
            scratch: PosedAlternativesScratch::for_models(models),
            plans: [Plan::UNREACHABLE; MAX_ALTERNATIVES],
        }
    }
}

/// Answers a posed alternatives request from a generation into `out` (header already
/// set): the k best sequences of the object's augmented model under the request's
/// constraints, best first.
///
/// # Real-time
/// No allocation (storage made at set-up), but O(k x horizon) solves of the augmented
/// model (about 6 ms for 16 at 792 states, BENCHMARKS.md): the alternatives thread
/// runs it, never the request thread.
pub fn answer_posed_alternatives(
    request: &WirePosedAlternativesRequest,
    generation: &Generation,
    work: &mut AlternativesWork,
    out: &mut WirePosedAlternativesResponse,
) -> u32 {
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
    kind::POSED_ALTERNATIVES
}

/// Answers a cloud classification from a generation into `out` (header already set):
/// the cylinder fit of the points, read in place, and the class of its dimensions.
///
/// Not real-time: the fit allocates its working copy of the points and takes
/// milliseconds; the worker thread runs it, never the request thread.
pub fn answer_classify_cloud(
    request: &WireClassifyCloudRequest,
    generation: &Generation,
    out: &mut WireClassifyCloudResponse,
) {
    let answer = classify_cloud::decode(request).and_then(|points| {
        let (fit, class) = inhand_cloud::classify_cloud(
            generation.planner.objects(),
            points,
            &inhand_cloud::FitOptions::default(),
        )?;
        classify_cloud::write_cloud_answer(&fit, &class, out);
        Ok(())
    });
    if let Err(r) = answer {
        r.write(&mut out.header);
    }
}

/// Answers a ranking request (see [`answer_plan`]).
///
/// # Real-time
/// No allocation: candidates and results in fixed arrays.
pub fn answer_rank(
    request: &WireRankRequest,
    generation: &Generation,
    work: &mut Workspace,
    out: &mut WireRankResponse,
) -> u32 {
    match rank::decode(request) {
        Err(r) => r.write(&mut out.header),
        Ok(q) => match generation.planner.rank(&q.request(), &mut work.ranked) {
            Ok(count) => rank::write_ranking(
                &work.ranked[..count],
                |r| generation.planner.ranked_plan(&q.request(), r),
                out,
            ),
            Err(e) => Rejection::from(e).write(&mut out.header),
        },
    }
    kind::RANK
}

/// Answers a classification request (see [`answer_plan`]).
///
/// # Real-time
/// No allocation: a fixed posterior array.
pub fn answer_classify(
    request: &WireClassifyRequest,
    generation: &Generation,
    out: &mut WireClassifyResponse,
) -> u32 {
    let answer = classify::decode(request).and_then(|(d, l)| {
        generation
            .planner
            .objects()
            .classify(d, l)
            .map_err(Rejection::from)
    });
    match answer {
        Ok(c) => classify::write_classification(&c, out),
        Err(r) => r.write(&mut out.header),
    }
    kind::CLASSIFY
}

impl Answer for PlanEndpoint {
    fn answer(
        r: &WirePlanRequest,
        g: &Generation,
        work: &mut Workspace,
        _: &DaemonInfo,
        _: &Stats,
        out: &mut WirePlanResponse,
    ) -> u32 {
        answer_plan(r, g, work, out)
    }
}

impl Answer for PosedPlanEndpoint {
    fn answer(
        r: &WirePosedPlanRequest,
        g: &Generation,
        work: &mut Workspace,
        _: &DaemonInfo,
        _: &Stats,
        out: &mut WirePosedPlanResponse,
    ) -> u32 {
        answer_posed_plan(r, g, work, out)
    }
}

impl Answer for RankEndpoint {
    fn answer(
        r: &WireRankRequest,
        g: &Generation,
        work: &mut Workspace,
        _: &DaemonInfo,
        _: &Stats,
        out: &mut WireRankResponse,
    ) -> u32 {
        answer_rank(r, g, work, out)
    }
}

impl Answer for ClassifyEndpoint {
    fn answer(
        r: &WireClassifyRequest,
        g: &Generation,
        _: &mut Workspace,
        _: &DaemonInfo,
        _: &Stats,
        out: &mut WireClassifyResponse,
    ) -> u32 {
        answer_classify(r, g, out)
    }
}

impl Answer for DemonstrationsEndpoint {
    fn answer(
        r: &Self::Request,
        g: &Generation,
        _: &mut Workspace,
        _: &DaemonInfo,
        _: &Stats,
        out: &mut Self::Response,
    ) -> u32 {
        let planner = &g.planner;
        let answer = demonstrations::decode(r).and_then(|object| {
            planner
                .demonstrations(object)
                .map(|counts| (object, counts))
                .ok_or_else(|| inhand_policies::DemonstrationError::Object(object).into())
        });
        match answer {
            Ok((object, counts)) => {
                demonstrations::write_counts(object, counts, planner.config().policy_prior_weight, out)
            }
            Err(rejection) => rejection.write(&mut out.header),
        }
        kind::DEMONSTRATIONS
    }
}

impl Answer for ImportsEndpoint {
    fn answer(
        r: &Self::Request,
        g: &Generation,
        _: &mut Workspace,
        _: &DaemonInfo,
        _: &Stats,
        out: &mut Self::Response,
    ) -> u32 {
        match stats::decode(r) {
            Ok(()) => inhand_schemas::endpoint::imports::write_imports(&g.imports, out),
            Err(rejection) => rejection.write(&mut out.header),
        }
        kind::IMPORTS
    }
}

impl Answer for StatsEndpoint {
    fn answer(
        r: &Self::Request,
        g: &Generation,
        _: &mut Workspace,
        info: &DaemonInfo,
        counters: &Stats,
        out: &mut Self::Response,
    ) -> u32 {
        if let Err(rejection) = stats::decode(r) {
            rejection.write(&mut out.header);
            return kind::STATS;
        }
        out.uptime_ns = info.started.elapsed().as_nanos() as u64;
        out.pid = std::process::id();
        out.serving_mode = info.mode;
        out.requests = *counters.requests();
        for (k, slot) in out.latency.iter_mut().enumerate() {
            *slot = counters.percentiles(k);
        }
        out.events_folded = info.events_folded;
        out.last_sequence = info.last_sequence;
        out.queue_depth = info.queue_depth;
        out.queue_capacity = info.queue_capacity;
        out.model_fingerprint = g.fingerprint();
        out.catalog_fingerprint = info.catalog_fingerprint;
        out.horizon = g.planner.horizon() as u32;
        out.object_count = g.planner.objects().len() as u32;
        out.prior_weight = g.planner.model().prior_weight();
        out.hot_path_allocations = crate::alloc::handling_allocations();
        out.transport_allocations = crate::alloc::transport_allocations();
        kind::STATS
    }
}

impl Answer for ModelEndpoint {
    fn answer(
        r: &Self::Request,
        g: &Generation,
        _: &mut Workspace,
        info: &DaemonInfo,
        _: &Stats,
        out: &mut Self::Response,
    ) -> u32 {
        match stats::decode(r) {
            Err(rejection) => rejection.write(&mut out.header),
            Ok(()) => {
                let own = g
                    .own
                    .iter()
                    .map(|(t, c)| (t.object, t.from, t.to, c.attempts, c.successes));
                let source = model::ModelSource {
                    catalog_fingerprint: info.catalog_fingerprint,
                    model_fingerprint: g.fingerprint(),
                    origin: info.origin.0,
                    last_sequence: g.last_seq,
                };
                model::write_model(&g.planner, own, source, out);
            }
        }
        kind::MODEL
    }
}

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
