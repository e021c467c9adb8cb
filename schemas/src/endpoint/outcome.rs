//! `P/outcome`: an executed transition, for the daemon's learner.

use super::{Call, Endpoint, check_header, grasp, object};
use crate::codes::{field, kind};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{ActionSequence, CatalogSize, FoldError, MAX_SEQUENCE_ACTIONS, Outcome};

/// An outcome as a client reports it: the trial and, optionally, the action sequence
/// it executed (`None`: the one the plan named).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReportedOutcome {
    /// The trial.
    pub outcome: Outcome,
    /// The actions executed, if the executor says.
    pub actions: Option<ActionSequence>,
}

impl From<Outcome> for ReportedOutcome {
    fn from(outcome: Outcome) -> ReportedOutcome {
        ReportedOutcome {
            outcome,
            actions: None,
        }
    }
}

/// An executed transition attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.OutcomeRequest.v2")]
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
    /// The action sequence executed: action codes (PROTOCOL.md "Actions"), then
    /// zeros; all zeros = the sequence the plan named.
    pub actions: [u8; MAX_SEQUENCE_ACTIONS],
    /// 0.
    pub _reserved: u32,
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
pub fn decode(request: &WireOutcomeRequest) -> Result<ReportedOutcome, Rejection> {
    check_header(&request.header)?;
    let success = match request.success {
        0 => false,
        1 => true,
        _ => return Err(Rejection::invalid(field::SUCCESS, 0)),
    };
    if request._reserved != 0 {
        return Err(Rejection::invalid(field::RESERVED, 0));
    }
    let outcome = Outcome {
        object: object(request.object)?,
        from: grasp(request.from, field::FROM, 0)?,
        to: grasp(request.to, field::TO, 0)?,
        success,
    };
    let actions =
        super::plan::read_actions(&request.actions).map_err(|_| Rejection::invalid(field::ACTIONS, 0))?;
    Ok(ReportedOutcome {
        outcome,
        actions: (!actions.is_empty()).then_some(actions),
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
            FoldError::Candidate { .. } | FoldError::Sequence { .. } => Rejection::invalid(field::ACTIONS, 0),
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
    type Args<'a> = ReportedOutcome;
    type Output = ();
    const AFTER_THE_LOG: bool = true;

    fn fill(reported: &ReportedOutcome, r: &mut WireOutcomeRequest) {
        let o = &reported.outcome;
        r.object = u32::from(o.object.0);
        r.from = u32::from(o.from.get());
        r.to = u32::from(o.to.get());
        r.success = u32::from(o.success);
        r.actions = reported.actions.unwrap_or(ActionSequence::EMPTY).padded();
    }

    fn read(_: &ReportedOutcome, _: &WireOutcomeResponse) -> Result<(), BadResponse> {
        Ok(())
    }

    fn refusal(reported: &ReportedOutcome, rejection: Rejection, size: CatalogSize) -> Refusal {
        let o = &reported.outcome;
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
