//! `P/posed-alternatives`: the k best distinct sequences over the augmented model
//! (grasp, pose). Its own endpoint, served by the daemon's alternatives thread, not
//! the request thread: Yen's search over up to 792 states takes milliseconds (about
//! 6 ms for 16 at 792 states, BENCHMARKS.md), which would hold up every plan queued
//! behind it.
//!
//! The request is a posed plan request (its header is this request's header) and how
//! many sequences; its policy must be the model's (0): alternatives rank the model's
//! sequences, the demonstrated policy gives one walk.

use super::posed_plan::{
    PosedQuery, WirePosedPlan, WirePosedPlanRequest, fill_posed, posed_refusal, precheck_posed,
    read_posed_route, write_posed_plan,
};
use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::codes::{MAX_ALTERNATIVES, field};
use crate::endpoint::plan::Policy;
use crate::header::{RequestHeader, ResponseHeader, WireRequest, headed};
use crate::rejection::{BadResponse, Refusal, Rejection};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{CatalogSize, Plan, PlanError, PosedModel, PosedRequest};

/// A posed alternatives request: a posed plan request and how many sequences.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.PosedAlternativesRequest.v1")]
#[repr(C)]
pub struct WirePosedAlternativesRequest {
    /// The query; its header is this request's, its `policy` must be 0 (the model's).
    pub query: WirePosedPlanRequest,
    /// How many sequences (1..=16).
    pub alternatives: u32,
    /// 0.
    pub _reserved: u32,
}

impl WireRequest for WirePosedAlternativesRequest {
    fn header(&self) -> &RequestHeader {
        &self.query.header
    }
    fn header_mut(&mut self) -> &mut RequestHeader {
        &mut self.query.header
    }
}

/// The posed alternatives, best first.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.PosedAlternativesResponse.v1")]
#[repr(C)]
pub struct WirePosedAlternativesResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// The object class's pose classes (every pose in `plans` is at most this).
    pub pose_classes: u32,
    /// The pose class (1-based) the start was taken in.
    pub from_pose: u32,
    /// Sequences in `plans` (0 when none reaches the task; fewer than asked when
    /// fewer exist).
    pub plan_count: u32,
    /// 0.
    pub _reserved: u32,
    /// The sequences, `plans[..plan_count]`, then zeros.
    pub plans: [WirePosedPlan; MAX_ALTERNATIVES],
}

headed!(WireResponse, ResponseHeader: WirePosedAlternativesResponse);

/// The k best sequences over the augmented model.
#[derive(Debug, Clone, Copy)]
pub struct PosedAlternativesEndpoint;

impl Endpoint for PosedAlternativesEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WirePosedAlternativesRequest { query, alternatives, _reserved }),
            crate::wire_layout!(WirePosedAlternativesResponse { header, pose_classes, from_pose, plan_count, _reserved, plans }),
        ]
    }
    type Request = WirePosedAlternativesRequest;
    type Response = WirePosedAlternativesResponse;
    const SUFFIX: &'static str = "posed-alternatives";
    const KIND: u32 = 13;
    const NAME: &'static str = "posed-alternatives";
}

/// Decodes a posed alternatives request: the posed plan request's checks
/// ([`super::posed_plan::decode`]), its policy the model's, and the count within 1..=16.
///
/// # Real-time
/// No allocation: fixed arrays.
pub fn decode(request: &WirePosedAlternativesRequest) -> Result<(PosedQuery, usize), Rejection> {
    let query = super::posed_plan::decode(&request.query)?;
    if request._reserved != 0 {
        return Err(Rejection::invalid(field::RESERVED, 0));
    }
    if query.policy() != Policy::Model {
        return Err(Rejection::invalid(field::POLICY, 0));
    }
    let k = request.alternatives as usize;
    if !(1..=MAX_ALTERNATIVES).contains(&k) {
        return Err(Rejection::from(PlanError::Alternatives(k)));
    }
    Ok((query, k))
}

/// Writes the sequences of `model` (their states its indices), best first.
///
/// # Real-time
/// No allocation.
pub fn write_posed_alternatives(plans: &[Plan], model: &PosedModel, out: &mut WirePosedAlternativesResponse) {
    for (plan, slot) in plans.iter().zip(out.plans.iter_mut()) {
        write_posed_plan(plan, model, slot);
    }
    out.plan_count = plans.len().min(MAX_ALTERNATIVES) as u32;
}

/// Up to [`MAX_ALTERNATIVES`] posed sequences, best first, as a client reads them:
/// `Copy`, no allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosedAlternatives {
    count: usize,
    routes: [super::posed_plan::PosedRoute; MAX_ALTERNATIVES],
}

impl PosedAlternatives {
    /// The sequences found, best first (none when no sequence reaches the task).
    pub fn routes(&self) -> &[super::posed_plan::PosedRoute] {
        &self.routes[..self.count]
    }
}

/// Reads the alternatives the daemon wrote, checking every field.
pub fn read_posed_alternatives(r: &WirePosedAlternativesResponse) -> Result<PosedAlternatives, BadResponse> {
    let count = r.plan_count as usize;
    if count > MAX_ALTERNATIVES {
        return Err(BadResponse("more alternatives than the contract allows"));
    }
    if r._reserved != 0 {
        return Err(BadResponse("reserved word is not zero"));
    }
    let first = read_posed_route(r.pose_classes, r.from_pose, &r.plans[0])?;
    let mut routes = [first; MAX_ALTERNATIVES];
    for (k, (route, wire)) in routes.iter_mut().zip(&r.plans).enumerate() {
        if k < count {
            *route = read_posed_route(r.pose_classes, r.from_pose, wire)?;
            if route.is_unreachable() {
                return Err(BadResponse("an alternative is unreachable"));
            }
        } else if *wire != WirePosedPlan::zeroed() {
            return Err(BadResponse("alternatives past the count"));
        }
    }
    Ok(PosedAlternatives { count, routes })
}

/// A posed alternatives call: the request and how many sequences.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosedAlternativesCall<'a> {
    /// The query.
    pub request: PosedRequest<'a>,
    /// How many sequences (1..=16).
    pub alternatives: usize,
}

impl Call for PosedAlternativesEndpoint {
    type Args<'a> = PosedAlternativesCall<'a>;
    type Output = PosedAlternatives;

    fn precheck(call: &PosedAlternativesCall<'_>, size: CatalogSize) -> Result<(), Refusal> {
        if !(1..=MAX_ALTERNATIVES).contains(&call.alternatives) {
            return Err(Refusal::Plan(PlanError::Alternatives(call.alternatives)));
        }
        precheck_posed(&call.request, size)
    }

    fn fill(call: &PosedAlternativesCall<'_>, r: &mut WirePosedAlternativesRequest) {
        fill_posed(&call.request, Policy::Model, &mut r.query);
        r.alternatives = call.alternatives as u32;
    }

    fn read(
        _: &PosedAlternativesCall<'_>,
        r: &WirePosedAlternativesResponse,
    ) -> Result<PosedAlternatives, BadResponse> {
        read_posed_alternatives(r)
    }

    fn refusal(call: &PosedAlternativesCall<'_>, rejection: Rejection, size: CatalogSize) -> Refusal {
        if rejection.field == field::ALTERNATIVES {
            return Refusal::matching(rejection, Some(PlanError::Alternatives(call.alternatives)));
        }
        posed_refusal(&call.request, rejection, size)
    }
}
