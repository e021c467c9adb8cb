//! Every field of every request out of range is answered with the right status and
//! field; arbitrary bytes never crash or wedge the daemon, and valid requests
//! interleaved with them keep getting correct answers.

use inhand_policies::grasp_id;
use inhand_policies::{ObjectId, PlanRequest as CoreRequest, Planner};
use inhand_schemas::*;
use inhand_tests::harness::{Daemon, RawClient};
use proptest::prelude::*;
use std::time::Duration;

const WAIT: Duration = Duration::from_secs(5);

/// A named change to a valid request and the (status, field, index) it must get.
type Case<R> = (&'static str, Box<dyn Fn(&mut R)>, u32, u32, u32);

fn valid_plan() -> WirePlanRequest {
    WirePlanRequest {
        header: RequestHeader::new(77),
        object: 2,
        from: 8,
        to: 15,
        ..WirePlanRequest::default()
    }
}

fn valid_rank() -> WireRankRequest {
    let mut r = WireRankRequest {
        header: RequestHeader::new(78),
        object: 8,
        task: 8,
        candidate_count: 3,
        ..WireRankRequest::default()
    };
    for (i, g) in [9u32, 6, 1].into_iter().enumerate() {
        r.candidates[i] = WireCandidate {
            grasp: g,
            has_quality: 1,
            quality: 0.6,
            id: i as u64,
            has_id: 1,
            _reserved: 0,
        };
    }
    r
}

fn expect(header: &ResponseHeader, sequence: u64, status: u32, field: u32, index: u32, what: &str) {
    assert_eq!(header.sequence, sequence, "{what}: sequence echoed");
    assert_eq!(
        (header.status, header.bad_field, header.bad_index),
        (status, field, index),
        "{what}"
    );
}

#[test]
fn every_bad_field_gets_its_status() {
    let daemon = Daemon::start("bad-fields", "spin", "");
    let plan = RawClient::<PlanEndpoint>::open(&daemon.prefix);
    let cases: Vec<Case<WirePlanRequest>> = vec![
        (
            "version 3",
            Box::new(|r| r.header.version = 3),
            status::UNSUPPORTED_VERSION,
            field::VERSION,
            0,
        ),
        (
            "version 0",
            Box::new(|r| r.header.version = 0),
            status::UNSUPPORTED_VERSION,
            field::VERSION,
            0,
        ),
        (
            "header reserved",
            Box::new(|r| r.header._reserved = 1),
            status::INVALID_FIELD,
            field::RESERVED,
            0,
        ),
        (
            "policy 2",
            Box::new(|r| r.policy = 2),
            status::INVALID_FIELD,
            field::POLICY,
            0,
        ),
        (
            "demonstrated policy with alternatives",
            Box::new(|r| {
                r.policy = policy::DEMONSTRATED;
                r.alternatives = 3;
            }),
            status::INVALID_FIELD,
            field::POLICY,
            0,
        ),
        (
            "object 19",
            Box::new(|r| r.object = 19),
            status::INVALID_FIELD,
            field::OBJECT,
            0,
        ),
        (
            "object max",
            Box::new(|r| r.object = u32::MAX),
            status::INVALID_FIELD,
            field::OBJECT,
            0,
        ),
        (
            "from 0",
            Box::new(|r| r.from = 0),
            status::INVALID_FIELD,
            field::FROM,
            0,
        ),
        (
            "from 34",
            Box::new(|r| r.from = 34),
            status::INVALID_FIELD,
            field::FROM,
            0,
        ),
        (
            "from 255",
            Box::new(|r| r.from = 255),
            status::INVALID_FIELD,
            field::FROM,
            0,
        ),
        (
            "from 256",
            Box::new(|r| r.from = 256),
            status::INVALID_FIELD,
            field::FROM,
            0,
        ),
        (
            "to 0",
            Box::new(|r| r.to = 0),
            status::INVALID_FIELD,
            field::TO,
            0,
        ),
        (
            "to 34",
            Box::new(|r| r.to = 34),
            status::INVALID_FIELD,
            field::TO,
            0,
        ),
        (
            "horizon 33",
            Box::new(|r| r.horizon = 33),
            status::INVALID_FIELD,
            field::HORIZON,
            0,
        ),
        (
            "alternatives 17",
            Box::new(|r| r.alternatives = 17),
            status::CAPACITY_EXCEEDED,
            field::ALTERNATIVES,
            0,
        ),
        (
            "excluded 17",
            Box::new(|r| r.excluded_count = 17),
            status::CAPACITY_EXCEEDED,
            field::EXCLUDED_COUNT,
            0,
        ),
        (
            "excluded max",
            Box::new(|r| r.excluded_count = u32::MAX),
            status::CAPACITY_EXCEEDED,
            field::EXCLUDED_COUNT,
            0,
        ),
        (
            "excluded grasp 40",
            Box::new(|r| {
                r.excluded_count = 2;
                r.excluded[0] = [6, 22];
                r.excluded[1] = [1, 40];
            }),
            status::INVALID_FIELD,
            field::EXCLUDED,
            1,
        ),
        (
            "excluded self loop",
            Box::new(|r| {
                r.excluded_count = 1;
                r.excluded[0] = [5, 5];
            }),
            status::INVALID_FIELD,
            field::EXCLUDED,
            0,
        ),
        (
            "avoided 17",
            Box::new(|r| r.avoided_count = 17),
            status::CAPACITY_EXCEEDED,
            field::AVOIDED_COUNT,
            0,
        ),
        (
            "avoided 0",
            Box::new(|r| {
                r.avoided_count = 3;
                r.avoided[..3].copy_from_slice(&[9, 13, 0]);
            }),
            status::INVALID_FIELD,
            field::AVOIDED,
            2,
        ),
        (
            "avoided task",
            Box::new(|r| {
                r.avoided_count = 1;
                r.avoided[0] = 15;
            }),
            status::INVALID_FIELD,
            field::AVOIDED,
            0,
        ),
    ];
    for (what, mutate, status, field, index) in cases {
        let mut r = valid_plan();
        mutate(&mut r);
        let response = plan.send(r, WAIT).unwrap_or_else(|| panic!("{what}: no answer"));
        expect(&response.header, 77, status, field, index, what);
        assert_eq!(response.plan_count, 0, "{what}");
    }
    let good = plan.send(valid_plan(), WAIT).unwrap();
    expect(&good.header, 77, status::OK, field::NONE, 0, "valid");
    assert_eq!(&good.plans[0].grasps[..5], &[8, 6, 22, 2, 15]);

    let rank = RawClient::<RankEndpoint>::open(&daemon.prefix);
    let rank_cases: Vec<Case<WireRankRequest>> = vec![
        (
            "version",
            Box::new(|r| r.header.version = 99),
            status::UNSUPPORTED_VERSION,
            field::VERSION,
            0,
        ),
        (
            "object",
            Box::new(|r| r.object = 19),
            status::INVALID_FIELD,
            field::OBJECT,
            0,
        ),
        (
            "task",
            Box::new(|r| r.task = 34),
            status::INVALID_FIELD,
            field::TO,
            0,
        ),
        (
            "count 65",
            Box::new(|r| r.candidate_count = 65),
            status::CAPACITY_EXCEEDED,
            field::CANDIDATE_COUNT,
            0,
        ),
        (
            "count 0",
            Box::new(|r| r.candidate_count = 0),
            status::INVALID_FIELD,
            field::CANDIDATE_COUNT,
            0,
        ),
        (
            "method",
            Box::new(|r| r.method = 3),
            status::INVALID_FIELD,
            field::METHOD,
            0,
        ),
        (
            "parameter NaN",
            Box::new(|r| r.parameter = f64::NAN),
            status::INVALID_FIELD,
            field::PARAMETER,
            0,
        ),
        (
            "parameter inf",
            Box::new(|r| r.parameter = f64::INFINITY),
            status::INVALID_FIELD,
            field::PARAMETER,
            0,
        ),
        (
            "parameter -0.1",
            Box::new(|r| r.parameter = -0.1),
            status::INVALID_FIELD,
            field::PARAMETER,
            0,
        ),
        (
            "parameter 1.5",
            Box::new(|r| r.parameter = 1.5),
            status::INVALID_FIELD,
            field::PARAMETER,
            0,
        ),
        (
            "grasp 0",
            Box::new(|r| r.candidates[2].grasp = 0),
            status::INVALID_FIELD,
            field::CANDIDATE_GRASP,
            2,
        ),
        (
            "grasp 34",
            Box::new(|r| r.candidates[1].grasp = 34),
            status::INVALID_FIELD,
            field::CANDIDATE_GRASP,
            1,
        ),
        (
            "has_quality 2",
            Box::new(|r| r.candidates[1].has_quality = 2),
            status::INVALID_FIELD,
            field::CANDIDATE_QUALITY,
            1,
        ),
        (
            "quality NaN",
            Box::new(|r| r.candidates[0].quality = f64::NAN),
            status::INVALID_FIELD,
            field::CANDIDATE_QUALITY,
            0,
        ),
        (
            "quality -1",
            Box::new(|r| r.candidates[2].quality = -1.0),
            status::INVALID_FIELD,
            field::CANDIDATE_QUALITY,
            2,
        ),
        (
            "quality inf",
            Box::new(|r| r.candidates[2].quality = f64::INFINITY),
            status::INVALID_FIELD,
            field::CANDIDATE_QUALITY,
            2,
        ),
        (
            "has_id 7",
            Box::new(|r| r.candidates[0].has_id = 7),
            status::INVALID_FIELD,
            field::CANDIDATE_ID,
            0,
        ),
        (
            "candidate reserved",
            Box::new(|r| r.candidates[1]._reserved = 1),
            status::INVALID_FIELD,
            field::RESERVED,
            1,
        ),
    ];
    for (what, mutate, status, field, index) in rank_cases {
        let mut r = valid_rank();
        mutate(&mut r);
        let response = rank.send(r, WAIT).unwrap_or_else(|| panic!("{what}: no answer"));
        expect(&response.header, 78, status, field, index, what);
    }
    let good = rank.send(valid_rank(), WAIT).unwrap();
    expect(&good.header, 78, status::OK, field::NONE, 0, "valid rank");
    assert_eq!(good.count, 3);

    let classify = RawClient::<ClassifyEndpoint>::open(&daemon.prefix);
    let c = |d: f64, l: f64| WireClassifyRequest {
        header: RequestHeader::new(79),
        diameter_mm: d,
        length_mm: l,
    };
    for (d, l, field) in [
        (f64::NAN, 10.0, field::DIAMETER),
        (f64::INFINITY, 10.0, field::DIAMETER),
        (-1.0, 10.0, field::DIAMETER),
        (0.0, 10.0, field::DIAMETER),
        (1e5, 10.0, field::DIAMETER),
        (10.0, f64::NAN, field::LENGTH),
        (10.0, -0.0, field::LENGTH),
        (10.0, f64::NEG_INFINITY, field::LENGTH),
    ] {
        let response = classify.send(c(d, l), WAIT).unwrap();
        expect(
            &response.header,
            79,
            status::INVALID_FIELD,
            field,
            0,
            &format!("classify {d} x {l}"),
        );
    }
    let good = classify.send(c(15.0, 130.0), WAIT).unwrap();
    assert_eq!(
        (good.header.status, good.class, good.class_count),
        (status::OK, 2, 9)
    );

    let outcome = RawClient::<OutcomeEndpoint>::open(&daemon.prefix);
    let o = |object: u32, from: u32, to: u32, success: u32| WireOutcomeRequest {
        header: RequestHeader::new(80),
        object,
        from,
        to,
        success,
        ..Default::default()
    };
    let with_actions = |actions: [u8; 4]| WireOutcomeRequest {
        actions,
        ..o(8, 9, 8, 1)
    };
    // Pose classes are numbered from 1; the pen (object 2) has 6, its tripod grasp
    // (14) turns it.
    let posed = |object: u32, from: u32, to: u32, from_pose: u16, to_pose: u16| WireOutcomeRequest {
        from_pose,
        to_pose,
        ..o(object, from, to, 0)
    };
    for (request, field) in [
        // A code after a 0, a sequence the hand does not offer for 9 -> 8 (it offers
        // finger-gait-middle, code 10), codes outside the library.
        (with_actions([10, 0, 3, 0]), field::ACTIONS),
        (with_actions([6, 0, 0, 0]), field::ACTIONS),
        (with_actions([200, 0, 0, 0]), field::ACTIONS),
        // One pose named without the other; a grasp change between two pose classes
        // or in one the object does not have; a rotation to the same class, out of the
        // classes, or with actions its step does not name.
        (posed(2, 14, 14, 0, 3), field::FROM_POSE),
        (posed(2, 14, 14, 3, 0), field::TO_POSE),
        (posed(2, 8, 6, 1, 2), field::TO_POSE),
        (posed(2, 8, 6, 7, 7), field::FROM_POSE),
        (posed(2, 8, 6, u16::MAX, u16::MAX), field::FROM_POSE),
        (posed(2, 14, 14, 1, 1), field::TO_POSE),
        (posed(2, 14, 14, 1, 7), field::TO_POSE),
        (posed(2, 14, 14, 7, 1), field::FROM_POSE),
        (posed(19, 14, 14, 1, 2), field::OBJECT),
        (
            WireOutcomeRequest {
                actions: [6, 0, 0, 0],
                ..posed(2, 14, 14, 1, 2)
            },
            field::ACTIONS,
        ),
        (o(8, 9, 8, 2), field::SUCCESS),
        (o(8, 9, 8, u32::MAX), field::SUCCESS),
        (o(8, 9, 9, 1), field::TO),
        (o(100, 9, 8, 1), field::OBJECT),
        (o(8, 0, 8, 1), field::FROM),
        (o(8, 9, 255, 0), field::TO),
    ] {
        let response = outcome.send(request, WAIT).unwrap();
        expect(
            &response.header,
            80,
            status::INVALID_FIELD,
            field,
            0,
            &format!("{request:?}"),
        );
    }
    let demonstration = RawClient::<DemonstrationEndpoint>::open(&daemon.prefix);
    let d = |object: u32, grasps: &[u32]| {
        let mut r = WireDemonstrationRequest {
            header: RequestHeader::new(83),
            object,
            grasp_count: grasps.len() as u32,
            ..WireDemonstrationRequest::default()
        };
        r.grasps[..grasps.len()].copy_from_slice(grasps);
        r
    };
    let too_long = {
        let mut r = d(2, &[8, 6]);
        r.grasp_count = MAX_PLAN_GRASPS as u32 + 1;
        r
    };
    let reserved = {
        let mut r = d(2, &[8, 6]);
        r._reserved = 1;
        r
    };
    for (request, status, field, index) in [
        (d(19, &[8, 6, 15]), status::INVALID_FIELD, field::OBJECT, 0),
        (d(2, &[]), status::INVALID_FIELD, field::GRASP_COUNT, 0),
        (d(2, &[8]), status::INVALID_FIELD, field::GRASP_COUNT, 0),
        (too_long, status::CAPACITY_EXCEEDED, field::GRASP_COUNT, 0),
        (d(2, &[8, 0, 15]), status::INVALID_FIELD, field::GRASPS, 1),
        (d(2, &[8, 6, 34]), status::INVALID_FIELD, field::GRASPS, 2),
        (d(2, &[8, 6, 6, 15]), status::INVALID_FIELD, field::GRASPS, 2),
        (d(2, &[8, 15, 6, 15]), status::INVALID_FIELD, field::GRASPS, 1),
        (reserved, status::INVALID_FIELD, field::RESERVED, 0),
    ] {
        let response = demonstration.send(request, WAIT).unwrap();
        expect(
            &response.header,
            83,
            status,
            field,
            index,
            &format!("demonstration {:?}", &request.grasps[..4]),
        );
        assert_eq!(response.transitions, 0);
    }
    let demonstrations = RawClient::<DemonstrationsEndpoint>::open(&daemon.prefix);
    for (object, reserved, field) in [
        (19, 0, field::OBJECT),
        (u32::MAX, 0, field::OBJECT),
        (2, 5, field::RESERVED),
    ] {
        let request = WireDemonstrationsRequest {
            header: RequestHeader::new(84),
            object,
            _reserved: reserved,
        };
        let response = demonstrations.send(request, WAIT).unwrap();
        expect(
            &response.header,
            84,
            status::INVALID_FIELD,
            field,
            0,
            "demonstrations",
        );
        assert_eq!(response.transitions, 0);
    }
    let stats = RawClient::<StatsEndpoint>::open(&daemon.prefix);
    let bad_version = WireInfoRequest {
        header: RequestHeader {
            version: 7,
            _reserved: 0,
            sequence: 81,
        },
    };
    expect(
        &stats.send(bad_version, WAIT).unwrap().header,
        81,
        status::UNSUPPORTED_VERSION,
        field::VERSION,
        0,
        "stats",
    );
    // The model answer is over half a megabyte, returned by value: on a thread with
    // the stack for it (a test thread has 2 MiB, and a debug build copies it).
    let prefix = daemon.prefix.clone();
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || {
            let model = RawClient::<ModelEndpoint>::open(&prefix);
            expect(
                &model.send(bad_version, WAIT).unwrap().header,
                81,
                status::UNSUPPORTED_VERSION,
                field::VERSION,
                0,
                "model",
            );
        })
        .unwrap()
        .join()
        .unwrap();
    // Nothing was folded by the refused outcomes and demonstrations.
    let s = stats
        .send(
            WireInfoRequest {
                header: RequestHeader::new(82),
            },
            WAIT,
        )
        .unwrap();
    assert_eq!(
        (s.header.status, s.events_folded, s.header.generation),
        (status::OK, 0, 1)
    );
    assert!(s.requests[kind::PLAN as usize][status::INVALID_FIELD as usize] >= 10);
}

fn bytes_of<T: Copy>(value: &T) -> Vec<u8> {
    // SAFETY: reading the bytes of a plain `#[repr(C)]` value.
    unsafe { std::slice::from_raw_parts((value as *const T).cast::<u8>(), std::mem::size_of::<T>()).to_vec() }
}

/// Arbitrary payload bytes, half of them with a valid header so validation goes deep.
fn payload(size: usize) -> impl Strategy<Value = Vec<u8>> {
    (prop::collection::vec(any::<u8>(), size), any::<bool>()).prop_map(|(mut bytes, valid_header)| {
        if valid_header {
            bytes[..4].copy_from_slice(&SCHEMA_VERSION.to_le_bytes());
            bytes[4..8].fill(0);
        }
        bytes
    })
}

fn sequence_of(bytes: &[u8]) -> u64 {
    u64::from_le_bytes(bytes[8..16].try_into().unwrap())
}

#[test]
fn arbitrary_bytes_never_crash_or_wedge_the_daemon() {
    let daemon = Daemon::start("fuzz", "spin", "");
    let plan = RawClient::<PlanEndpoint>::open(&daemon.prefix);
    let rank = RawClient::<RankEndpoint>::open(&daemon.prefix);
    let classify = RawClient::<ClassifyEndpoint>::open(&daemon.prefix);
    let outcome = RawClient::<OutcomeEndpoint>::open(&daemon.prefix);
    let demonstration = RawClient::<DemonstrationEndpoint>::open(&daemon.prefix);
    let stats = RawClient::<StatsEndpoint>::open(&daemon.prefix);
    let posed = RawClient::<PosedPlanEndpoint>::open(&daemon.prefix);
    let alternatives = RawClient::<PosedAlternativesEndpoint>::open(&daemon.prefix);
    let core = Planner::shipped();
    let mut scratch = core.scratch();
    let expected = core
        .plan(
            &CoreRequest::new(ObjectId(2), grasp_id!(8), grasp_id!(15)),
            &mut scratch,
        )
        .unwrap();
    let check_valid = |plan: &RawClient<PlanEndpoint>| {
        let good = plan
            .send(valid_plan(), WAIT)
            .expect("a valid request is still answered");
        assert_eq!(good.header.status, status::OK);
        let n = good.plans[0].grasp_count as usize;
        let got: Vec<u16> = good.plans[0].grasps[..n]
            .iter()
            .map(|g| (*g - 1) as u16)
            .collect();
        assert_eq!(got, expected.states());
        assert_eq!(
            good.plans[0].probability.to_bits(),
            expected.probability().to_bits()
        );
    };
    let config = ProptestConfig {
        cases: 48,
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let mut runner = proptest::test_runner::TestRunner::new(config);
    let sizes = (
        std::mem::size_of::<WirePlanRequest>(),
        std::mem::size_of::<WireRankRequest>(),
        std::mem::size_of::<WireClassifyRequest>(),
        std::mem::size_of::<WireOutcomeRequest>(),
        std::mem::size_of::<WireInfoRequest>(),
        std::mem::size_of::<WireDemonstrationRequest>(),
        std::mem::size_of::<WirePosedPlanRequest>(),
        std::mem::size_of::<WirePosedAlternativesRequest>(),
    );
    runner
        .run(
            &(
                payload(sizes.0),
                payload(sizes.1),
                payload(sizes.2),
                payload(sizes.3),
                payload(sizes.4),
                payload(sizes.5),
                payload(sizes.6),
                payload(sizes.7),
            ),
            |(p, r, c, o, s, d, q, k)| {
                let answers = [
                    plan.send_bytes(&p, WAIT).map(|x| (x.header, sequence_of(&p))),
                    rank.send_bytes(&r, WAIT).map(|x| (x.header, sequence_of(&r))),
                    classify.send_bytes(&c, WAIT).map(|x| (x.header, sequence_of(&c))),
                    outcome.send_bytes(&o, WAIT).map(|x| (x.header, sequence_of(&o))),
                    stats.send_bytes(&s, WAIT).map(|x| (x.header, sequence_of(&s))),
                    demonstration
                        .send_bytes(&d, WAIT)
                        .map(|x| (x.header, sequence_of(&d))),
                    posed.send_bytes(&q, WAIT).map(|x| (x.header, sequence_of(&q))),
                    alternatives
                        .send_bytes(&k, WAIT)
                        .map(|x| (x.header, sequence_of(&k))),
                ];
                for answer in answers {
                    let (header, sequence) = answer.expect("every request is answered");
                    prop_assert_eq!(header.sequence, sequence);
                    prop_assert!((header.status as usize) < status::COUNT);
                }
                check_valid(&plan);
                Ok(())
            },
        )
        .unwrap();
    // The typed encoding and the raw bytes agree (the fuzzer writes what a peer would).
    assert_eq!(
        bytes_of(&valid_plan()).len(),
        std::mem::size_of::<WirePlanRequest>()
    );
    check_valid(&plan);
}

fn valid_posed() -> WirePosedPlanRequest {
    WirePosedPlanRequest {
        header: RequestHeader::new(79),
        object: 2,
        from: 14,
        from_pose: 3,
        to: 15,
        to_pose: 1,
        ..WirePosedPlanRequest::default()
    }
}

/// Bad fields of a posed request, each with the refusal it must get (the posed plan
/// and posed alternatives endpoints decode them alike).
fn posed_cases() -> Vec<Case<WirePosedPlanRequest>> {
    vec![
        (
            "version 3",
            Box::new(|r| r.header.version = 3),
            status::UNSUPPORTED_VERSION,
            field::VERSION,
            0,
        ),
        (
            "policy 2",
            Box::new(|r| r.policy = 2),
            status::INVALID_FIELD,
            field::POLICY,
            0,
        ),
        (
            "object 19",
            Box::new(|r| r.object = 19),
            status::INVALID_FIELD,
            field::OBJECT,
            0,
        ),
        (
            "from 34",
            Box::new(|r| r.from = 34),
            status::INVALID_FIELD,
            field::FROM,
            0,
        ),
        (
            "to 0",
            Box::new(|r| r.to = 0),
            status::INVALID_FIELD,
            field::TO,
            0,
        ),
        (
            "from pose 7",
            Box::new(|r| r.from_pose = 7),
            status::INVALID_FIELD,
            field::FROM_POSE,
            0,
        ),
        (
            "to pose max",
            Box::new(|r| r.to_pose = u32::MAX),
            status::INVALID_FIELD,
            field::TO_POSE,
            0,
        ),
        (
            "horizon 33",
            Box::new(|r| r.horizon = 33),
            status::INVALID_FIELD,
            field::HORIZON,
            0,
        ),
        (
            "horizon 32 to any pose",
            Box::new(|r| {
                r.horizon = 32;
                r.to_pose = 0;
            }),
            status::INVALID_FIELD,
            field::HORIZON,
            0,
        ),
        (
            "17 exclusions",
            Box::new(|r| r.excluded_count = 17),
            status::CAPACITY_EXCEEDED,
            field::EXCLUDED_COUNT,
            0,
        ),
        (
            "17 avoided states",
            Box::new(|r| r.avoided_state_count = 17),
            status::CAPACITY_EXCEEDED,
            field::AVOIDED_STATE_COUNT,
            0,
        ),
        (
            "excluded stay",
            Box::new(|r| {
                r.excluded_count = 2;
                r.excluded[0] = [6, 22];
                r.excluded[1] = [6, 6];
            }),
            status::INVALID_FIELD,
            field::EXCLUDED,
            1,
        ),
        (
            "avoided state without a pose",
            Box::new(|r| {
                r.avoided_state_count = 1;
                r.avoided_states[0] = [6, 0];
            }),
            status::INVALID_FIELD,
            field::AVOIDED_STATES,
            0,
        ),
        (
            "avoided state in pose 7",
            Box::new(|r| {
                r.avoided_state_count = 2;
                r.avoided_states[0] = [6, 1];
                r.avoided_states[1] = [6, 7];
            }),
            status::INVALID_FIELD,
            field::AVOIDED_STATES,
            1,
        ),
        (
            "the task state avoided",
            Box::new(|r| {
                r.avoided_state_count = 1;
                r.avoided_states[0] = [15, 1];
            }),
            status::INVALID_FIELD,
            field::AVOIDED_STATES,
            0,
        ),
    ]
}

#[test]
fn every_bad_posed_field_gets_its_status() {
    let daemon = Daemon::start("bad-posed", "spin", "");
    let posed = RawClient::<PosedPlanEndpoint>::open(&daemon.prefix);
    let good = posed.send(valid_posed(), WAIT).expect("answered");
    expect(&good.header, 79, status::OK, field::NONE, 0, "valid");
    // The pen has 6 pose classes; the start is the one asked, the plan ends in pose 1.
    assert_eq!((good.pose_classes, good.from_pose), (6, 3));
    let n = good.plan.state_count as usize;
    assert!(n >= 2);
    assert_eq!((good.plan.grasps[0], good.plan.poses[0]), (14, 3));
    assert_eq!((good.plan.grasps[n - 1], good.plan.poses[n - 1]), (15, 1));
    for (what, change, status, field, index) in posed_cases() {
        let mut r = valid_posed();
        change(&mut r);
        let answer = posed.send(r, WAIT).unwrap_or_else(|| panic!("{what}: answered"));
        expect(&answer.header, 79, status, field, index, what);
        assert_eq!(answer.plan.state_count, 0, "{what}: no plan in a refusal");
    }
    // Avoiding a posed state on the way is a replan that goes around it.
    let mut r = valid_posed();
    let second = (good.plan.grasps[1], good.plan.poses[1]);
    r.avoided_state_count = 1;
    r.avoided_states[0] = [second.0, second.1];
    let around = posed.send(r, WAIT).expect("answered");
    expect(&around.header, 79, status::OK, field::NONE, 0, "avoiding a state");
    let m = around.plan.state_count as usize;
    assert!(m >= 2);
    assert!(
        (0..m).all(|k| (around.plan.grasps[k], around.plan.poses[k]) != second),
        "{around:?}"
    );
}

#[test]
fn every_bad_posed_alternatives_field_gets_its_status() {
    let daemon = Daemon::start("bad-posed-k", "spin", "");
    let alternatives = RawClient::<PosedAlternativesEndpoint>::open(&daemon.prefix);
    let valid = |k: u32| WirePosedAlternativesRequest {
        query: valid_posed(),
        alternatives: k,
        _reserved: 0,
    };
    let good = alternatives.send(valid(4), WAIT).expect("answered");
    expect(&good.header, 79, status::OK, field::NONE, 0, "valid");
    assert_eq!((good.pose_classes, good.from_pose, good.plan_count), (6, 3, 4));
    for plan in &good.plans[..4] {
        let n = plan.state_count as usize;
        assert_eq!((plan.grasps[0], plan.poses[0]), (14, 3));
        assert_eq!((plan.grasps[n - 1], plan.poses[n - 1]), (15, 1));
    }
    assert!(
        good.plans[..4]
            .windows(2)
            .all(|w| w[0].probability >= w[1].probability)
    );
    assert_eq!(good.plans[4].state_count, 0);
    let own: Vec<Case<WirePosedAlternativesRequest>> = vec![
        (
            "0 alternatives",
            Box::new(|r| r.alternatives = 0),
            status::CAPACITY_EXCEEDED,
            field::ALTERNATIVES,
            0,
        ),
        (
            "17 alternatives",
            Box::new(|r| r.alternatives = 17),
            status::CAPACITY_EXCEEDED,
            field::ALTERNATIVES,
            0,
        ),
        (
            "reserved 1",
            Box::new(|r| r._reserved = 1),
            status::INVALID_FIELD,
            field::RESERVED,
            0,
        ),
        (
            "the demonstrated policy",
            Box::new(|r| r.query.policy = 1),
            status::INVALID_FIELD,
            field::POLICY,
            0,
        ),
    ];
    let shared = posed_cases()
        .into_iter()
        .map(|(what, change, status, field, index)| {
            let change: Box<dyn Fn(&mut WirePosedAlternativesRequest)> =
                Box::new(move |r| change(&mut r.query));
            (what, change, status, field, index)
        });
    for (what, change, status, field, index) in own.into_iter().chain(shared) {
        let mut r = valid(4);
        change(&mut r);
        let answer = alternatives
            .send(r, WAIT)
            .unwrap_or_else(|| panic!("{what}: answered"));
        expect(&answer.header, 79, status, field, index, what);
        assert_eq!(answer.plan_count, 0, "{what}: no plans in a refusal");
        assert!(answer.plans.iter().all(|p| p.state_count == 0), "{what}");
    }
    // Still answering after every refusal, and the request thread's plans too.
    let again = alternatives.send(valid(16), WAIT).expect("answered");
    expect(&again.header, 79, status::OK, field::NONE, 0, "valid again");
    assert_eq!(again.plans[..4], good.plans[..4]);
    let posed = RawClient::<PosedPlanEndpoint>::open(&daemon.prefix);
    let plan = posed.send(valid_posed(), WAIT).expect("answered");
    assert_eq!(plan.plan, good.plans[0]);
}
