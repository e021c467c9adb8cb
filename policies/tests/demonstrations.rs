//! Demonstrations teach the policy of eq. 4.23: the planner's walk over them agrees
//! with the table-built policy, enough demonstrations of a route make the walk follow
//! it, constraints hold, restores equal live counting, and bad sequences count nothing.

use inhand_policies::*;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn ids(sequence: &[u8]) -> Vec<GraspId> {
    sequence.iter().map(|&g| GraspId::new(g).unwrap()).collect()
}

/// A random demonstration between distinct grasps the object's class can be held in
/// that never revisits its task early.
fn random_demonstration(rng: &mut StdRng, planner: &Planner, object: ObjectId) -> Vec<GraspId> {
    let held = planner.objects().class_of(object).unwrap().compatible_grasps();
    let pick = |rng: &mut StdRng| held[rng.random_range(0..held.len())];
    let task = pick(rng);
    let len = rng.random_range(2..=6usize);
    let mut sequence = Vec::with_capacity(len);
    while sequence.len() < len - 1 {
        let g = pick(rng);
        if g != task && sequence.last() != Some(&g) {
            sequence.push(g);
        }
    }
    sequence.push(task);
    sequence
}

#[test]
fn the_walk_equals_the_table_policys_greedy_walk() {
    let mut planner = Planner::shipped();
    let ball = planner.objects().resolve("orange").unwrap();
    let mut rng = StdRng::seed_from_u64(7);
    for _ in 0..300 {
        let demonstration = random_demonstration(&mut rng, &planner, ball);
        planner.demonstrate(ball, &demonstration).unwrap();
    }
    let table = planner.demonstrated_policy(ball).unwrap();
    let mut scratch = planner.scratch();
    let horizon = planner.horizon();
    let mut reached = 0;
    for from in 0..33 {
        for to in 0..33 {
            let request = PlanRequest::new(
                ball,
                GraspId::from_index(from).unwrap(),
                GraspId::from_index(to).unwrap(),
            );
            let walk = planner.plan_demonstrated(&request, &mut scratch).unwrap();
            let expected = table.greedy_sequence(from, to, horizon);
            let got: Option<Vec<usize>> =
                (!walk.is_unreachable()).then(|| walk.states().iter().map(|&s| usize::from(s)).collect());
            assert_eq!(got, expected, "{from} -> {to}");
            reached += usize::from(got.is_some());
        }
    }
    // Demonstrations pass only through grasps the ball can be held in.
    let held = planner
        .objects()
        .class_of(ball)
        .unwrap()
        .compatible_grasps()
        .len();
    assert!(
        reached >= held * (held - 1) / 2,
        "only {reached} walks reached their task"
    );
}

#[test]
fn without_demonstrations_the_walk_is_algorithm_1_on_the_model() {
    let planner = Planner::shipped();
    let pen = planner.objects().resolve("pen").unwrap();
    // Built independently: from the model's matrix, solved again.
    let policy = DemonstratedPolicy::from_matrix(
        planner.model().matrix(pen).unwrap(),
        33,
        planner.horizon(),
        DEFAULT_POLICY_PRIOR_WEIGHT,
    );
    for (from, to) in [(8, 15), (9, 8), (1, 33), (17, 2), (2, 8)] {
        let walk = planner
            .plan_demonstrated(
                &PlanRequest::new(pen, GraspId::new(from).unwrap(), GraspId::new(to).unwrap()),
                &mut planner.scratch(),
            )
            .unwrap();
        let expected = policy.greedy_sequence(usize::from(from - 1), usize::from(to - 1), planner.horizon());
        let got: Option<Vec<usize>> =
            (!walk.is_unreachable()).then(|| walk.states().iter().map(|&s| usize::from(s)).collect());
        assert_eq!(got, expected, "{from} -> {to}");
    }
}

#[test]
fn enough_demonstrations_of_a_route_make_the_walk_follow_it_with_the_models_probability() {
    let mut planner = Planner::shipped();
    let pen = planner.objects().resolve("pen").unwrap();
    let route = ids(&[8, 6, 22, 5, 15]);
    let request = PlanRequest::new(pen, grasp_id!(8), grasp_id!(15));
    let mut scratch = planner.scratch();
    let before = planner.plan_demonstrated(&request, &mut scratch).unwrap();
    assert_ne!(
        before.grasps().collect::<Vec<_>>(),
        route,
        "the test needs a route the prior does not take"
    );
    let mut followed_after = None;
    for k in 1..=60 {
        planner.demonstrate(pen, &route).unwrap();
        let walk = planner.plan_demonstrated(&request, &mut scratch).unwrap();
        if walk.grasps().collect::<Vec<_>>() == route {
            followed_after.get_or_insert(k);
            let p: f64 = route
                .windows(2)
                .map(|w| planner.model().probability(pen, w[0], w[1]))
                .product();
            assert_eq!(walk.probability(), p);
        }
    }
    let k = followed_after.expect("60 demonstrations make the walk follow them");
    // h = 30 pseudo-demonstrations: one demonstration is not enough to overturn the prior.
    assert!(k > 1, "followed after {k}");
    // The model's own plan is unchanged: demonstrations teach the policy, not P.
    let plan = planner.plan(&request, &mut planner.scratch()).unwrap();
    assert_eq!(plan.grasps().collect::<Vec<_>>(), ids(&[8, 6, 22, 2, 15]));
}

#[test]
fn the_walk_skips_excluded_transitions_and_avoided_grasps() {
    let mut planner = Planner::shipped();
    let pen = planner.objects().resolve("pen").unwrap();
    for _ in 0..50 {
        planner.demonstrate(pen, &ids(&[8, 6, 22, 2, 15])).unwrap();
    }
    let excluded = [(grasp_id!(6), grasp_id!(22))];
    let avoided = [grasp_id!(2)];
    let mut scratch = planner.scratch();
    let request = PlanRequest {
        excluded: &excluded,
        avoided: &avoided,
        ..PlanRequest::new(pen, grasp_id!(8), grasp_id!(15))
    };
    let walk = planner.plan_demonstrated(&request, &mut scratch).unwrap();
    let grasps = walk.grasps().collect::<Vec<_>>();
    assert_eq!(
        (grasps.first(), grasps.last()),
        (Some(&grasp_id!(8)), Some(&grasp_id!(15)))
    );
    assert!(!grasps.contains(&grasp_id!(2)), "{grasps:?}");
    assert!(
        !grasps.windows(2).any(|w| (w[0], w[1]) == excluded[0]),
        "{grasps:?}"
    );
    let short = PlanRequest {
        horizon: Some(1),
        ..PlanRequest::new(pen, grasp_id!(8), grasp_id!(15))
    };
    assert!(
        planner
            .plan_demonstrated(&short, &mut scratch)
            .unwrap()
            .is_unreachable()
    );
    assert_eq!(
        planner.plan_demonstrated(
            &PlanRequest::new(ObjectId(40), grasp_id!(8), grasp_id!(15)),
            &mut scratch
        ),
        Err(PlanError::Object(ObjectId(40)))
    );
}

#[test]
fn bad_demonstrations_are_named_and_count_nothing() {
    let mut planner = Planner::shipped();
    let pen = planner.objects().resolve("pen").unwrap();
    let cases = [
        (
            pen,
            ids(&[8]),
            DemonstrationError::Length {
                len: 1,
                max: MAX_PLAN_LEN,
            },
        ),
        (
            pen,
            ids(&[8, 6, 6, 15]),
            DemonstrationError::Repeated {
                index: 2,
                grasp: grasp_id!(6),
            },
        ),
        (
            pen,
            ids(&[8, 15, 6, 15]),
            DemonstrationError::TaskBeforeEnd {
                index: 1,
                grasp: grasp_id!(15),
            },
        ),
        (
            ObjectId(19),
            ids(&[8, 15]),
            DemonstrationError::Object(ObjectId(19)),
        ),
    ];
    for (object, sequence, error) in cases {
        assert_eq!(planner.demonstrate(object, &sequence), Err(error), "{sequence:?}");
    }
    // Grasps outside 1-33 cannot be made; one beyond a smaller taxonomy is named.
    assert!(GraspId::new(0).is_err() && GraspId::new(34).is_err());
    let small = CatalogSize {
        grasps: 30,
        objects: 9,
    };
    assert_eq!(
        Demonstration::new(pen, &ids(&[8, 6, 31])).unwrap().check(small),
        Err(DemonstrationError::Grasp {
            index: 2,
            grasp: grasp_id!(31)
        })
    );
    let long = [grasp_id!(1), grasp_id!(2)].repeat(17);
    assert!(matches!(
        planner.demonstrate(pen, &long),
        Err(DemonstrationError::Length { len: 34, .. })
    ));
    assert_eq!(planner.demonstrations(pen).unwrap().transitions(), 0);
    let bad_count = DemonstratedCount {
        object: pen,
        state: grasp_id!(8),
        task: grasp_id!(8),
        action: grasp_id!(6),
        count: 1,
    };
    assert_eq!(
        planner.add_demonstrated(&[bad_count]),
        Err((0, DemonstrationError::Count))
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, failure_persistence: None, ..ProptestConfig::default() })]

    /// Restoring the counts (what a daemon does from its snapshot) gives the same
    /// policy as counting the demonstrations one by one.
    #[test]
    fn restored_counts_equal_live_counting(seed in any::<u64>(), count in 1usize..40) {
        let mut live = Planner::shipped();
        let mut rng = StdRng::seed_from_u64(seed);
        let object = ObjectId(rng.random_range(0..19u32));
        for _ in 0..count {
            let demonstration = random_demonstration(&mut rng, &live, object);
            live.demonstrate(object, &demonstration).unwrap();
        }
        let counts = live.demonstrations(object).unwrap();
        let entries: Vec<DemonstratedCount> = counts.counted(object).collect();
        let mut restored = Planner::shipped();
        restored.add_demonstrated(&entries).unwrap();
        prop_assert_eq!(restored.demonstrations(object), live.demonstrations(object));
        prop_assert_eq!(restored.demonstrated_policy(object), live.demonstrated_policy(object));
    }
}
