//! The client door, against a real daemon: names resolve against the daemon's own
//! catalog, ids cannot be out of range, plans read as grasps, and a refusal reads as
//! the offline planner's error.

use inhand_client::prelude::*;
use inhand_policies::{Planner, Taxonomy};
use inhand_schemas::Catalog;
use inhand_tests::harness::Daemon;

#[test]
fn names_resolve_against_the_daemons_catalog_as_offline() {
    let daemon = Daemon::start("door-names", "spin", "");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let shipped = Planner::shipped();
    // The catalog the daemon sends is the planner's own.
    assert_eq!(client.catalog().unwrap(), &Catalog::of(&shipped));
    let taxonomy = Taxonomy::shipped();
    let texts = [
        "test tube",
        "Test Tube",
        "pen",
        "can",
        "bottle",
        "rubik's cube",
        "mug handle",
        "mug-body",
        "anvil",
        "pen;",
        "",
    ];
    for text in texts {
        let offline = shipped.objects().resolve(text);
        match client.object(text) {
            Ok(id) => assert_eq!(Ok(id), offline, "{text}"),
            Err(CallError::UnknownObject(e)) => assert_eq!(Err(e), offline, "{text}"),
            Err(e) => panic!("{text}: {e}"),
        }
    }
    for text in [
        "tip-pinch",
        "Tip Pinch",
        "24",
        " 9 ",
        "0",
        "34",
        "hook",
        "fixed-hook",
        "tip/pinch",
    ] {
        let offline = taxonomy.parse_grasp(text);
        match client.grasp(text) {
            Ok(id) => assert_eq!(Ok(id), offline, "{text}"),
            Err(CallError::UnknownGrasp(e)) => {
                assert_eq!(e.to_string(), offline.unwrap_err().to_string(), "{text}")
            }
            Err(e) => panic!("{text}: {e}"),
        }
    }
    // A controller needs no id of its own: the seed's pipette by name.
    let tube = client.object("test tube").unwrap();
    let (from, to) = (
        client.grasp("prismatic-2-finger").unwrap(),
        client.grasp("fixed-hook").unwrap(),
    );
    let plan = client.plan(&PlanRequest::new(tube, from, to)).unwrap().value;
    let grasps: Vec<u8> = plan.grasps().map(GraspId::get).collect();
    assert_eq!(grasps, [8, 6, 22, 2, 15]);
    assert_eq!(
        format!("{plan:?}"),
        "Plan { grasps: [8, 6, 22, 2, 15], probability: 0.40960000000000013 }"
    );
}

#[test]
fn a_refusal_reads_as_the_offline_planners_error() {
    let daemon = Daemon::start("door-refusal", "spin", "");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let planner = Planner::shipped();
    let pen = client.object("pen").unwrap();
    let (from, to) = (grasp_id!(8), grasp_id!(15));
    /// Exclusions, avoided grasps and a horizon the planner refuses.
    type Case = (Vec<(GraspId, GraspId)>, Vec<GraspId>, Option<usize>);
    let cases: Vec<Case> = vec![
        (vec![], vec![grasp_id!(9), to], None),
        (
            vec![(grasp_id!(6), grasp_id!(22)), (grasp_id!(5), grasp_id!(5))],
            vec![],
            None,
        ),
        (vec![], vec![], Some(40)),
        (vec![(grasp_id!(1), grasp_id!(2)); 17], vec![], None),
    ];
    for (excluded, avoided, horizon) in cases {
        let request = PlanRequest {
            excluded: &excluded,
            avoided: &avoided,
            horizon,
            ..PlanRequest::new(pen, from, to)
        };
        let offline = planner.plan(&request, &mut planner.scratch()).unwrap_err();
        match client.plan(&request) {
            Err(CallError::Refused(refusal)) => {
                assert_eq!(refusal, Refusal::Plan(offline));
                assert_eq!(CallError::Refused(refusal).to_string(), offline.to_string());
            }
            other => panic!("{request:?}: expected a refusal, got {other:?}"),
        }
    }
    // Out of the planner's hands: an unknown object for ranking, a stay for an event.
    let candidates = [Candidate {
        grasp: grasp_id!(9),
        quality: Some(2.0),
        id: None,
    }];
    match client.rank(&RankRequest::new(ObjectId(19), to, &candidates)) {
        Err(CallError::Refused(Refusal::Rank(RankError::Object(ObjectId(19))))) => {}
        other => panic!("{other:?}"),
    }
    match client.rank(&RankRequest::new(pen, to, &candidates)) {
        Err(e @ CallError::Refused(Refusal::Rank(RankError::Quality { index: 0, .. }))) => {
            assert_eq!(e.to_string(), "candidate 0: quality 2 is not a number in [0, 1]");
        }
        other => panic!("{other:?}"),
    }
    let stay = Outcome {
        object: pen,
        from,
        to: from,
        success: true,
    };
    match client.report(stay) {
        Err(e @ CallError::Refused(Refusal::Outcome(FoldError::SameGrasp(_)))) => {
            assert_eq!(
                e.to_string(),
                "from and to are both grasp 8: staying is not a transition"
            );
        }
        other => panic!("{other:?}"),
    }
    match client.classify(f64::NAN, 10.0) {
        Err(CallError::Refused(Refusal::Classify(ClassifyError::Diameter(d)))) => assert!(d.is_nan()),
        other => panic!("{other:?}"),
    }
    // Nothing refused was folded.
    assert_eq!(client.stats().unwrap().value.events_folded, 0);
}
