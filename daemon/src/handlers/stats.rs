//! `P/stats`: the daemon's figures and every thread's request counters. Bounded: the
//! counters are read, the percentiles found in one pass per kind counted; a model
//! fingerprint not computed yet (about 50 us) is left to the worker.

use crate::answer::{Answer, Asked, Later, LaterSpace, Reply, Workspace};
use crate::generation::Generation;
use inhand_schemas::endpoint::stats;
use inhand_schemas::{Endpoint, StatsEndpoint, WireStatsResponse, kind};
use std::sync::Arc;
use std::sync::atomic::Ordering;

/// A stats answer waiting for its generation's model fingerprint.
pub(crate) struct FingerprintLater {
    generation: Arc<Generation>,
    out: WireStatsResponse,
}

impl Later<StatsEndpoint> for FingerprintLater {
    type Done = WireStatsResponse;
    fn finish(mut self, _: &mut LaterSpace) -> WireStatsResponse {
        self.out.model_fingerprint = self.generation.fingerprint();
        self.out
    }
    fn deliver(done: WireStatsResponse, _: &mut Workspace, out: &mut WireStatsResponse) {
        *out = done;
    }
}

impl Answer for StatsEndpoint {
    type Later = FingerprintLater;
    fn answer(r: &Self::Request, cx: &mut Asked<'_>, out: &mut Self::Response) -> Reply<FingerprintLater> {
        if let Err(rejection) = stats::decode(r) {
            rejection.write(&mut out.header);
            return Reply::Answered(Self::KIND);
        }
        let (g, info) = (cx.generation, cx.info);
        out.uptime_ns = info.started.elapsed().as_nanos() as u64;
        out.pid = std::process::id();
        out.serving_mode = info.mode;
        out.kind_count = kind::COUNT as u32;
        out.requests = *cx.stats.requests();
        for (k, slot) in out.latency.iter_mut().take(kind::COUNT).enumerate() {
            *slot = cx.stats.percentiles(k);
        }
        for lane in cx.lanes {
            lane.add_to(&mut out.requests, &mut out.latency);
        }
        out.events_folded = info.folded.load(Ordering::Relaxed);
        out.last_sequence = info.last_seq.load(Ordering::Relaxed);
        out.queue_depth = cx.queue.depth();
        out.queue_capacity = info.queue_capacity;
        out.catalog_fingerprint = info.catalog_fingerprint;
        out.horizon = g.planner.horizon() as u32;
        out.object_count = g.planner.objects().object_count() as u32;
        out.prior_weight = g.planner.model().prior_weight();
        out.hot_path_allocations = crate::alloc::handling_allocations();
        out.transport_allocations = crate::alloc::transport_allocations();
        match g.known_fingerprint() {
            Some(fingerprint) => {
                out.model_fingerprint = fingerprint;
                Reply::Answered(Self::KIND)
            }
            None => Reply::Later(FingerprintLater {
                generation: Arc::clone(g),
                out: *out,
            }),
        }
    }
}
