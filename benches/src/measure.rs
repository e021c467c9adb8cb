//! What is measured and how: the query kinds, a seeded mix of queries, the
//! candidates, and timing into histograms.

use hdrhistogram::Histogram;
use inhand_policies::{Candidate, GraspId, ObjectId, grasp_id};
use serde_json::{Value, json};
use std::time::Instant;

/// The query kinds measured.
pub const QUERIES: [&str; 6] = ["plan", "replan", "alternatives", "rank16", "rank64", "classify"];

/// A fixed, seeded mix of (object, from, to): all objects, unreachable pairs (an
/// incompatible start grasp) and one-step pairs among them.
pub fn mix(n: usize) -> Vec<(ObjectId, GraspId, GraspId)> {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut out: Vec<(ObjectId, GraspId, GraspId)> = vec![
        (ObjectId(8), grasp_id!(9), grasp_id!(8)),  // the coke can: one step
        (ObjectId(2), grasp_id!(8), grasp_id!(15)), // the pipette: four steps
        (ObjectId(2), grasp_id!(1), grasp_id!(15)), // grasp 1 does not fit a pen: unreachable
    ];
    while out.len() < n {
        out.push((ObjectId((next() % 9) as u32), grasp(next()), grasp(next())));
    }
    out
}

/// The grasp of a number, any number.
fn grasp(k: u64) -> GraspId {
    GraspId::from_index((k % u64::from(GraspId::MAX)) as usize).unwrap_or(grasp_id!(1))
}

/// `n` candidates of every grasp in turn, with qualities and ids.
pub fn candidates(n: usize) -> Vec<Candidate> {
    (0..n)
        .map(|i| Candidate {
            grasp: grasp(i as u64 * 7),
            quality: Some((i % 10) as f64 / 10.0),
            id: Some(i as u64),
        })
        .collect()
}

/// A histogram of ns from 1 ns to a minute.
pub fn new_histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds")
}

/// One measured row.
pub struct Row {
    /// The query kind.
    pub query: String,
    /// Where it ran.
    pub transport: String,
    /// Client processes.
    pub clients: u64,
    /// Background outcome events per second.
    pub events_per_s: u64,
    /// The latencies, in ns.
    pub hist: Histogram<u64>,
}

impl Row {
    /// The row as the JSON document lists it.
    pub fn json(&self) -> Value {
        let us = |ns: f64| (ns / 10.0).round() / 100.0;
        json!({
            "query": self.query, "transport": self.transport, "clients": self.clients,
            "events_per_s": self.events_per_s, "n": self.hist.len(),
            "mean_us": us(self.hist.mean()),
            "p50_us": us(self.hist.value_at_quantile(0.5) as f64),
            "p90_us": us(self.hist.value_at_quantile(0.9) as f64),
            "p99_us": us(self.hist.value_at_quantile(0.99) as f64),
            "p999_us": us(self.hist.value_at_quantile(0.999) as f64),
            "max_us": us(self.hist.max() as f64),
        })
    }
}

/// Times `f` `iterations` times after `warmup` calls. The closure runs the query;
/// timing and recording do not allocate.
pub fn measure(warmup: u64, iterations: u64, mut f: impl FnMut(u64)) -> Histogram<u64> {
    let mut hist = new_histogram();
    for i in 0..warmup {
        f(i);
    }
    for i in 0..iterations {
        let t = Instant::now();
        f(i);
        hist.saturating_record(t.elapsed().as_nanos() as u64);
    }
    hist
}
