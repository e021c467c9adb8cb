//! The same queries in this process, on the core: what planning costs without a
//! transport.

use crate::measure::{candidates, measure, mix};
use hdrhistogram::Histogram;
use inhand_policies::{Plan, PlanRequest as CoreRequest, Planner, RankRequest, RankedCandidate, grasp_id};

/// The same queries in this process, on the core.
pub fn measure_inproc(query: &str, warmup: u64, iterations: u64) -> Histogram<u64> {
    let planner = Planner::shipped();
    let mut scratch = planner.scratch();
    let queries = mix(256);
    let (c16, c64) = (candidates(16), candidates(64));
    let mut ranked = vec![RankedCandidate::EMPTY; 64];
    let mut out = [Plan::UNREACHABLE; 3];
    let excluded = [(grasp_id!(6), grasp_id!(22))];
    measure(warmup, iterations, |i| {
        let (object, from, to) = queries[(i % 256) as usize];
        match query {
            "plan" => drop(std::hint::black_box(
                planner.plan(&CoreRequest::new(object, from, to), &mut scratch),
            )),
            "replan" => drop(std::hint::black_box(planner.plan(
                &CoreRequest {
                    excluded: &excluded,
                    ..CoreRequest::new(object, from, to)
                },
                &mut scratch,
            ))),
            "alternatives" => drop(std::hint::black_box(planner.alternatives(
                &CoreRequest::new(object, from, to),
                3,
                &mut scratch,
                &mut out,
            ))),
            "rank16" => drop(std::hint::black_box(
                planner.rank(&RankRequest::new(object, to, &c16), &mut ranked),
            )),
            "rank64" => drop(std::hint::black_box(
                planner.rank(&RankRequest::new(object, to, &c64), &mut ranked),
            )),
            _ => drop(std::hint::black_box(
                planner
                    .objects()
                    .classify(10.0 + (i % 100) as f64, 50.0 + (i % 150) as f64),
            )),
        }
    })
}
