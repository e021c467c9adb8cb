//! A bounded soak: 8 library clients at about 1 kHz each for 10 s while outcome events
//! stream in. Zero errors, and every answer equals the core's plan at the generation
//! the answer names (generation g includes the events with sequence numbers below g).
//!
//! One test in this binary, so nothing else runs beside it.

use inhand_client::Client;
use inhand_policies::{GraspId, ObjectId, Outcome, PlanRequest, Planner};
use inhand_tests::harness::{Daemon, fold_as_reported};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

const CLIENTS: u64 = 8;
const SOAK: Duration = Duration::from_secs(10);

/// xorshift64*: seeded, so a failure can be replayed.
struct Stream(u64);
impl Stream {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) % n
    }
    /// An object class and two different grasps it can be held in.
    fn transition(&mut self, core: &Planner) -> (ObjectId, GraspId, GraspId) {
        let classes = core.objects().classes();
        let object = ObjectId(self.below(classes.len() as u64) as u32);
        let grasps = classes[object.index()].compatible_grasps();
        let from = grasps[self.below(grasps.len() as u64) as usize];
        let mut to = from;
        while to == from {
            to = grasps[self.below(grasps.len() as u64) as usize];
        }
        (object, from, to)
    }
}

struct Answer {
    generation: u64,
    query: (ObjectId, GraspId, GraspId),
    states: Vec<GraspId>,
    probability: u64,
}

#[test]
fn eight_clients_at_1khz_for_10_s_with_an_event_stream_get_exact_answers_and_no_errors() {
    let daemon = Daemon::start("soak", "adaptive", "[learner]\nmax_batch = 1\n");
    let stop = Arc::new(AtomicBool::new(false));
    let core = Planner::shipped();
    let clients: Vec<_> = (0..CLIENTS)
        .map(|k| {
            let prefix = daemon.prefix.clone();
            let stop = stop.clone();
            let core = core.clone();
            std::thread::spawn(move || {
                let mut client = Client::connect(&prefix).expect("a soak client connects");
                let mut stream = Stream(0x9e37_79b9_7f4a_7c15 ^ (k + 1));
                let mut answers = Vec::with_capacity(11_000);
                let mut next = Instant::now();
                while !stop.load(Ordering::Relaxed) && answers.len() < 20_000 {
                    let query = stream.transition(&core);
                    let answer = client
                        .plan(&PlanRequest::new(query.0, query.1, query.2))
                        .unwrap_or_else(|e| panic!("client {k}: {query:?}: {e}"));
                    answers.push(Answer {
                        generation: answer.generation,
                        query,
                        states: answer.value.grasps().collect(),
                        probability: answer.value.probability().to_bits(),
                    });
                    next += Duration::from_millis(1);
                    if let Some(wait) = next.checked_duration_since(Instant::now()) {
                        std::thread::sleep(wait);
                    }
                }
                answers
            })
        })
        .collect();

    // The event stream: about 100 outcomes a second, each acknowledged with the
    // generation that includes it.
    let mut reporter = Client::connect(&daemon.prefix).unwrap();
    let mut stream = Stream(42);
    let mut events = Vec::new();
    let started = Instant::now();
    while started.elapsed() < SOAK {
        let (object, from, to) = stream.transition(&core);
        let outcome = Outcome {
            object,
            from,
            to,
            success: stream.below(3) != 0,
        };
        let ack = reporter.report(outcome).expect("an outcome is taken");
        events.push(outcome);
        assert_eq!(
            ack.generation,
            events.len() as u64 + 1,
            "one event per generation"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    stop.store(true, Ordering::Relaxed);
    let mut answers: Vec<Answer> = clients.into_iter().flat_map(|c| c.join().unwrap()).collect();
    assert!(
        answers.len() as u64 > CLIENTS * 5_000,
        "{} answers in {SOAK:?}: far below 8 x 1 kHz",
        answers.len()
    );

    answers.sort_by_key(|a| a.generation);
    let mut core = Planner::shipped();
    let mut scratch = core.scratch();
    let mut folded = 0usize;
    let mut generations = std::collections::BTreeSet::new();
    for a in &answers {
        let included = (a.generation - 1) as usize;
        assert!(
            included <= events.len(),
            "generation {} is beyond the events sent",
            a.generation
        );
        if included > folded {
            fold_as_reported(&mut core, &events[folded..included]);
            folded = included;
            scratch = core.scratch();
        }
        generations.insert(a.generation);
        let plan = core
            .plan(&PlanRequest::new(a.query.0, a.query.1, a.query.2), &mut scratch)
            .unwrap();
        assert_eq!(
            a.states,
            plan.grasps().collect::<Vec<_>>(),
            "{:?} at generation {}",
            a.query,
            a.generation
        );
        assert_eq!(
            a.probability,
            plan.probability().to_bits(),
            "{:?} at generation {}",
            a.query,
            a.generation
        );
    }
    assert!(
        generations.len() > 100,
        "answers span {} generations",
        generations.len()
    );
    let stats = reporter.stats().unwrap().value;
    assert_eq!(stats.hot_path_allocations, 0);
    let errors: u64 = stats
        .requests
        .iter()
        .map(|by_status| {
            by_status
                .iter()
                .enumerate()
                .filter(|(s, _)| *s as u32 != inhand_schemas::status::OK)
                .map(|(_, n)| n)
                .sum::<u64>()
        })
        .sum();
    eprintln!(
        "soak: {} answers over {} generations, {} events, {errors} non-OK answers",
        answers.len(),
        generations.len(),
        events.len()
    );
    assert_eq!(
        errors, 0,
        "the daemon answered {errors} requests with an error status"
    );
}
