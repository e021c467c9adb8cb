//! `P/demonstration`: a human demonstration, for the daemon's learner.

use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::decode::{check_header, grasp, object};
use crate::codes::{MAX_PLAN_GRASPS, field};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{CatalogSize, Demonstration, DemonstrationError, GraspId, ObjectId};

/// A human demonstration: the grasps a person went through with an object, first to
/// last; the last is the task grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.DemonstrationRequest.v1")]
#[repr(C)]
pub struct WireDemonstrationRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Object class index.
    pub object: u32,
    /// Entries used in `grasps`, 2..=MAX_PLAN_GRASPS.
    pub grasp_count: u32,
    /// Grasp ids (1-33), `grasps[..grasp_count]`; none repeats the one before it and
    /// the last does not appear earlier.
    pub grasps: [u32; MAX_PLAN_GRASPS],
    /// 0.
    pub _reserved: u32,
}

impl Default for WireDemonstrationRequest {
    fn default() -> Self {
        WireDemonstrationRequest {
            header: RequestHeader::new(0),
            ..Zeroable::zeroed()
        }
    }
}

/// The demonstration was taken: `header.generation` is the first generation whose
/// demonstrated policy includes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.DemonstrationResponse.v1")]
#[repr(C)]
pub struct WireDemonstrationResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Events waiting in the learner's queue when this one was answered.
    pub queue_depth: u32,
    /// Transitions counted (grasp_count - 1), 0 if refused.
    pub transitions: u32,
}

headed!(WireRequest, RequestHeader: WireDemonstrationRequest);
headed!(WireResponse, ResponseHeader: WireDemonstrationResponse);

/// Human demonstrations for the learner.
#[derive(Debug, Clone, Copy)]
pub struct DemonstrationEndpoint;

impl Endpoint for DemonstrationEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireDemonstrationRequest { header, object, grasp_count, grasps, _reserved }),
            crate::wire_layout!(WireDemonstrationResponse { header, queue_depth, transitions }),
        ]
    }
    type Request = WireDemonstrationRequest;
    type Response = WireDemonstrationResponse;
    const SUFFIX: &'static str = "demonstration";
    const KIND: u32 = 7;
    const NAME: &'static str = "demonstration";
}

/// A demonstration as the daemon decoded it: the object and the grasps (structure
/// checked; its shape and catalog are the planner's to judge:
/// [`inhand_policies::Planner::check_demonstration`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DemonstrationQuery {
    /// Object class.
    pub object: ObjectId,
    grasps: [GraspId; MAX_PLAN_GRASPS],
    len: usize,
}

impl DemonstrationQuery {
    /// The grasps, first to last.
    pub fn sequence(&self) -> &[GraspId] {
        &self.grasps[..self.len]
    }
}

/// Decodes a demonstration event, checking its structure: version and reserved
/// words, the count within the array, grasp ids.
///
/// # Real-time
/// No allocation: a fixed array.
pub fn decode(request: &WireDemonstrationRequest) -> Result<DemonstrationQuery, Rejection> {
    check_header(&request.header)?;
    if request._reserved != 0 {
        return Err(Rejection::invalid(field::RESERVED, 0));
    }
    let object = object(request.object)?;
    let len = request.grasp_count as usize;
    if len > MAX_PLAN_GRASPS {
        return Err(Rejection::capacity(field::GRASP_COUNT));
    }
    let mut query = DemonstrationQuery {
        object,
        grasps: [inhand_policies::grasp_id!(1); MAX_PLAN_GRASPS],
        len,
    };
    for (i, g) in request.grasps[..len].iter().enumerate() {
        query.grasps[i] = grasp(*g, field::GRASPS, i)?;
    }
    Ok(query)
}

impl From<DemonstrationError> for Rejection {
    fn from(e: DemonstrationError) -> Rejection {
        match e {
            DemonstrationError::Grasp { index, .. }
            | DemonstrationError::Repeated { index, .. }
            | DemonstrationError::TaskBeforeEnd { index, .. }
            | DemonstrationError::NotHeld { index, .. } => Rejection::invalid(field::GRASPS, index),
            DemonstrationError::Object(_) => Rejection::invalid(field::OBJECT, 0),
            DemonstrationError::Length { len, .. } if len > MAX_PLAN_GRASPS => {
                Rejection::capacity(field::GRASP_COUNT)
            }
            DemonstrationError::Length { .. } | DemonstrationError::Count => {
                Rejection::invalid(field::GRASP_COUNT, 0)
            }
        }
    }
}

/// Writes what a demonstration's answer reports besides its header: the queue depth,
/// and the transitions counted when it was taken.
///
/// # Real-time
/// No allocation.
pub fn write_response(
    queue_depth: u32,
    taken: Option<&WireDemonstrationRequest>,
    out: &mut WireDemonstrationResponse,
) {
    out.queue_depth = queue_depth;
    // Validated when taken: 2..=MAX_PLAN_GRASPS grasps.
    out.transitions = taken.map_or(0, |r| r.grasp_count.saturating_sub(1));
}

/// What a client demonstrates: an object and the grasps, first to last.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DemonstrationCall<'a> {
    /// The object class handled.
    pub object: ObjectId,
    /// The grasps a person went through (the last is the task grasp).
    pub sequence: &'a [GraspId],
}

impl DemonstrationCall<'_> {
    fn check(&self, size: CatalogSize) -> Result<(), DemonstrationError> {
        Demonstration::new(self.object, self.sequence)?.check(size)
    }
}

impl Call for DemonstrationEndpoint {
    type Args<'a> = DemonstrationCall<'a>;
    /// The transitions counted.
    type Output = usize;
    const AFTER_THE_LOG: bool = true;

    fn precheck(args: &DemonstrationCall<'_>, size: CatalogSize) -> Result<(), Refusal> {
        if args.sequence.len() > MAX_PLAN_GRASPS {
            return args.check(size).map_err(Refusal::Demonstration);
        }
        Ok(())
    }

    fn fill(args: &DemonstrationCall<'_>, r: &mut WireDemonstrationRequest) {
        r.object = args.object.0;
        r.grasp_count = args.sequence.len() as u32;
        for (slot, g) in r.grasps.iter_mut().zip(args.sequence) {
            *slot = u32::from(g.get());
        }
    }

    fn read(args: &DemonstrationCall<'_>, r: &WireDemonstrationResponse) -> Result<usize, BadResponse> {
        let expected = args.sequence.len().saturating_sub(1);
        if r.transitions as usize != expected {
            return Err(BadResponse("the daemon counted another number of transitions"));
        }
        Ok(expected)
    }

    fn refusal(args: &DemonstrationCall<'_>, rejection: Rejection, size: CatalogSize) -> Refusal {
        // A grasp refused although it is in the taxonomy and the sequence is well
        // formed: the only remaining reason is that the class cannot be held in it.
        let core = args.check(size).err().or_else(|| {
            let index = rejection.index as usize;
            (rejection.status == crate::status::INVALID_FIELD && rejection.field == field::GRASPS)
                .then(|| args.sequence.get(index))
                .flatten()
                .map(|&grasp| DemonstrationError::NotHeld { index, grasp })
        });
        Refusal::matching(rejection, core)
    }
}
