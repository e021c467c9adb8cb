//! Request counters and server-side latency histograms: the request thread's own
//! ([`Stats`]), and those of the threads that serve the other endpoints
//! ([`LaneStats`]), which they share through atomics ([`LaneCounters`]) so the stats
//! answer on the request thread reads them without a lock.

use hdrhistogram::Histogram;
use inhand_schemas::{MAX_KINDS, WirePercentiles, kind, status};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// Counters per kind and status, and a latency histogram per kind.
pub struct Stats {
    requests: [[u64; status::COUNT]; MAX_KINDS],
    latency: Vec<Histogram<u64>>,
}

impl Default for Stats {
    fn default() -> Self {
        Stats::new()
    }
}

impl Stats {
    /// Allocates the histograms (set-up; recording does not allocate).
    pub fn new() -> Stats {
        Stats {
            requests: [[0; status::COUNT]; MAX_KINDS],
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
    pub fn requests(&self) -> &[[u64; status::COUNT]; MAX_KINDS] {
        &self.requests
    }

    /// Total answered requests and those not OK.
    pub fn totals(&self) -> (u64, u64) {
        let all: u64 = self.requests.iter().flatten().sum();
        let ok: u64 = self.requests.iter().map(|r| r[status::OK as usize]).sum();
        (all, all - ok)
    }

    /// Percentiles of one kind, from one pass over its histogram (what
    /// `value_at_quantile` gives for each).
    ///
    /// # Real-time
    /// No allocation; a kind never counted costs nothing, one counted a scan of its
    /// buckets up to its 99.9th percentile.
    pub fn percentiles(&self, kind: usize) -> WirePercentiles {
        let Some(h) = self.latency.get(kind).filter(|h| !h.is_empty()) else {
            return WirePercentiles::default();
        };
        let total = h.len();
        let target = |q: f64| ((q * total as f64).ceil() as u64).max(1);
        let targets = [target(0.5), target(0.9), target(0.99), target(0.999)];
        let mut found = [0u64; 4];
        let mut next = 0;
        let mut seen = 0u64;
        for v in h.iter_recorded() {
            seen += v.count_at_value();
            while next < targets.len() && seen >= targets[next] {
                found[next] = v.value_iterated_to();
                next += 1;
            }
            if next == targets.len() {
                break;
            }
        }
        WirePercentiles {
            p50_ns: found[0],
            p90_ns: found[1],
            p99_ns: found[2],
            p999_ns: found[3],
            max_ns: h.max(),
        }
    }
}

/// The counters a thread other than the request thread keeps for its endpoints,
/// written by it and read by the stats answer: relaxed atomics, each value whole (a
/// reader may see one kind's counts a request apart from its percentiles).
#[derive(Debug)]
pub struct LaneCounters {
    requests: [[AtomicU64; status::COUNT]; MAX_KINDS],
    /// p50, p90, p99, p99.9, max per kind, ns.
    latency: [[AtomicU64; 5]; MAX_KINDS],
}

impl Default for LaneCounters {
    fn default() -> Self {
        LaneCounters {
            requests: std::array::from_fn(|_| std::array::from_fn(|_| AtomicU64::new(0))),
            latency: std::array::from_fn(|_| std::array::from_fn(|_| AtomicU64::new(0))),
        }
    }
}

impl LaneCounters {
    /// Adds this lane's counts into `requests`, and its percentiles into `latency`
    /// for the kinds the request thread never counted.
    ///
    /// # Real-time
    /// No allocation, no lock: loads.
    pub fn add_to(&self, requests: &mut [[u64; status::COUNT]; MAX_KINDS], latency: &mut [WirePercentiles]) {
        for (k, row) in self.requests.iter().enumerate() {
            let mut any = false;
            for (s, count) in row.iter().enumerate() {
                let n = count.load(Ordering::Relaxed);
                requests[k][s] += n;
                any |= n > 0;
            }
            if let Some(slot) = latency.get_mut(k)
                && any
                && slot.max_ns == 0
            {
                let [p50, p90, p99, p999, max] = &self.latency[k];
                *slot = WirePercentiles {
                    p50_ns: p50.load(Ordering::Relaxed),
                    p90_ns: p90.load(Ordering::Relaxed),
                    p99_ns: p99.load(Ordering::Relaxed),
                    p999_ns: p999.load(Ordering::Relaxed),
                    max_ns: max.load(Ordering::Relaxed),
                };
            }
        }
    }
}

/// A thread's own recorder, shared through its [`LaneCounters`].
pub struct LaneStats {
    stats: Stats,
    shared: Arc<LaneCounters>,
}

impl LaneStats {
    /// A recorder writing into `shared`.
    pub fn new(shared: Arc<LaneCounters>) -> LaneStats {
        LaneStats {
            stats: Stats::new(),
            shared,
        }
    }

    /// Counts one answered request and shares that kind's counters and percentiles.
    pub fn record(&mut self, kind: u32, status: u32, nanos: u64) {
        self.stats.record(kind, status, nanos);
        let (k, s) = (kind as usize, status as usize);
        if k >= kind::COUNT || s >= status::COUNT {
            return;
        }
        self.shared.requests[k][s].store(self.stats.requests[k][s], Ordering::Relaxed);
        let p = self.stats.percentiles(k);
        for (slot, value) in self.shared.latency[k]
            .iter()
            .zip([p.p50_ns, p.p90_ns, p.p99_ns, p.p999_ns, p.max_ns])
        {
            slot.store(value, Ordering::Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_pass_percentiles_are_what_value_at_quantile_gives() {
        let mut stats = Stats::new();
        for i in 1..=10_000u64 {
            stats.record(kind::PLAN, status::OK, i * 37 % 9_973 + 1);
        }
        let h = &stats.latency[kind::PLAN as usize];
        let p = stats.percentiles(kind::PLAN as usize);
        assert_eq!(
            [p.p50_ns, p.p90_ns, p.p99_ns, p.p999_ns, p.max_ns],
            [
                h.value_at_quantile(0.5),
                h.value_at_quantile(0.9),
                h.value_at_quantile(0.99),
                h.value_at_quantile(0.999),
                h.max()
            ]
        );
        assert_eq!(stats.percentiles(kind::RANK as usize), WirePercentiles::default());
    }

    #[test]
    fn a_lane_s_counts_add_to_the_request_thread_s() {
        let shared = Arc::new(LaneCounters::default());
        let mut lane = LaneStats::new(shared.clone());
        lane.record(kind::CLASSIFY_CLOUD, status::OK, 5_000_000);
        lane.record(kind::CLASSIFY_CLOUD, status::INVALID_FIELD, 1_000);
        let mut requests = [[0; status::COUNT]; MAX_KINDS];
        requests[kind::PLAN as usize][0] = 3;
        let mut latency = [WirePercentiles::default(); MAX_KINDS];
        shared.add_to(&mut requests, &mut latency);
        let cloud = kind::CLASSIFY_CLOUD as usize;
        assert_eq!(
            (requests[cloud][0], requests[cloud][1], requests[0][0]),
            (1, 1, 3)
        );
        assert!(latency[cloud].max_ns >= 5_000_000, "{:?}", latency[cloud]);
    }
}
