//! A daemon's rejection turns back into the planner's own error: for requests with
//! every kind of fault, the core error the planner gives, sent over the wire as a
//! rejection and rebuilt by the client from what it asked, is the same error (so the
//! client prints the offline planner's sentence).

use inhand_policies::*;
use inhand_schemas::*;
use proptest::prelude::*;

fn grasp() -> impl Strategy<Value = GraspId> {
    (1u8..=33).prop_map(|g| GraspId::new(g).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn plan_refusals_round_trip(
        object in 0u32..24,
        from in grasp(),
        to in grasp(),
        excluded in prop::collection::vec((grasp(), grasp()), 0..4),
        avoided in prop::collection::vec(grasp(), 0..4),
        horizon in prop::option::of(0usize..40),
        alternatives in 0usize..18,
        small in any::<bool>(),
    ) {
        // A smaller taxonomy makes "not in the taxonomy" reachable with valid ids.
        let size = CatalogSize { grasps: if small { 30 } else { 33 }, objects: 19 };
        let request = PlanRequest { object: ObjectId(object), from, to, excluded: &excluded, avoided: &avoided, horizon };
        if let Err(e) = request.check(size, alternatives) {
            let call = PlanCall { request, alternatives, policy: Policy::Model };
            prop_assert_eq!(PlanEndpoint::refusal(&call, Rejection::from(e), size), Refusal::Plan(e));
        }
    }

    #[test]
    fn rank_refusals_round_trip(
        object in 0u32..24,
        task in grasp(),
        grasps in prop::collection::vec(grasp(), 0..5),
        qualities in prop::collection::vec(prop::option::of(-0.5f64..1.5), 5),
        parameter in -0.5f64..1.5,
        small in any::<bool>(),
    ) {
        let size = CatalogSize { grasps: if small { 30 } else { 33 }, objects: 19 };
        let candidates: Vec<Candidate> = grasps.iter().zip(&qualities)
            .map(|(&grasp, &quality)| Candidate { grasp, quality, id: None }).collect();
        let request = RankRequest {
            object: ObjectId(object),
            task,
            candidates: &candidates,
            method: MergeMethod::QualityFirst { threshold: parameter },
        };
        if let Err(e) = request.check(size) {
            prop_assert_eq!(RankEndpoint::refusal(&request, Rejection::from(e), size), Refusal::Rank(e));
        }
    }

    #[test]
    fn event_refusals_round_trip(object in 0u32..24, grasps in prop::collection::vec(grasp(), 0..6), success in any::<bool>()) {
        let size = CatalogSize { grasps: 30, objects: 19 };
        if let [from, to, ..] = grasps[..] {
            let outcome = Outcome { object: ObjectId(object), from, to, success };
            if let Err(e) = outcome.check(size) {
                prop_assert_eq!(OutcomeEndpoint::refusal(&outcome.into(), Rejection::from(e), size), Refusal::Outcome(e));
            }
        }
        let call = DemonstrationCall { object: ObjectId(object), sequence: &grasps };
        if let Err(e) = Demonstration::new(call.object, call.sequence).and_then(|d| d.check(size)) {
            prop_assert_eq!(DemonstrationEndpoint::refusal(&call, Rejection::from(e), size), Refusal::Demonstration(e));
        }
    }
}

#[test]
fn a_rejection_the_planner_would_not_give_stays_a_contract_refusal() {
    let size = CatalogSize {
        grasps: 33,
        objects: 9,
    };
    let request = PlanRequest::new(ObjectId(2), grasp_id!(8), grasp_id!(15));
    let call = PlanCall {
        request,
        alternatives: 0,
        policy: Policy::Model,
    };
    let version = Rejection {
        status: status::UNSUPPORTED_VERSION,
        field: field::VERSION,
        index: 0,
    };
    assert_eq!(
        PlanEndpoint::refusal(&call, version, size),
        Refusal::Contract(version)
    );
    assert_eq!(
        Refusal::Contract(version).to_string(),
        "the daemon refused the request: unsupported-version in field version"
    );
    let cylinder = Cylinder {
        diameter_mm: f64::NAN,
        length_mm: 10.0,
    };
    let rejection = Rejection::invalid(field::DIAMETER, 0);
    assert!(
        matches!(ClassifyEndpoint::refusal(&cylinder, rejection, size), Refusal::Classify(ClassifyError::Diameter(d)) if d.is_nan())
    );
}
