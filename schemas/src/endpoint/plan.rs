//! `P/plan`: a plan, a replan under constraints, the k best alternatives, or the walk
//! of the demonstrated policy.

use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::decode::{check_header, grasp, object, read_grasp_lists};
use crate::codes::{MAX_ALTERNATIVES, MAX_AVOIDED, MAX_EXCLUDED, MAX_PLAN_GRASPS, MAX_TRANSITIONS, field, policy};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection, probability};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{
    ActionSequence, CatalogSize, GraspId, MAX_SEQUENCE_ACTIONS, ObjectId, Plan, PlanError, PlanRequest,
};

/// One grasp sequence.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.WirePlan.v2")]
#[repr(C)]
pub struct WirePlan {
    /// Success probability (0 and `grasp_count` 0 when unreachable).
    pub probability: f64,
    /// Grasps in `grasps` (transitions + 1; 0 when unreachable).
    pub grasp_count: u32,
    /// 0.
    pub _reserved: u32,
    /// Grasp ids (1-33), `grasps[..grasp_count]`.
    pub grasps: [u32; MAX_PLAN_GRASPS],
    /// 0.
    pub _reserved2: u32,
    /// Each transition's success probability, `step_p[..grasp_count - 1]`.
    pub step_p: [f64; MAX_TRANSITIONS],
    /// Each transition's action sequence, `actions[..grasp_count - 1]`: action codes
    /// (PROTOCOL.md "Actions"), then zeros; all zeros where the hand offers none.
    pub actions: [[u8; MAX_SEQUENCE_ACTIONS]; MAX_TRANSITIONS],
}

/// Plan, replan with constraints, or alternatives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.PlanRequest.v1")]
#[repr(C)]
pub struct WirePlanRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Object class index (0-based, as `inhand objects` lists them).
    pub object: u32,
    /// Current grasp id (1-33).
    pub from: u32,
    /// Task grasp id (1-33).
    pub to: u32,
    /// Most transitions; 0 = the daemon's horizon.
    pub horizon: u32,
    /// 0 = the plan only; k in 1..=MAX_ALTERNATIVES = the k best sequences.
    pub alternatives: u32,
    /// Entries used in `excluded`.
    pub excluded_count: u32,
    /// Entries used in `avoided`.
    pub avoided_count: u32,
    /// A [`policy`] code (0, the model's, in requests of older clients, where this
    /// word was reserved).
    pub policy: u32,
    /// Directed transitions [from, to] not to use.
    pub excluded: [[u32; 2]; MAX_EXCLUDED],
    /// Grasps not to pass through.
    pub avoided: [u32; MAX_AVOIDED],
}

impl Default for WirePlanRequest {
    fn default() -> Self {
        WirePlanRequest {
            header: RequestHeader::new(0),
            ..Zeroable::zeroed()
        }
    }
}

/// The plan (`plans[0]`) and any alternatives.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.PlanResponse.v2")]
#[repr(C)]
pub struct WirePlanResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Entries used in `plans` (1 for a plan, up to k for alternatives, 0 on error
    /// or when no sequence exists and alternatives were asked).
    pub plan_count: u32,
    /// 0.
    pub _reserved: u32,
    /// Best first.
    pub plans: [WirePlan; MAX_ALTERNATIVES],
}

headed!(WireRequest, RequestHeader: WirePlanRequest);
headed!(WireResponse, ResponseHeader: WirePlanResponse);

/// Plans, replans and alternatives.
#[derive(Debug, Clone, Copy)]
pub struct PlanEndpoint;

impl Endpoint for PlanEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WirePlanRequest { header, object, from, to, horizon, alternatives, excluded_count, avoided_count, policy, excluded, avoided }),
            crate::wire_layout!(WirePlan { probability, grasp_count, _reserved, grasps, _reserved2, step_p, actions }),
            crate::wire_layout!(WirePlanResponse { header, plan_count, _reserved, plans }),
        ]
    }
    type Request = WirePlanRequest;
    type Response = WirePlanResponse;
    const SUFFIX: &'static str = "plan";
    const KIND: u32 = 0;
    const NAME: &'static str = "plan";
    const OTHER_KINDS: &'static [(u32, &'static str)] = &[(ALTERNATIVES_KIND, "alternatives")];
}

/// The kind a plan request with alternatives > 0 is counted as.
pub const ALTERNATIVES_KIND: u32 = 1;

/// Which policy a plan follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Policy {
    /// The optimal policy of the learned transition model.
    #[default]
    Model,
    /// The greedy walk of the policy learned from demonstrations (eq. 4.23).
    Demonstrated,
}

impl Policy {
    /// Its wire code.
    pub fn code(self) -> u32 {
        match self {
            Policy::Model => policy::MODEL,
            Policy::Demonstrated => policy::DEMONSTRATED,
        }
    }
}

/// A plan request as the daemon decoded it: the structure checked, the meaning left to
/// the planner ([`PlanRequest::check`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanQuery {
    /// Object class.
    pub object: ObjectId,
    /// Current grasp.
    pub from: GraspId,
    /// Task grasp.
    pub to: GraspId,
    /// `None` for the daemon's horizon.
    pub horizon: Option<usize>,
    /// 0 for the plan only.
    pub alternatives: usize,
    /// The policy to follow.
    pub policy: Policy,
    excluded: [(GraspId, GraspId); MAX_EXCLUDED],
    excluded_count: usize,
    avoided: [GraspId; MAX_AVOIDED],
    avoided_count: usize,
}

impl PlanQuery {
    /// The core's request.
    pub fn request(&self) -> PlanRequest<'_> {
        PlanRequest {
            object: self.object,
            from: self.from,
            to: self.to,
            excluded: &self.excluded[..self.excluded_count],
            avoided: &self.avoided[..self.avoided_count],
            horizon: self.horizon,
        }
    }
}

/// Decodes a plan request, checking its structure: version and reserved words, codes,
/// counts within the arrays, ids that are grasp ids.
///
/// # Real-time
/// No allocation: fixed arrays.
pub fn decode(request: &WirePlanRequest) -> Result<PlanQuery, Rejection> {
    check_header(&request.header)?;
    let policy = match request.policy {
        policy::MODEL => Policy::Model,
        policy::DEMONSTRATED => Policy::Demonstrated,
        _ => return Err(Rejection::invalid(field::POLICY, 0)),
    };
    let alternatives = request.alternatives as usize;
    if alternatives > MAX_ALTERNATIVES {
        return Err(Rejection::capacity(field::ALTERNATIVES));
    }
    if policy == Policy::Demonstrated && alternatives > 0 {
        // A greedy walk has one sequence; ranked alternatives are the model's.
        return Err(Rejection::invalid(field::POLICY, 0));
    }
    let excluded_count = request.excluded_count as usize;
    if excluded_count > MAX_EXCLUDED {
        return Err(Rejection::capacity(field::EXCLUDED_COUNT));
    }
    let avoided_count = request.avoided_count as usize;
    if avoided_count > MAX_AVOIDED {
        return Err(Rejection::capacity(field::AVOIDED_COUNT));
    }
    let from = grasp(request.from, field::FROM, 0)?;
    let mut query = PlanQuery {
        object: object(request.object)?,
        from,
        to: grasp(request.to, field::TO, 0)?,
        horizon: (request.horizon > 0).then_some(request.horizon as usize),
        alternatives,
        policy,
        excluded: [(from, from); MAX_EXCLUDED],
        excluded_count,
        avoided: [from; MAX_AVOIDED],
        avoided_count,
    };
    read_grasp_lists(
        &request.excluded[..excluded_count],
        &request.avoided[..avoided_count],
        &mut query.excluded,
        &mut query.avoided,
    )?;
    Ok(query)
}

impl From<PlanError> for Rejection {
    fn from(e: PlanError) -> Rejection {
        match e {
            PlanError::Object(_) => Rejection::invalid(field::OBJECT, 0),
            PlanError::From(_) => Rejection::invalid(field::FROM, 0),
            PlanError::To(_) => Rejection::invalid(field::TO, 0),
            PlanError::Horizon(_) => Rejection::invalid(field::HORIZON, 0),
            PlanError::Alternatives(_) => Rejection::capacity(field::ALTERNATIVES),
            PlanError::TooManyExcluded(_) => Rejection::capacity(field::EXCLUDED_COUNT),
            PlanError::TooManyAvoided(_) => Rejection::capacity(field::AVOIDED_COUNT),
            PlanError::Excluded { index, .. } | PlanError::ExcludedStay { index, .. } => {
                Rejection::invalid(field::EXCLUDED, index)
            }
            PlanError::Avoided { index, .. } | PlanError::TaskAvoided { index, .. } => {
                Rejection::invalid(field::AVOIDED, index)
            }
            PlanError::Scratch => Rejection::invalid(field::NONE, 0),
        }
    }
}

/// Writes a plan into its wire form.
///
/// # Real-time
/// No allocation.
pub fn write_plan(plan: &Plan, out: &mut WirePlan) {
    *out = Zeroable::zeroed();
    out.probability = plan.probability();
    out.grasp_count = plan.states().len() as u32;
    for (slot, g) in out.grasps.iter_mut().zip(plan.grasps()) {
        *slot = u32::from(g.get());
    }
    out.step_p[..plan.transitions()].copy_from_slice(plan.step_probabilities());
    for (slot, sequence) in out.actions.iter_mut().zip(plan.step_actions()) {
        *slot = sequence.padded();
    }
}

/// Reads one step's action codes: codes, then zeros.
pub fn read_actions(codes: &[u8; MAX_SEQUENCE_ACTIONS]) -> Result<ActionSequence, BadResponse> {
    let len = codes.iter().position(|&c| c == 0).unwrap_or(MAX_SEQUENCE_ACTIONS);
    if codes[len..].iter().any(|&c| c != 0) {
        return Err(BadResponse("an action code follows a 0"));
    }
    ActionSequence::new(&codes[..len]).ok_or(BadResponse("action sequence too long"))
}

/// Writes the plans of an answer, best first.
///
/// # Real-time
/// No allocation.
pub fn write_plans(plans: &[Plan], out: &mut WirePlanResponse) {
    for (plan, slot) in plans.iter().zip(out.plans.iter_mut()) {
        write_plan(plan, slot);
    }
    out.plan_count = plans.len().min(MAX_ALTERNATIVES) as u32;
}

/// Reads a plan the daemon wrote, checking every field.
pub fn read_plan(wire: &WirePlan) -> Result<Plan, BadResponse> {
    let count = wire.grasp_count as usize;
    if count > MAX_PLAN_GRASPS {
        return Err(BadResponse("plan longer than the contract allows"));
    }
    if !probability(wire.probability) {
        return Err(BadResponse("plan probability outside [0, 1]"));
    }
    if count == 0 {
        return Ok(Plan::UNREACHABLE);
    }
    let mut states = [0u16; MAX_PLAN_GRASPS];
    for (s, g) in states.iter_mut().zip(&wire.grasps[..count]) {
        let g = GraspId::try_from(*g).map_err(|_| BadResponse("plan names a grasp outside the taxonomy"))?;
        *s = g.index() as u16;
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
    Ok(plan)
}

/// What a client asks of `P/plan`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanCall<'a> {
    /// The query.
    pub request: PlanRequest<'a>,
    /// 0 for the plan alone; k for the k best sequences.
    pub alternatives: usize,
    /// The policy to follow (alternatives are the model's).
    pub policy: Policy,
}

/// Up to [`MAX_ALTERNATIVES`] plans, best first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alternatives {
    count: usize,
    plans: [Plan; MAX_ALTERNATIVES],
}

impl Alternatives {
    /// The plans found, best first (one for a plan; none when alternatives were asked
    /// and no sequence exists).
    pub fn plans(&self) -> &[Plan] {
        &self.plans[..self.count]
    }

    /// The best plan (the unreachable plan when there is none).
    pub fn best(&self) -> Plan {
        self.plans().first().copied().unwrap_or(Plan::UNREACHABLE)
    }
}

impl Call for PlanEndpoint {
    type Args<'a> = PlanCall<'a>;
    type Output = Alternatives;

    fn precheck(args: &PlanCall<'_>, size: CatalogSize) -> Result<(), Refusal> {
        let r = &args.request;
        if r.excluded.len() > MAX_EXCLUDED
            || r.avoided.len() > MAX_AVOIDED
            || args.alternatives > MAX_ALTERNATIVES
        {
            return r.check(size, args.alternatives).map_err(Refusal::Plan);
        }
        Ok(())
    }

    fn fill(args: &PlanCall<'_>, r: &mut WirePlanRequest) {
        let q = &args.request;
        r.object = q.object.0;
        r.from = u32::from(q.from.get());
        r.to = u32::from(q.to.get());
        r.horizon = q.horizon.map_or(0, |h| u32::try_from(h).unwrap_or(u32::MAX));
        r.alternatives = args.alternatives as u32;
        r.policy = args.policy.code();
        r.excluded_count = q.excluded.len() as u32;
        for (slot, (a, b)) in r.excluded.iter_mut().zip(q.excluded) {
            *slot = [u32::from(a.get()), u32::from(b.get())];
        }
        r.avoided_count = q.avoided.len() as u32;
        for (slot, g) in r.avoided.iter_mut().zip(q.avoided) {
            *slot = u32::from(g.get());
        }
    }

    fn read(args: &PlanCall<'_>, r: &WirePlanResponse) -> Result<Alternatives, BadResponse> {
        let count = r.plan_count as usize;
        let fits = if args.alternatives == 0 {
            count == 1
        } else {
            count <= args.alternatives
        };
        if count > MAX_ALTERNATIVES || !fits {
            return Err(BadResponse("unexpected number of plans"));
        }
        let mut out = Alternatives {
            count,
            plans: [Plan::UNREACHABLE; MAX_ALTERNATIVES],
        };
        for (slot, wire) in out.plans.iter_mut().zip(&r.plans[..count]) {
            *slot = read_plan(wire)?;
        }
        Ok(out)
    }

    fn refusal(args: &PlanCall<'_>, rejection: Rejection, size: CatalogSize) -> Refusal {
        Refusal::matching(rejection, args.request.check(size, args.alternatives).err())
    }
}
