//! `P/stats`: the daemon's statistics (its request carries nothing but a header, as
//! the model's does).

use crate::contract::{Call, Endpoint};
use crate::layout::TypeLayout;
use crate::decode::{check_header};
use crate::codes::{MAX_KINDS, status};
use crate::header::{RequestHeader, ResponseHeader, headed};
use crate::rejection::{BadResponse, Refusal, Rejection};
use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;
use inhand_policies::CatalogSize;

/// Ask for statistics, or for the model (same shape).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.InfoRequest.v1")]
#[repr(C)]
pub struct WireInfoRequest {
    /// Version and sequence.
    pub header: RequestHeader,
}

/// Latency percentiles of server-side processing, nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.Percentiles.v1")]
#[repr(C)]
pub struct WirePercentiles {
    /// Median.
    pub p50_ns: u64,
    /// 90th.
    pub p90_ns: u64,
    /// 99th.
    pub p99_ns: u64,
    /// 99.9th.
    pub p999_ns: u64,
    /// Largest.
    pub max_ns: u64,
}

/// The daemon's statistics.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Pod, Zeroable)]
#[type_name("inhand.StatsResponse.v5")]
#[repr(C)]
pub struct WireStatsResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Since start, ns.
    pub uptime_ns: u64,
    /// The daemon's process id.
    pub pid: u32,
    /// A [`serving_mode`] code.
    pub serving_mode: u32,
    /// Kinds counted in `requests` and `latency` (the rest are 0).
    pub kind_count: u32,
    /// 0.
    pub _reserved: u32,
    /// requests[kind][status]: answered requests, for every endpoint the daemon serves
    /// whichever of its threads answers it.
    pub requests: [[u64; status::COUNT]; MAX_KINDS],
    /// Server-side processing time per kind: from the request taken to the answer
    /// sent (for a request a thread hands on, its whole way).
    pub latency: [WirePercentiles; MAX_KINDS],
    /// Outcome and demonstration events folded since the daemon started.
    pub events_folded: u64,
    /// The sequence number of the last record in the durable log (events and imports
    /// learned over the state directory's whole life).
    pub last_sequence: u64,
    /// Events waiting in the learner's queue.
    pub queue_depth: u32,
    /// The queue's capacity.
    pub queue_capacity: u32,
    /// Fingerprint of the learned model (equal models, equal fingerprints).
    pub model_fingerprint: u64,
    /// Fingerprint of the taxonomy and object classes the daemon serves.
    pub catalog_fingerprint: u64,
    /// The default horizon.
    pub horizon: u32,
    /// Object classes.
    pub object_count: u32,
    /// The prior's weight in imaginary attempts.
    pub prior_weight: f64,
    /// Heap allocations counted on the request thread outside iceoryx2's own calls
    /// (dispatching, validating, planning, writing answers, handing work on, counting)
    /// and in the worker's searches: expected 0.
    pub hot_path_allocations: u64,
    /// Heap allocations counted inside the transport's receive, loan and send
    /// (iceoryx2 0.10 makes two small reference-counted objects per request).
    pub transport_allocations: u64,
}

headed!(WireRequest, RequestHeader: WireInfoRequest);
headed!(WireResponse, ResponseHeader: WireStatsResponse);

/// Statistics.
#[derive(Debug, Clone, Copy)]
pub struct StatsEndpoint;

impl Endpoint for StatsEndpoint {
    fn layouts() -> Vec<TypeLayout> {
        vec![
            crate::wire_layout!(WireInfoRequest { header }),
            crate::wire_layout!(WireStatsResponse { header, uptime_ns, pid, serving_mode, kind_count, _reserved, requests, latency, events_folded, last_sequence, queue_depth, queue_capacity, model_fingerprint, catalog_fingerprint, horizon, object_count, prior_weight, hot_path_allocations, transport_allocations }),
            crate::wire_layout!(WirePercentiles { p50_ns, p90_ns, p99_ns, p999_ns, max_ns }),
        ]
    }
    type Request = WireInfoRequest;
    type Response = WireStatsResponse;
    const SUFFIX: &'static str = "stats";
    const KIND: u32 = 5;
    const NAME: &'static str = "stats";
}

/// Decodes a request for statistics or the model: the header only.
pub fn decode(request: &WireInfoRequest) -> Result<(), Rejection> {
    check_header(&request.header)
}

impl Call for StatsEndpoint {
    type Args<'a> = ();
    type Output = WireStatsResponse;

    fn fill(_: &(), _: &mut WireInfoRequest) {}

    fn read(_: &(), r: &WireStatsResponse) -> Result<WireStatsResponse, BadResponse> {
        Ok(*r)
    }

    fn refusal(_: &(), rejection: Rejection, _: CatalogSize) -> Refusal {
        Refusal::Contract(rejection)
    }
}
