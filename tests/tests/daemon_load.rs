//! Eight client processes at once issue mixed queries while outcome events stream in:
//! every answer equals what the core computes for the generation the answer names.

use inhand_client::Client;
use inhand_policies::{
    Candidate, GraspId, MergeMethod, ObjectId, Outcome, Plan, PlanRequest, Planner, RankedCandidate,
};
use inhand_tests::harness::{Daemon, binary, fold_as_reported};
use serde_json::Value;
use std::process::{Command, Stdio};

fn states(plan: &Plan) -> Vec<u64> {
    plan.states().iter().map(|s| u64::from(*s) + 1).collect()
}

fn seq(v: &Value) -> Vec<u64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect()
}

fn grasp(v: &Value) -> GraspId {
    GraspId::new(v.as_u64().unwrap() as u8).unwrap()
}

fn check(core: &Planner, line: &Value) {
    let mut scratch = core.scratch();
    let object = ObjectId(line["object"].as_u64().unwrap_or(0) as u32);
    match line["kind"].as_str().unwrap() {
        "plan" | "replan" => {
            let excluded: Vec<(GraspId, GraspId)> = line["excluded"]
                .as_array()
                .map(|a| a.iter().map(|p| (grasp(&p[0]), grasp(&p[1]))).collect())
                .unwrap_or_default();
            let request = PlanRequest {
                excluded: &excluded,
                ..PlanRequest::new(object, grasp(&line["from"]), grasp(&line["to"]))
            };
            let plan = core.plan(&request, &mut scratch).unwrap();
            assert_eq!(seq(&line["sequence"]), states(&plan), "{line}");
            assert_eq!(
                line["probability"].as_f64().unwrap().to_bits(),
                plan.probability().to_bits(),
                "{line}"
            );
        }
        "alternatives" => {
            let request = PlanRequest::new(object, grasp(&line["from"]), grasp(&line["to"]));
            let mut out = [Plan::UNREACHABLE; 3];
            let n = core.alternatives(&request, 3, &mut scratch, &mut out).unwrap();
            let plans = line["plans"].as_array().unwrap();
            assert_eq!(plans.len(), n, "{line}");
            for (p, e) in plans.iter().zip(&out[..n]) {
                assert_eq!(seq(&p["sequence"]), states(e), "{line}");
                assert_eq!(
                    p["probability"].as_f64().unwrap().to_bits(),
                    e.probability().to_bits(),
                    "{line} vs {:?} {:?}",
                    e.states(),
                    e.step_probabilities()
                );
            }
        }
        "rank" => {
            let candidates: Vec<Candidate> = line["candidates"]
                .as_array()
                .unwrap()
                .iter()
                .enumerate()
                .map(|(k, c)| Candidate {
                    grasp: GraspId::new(c[0].as_f64().unwrap() as u8).unwrap(),
                    quality: Some(c[1].as_f64().unwrap()),
                    id: Some(k as u64),
                })
                .collect();
            let mut out = vec![RankedCandidate::EMPTY; candidates.len()];
            let request = inhand_policies::RankRequest {
                object,
                task: grasp(&line["to"]),
                candidates: &candidates,
                method: MergeMethod::default(),
            };
            core.rank(&request, &mut out).unwrap();
            let ranked = line["ranked"].as_array().unwrap();
            for (r, e) in ranked.iter().zip(&out) {
                assert_eq!(r["index"].as_u64().unwrap() as usize, e.index, "{line}");
                assert_eq!(
                    r["relevance"].as_f64().unwrap().to_bits(),
                    e.relevance.to_bits(),
                    "{line}"
                );
                assert_eq!(
                    seq(&r["sequence"]),
                    states(&core.ranked_plan(&request, e)),
                    "{line}"
                );
            }
        }
        "classify" => {
            let c = core
                .objects()
                .classify(
                    line["diameter"].as_f64().unwrap(),
                    line["length"].as_f64().unwrap(),
                )
                .unwrap();
            assert_eq!(line["class"].as_u64().unwrap(), u64::from(c.class.0), "{line}");
        }
        other => panic!("unknown kind {other}"),
    }
}

#[test]
fn eight_clients_and_an_event_stream_get_answers_of_the_generation_they_name() {
    let daemon = Daemon::start("load", "adaptive", "[learner]\nmax_batch = 1\n");
    let clients: Vec<_> = (0..8)
        .map(|k| {
            Command::new(binary("load_client"))
                .args([daemon.prefix.as_str(), &(1000 + k).to_string(), "250"])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect("load_client")
        })
        .collect();
    // Stream outcome events, one at a time: event k (from 0) makes generation k + 2.
    let mut reporter = Client::connect(&daemon.prefix).unwrap();
    let catalog = Planner::shipped();
    let mut events = Vec::new();
    let mut k = 0u64;
    let mut running = true;
    while running || k < 20 {
        // Grasps the object's class can be held in (others are refused).
        let object = ObjectId((k % 9) as u32);
        let held = catalog.objects().class_of(object).unwrap().compatible_grasps();
        let from = held[(k * 7) as usize % held.len()];
        let to = held[(k * 7 + 1 + k % 5) as usize % held.len()];
        let to = if to == from {
            held[(held.iter().position(|g| *g == from).unwrap() + 1) % held.len()]
        } else {
            to
        };
        let outcome = Outcome {
            object,
            from,
            to,
            success: !k.is_multiple_of(3),
        };
        let ack = reporter.report(outcome).unwrap();
        assert_eq!(ack.generation, k + 2, "one event per generation");
        events.push(outcome);
        k += 1;
        running = k < 400;
    }
    let mut lines = Vec::new();
    for child in clients {
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "load_client failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        for l in String::from_utf8(out.stdout).unwrap().lines() {
            lines.push(serde_json::from_str::<Value>(l).unwrap());
        }
    }
    assert_eq!(lines.len(), 8 * 250);
    lines.sort_by_key(|l| l["generation"].as_u64().unwrap());
    let generations: std::collections::BTreeSet<u64> =
        lines.iter().map(|l| l["generation"].as_u64().unwrap()).collect();
    assert!(
        generations.len() > 5,
        "answers should span several generations: {generations:?}"
    );
    let mut core = Planner::shipped();
    let mut folded = 0usize;
    for line in &lines {
        let g = line["generation"].as_u64().unwrap() as usize;
        assert!(g >= 1 && g - 1 <= events.len());
        if g - 1 > folded {
            fold_as_reported(&mut core, &events[folded..g - 1]);
            folded = g - 1;
        }
        check(&core, line);
    }
    // Thousands of mixed requests and 400 folds later, handling them allocated nothing.
    let stats = reporter.stats().unwrap().value;
    assert_eq!(
        stats.hot_path_allocations, 0,
        "the request handling path allocated"
    );
    assert!(stats.requests.iter().flatten().sum::<u64>() > 2400);
}
