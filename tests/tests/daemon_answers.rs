//! A real inhandd answers like the core, in every serving mode; outcome events fold
//! exactly as the core folds them and the next queries see the new generation.

use inhand_client::{CallError, Client};
use inhand_policies::grasp_id;
use inhand_policies::{Candidate, GraspId, MergeMethod, ObjectId, Outcome, Plan, PlanRequest, Planner};
use inhand_tests::harness::Daemon;

fn same(a: &Plan, b: &Plan) -> bool {
    a.states() == b.states() && a.probability().to_bits() == b.probability().to_bits()
}

fn check_answers(mode: &str) {
    // Spin mode pins its request thread to CPU 0, as a deployment would.
    let config = if mode == "spin" {
        "[serving]\ncpu = 0\n"
    } else {
        ""
    };
    let daemon = Daemon::start(&format!("answers-{mode}"), mode, config);
    let core = Planner::shipped();
    let mut scratch = core.scratch();
    let mut client = Client::connect(&daemon.prefix).unwrap();
    for m in 0..19u32 {
        for (from, to) in [(8, 15), (9, 8), (1, 33), (24, 16), (5, 5), (1, 2)] {
            let (object, from, to) = (
                ObjectId(m),
                GraspId::new(from).unwrap(),
                GraspId::new(to).unwrap(),
            );
            let answer = client.plan(&PlanRequest::new(object, from, to)).unwrap();
            assert_eq!(answer.generation, 1);
            let expected = core
                .plan(&PlanRequest::new(object, from, to), &mut scratch)
                .unwrap();
            assert!(same(&answer.value, &expected), "{mode}: {m} {from}->{to}");
            let excluded = [(grasp_id!(6), grasp_id!(22))];
            let avoided = [grasp_id!(9)];
            let q = PlanRequest {
                excluded: &excluded,
                avoided: &avoided,
                horizon: Some(7),
                ..PlanRequest::new(object, from, to)
            };
            let r = PlanRequest {
                excluded: &excluded,
                avoided: &avoided,
                horizon: Some(7),
                ..PlanRequest::new(object, from, to)
            };
            if to != grasp_id!(9) {
                let answer = client.alternatives(&q, 4).unwrap();
                let mut expected = [Plan::UNREACHABLE; 4];
                let n = core.alternatives(&r, 4, &mut scratch, &mut expected).unwrap();
                assert_eq!(answer.value.plans().len(), n);
                for (a, b) in answer.value.plans().iter().zip(&expected[..n]) {
                    assert!(same(a, b), "{mode}: alternatives {m} {from}->{to}");
                }
            }
        }
    }
    let candidates = [
        Candidate {
            grasp: grasp_id!(9),
            quality: Some(0.7),
            id: Some(1),
        },
        Candidate {
            grasp: grasp_id!(6),
            quality: Some(0.9),
            id: None,
        },
        Candidate {
            grasp: grasp_id!(1),
            quality: None,
            id: Some(3),
        },
    ];
    let can = core.objects().resolve("can").unwrap();
    for method in [
        MergeMethod::default(),
        MergeMethod::RelevanceFirst { threshold: 0.3 },
        MergeMethod::Weighted { quality_weight: 0.4 },
    ] {
        let request = inhand_policies::RankRequest {
            object: can,
            task: grasp_id!(8),
            candidates: &candidates,
            method,
        };
        let answer = client.rank(&request).unwrap();
        let mut expected = [inhand_policies::RankedCandidate::EMPTY; 3];
        core.rank(&request, &mut expected).unwrap();
        let got: Vec<_> = answer
            .value
            .ranked()
            .iter()
            .map(|r| (r.candidate, r.relevance.to_bits(), r.selected, r.score.to_bits()))
            .collect();
        let want: Vec<_> = expected
            .iter()
            .map(|r| (r.candidate, r.relevance.to_bits(), r.selected, r.score.to_bits()))
            .collect();
        assert_eq!(got, want, "{mode}: {method:?}");
        // Each entry's sequence, built by the daemon into the answer, is the core's.
        for (plan, r) in answer.value.plans().iter().zip(&expected) {
            assert_eq!(*plan, core.ranked_plan(&request, r), "{mode}: {method:?}");
            assert!(inhand_policies::probability_tie(plan.probability(), r.relevance));
        }
    }
    let c = client.classify(15.0, 130.0).unwrap().value;
    let e = core.objects().classify(15.0, 130.0).unwrap();
    assert_eq!(
        (c.class, &c.posterior[..c.count]),
        (e.class, &e.posterior[..e.count])
    );
    let stats = client.stats().unwrap().value;
    assert_eq!(stats.pid, daemon.pid());
    assert!(stats.requests[inhand_schemas::kind::PLAN as usize][0] >= 54);
    assert_eq!(stats.horizon, 9);
}

#[test]
fn answers_match_the_core_in_spin_mode() {
    check_answers("spin");
}

#[test]
fn answers_match_the_core_in_event_mode() {
    check_answers("event");
}

#[test]
fn answers_match_the_core_in_adaptive_mode() {
    check_answers("adaptive");
}

#[test]
fn outcomes_fold_like_the_core_and_new_generations_are_seen() {
    let daemon = Daemon::start("fold", "adaptive", "");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let mut core = Planner::shipped();
    let can = core.objects().resolve("can").unwrap();
    let mut scratch = core.scratch();
    let mut last_generation = 1;
    for k in 0..30 {
        let outcome = Outcome {
            object: can,
            from: grasp_id!(9),
            to: grasp_id!(8),
            success: k % 5 == 0,
        };
        let ack = client.report(outcome).unwrap();
        assert!(
            ack.generation > last_generation,
            "each acknowledged event makes a new generation"
        );
        last_generation = ack.generation;
        core.fold_outcome(outcome).unwrap();
        // The next query sees at least the acknowledged generation, and the core's answer.
        let answer = client
            .plan(&PlanRequest::new(can, grasp_id!(9), grasp_id!(8)))
            .unwrap();
        assert!(answer.generation >= ack.generation);
        let expected = core
            .plan(&PlanRequest::new(can, grasp_id!(9), grasp_id!(8)), &mut scratch)
            .unwrap();
        assert!(same(&answer.value, &expected), "after {} events", k + 1);
    }
    let model = client.model().unwrap().value;
    assert_eq!(model.source.model_fingerprint, core.model().fingerprint());
    let cell = (can.index() * 33 + 8) * 33 + 7;
    assert_eq!((model.attempts[cell], model.successes[cell]), (30, 6));
    assert_eq!(
        model.p[cell].to_bits(),
        core.model()
            .probability(can, grasp_id!(9), grasp_id!(8))
            .to_bits()
    );
    let stats = client.stats().unwrap().value;
    assert_eq!(stats.events_folded, 30);
    assert_eq!(stats.model_fingerprint, core.model().fingerprint());
    // The plan moved away from the failing direct transition.
    let plan = client
        .plan(&PlanRequest::new(can, grasp_id!(9), grasp_id!(8)))
        .unwrap()
        .value;
    assert!(plan.transitions() >= 2, "{:?}", plan.states());
    // Invalid outcomes are refused and change nothing.
    for bad in [
        Outcome {
            object: can,
            from: grasp_id!(9),
            to: grasp_id!(9),
            success: true,
        },
        Outcome {
            object: ObjectId(19),
            from: grasp_id!(9),
            to: grasp_id!(8),
            success: true,
        },
        // (A grasp outside 1-33 cannot be made; daemon_bad_input sends one raw.)
    ] {
        assert!(
            matches!(client.report(bad), Err(CallError::Refused(_))),
            "{bad:?}"
        );
    }
    assert_eq!(
        client.stats().unwrap().value.model_fingerprint,
        core.model().fingerprint()
    );
}

#[test]
fn sigterm_folds_what_was_accepted_and_exits_0() {
    let mut daemon = Daemon::start("sigterm", "event", "[learner]\nmax_batch = 1\n");
    let prefix = daemon.prefix.clone();
    // The reporter says when its first event is acknowledged, so a slow connect
    // under a loaded machine cannot meet a daemon that is already shutting down.
    let (first_ack, acked) = std::sync::mpsc::channel();
    let reporter = std::thread::spawn(move || {
        let mut client = Client::connect(&prefix).unwrap();
        let mut acknowledged = 0u64;
        for k in 0..10_000u32 {
            let outcome = Outcome {
                object: ObjectId(8),
                from: grasp_id!(9),
                to: grasp_id!(8),
                success: k % 2 == 0,
            };
            match client.report(outcome) {
                Ok(_) => acknowledged += 1,
                Err(_) => break,
            }
            if acknowledged == 1 {
                let _ = first_ack.send(());
            }
        }
        acknowledged
    });
    acked
        .recv_timeout(std::time::Duration::from_secs(20))
        .expect("the reporter's first event acknowledged within 20 s");
    std::thread::sleep(std::time::Duration::from_millis(300));
    let status = daemon.terminate();
    assert!(status.success(), "exit status {status}: {}", daemon.log());
    let acknowledged = reporter.join().unwrap();
    assert!(acknowledged > 0);
    let log = daemon.log();
    let folded: u64 = log
        .split("events_folded=")
        .nth(1)
        .and_then(|s| s.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no summary in the log: {log}"));
    assert!(
        folded >= acknowledged,
        "folded {folded} < acknowledged {acknowledged}"
    );
}

#[test]
fn a_full_learner_queue_answers_busy_and_drops_nothing() {
    use inhand_schemas::{OutcomeEndpoint, RequestHeader, WireOutcomeRequest as OutcomeRequest, status};
    use inhand_tests::harness::RawClient;
    let daemon = Daemon::start("busy", "spin", "[learner]\nqueue_capacity = 1\nmax_batch = 1\n");
    let barrier = std::sync::Barrier::new(4);
    // Four client threads, each with four events in flight per round: 16 events
    // against a queue of one.
    let counts: Vec<(u64, u64)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4u64)
            .map(|c| {
                let (prefix, barrier) = (daemon.prefix.clone(), &barrier);
                s.spawn(move || {
                    let raw = RawClient::<OutcomeEndpoint>::open(&prefix);
                    let (mut ok, mut busy) = (0, 0);
                    for round in 0..20u64 {
                        let batch: Vec<OutcomeRequest> = (0..4u64)
                            .map(|i| OutcomeRequest {
                                header: RequestHeader::new(round * 100 + c * 10 + i),
                                object: 8,
                                from: 9,
                                to: 8,
                                success: u32::from(i % 2 == 0),
                                ..Default::default()
                            })
                            .collect();
                        barrier.wait();
                        let answers = raw.send_all(&batch, std::time::Duration::from_secs(10));
                        for (request, answer) in batch.iter().zip(answers) {
                            let answer = answer.expect("every event is answered, none dropped");
                            assert_eq!(answer.header.sequence, request.header.sequence);
                            match answer.header.status {
                                status::OK => ok += 1,
                                status::BUSY_RETRY => busy += 1,
                                other => panic!("unexpected status {other}"),
                            }
                        }
                    }
                    (ok, busy)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let ok: u64 = counts.iter().map(|c| c.0).sum();
    let busy: u64 = counts.iter().map(|c| c.1).sum();
    assert_eq!(ok + busy, 20 * 16);
    assert!(busy > 0, "a queue of one under 16 events in flight should fill");
    assert!(ok > 0);
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let stats = client.stats().unwrap().value;
    assert_eq!(
        stats.events_folded, ok,
        "exactly the acknowledged events were folded"
    );
    let model = client.model().unwrap().value;
    let cell = (8 * 33 + 8) * 33 + 7;
    assert_eq!(u64::from(model.attempts[cell]), ok);
}
