//! A client process for the daemon tests: issues a seeded mix of queries and prints one
//! JSON line per answer, with the generation it names, so the test can check each
//! answer against the core at that generation.
//!
//! `load_client PREFIX SEED COUNT [PAUSE_MS]`

use inhand_client::Client;
use inhand_policies::{Candidate, GraspId, ObjectId};
use inhand_policies::{PlanRequest, RankRequest};
use serde_json::json;
use std::io::Write;

/// xorshift64*: a dependency-free seeded stream, reproduced by the test.
struct Stream(u64);

impl Stream {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn grasp(&mut self) -> GraspId {
        GraspId::new(1 + self.below(33) as u8).unwrap()
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, prefix, seed, count, rest @ ..] = args.as_slice() else {
        eprintln!("usage: load_client PREFIX SEED COUNT [PAUSE_MS]");
        std::process::exit(2);
    };
    let seed: u64 = seed.parse().expect("SEED");
    let count: usize = count.parse().expect("COUNT");
    let pause = rest
        .first()
        .map(|p| std::time::Duration::from_millis(p.parse().expect("PAUSE_MS")));
    let mut planner = Client::connect(prefix).unwrap_or_else(|e| {
        eprintln!("load_client: {e}");
        std::process::exit(3)
    });
    let mut rng = Stream(seed | 1);
    let mut out = std::io::stdout().lock();
    for i in 0..count {
        let object = ObjectId(rng.below(9) as u32);
        let (from, to) = (rng.grasp(), rng.grasp());
        let line = match rng.below(5) {
            0 => {
                let a = planner.plan(&PlanRequest::new(object, from, to)).expect("plan");
                json!({"kind": "plan", "object": object.0, "from": from.get(), "to": to.get(), "generation": a.generation,
                       "sequence": states(&a.value), "probability": a.value.probability()})
            }
            1 => {
                let excluded = [(rng.grasp(), rng.grasp())];
                let excluded: Vec<_> = excluded.into_iter().filter(|(a, b)| a != b).collect();
                let q = PlanRequest {
                    excluded: &excluded,
                    ..PlanRequest::new(object, from, to)
                };
                let a = planner.plan(&q).expect("replan");
                json!({"kind": "replan", "object": object.0, "from": from.get(), "to": to.get(),
                       "excluded": excluded.iter().map(|(a, b)| [a.get(), b.get()]).collect::<Vec<_>>(),
                       "generation": a.generation, "sequence": states(&a.value), "probability": a.value.probability()})
            }
            2 => {
                let a = planner
                    .alternatives(&PlanRequest::new(object, from, to), 3)
                    .expect("alternatives");
                json!({"kind": "alternatives", "object": object.0, "from": from.get(), "to": to.get(), "generation": a.generation,
                       "plans": a.value.plans().iter().map(|p| json!({"sequence": states(p), "probability": p.probability()})).collect::<Vec<_>>()})
            }
            3 => {
                let candidates: Vec<Candidate> = (0..8)
                    .map(|k| Candidate {
                        grasp: rng.grasp(),
                        quality: Some(rng.below(101) as f64 / 100.0),
                        id: Some(k),
                    })
                    .collect();
                let a = planner
                    .rank(&RankRequest::new(object, to, &candidates))
                    .expect("rank");
                json!({"kind": "rank", "object": object.0, "to": to.get(), "generation": a.generation,
                       "candidates": candidates.iter().map(|c| [c.grasp.get() as f64, c.quality.unwrap_or(0.0)]).collect::<Vec<_>>(),
                       "ranked": a.value.ranked().iter().zip(a.value.plans()).map(|(r, plan)| json!({"index": r.index, "relevance": r.relevance, "sequence": states(plan)})).collect::<Vec<_>>()})
            }
            _ => {
                let (d, l) = (1.0 + rng.below(200) as f64, 1.0 + rng.below(300) as f64);
                let a = planner.classify(d, l).expect("classify");
                json!({"kind": "classify", "diameter": d, "length": l, "generation": a.generation, "class": a.value.class.0})
            }
        };
        writeln!(out, "{line}").expect("stdout");
        out.flush().expect("stdout");
        if let Some(pause) = pause {
            std::thread::sleep(pause);
        }
        let _ = i;
    }
}

fn states(plan: &inhand_policies::Plan) -> Vec<u16> {
    plan.states().iter().map(|s| s + 1).collect()
}
