//! Request counters and server-side latency histograms, owned by the request thread.

use hdrhistogram::Histogram;
use inhand_schemas::{WirePercentiles, kind, status};

/// Counters per kind and status, and a latency histogram per kind.
pub struct Stats {
    requests: [[u64; status::COUNT]; kind::COUNT],
    latency: Vec<Histogram<u64>>,
}

impl Stats {
    /// Allocates the histograms (set-up; recording does not allocate).
    pub fn new() -> Stats {
        Stats {
            requests: [[0; status::COUNT]; kind::COUNT],
            latency: (0..kind::COUNT)
                .map(|_| Histogram::new_with_bounds(1, 10_000_000_000, 2).expect("valid histogram bounds"))
                .collect(),
        }
    }

    /// Counts one answered request and its processing time.
    ///
    /// # Real-time
    /// No allocation: histogram buckets exist from creation; values beyond the bounds
    /// saturate.
    pub fn record(&mut self, kind: u32, status: u32, nanos: u64) {
        let (k, s) = (kind as usize, status as usize);
        if k < kind::COUNT && s < status::COUNT {
            self.requests[k][s] += 1;
            self.latency[k].saturating_record(nanos.max(1));
        }
    }

    /// All counters.
    pub fn requests(&self) -> &[[u64; status::COUNT]; kind::COUNT] {
        &self.requests
    }

    /// Total answered requests and those not OK.
    pub fn totals(&self) -> (u64, u64) {
        let all: u64 = self.requests.iter().flatten().sum();
        let ok: u64 = self.requests.iter().map(|r| r[status::OK as usize]).sum();
        (all, all - ok)
    }

    /// Percentiles of one kind.
    pub fn percentiles(&self, kind: usize) -> WirePercentiles {
        let h = &self.latency[kind];
        if h.is_empty() {
            return WirePercentiles::default();
        }
        WirePercentiles {
            p50_ns: h.value_at_quantile(0.5),
            p90_ns: h.value_at_quantile(0.9),
            p99_ns: h.value_at_quantile(0.99),
            p999_ns: h.value_at_quantile(0.999),
            max_ns: h.max(),
        }
    }
}
