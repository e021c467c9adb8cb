//! `P/outcome`: an executed transition, for the daemon's learner.

use super::{Call, Endpoint, check_header, grasp, object};
use crate::codes::{field, kind};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{CatalogSize, FoldError, Outcome};

/// An executed transition attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.OutcomeRequest.v1")]
#[repr(C)]
pub struct WireOutcomeRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Object class index.
    pub object: u32,
    /// Grasp before the attempt.
    pub from: u32,
    /// Grasp aimed at.
    pub to: u32,
    /// 1 = reached `to`, 0 = failed; anything else is invalid.
    pub success: u32,
}

/// The event was taken: `header.generation` is the first generation that includes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.OutcomeResponse.v1")]
#[repr(C)]
pub struct WireOutcomeResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Events waiting in the learner's queue when this one was answered.
    pub queue_depth: u32,
    /// 0.
    pub _reserved: u32,
}

headed!(WireRequest, RequestHeader: WireOutcomeRequest);
headed!(WireResponse, ResponseHeader: WireOutcomeResponse);

/// Outcome events for the learner.
#[derive(Debug, Clone, Copy)]
pub struct OutcomeEndpoint;

impl Endpoint for OutcomeEndpoint {
    type Request = WireOutcomeRequest;
    type Response = WireOutcomeResponse;
    const SUFFIX: &'static str = "outcome";
    const KIND: u32 = kind::OUTCOME;
}

/// Decodes an outcome event, checking its structure (whether the catalog has the
/// object and grasps, and that it is not a stay, is the planner's to say:
/// [`Outcome::check`]).
///
/// # Real-time
/// No allocation.
pub fn decode(request: &WireOutcomeRequest) -> Result<Outcome, Rejection> {
    check_header(&request.header)?;
    let success = match request.success {
        0 => false,
        1 => true,
        _ => return Err(Rejection::invalid(field::SUCCESS, 0)),
    };
    Ok(Outcome {
        object: object(request.object)?,
        from: grasp(request.from, field::FROM, 0)?,
        to: grasp(request.to, field::TO, 0)?,
        success,
    })
}

impl From<FoldError> for Rejection {
    fn from(e: FoldError) -> Rejection {
        match e {
            FoldError::Object(_) => Rejection::invalid(field::OBJECT, 0),
            FoldError::From(_) | FoldError::FromNotHeld { .. } => Rejection::invalid(field::FROM, 0),
            FoldError::To(_) | FoldError::ToNotHeld { .. } | FoldError::SameGrasp(_) => {
                Rejection::invalid(field::TO, 0)
            }
            FoldError::Counts { .. } => Rejection::invalid(field::SUCCESS, 0),
        }
    }
}

/// Writes what an outcome's answer reports besides its header.
///
/// # Real-time
/// No allocation.
pub fn write_response(queue_depth: u32, out: &mut WireOutcomeResponse) {
    out.queue_depth = queue_depth;
}

impl Call for OutcomeEndpoint {
    type Args<'a> = Outcome;
    type Output = ();
    const AFTER_THE_LOG: bool = true;

    fn fill(o: &Outcome, r: &mut WireOutcomeRequest) {
        r.object = u32::from(o.object.0);
        r.from = u32::from(o.from.get());
        r.to = u32::from(o.to.get());
        r.success = u32::from(o.success);
    }

    fn read(_: &Outcome, _: &WireOutcomeResponse) -> Result<(), BadResponse> {
        Ok(())
    }

    fn refusal(o: &Outcome, rejection: Rejection, size: CatalogSize) -> Refusal {
        // From or to refused although in the taxonomy and different: the only
        // remaining reason is that the object's class cannot be held in it.
        let not_held = match (rejection.status, rejection.field) {
            (crate::status::INVALID_FIELD, field::FROM) => Some(FoldError::FromNotHeld {
                object: o.object,
                grasp: o.from,
            }),
            (crate::status::INVALID_FIELD, field::TO) => Some(FoldError::ToNotHeld {
                object: o.object,
                grasp: o.to,
            }),
            _ => None,
        };
        let core = o.check(size).err().or(not_held);
        Refusal::matching(rejection, core)
    }
}
