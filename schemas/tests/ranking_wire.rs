//! A ranking over the wire: every entry's plan is the planner's for its grasp, also
//! where candidates share a grasp (written and decoded once, copied for the rest),
//! and a copied plan is still checked: one entry's plan changed on the wire is read
//! as that plan, or refused, never taken for its grasp's earlier one.

use inhand_policies::*;
use inhand_schemas::*;
use proptest::prelude::*;

fn rank_over_wire(
    planner: &Planner,
    request: &RankRequest<'_>,
    tamper: impl FnOnce(&mut WireRankResponse),
) -> Result<Ranking, BadResponse> {
    let mut wire_request = bytemuck::zeroed_box::<WireRankRequest>();
    RankEndpoint::fill(request, &mut wire_request);
    let mut ranked = vec![RankedCandidate::EMPTY; request.candidates.len()];
    let n = planner.rank(request, &mut ranked).unwrap();
    let mut response = bytemuck::zeroed_box::<WireRankResponse>();
    inhand_schemas::endpoint::rank::write_ranking(
        &ranked[..n],
        |r| planner.ranked_plan(request, r),
        &mut response,
    );
    tamper(&mut response);
    RankEndpoint::read(request, &response)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn every_plan_is_its_grasps_also_when_grasps_repeat(
        object in 0u32..19,
        task in 1u8..=33,
        grasps in prop::collection::vec(1u8..=33, 1..=inhand_policies::MAX_CANDIDATES),
    ) {
        let planner = Planner::shipped();
        let candidates: Vec<Candidate> = grasps
            .iter()
            .enumerate()
            .map(|(i, &g)| Candidate { grasp: GraspId::new(g).unwrap(), quality: Some((i % 7) as f64 / 7.0), id: None })
            .collect();
        let request = RankRequest::new(ObjectId(object), GraspId::new(task).unwrap(), &candidates);
        let ranking = rank_over_wire(&planner, &request, |_| {}).unwrap();
        prop_assert_eq!(ranking.ranked().len(), candidates.len());
        for (r, plan) in ranking.ranked().iter().zip(ranking.plans()) {
            prop_assert_eq!(*plan, planner.ranked_plan(&request, r));
        }
    }
}

/// Two candidates of one reachable grasp; the second entry's copied plan is changed.
fn tampered(tamper: impl FnOnce(&mut WirePlan)) -> (Result<Ranking, BadResponse>, Plan) {
    let planner = Planner::shipped();
    let pen = planner.objects().resolve("pen").unwrap();
    let candidates = [
        Candidate {
            grasp: grasp_id!(8),
            quality: Some(0.9),
            id: None,
        },
        Candidate {
            grasp: grasp_id!(8),
            quality: Some(0.8),
            id: None,
        },
    ];
    let request = RankRequest::new(pen, grasp_id!(15), &candidates);
    let honest = rank_over_wire(&planner, &request, |_| {}).unwrap().plans()[0];
    assert!(honest.transitions() > 1, "the test needs a plan of several steps");
    (
        rank_over_wire(&planner, &request, |r| tamper(&mut r.ranked[1].plan)),
        honest,
    )
}

#[test]
fn a_copied_plan_that_differs_on_the_wire_is_decoded_and_checked() {
    // Out of range: refused, although an earlier entry of the grasp was fine.
    let (read, _) = tampered(|p| p.grasps[1] = 200);
    assert_eq!(
        read.unwrap_err(),
        BadResponse("plan names a grasp outside the taxonomy")
    );
    // Valid but different (unreachable): read as sent, not as the grasp's first plan.
    let (read, honest) = tampered(|p| *p = bytemuck::Zeroable::zeroed());
    let ranking = read.unwrap();
    assert_eq!(ranking.plans()[0], honest);
    assert_eq!(ranking.plans()[1], Plan::UNREACHABLE);
}
