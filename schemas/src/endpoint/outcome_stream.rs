//! `P/outcome-stream`: outcomes sent without waiting for each answer, for clients that
//! report as fast as trials happen (a simulation farm, a robot's executor replaying its
//! trials).
//!
//! A stream is a client's run of outcomes numbered 1, 2, 3, ... (its stream sequence).
//! The client sends them in batches of up to [`MAX_STREAM_BATCH`], several batches in
//! flight at once (up to the service's requests per client); each batch is answered
//! once the learner has logged (and, with `fsync`, synced) and folded every outcome
//! in it, with the highest stream sequence that is now acknowledged (the watermark).
//! A batch with one bad outcome is refused whole, naming the outcome (`bad_index`):
//! nothing of it is folded, so a refusal never leaves half a batch behind. A batch the
//! learner's queue cannot take is answered busy and the client sends it again: never
//! dropped silently.

use crate::codes::field;
use crate::contract::{Call, Endpoint};
use crate::endpoint::outcome::{OutcomeEndpoint, ReportedOutcome, WireOutcomeRequest};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::layout::TypeLayout;
use crate::rejection::{BadResponse, Refusal, Rejection};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::{CatalogSize, MAX_SEQUENCE_ACTIONS};

/// Most outcomes one stream request carries.
pub const MAX_STREAM_BATCH: usize = 64;

/// One outcome of a stream batch: the fields of [`WireOutcomeRequest`] without its
/// header, checked the same way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.StreamedOutcome.v1")]
#[repr(C)]
pub struct WireStreamedOutcome {
    /// Object class index.
    pub object: u32,
    /// Grasp before the attempt.
    pub from: u32,
    /// Grasp aimed at.
    pub to: u32,
    /// 1 = reached `to`, 0 = failed.
    pub success: u32,
    /// The action sequence executed (all zeros: the one the plan named).
    pub actions: [u8; MAX_SEQUENCE_ACTIONS],
    /// The pose class before, from 1 (0 = not named).
    pub from_pose: u16,
    /// The pose class after (0 = not named).
    pub to_pose: u16,
}

/// A batch of a stream's outcomes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.OutcomeStreamRequest.v1")]
#[repr(C)]
pub struct WireOutcomeStreamRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// The stream sequence of `outcomes[0]` (from 1); the others follow it.
    pub first: u64,
    /// Outcomes in the batch, 1..=[`MAX_STREAM_BATCH`].
    pub count: u32,
    /// 0.
    pub _reserved: u32,
    /// The outcomes; entries past `count` are ignored.
    pub outcomes: [WireStreamedOutcome; MAX_STREAM_BATCH],
}

impl Default for WireOutcomeStreamRequest {
    fn default() -> Self {
        Zeroable::zeroed()
    }
}

/// A batch acknowledged: logged and folded, `header.generation` the first generation
/// that includes all of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.OutcomeStreamResponse.v1")]
#[repr(C)]
pub struct WireOutcomeStreamResponse {
    /// Sequence, generation, status (a refusal's `bad_index` is the outcome's place in
    /// the batch).
    pub header: ResponseHeader,
    /// The stream sequence of the batch's last outcome: every outcome up to it is
    /// acknowledged (the batches of one client are taken in order).
    pub acked_through: u64,
    /// Events waiting in the learner's queue when the batch was answered.
    pub queue_depth: u32,
    /// 0.
    pub _reserved: u32,
}

headed!(WireRequest, RequestHeader: WireOutcomeStreamRequest);
headed!(WireResponse, ResponseHeader: WireOutcomeStreamResponse);

/// Batches of streamed outcomes for the learner.
#[derive(Debug, Clone, Copy)]
pub struct OutcomeStreamEndpoint;

impl Endpoint for OutcomeStreamEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireOutcomeStreamRequest { header, first, count, _reserved, outcomes }),
            crate::wire_layout!(WireStreamedOutcome { object, from, to, success, actions, from_pose, to_pose }),
            crate::wire_layout!(WireOutcomeStreamResponse { header, acked_through, queue_depth, _reserved }),
        ]
    }
    type Request = WireOutcomeStreamRequest;
    type Response = WireOutcomeStreamResponse;
    const SUFFIX: &'static str = "outcome-stream";
    const KIND: u32 = 15;
    const NAME: &'static str = "outcome-stream";
}

impl WireStreamedOutcome {
    /// The same fields as a single outcome's request, to be checked as one.
    pub fn as_request(&self) -> WireOutcomeRequest {
        WireOutcomeRequest {
            header: RequestHeader::new(0),
            object: self.object,
            from: self.from,
            to: self.to,
            success: self.success,
            actions: self.actions,
            from_pose: self.from_pose,
            to_pose: self.to_pose,
        }
    }

    /// The wire form of a reported outcome.
    pub fn of(reported: &ReportedOutcome) -> WireStreamedOutcome {
        let mut r = WireOutcomeRequest::default();
        <OutcomeEndpoint as Call>::fill(reported, &mut r);
        WireStreamedOutcome {
            object: r.object,
            from: r.from,
            to: r.to,
            success: r.success,
            actions: r.actions,
            from_pose: r.from_pose,
            to_pose: r.to_pose,
        }
    }
}

/// Checks a batch's own fields: the header, the reserved word, `count` within
/// 1..=[`MAX_STREAM_BATCH`] and a first stream sequence of at least 1. Each outcome is
/// then checked as [`crate::endpoint::outcome::decode`] checks one, its place in the
/// batch as the refusal's index.
///
/// # Real-time
/// No allocation.
pub fn decode_batch(request: &WireOutcomeStreamRequest) -> Result<&[WireStreamedOutcome], Rejection> {
    crate::decode::check_header(&request.header)?;
    if request._reserved != 0 {
        return Err(Rejection::invalid(field::RESERVED, 0));
    }
    let count = request.count as usize;
    if !(1..=MAX_STREAM_BATCH).contains(&count) {
        return Err(Rejection::invalid(field::OUTCOME_COUNT, 0));
    }
    if request.first == 0 || request.first.checked_add(request.count as u64).is_none() {
        return Err(Rejection::invalid(field::SEQUENCE, 0));
    }
    Ok(&request.outcomes[..count])
}

/// Writes what a batch's answer reports besides its header.
///
/// # Real-time
/// No allocation.
pub fn write_response(queue_depth: u32, request: Option<&WireOutcomeStreamRequest>, out: &mut WireOutcomeStreamResponse) {
    out.queue_depth = queue_depth;
    out.acked_through = request.map_or(0, |r| r.first + u64::from(r.count) - 1);
}

/// What a stream sends in one request.
#[derive(Debug, Clone, Copy)]
pub struct StreamBatch<'a> {
    /// The stream sequence of `outcomes[0]`.
    pub first: u64,
    /// 1..=[`MAX_STREAM_BATCH`] outcomes.
    pub outcomes: &'a [ReportedOutcome],
}

impl Call for OutcomeStreamEndpoint {
    type Args<'a> = StreamBatch<'a>;
    /// The watermark: every stream sequence up to it is acknowledged.
    type Output = u64;
    const AFTER_THE_LOG: bool = true;

    fn precheck(batch: &StreamBatch<'_>, size: CatalogSize) -> Result<(), Refusal> {
        if !(1..=MAX_STREAM_BATCH).contains(&batch.outcomes.len()) || batch.first == 0 {
            return Err(Refusal::Contract(Rejection::invalid(field::OUTCOME_COUNT, 0)));
        }
        for reported in batch.outcomes {
            <OutcomeEndpoint as Call>::precheck(reported, size)?;
        }
        Ok(())
    }

    fn fill(batch: &StreamBatch<'_>, r: &mut WireOutcomeStreamRequest) {
        r.first = batch.first;
        let n = batch.outcomes.len().min(MAX_STREAM_BATCH);
        r.count = n as u32;
        for (slot, reported) in r.outcomes.iter_mut().zip(&batch.outcomes[..n]) {
            *slot = WireStreamedOutcome::of(reported);
        }
    }

    fn read(batch: &StreamBatch<'_>, response: &WireOutcomeStreamResponse) -> Result<u64, BadResponse> {
        let last = batch.first + batch.outcomes.len() as u64 - 1;
        if response.acked_through != last {
            return Err(BadResponse("acked_through is not the batch's last stream sequence"));
        }
        Ok(last)
    }

    /// The refusal of the outcome `bad_index` names, in the words a single outcome's
    /// refusal has; about the batch itself, the bare rejection.
    fn refusal(batch: &StreamBatch<'_>, rejection: Rejection, size: CatalogSize) -> Refusal {
        match batch.outcomes.get(rejection.index as usize) {
            Some(reported) if !matches!(rejection.field, field::OUTCOME_COUNT | field::SEQUENCE | field::RESERVED) => {
                <OutcomeEndpoint as Call>::refusal(reported, Rejection { index: 0, ..rejection }, size)
            }
            _ => Refusal::Contract(rejection),
        }
    }
}
