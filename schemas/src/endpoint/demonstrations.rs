//! `P/demonstrations`: one object's demonstrated choices.

use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::decode::{check_header, object};
use crate::codes::{GRASPS, field};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection};
use crate::settings::ServiceSettings;
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{CatalogSize, DemonstrationCounts, DemonstrationError, ObjectId};

/// Cells of one object's demonstration counts: tasks x states x actions.
pub const DEMONSTRATION_CELLS: usize = GRASPS * GRASPS * GRASPS;

/// The layout of [`WireDemonstrationsResponse::counts`].
const LAYOUT: CatalogSize = CatalogSize {
    grasps: GRASPS,
    objects: 1,
};

/// Ask for one object's demonstration counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.DemonstrationsRequest.v1")]
#[repr(C)]
pub struct WireDemonstrationsRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Object class index.
    pub object: u32,
    /// 0.
    pub _reserved: u32,
}

/// One object's demonstrated choices and the weight of the policy they update.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.DemonstrationsResponse.v1")]
#[repr(C)]
pub struct WireDemonstrationsResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// The object class index asked for.
    pub object: u32,
    /// [`GRASPS`].
    pub grasp_count: u32,
    /// h of eq. 4.23: the Algorithm 1 policy's weight in imaginary demonstrations.
    pub policy_prior_weight: f64,
    /// Demonstrated transitions counted for this object.
    pub transitions: u64,
    /// counts[(task * GRASPS + state) * GRASPS + action], 0-based grasp indices
    /// ([`CatalogSize::choice_cell`]): how often a human in `state`, on the way to
    /// `task`, went to `action` (saturating at u32::MAX).
    pub counts: [u32; DEMONSTRATION_CELLS],
    /// 0 (the padding the size always had, now written out).
    pub _reserved: u32,
}

headed!(WireRequest, RequestHeader: WireDemonstrationsRequest);
headed!(WireResponse, ResponseHeader: WireDemonstrationsResponse);

/// One object's demonstration counts (large and rare: one in flight).
#[derive(Debug, Clone, Copy)]
pub struct DemonstrationsEndpoint;

impl Endpoint for DemonstrationsEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireDemonstrationsRequest { header, object, _reserved }),
            crate::wire_layout!(WireDemonstrationsResponse { header, object, grasp_count, policy_prior_weight, transitions, counts, _reserved }),
        ]
    }
    type Request = WireDemonstrationsRequest;
    type Response = WireDemonstrationsResponse;
    const SUFFIX: &'static str = "demonstrations";
    const KIND: u32 = 8;
    const NAME: &'static str = "demonstrations";
    fn active_requests(_: ServiceSettings) -> usize {
        1
    }
}

/// Decodes a request for an object's demonstration counts (structure checked).
pub fn decode(request: &WireDemonstrationsRequest) -> Result<ObjectId, Rejection> {
    check_header(&request.header)?;
    if request._reserved != 0 {
        return Err(Rejection::invalid(field::RESERVED, 0));
    }
    object(request.object)
}

/// Writes one object's counts and the policy's prior weight.
///
/// # Real-time
/// No allocation: the counts table is walked in place.
pub fn write_counts(
    object: ObjectId,
    counts: &DemonstrationCounts,
    weight: f64,
    out: &mut WireDemonstrationsResponse,
) {
    out.object = object.0;
    out.grasp_count = GRASPS as u32;
    out.policy_prior_weight = weight;
    out.transitions = counts.transitions();
    for (state, task, action, count) in counts.entries() {
        if let Some(cell) = LAYOUT.choice_cell(state, task, action) {
            out.counts[cell] = u32::try_from(count).unwrap_or(u32::MAX);
        }
    }
}

/// One object's demonstrations as the daemon holds them.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstrations {
    /// h of eq. 4.23.
    pub policy_prior_weight: f64,
    /// The demonstrated choices.
    pub counts: DemonstrationCounts,
}

impl Call for DemonstrationsEndpoint {
    type Args<'a> = ObjectId;
    type Output = Demonstrations;

    fn fill(object: &ObjectId, r: &mut WireDemonstrationsRequest) {
        r.object = object.0;
    }

    fn read(object: &ObjectId, r: &WireDemonstrationsResponse) -> Result<Demonstrations, BadResponse> {
        let weight = r.policy_prior_weight;
        if r.object != object.0
            || r.grasp_count as usize != GRASPS
            || !(weight > 0.0 && weight <= 1e9)
        {
            return Err(BadResponse("demonstration counts out of range"));
        }
        let mut counts = DemonstrationCounts::new(GRASPS);
        for (cell, &c) in r.counts.iter().enumerate().filter(|(_, c)| **c > 0) {
            let Some((state, task, action)) = LAYOUT.choice_at(cell) else {
                continue;
            };
            if state == task || state == action {
                return Err(BadResponse("a demonstration count stays in a grasp"));
            }
            counts.add(state, task, action, u64::from(c));
        }
        Ok(Demonstrations {
            policy_prior_weight: weight,
            counts,
        })
    }

    fn refusal(object: &ObjectId, rejection: Rejection, size: CatalogSize) -> Refusal {
        let core = (object.index() >= size.objects).then_some(DemonstrationError::Object(*object));
        Refusal::matching(rejection, core)
    }
}
