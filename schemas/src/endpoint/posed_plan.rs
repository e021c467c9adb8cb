//! `P/posed-plan`: a plan over the augmented model, whose states are (grasp type,
//! hand-object pose class). Its own endpoint, so the grasp plan's request and its
//! lookup stay as they were: a posed task is solved on its first query and kept in
//! the daemon's bounded cache, a grasp task is precomputed.
//!
//! Pose classes are numbered from 1 on the wire, in the order the object's `poses`
//! list them (`inhand plan --json`, PROTOCOL.md "Poses"); 0 means none given: the
//! class's default pose for the start, any pose for the task.

use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::decode::{check_header, grasp, object, read_grasp_lists};
use crate::codes::{GRASPS, MAX_AVOIDED, MAX_EXCLUDED, MAX_PLAN_GRASPS, MAX_TRANSITIONS, field, policy};
use crate::endpoint::plan::{Policy, read_actions};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection, probability};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{
    ActionSequence, CatalogSize, GraspId, MAX_SEQUENCE_ACTIONS, ObjectId, Plan, PlanRequest, PosedError,
    PosedModel, PosedRequest, PosedState,
};

/// A posed plan request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.PosedPlanRequest.v2")]
#[repr(C)]
pub struct WirePosedPlanRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Object class index (0-based).
    pub object: u32,
    /// Current grasp id (1-33).
    pub from: u32,
    /// Current pose class (1-based; 0 = the object class's default pose).
    pub from_pose: u32,
    /// Task grasp id (1-33).
    pub to: u32,
    /// Task pose class (1-based; 0 = any pose).
    pub to_pose: u32,
    /// Most transitions; 0 = the daemon's horizon.
    pub horizon: u32,
    /// Entries used in `excluded`.
    pub excluded_count: u32,
    /// Entries used in `avoided`.
    pub avoided_count: u32,
    /// Entries used in `avoided_states`.
    pub avoided_state_count: u32,
    /// A [`policy`] code: 0 the model's best sequence, 1 the demonstrated policy's
    /// walk over grasps and poses (eq. 4.23; the grasp demonstrations counted in every
    /// pose).
    pub policy: u32,
    /// Directed grasp transitions [from, to] not to use, in any pose.
    pub excluded: [[u32; 2]; MAX_EXCLUDED],
    /// Grasps not to pass through, in any pose.
    pub avoided: [u32; MAX_AVOIDED],
    /// Posed states [grasp, pose (1-based)] not to pass through.
    pub avoided_states: [[u32; 2]; MAX_AVOIDED],
}

impl Default for WirePosedPlanRequest {
    fn default() -> Self {
        WirePosedPlanRequest {
            header: RequestHeader::new(0),
            ..Zeroable::zeroed()
        }
    }
}

/// One posed sequence.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.WirePosedPlan.v1")]
#[repr(C)]
pub struct WirePosedPlan {
    /// Success probability (0 and `state_count` 0 when unreachable).
    pub probability: f64,
    /// States in `grasps` and `poses` (transitions + 1; 0 when unreachable).
    pub state_count: u32,
    /// 0.
    pub _reserved: u32,
    /// Each state's grasp id (1-33), `grasps[..state_count]`.
    pub grasps: [u32; MAX_PLAN_GRASPS],
    /// Each state's pose class (1-based), `poses[..state_count]`.
    pub poses: [u32; MAX_PLAN_GRASPS],
    /// Each transition's success probability, `step_p[..state_count - 1]`.
    pub step_p: [f64; MAX_TRANSITIONS],
    /// Each transition's action codes, then zeros (as in `WirePlan`).
    pub actions: [[u8; MAX_SEQUENCE_ACTIONS]; MAX_TRANSITIONS],
}

/// The posed plan.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.PosedPlanResponse.v1")]
#[repr(C)]
pub struct WirePosedPlanResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// The object class's pose classes (every pose in `plan` is at most this).
    pub pose_classes: u32,
    /// The pose class (1-based) the start was taken in: the one asked, or the class's
    /// default.
    pub from_pose: u32,
    /// The plan (unreachable: `state_count` 0).
    pub plan: WirePosedPlan,
}

headed!(WireRequest, RequestHeader: WirePosedPlanRequest);
headed!(WireResponse, ResponseHeader: WirePosedPlanResponse);

/// Plans over the augmented model.
#[derive(Debug, Clone, Copy)]
pub struct PosedPlanEndpoint;

impl Endpoint for PosedPlanEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WirePosedPlanRequest { header, object, from, from_pose, to, to_pose, horizon, excluded_count, avoided_count, avoided_state_count, policy, excluded, avoided, avoided_states }),
            crate::wire_layout!(WirePosedPlan { probability, state_count, _reserved, grasps, poses, step_p, actions }),
            crate::wire_layout!(WirePosedPlanResponse { header, pose_classes, from_pose, plan }),
        ]
    }
    type Request = WirePosedPlanRequest;
    type Response = WirePosedPlanResponse;
    const SUFFIX: &'static str = "posed-plan";
    const KIND: u32 = 11;
    const NAME: &'static str = "posed-plan";
}

/// A posed plan request as the daemon decoded it (structure checked; poses against
/// the object's classes are the planner's to judge, [`PosedRequest::check`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosedQuery {
    object: ObjectId,
    from: GraspId,
    to: GraspId,
    from_pose: Option<usize>,
    to_pose: Option<usize>,
    horizon: Option<usize>,
    excluded: [(GraspId, GraspId); MAX_EXCLUDED],
    excluded_count: usize,
    avoided: [GraspId; MAX_AVOIDED],
    avoided_count: usize,
    avoided_states: [PosedState; MAX_AVOIDED],
    avoided_state_count: usize,
    policy: Policy,
}

impl PosedQuery {
    /// The policy the plan follows.
    pub fn policy(&self) -> Policy {
        self.policy
    }

    /// The core's request.
    pub fn request(&self) -> PosedRequest<'_> {
        PosedRequest {
            grasps: PlanRequest {
                object: self.object,
                from: self.from,
                to: self.to,
                excluded: &self.excluded[..self.excluded_count],
                avoided: &self.avoided[..self.avoided_count],
                horizon: self.horizon,
            },
            from_pose: self.from_pose,
            to_pose: self.to_pose,
            avoided_states: &self.avoided_states[..self.avoided_state_count],
        }
    }
}

/// A 1-based pose code, 0 for none.
fn pose_code(code: u32) -> Option<usize> {
    code.checked_sub(1).map(|k| k as usize)
}

/// Decodes a posed plan request, checking its structure: version and reserved word,
/// counts within the arrays, grasp ids, avoided states with a pose.
///
/// # Real-time
/// No allocation: fixed arrays.
pub fn decode(request: &WirePosedPlanRequest) -> Result<PosedQuery, Rejection> {
    check_header(&request.header)?;
    let policy = match request.policy {
        policy::MODEL => Policy::Model,
        policy::DEMONSTRATED => Policy::Demonstrated,
        _ => return Err(Rejection::invalid(field::POLICY, 0)),
    };
    let excluded_count = request.excluded_count as usize;
    if excluded_count > MAX_EXCLUDED {
        return Err(Rejection::capacity(field::EXCLUDED_COUNT));
    }
    let avoided_count = request.avoided_count as usize;
    if avoided_count > MAX_AVOIDED {
        return Err(Rejection::capacity(field::AVOIDED_COUNT));
    }
    let avoided_state_count = request.avoided_state_count as usize;
    if avoided_state_count > MAX_AVOIDED {
        return Err(Rejection::capacity(field::AVOIDED_STATE_COUNT));
    }
    let from = grasp(request.from, field::FROM, 0)?;
    let mut query = PosedQuery {
        object: object(request.object)?,
        from,
        to: grasp(request.to, field::TO, 0)?,
        from_pose: pose_code(request.from_pose),
        to_pose: pose_code(request.to_pose),
        horizon: (request.horizon > 0).then_some(request.horizon as usize),
        excluded: [(from, from); MAX_EXCLUDED],
        excluded_count,
        avoided: [from; MAX_AVOIDED],
        avoided_count,
        avoided_states: [PosedState { grasp: from, pose: 0 }; MAX_AVOIDED],
        avoided_state_count,
        policy,
    };
    read_grasp_lists(
        &request.excluded[..excluded_count],
        &request.avoided[..avoided_count],
        &mut query.excluded,
        &mut query.avoided,
    )?;
    for (i, [g, k]) in request.avoided_states[..avoided_state_count].iter().enumerate() {
        query.avoided_states[i] = PosedState {
            grasp: grasp(*g, field::AVOIDED_STATES, i)?,
            pose: pose_code(*k).ok_or(Rejection::invalid(field::AVOIDED_STATES, i))?,
        };
    }
    Ok(query)
}

impl From<PosedError> for Rejection {
    fn from(e: PosedError) -> Rejection {
        match e {
            PosedError::Plan(e) => e.into(),
            PosedError::Horizon(_) => Rejection::invalid(field::HORIZON, 0),
            PosedError::FromPose(_) => Rejection::invalid(field::FROM_POSE, 0),
            PosedError::ToPose(_) | PosedError::Pose(_) => Rejection::invalid(field::TO_POSE, 0),
            PosedError::TooManyAvoidedStates(_) => Rejection::capacity(field::AVOIDED_STATE_COUNT),
            PosedError::AvoidedState { index, .. } | PosedError::TaskStateAvoided { index, .. } => {
                Rejection::invalid(field::AVOIDED_STATES, index)
            }
        }
    }
}

/// Writes a walk of a solved task of `model` (its states are the model's indices) and
/// each step's actions.
///
/// # Real-time
/// No allocation: at most a horizon of lookups.
pub fn write_posed_plan(walk: &Plan, model: &PosedModel, out: &mut WirePosedPlan) {
    *out = Zeroable::zeroed();
    if walk.is_unreachable() {
        return;
    }
    out.probability = walk.probability();
    out.state_count = walk.states().len() as u32;
    for (k, &s) in walk.states().iter().enumerate() {
        if let Some(state) = model.state(usize::from(s)) {
            out.grasps[k] = u32::from(state.grasp.get());
            out.poses[k] = state.pose as u32 + 1;
        }
    }
    out.step_p[..walk.transitions()].copy_from_slice(walk.step_probabilities());
    for (slot, w) in out.actions.iter_mut().zip(walk.states().windows(2)) {
        *slot = model.actions_of(usize::from(w[0]), usize::from(w[1])).padded();
    }
}

/// A posed plan as a client reads it: `Copy`, no allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosedRoute {
    /// States as `pose * 33 + grasp index`, with each step's p and actions.
    plan: Plan,
    pose_classes: usize,
    from_pose: usize,
}

impl PosedRoute {
    /// The states, start first (none when unreachable).
    pub fn states(&self) -> impl ExactSizeIterator<Item = PosedState> + '_ {
        self.plan.states().iter().map(|&s| PosedState {
            grasp: GraspId::from_index(usize::from(s) % GRASPS).unwrap_or(inhand_policies::grasp_id!(1)),
            pose: usize::from(s) / GRASPS,
        })
    }

    /// The success probability (0 when unreachable).
    pub fn probability(&self) -> f64 {
        self.plan.probability()
    }

    /// Each transition's success probability.
    pub fn step_probabilities(&self) -> &[f64] {
        self.plan.step_probabilities()
    }

    /// Each transition's action sequence.
    pub fn step_actions(&self) -> &[ActionSequence] {
        self.plan.step_actions()
    }

    /// True when no sequence reaches the task within the horizon.
    pub fn is_unreachable(&self) -> bool {
        self.plan.is_unreachable()
    }

    /// The object class's number of pose classes.
    pub fn pose_classes(&self) -> usize {
        self.pose_classes
    }

    /// The pose (0-based) the start was taken in.
    pub fn from_pose(&self) -> usize {
        self.from_pose
    }
}

/// Reads a posed plan the daemon wrote, checking every field.
pub fn read_posed_plan(r: &WirePosedPlanResponse) -> Result<PosedRoute, BadResponse> {
    read_posed_route(r.pose_classes, r.from_pose, &r.plan)
}

/// Reads one posed sequence of an object with `pose_classes` classes whose start was
/// taken in `from_pose` (both as the response carries them), checking every field.
pub(crate) fn read_posed_route(
    pose_classes: u32,
    from_pose: u32,
    wire: &WirePosedPlan,
) -> Result<PosedRoute, BadResponse> {
    let classes = pose_classes as usize;
    if classes == 0 || classes * GRASPS > usize::from(u16::MAX) {
        return Err(BadResponse("pose class count outside the contract"));
    }
    if from_pose == 0 || from_pose as usize > classes {
        return Err(BadResponse("start pose outside the object's pose classes"));
    }
    let count = wire.state_count as usize;
    if count > MAX_PLAN_GRASPS {
        return Err(BadResponse("plan longer than the contract allows"));
    }
    if !probability(wire.probability) {
        return Err(BadResponse("plan probability outside [0, 1]"));
    }
    let from_pose = from_pose as usize - 1;
    if count == 0 {
        return Ok(PosedRoute {
            plan: Plan::UNREACHABLE,
            pose_classes: classes,
            from_pose,
        });
    }
    let mut states = [0u16; MAX_PLAN_GRASPS];
    for (k, s) in states[..count].iter_mut().enumerate() {
        let g = GraspId::try_from(wire.grasps[k])
            .map_err(|_| BadResponse("plan names a grasp outside the taxonomy"))?;
        let pose = wire.poses[k];
        if pose == 0 || pose as usize > classes {
            return Err(BadResponse("plan names a pose outside the object's pose classes"));
        }
        *s = ((pose as usize - 1) * GRASPS + g.index()) as u16;
    }
    let steps = &wire.step_p[..count - 1];
    if !steps.iter().all(|p| probability(*p)) {
        return Err(BadResponse("step probability outside [0, 1]"));
    }
    let mut plan = Plan::from_parts(&states[..count], steps, wire.probability)
        .ok_or(BadResponse("plan probability is not the product of its steps"))?;
    for (k, codes) in wire.actions[..count - 1].iter().enumerate() {
        plan.set_step_actions(k, read_actions(codes)?);
    }
    if wire.actions[count - 1..].iter().flatten().any(|&c| c != 0) {
        return Err(BadResponse("action codes past the plan's last step"));
    }
    if wire.grasps[count..]
        .iter()
        .chain(&wire.poses[count..])
        .any(|&c| c != 0)
    {
        return Err(BadResponse("states past the plan's last"));
    }
    Ok(PosedRoute {
        plan,
        pose_classes: classes,
        from_pose,
    })
}

/// The error the core gives for what the daemon refused in a pose field, rebuilt from
/// the request alone (the client does not know the object's pose classes).
fn pose_refusal(args: &PosedRequest<'_>, rejection: Rejection) -> Option<PosedError> {
    let index = rejection.index as usize;
    match rejection.field {
        field::FROM_POSE => Some(PosedError::FromPose(args.from_pose?)),
        field::TO_POSE => Some(PosedError::ToPose(args.to_pose?)),
        field::AVOIDED_STATES => {
            let s = *args.avoided_states.get(index)?;
            Some(if s.grasp == args.grasps.to && args.to_pose == Some(s.pose) {
                PosedError::TaskStateAvoided {
                    index,
                    grasp: s.grasp,
                    pose: s.pose,
                }
            } else {
                PosedError::AvoidedState {
                    index,
                    grasp: s.grasp,
                    pose: s.pose,
                }
            })
        }
        _ => None,
    }
}

/// A posed plan call: the request and the policy to follow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosedCall<'a> {
    /// The query.
    pub request: PosedRequest<'a>,
    /// The model's best sequence or the demonstrated policy's walk.
    pub policy: Policy,
}

/// Refuses, before anything is sent, a posed request longer than the wire's arrays.
pub(crate) fn precheck_posed(args: &PosedRequest<'_>, size: CatalogSize) -> Result<(), Refusal> {
    let g = &args.grasps;
    if g.excluded.len() > MAX_EXCLUDED
        || g.avoided.len() > MAX_AVOIDED
        || args.avoided_states.len() > MAX_AVOIDED
    {
        return args.check(size, usize::MAX).map_err(Refusal::Posed);
    }
    Ok(())
}

/// Writes a posed request's fields and `policy` (the client writes the header).
///
/// # Real-time
/// No allocation.
pub(crate) fn fill_posed(args: &PosedRequest<'_>, policy: Policy, r: &mut WirePosedPlanRequest) {
    r.policy = policy.code();
    let q = &args.grasps;
    let code = |k: Option<usize>| k.map_or(0, |k| u32::try_from(k + 1).unwrap_or(u32::MAX));
    r.object = q.object.0;
    r.from = u32::from(q.from.get());
    r.from_pose = code(args.from_pose);
    r.to = u32::from(q.to.get());
    r.to_pose = code(args.to_pose);
    r.horizon = q.horizon.map_or(0, |h| u32::try_from(h).unwrap_or(u32::MAX));
    r.excluded_count = q.excluded.len() as u32;
    for (slot, (a, b)) in r.excluded.iter_mut().zip(q.excluded) {
        *slot = [u32::from(a.get()), u32::from(b.get())];
    }
    r.avoided_count = q.avoided.len() as u32;
    for (slot, g) in r.avoided.iter_mut().zip(q.avoided) {
        *slot = u32::from(g.get());
    }
    r.avoided_state_count = args.avoided_states.len() as u32;
    for (slot, s) in r.avoided_states.iter_mut().zip(args.avoided_states) {
        *slot = [u32::from(s.grasp.get()), code(Some(s.pose))];
    }
}

/// The daemon's refusal of a posed request in the core's words.
pub(crate) fn posed_refusal(args: &PosedRequest<'_>, rejection: Rejection, size: CatalogSize) -> Refusal {
    let core = pose_refusal(args, rejection).or_else(|| args.check(size, usize::MAX).err());
    Refusal::matching(rejection, core)
}

impl Call for PosedPlanEndpoint {
    type Args<'a> = PosedCall<'a>;
    type Output = PosedRoute;

    fn precheck(call: &PosedCall<'_>, size: CatalogSize) -> Result<(), Refusal> {
        precheck_posed(&call.request, size)
    }

    fn fill(call: &PosedCall<'_>, r: &mut WirePosedPlanRequest) {
        fill_posed(&call.request, call.policy, r)
    }

    fn read(_: &PosedCall<'_>, r: &WirePosedPlanResponse) -> Result<PosedRoute, BadResponse> {
        read_posed_plan(r)
    }

    fn refusal(call: &PosedCall<'_>, rejection: Rejection, size: CatalogSize) -> Refusal {
        posed_refusal(&call.request, rejection, size)
    }
}
