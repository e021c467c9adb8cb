//! `P/outcome`: an executed transition, for the daemon's learner.

use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::decode::{check_header, grasp, object};
use crate::codes::{field};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{
    ActionSequence, CatalogSize, FoldError, MAX_SEQUENCE_ACTIONS, Outcome, Rotation, RotationOutcome,
};

/// An outcome as a client reports it: the trial, optionally the action sequence it
/// executed (`None`: the one the plan named), and optionally the pose classes before
/// and after (0-based; `None`: not named).
///
/// With poses, `outcome.from == outcome.to` is a rotation (the grasp kept, the object
/// turned from one pose class to another); a grasp change keeps its pose class
/// (naming two different ones is refused) and counts for the grasp transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReportedOutcome {
    /// The trial.
    pub outcome: Outcome,
    /// The actions executed, if the executor says.
    pub actions: Option<ActionSequence>,
    /// The pose classes before and after, if the executor says.
    pub poses: Option<(usize, usize)>,
}

impl From<Outcome> for ReportedOutcome {
    fn from(outcome: Outcome) -> ReportedOutcome {
        ReportedOutcome {
            outcome,
            actions: None,
            poses: None,
        }
    }
}

impl ReportedOutcome {
    /// The rotation it reports, if it keeps its grasp and names two pose classes.
    pub fn rotation(&self) -> Option<RotationOutcome> {
        let o = &self.outcome;
        let (from, to) = self.poses?;
        (o.from == o.to).then_some(RotationOutcome {
            object: o.object,
            rotation: Rotation {
                grasp: o.from,
                from,
                to,
            },
            success: o.success,
        })
    }

    /// What the core says is wrong with it regardless of the object's pose classes
    /// (those are the server's to check): a stay, a grasp outside the taxonomy, a
    /// grasp change between two pose classes.
    pub fn check(&self, size: CatalogSize) -> Result<(), FoldError> {
        let o = &self.outcome;
        match (self.poses, o.from == o.to) {
            // A stay, as before poses (a command line names the missing poses itself).
            (None, _) => o.check(size),
            (Some((from_pose, to_pose)), true) => {
                if o.object.index() >= size.objects {
                    return Err(FoldError::Object(o.object));
                }
                if o.from.index() >= size.grasps {
                    return Err(FoldError::From(o.from));
                }
                if from_pose == to_pose {
                    return Err(FoldError::SamePose {
                        grasp: o.from,
                        pose: from_pose,
                    });
                }
                Ok(())
            }
            (Some((from_pose, to_pose)), false) => {
                o.check(size)?;
                if from_pose != to_pose {
                    return Err(FoldError::GraspAndPose {
                        from: o.from,
                        from_pose,
                        to: o.to,
                        to_pose,
                    });
                }
                Ok(())
            }
        }
    }
}

/// An executed transition attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.OutcomeRequest.v3")]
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
    /// The pose class before, numbered from 1 as the object's `poses` list them;
    /// 0 = not named (then `to_pose` is 0 too).
    pub from_pose: u16,
    /// The pose class after (0 = not named). With `from == to` the trial is a
    /// rotation and both are named and differ; a grasp change names the same class
    /// twice, or none.
    pub to_pose: u16,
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
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireOutcomeRequest { header, object, from, to, success, actions, from_pose, to_pose }),
            crate::wire_layout!(WireOutcomeResponse { header, queue_depth, _reserved }),
        ]
    }
    type Request = WireOutcomeRequest;
    type Response = WireOutcomeResponse;
    const SUFFIX: &'static str = "outcome";
    const KIND: u32 = 4;
    const NAME: &'static str = "outcome";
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
    let poses = match (request.from_pose, request.to_pose) {
        (0, 0) => None,
        (0, _) => return Err(Rejection::invalid(field::FROM_POSE, 0)),
        (_, 0) => return Err(Rejection::invalid(field::TO_POSE, 0)),
        (a, b) => Some((usize::from(a) - 1, usize::from(b) - 1)),
    };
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
        poses,
    })
}

impl From<FoldError> for Rejection {
    fn from(e: FoldError) -> Rejection {
        match e {
            FoldError::Object(_) => Rejection::invalid(field::OBJECT, 0),
            // Index 1: the object is known but retired.
            FoldError::Retired(_) => Rejection::invalid(field::OBJECT, 1),
            FoldError::From(_) | FoldError::FromNotHeld { .. } => Rejection::invalid(field::FROM, 0),
            FoldError::To(_) | FoldError::ToNotHeld { .. } | FoldError::SameGrasp(_) => {
                Rejection::invalid(field::TO, 0)
            }
            FoldError::Counts { .. } => Rejection::invalid(field::SUCCESS, 0),
            FoldError::Candidate { .. } | FoldError::Sequence { .. } => Rejection::invalid(field::ACTIONS, 0),
            FoldError::FromPose(_) | FoldError::RotationPoses(_) => Rejection::invalid(field::FROM_POSE, 0),
            FoldError::ToPose(_) | FoldError::SamePose { .. } | FoldError::GraspAndPose { .. } => {
                Rejection::invalid(field::TO_POSE, 0)
            }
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
        r.object = o.object.0;
        r.from = u32::from(o.from.get());
        r.to = u32::from(o.to.get());
        r.success = u32::from(o.success);
        r.actions = reported.actions.unwrap_or(ActionSequence::EMPTY).padded();
        // Pose classes past the wire's range are sent as the last number, which no
        // object has: refused as such.
        let number = |k: usize| u16::try_from(k + 1).unwrap_or(u16::MAX);
        (r.from_pose, r.to_pose) = reported.poses.map_or((0, 0), |(a, b)| (number(a), number(b)));
    }

    fn read(_: &ReportedOutcome, _: &WireOutcomeResponse) -> Result<(), BadResponse> {
        Ok(())
    }

    fn refusal(reported: &ReportedOutcome, rejection: Rejection, size: CatalogSize) -> Refusal {
        let o = &reported.outcome;
        if let Some((from_pose, to_pose)) = reported.poses {
            // What the client can tell without the object's pose classes, then what
            // the daemon's field says of them.
            let core = reported
                .check(size)
                .err()
                .or(match (rejection.status, rejection.field) {
                    (crate::status::INVALID_FIELD, field::FROM) if o.from == o.to => {
                        Some(FoldError::FromNotHeld {
                            object: o.object,
                            grasp: o.from,
                        })
                    }
                    (crate::status::INVALID_FIELD, field::FROM_POSE) => Some(FoldError::FromPose(from_pose)),
                    (crate::status::INVALID_FIELD, field::TO_POSE) => Some(FoldError::ToPose(to_pose)),
                    (crate::status::INVALID_FIELD, field::ACTIONS) => Some(FoldError::Sequence {
                        from: o.from,
                        to: o.to,
                    }),
                    _ => None,
                });
            if core.is_some() || o.from == o.to {
                return Refusal::matching(rejection, core);
            }
        }
        // From or to refused although in the taxonomy and different: the only
        // remaining reason is that the object's class cannot be held in it.
        let not_held = match (rejection.status, rejection.field) {
            (crate::status::INVALID_FIELD, field::OBJECT) if rejection.index == 1 => Some(FoldError::Retired(o.object)),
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
