//! Folding outcomes: the pooled estimate (eq. 4.19 pooled with the class) exactly,
//! deterministic replay, and plans that follow.

use inhand_policies::*;
use rand::{Rng, SeedableRng};

fn outcomes(seed: u64, count: usize, objects: usize) -> Vec<Outcome> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let from = rng.random_range(1..=33u8);
            let mut to = rng.random_range(1..=33u8);
            if to == from {
                to = from % 33 + 1;
            }
            Outcome {
                object: ObjectId(rng.random_range(0..objects) as u32),
                from: GraspId::new(from).unwrap(),
                to: GraspId::new(to).unwrap(),
                success: rng.random_bool(0.6),
            }
        })
        .collect()
}

fn bits(planner: &Planner) -> Vec<u64> {
    (0..planner.objects().object_count())
        .flat_map(|m| {
            planner
                .model()
                .matrix(ObjectId(m as u32))
                .unwrap()
                .iter()
                .map(|p| p.to_bits())
        })
        .collect()
}

#[test]
fn folded_probability_is_the_pooled_estimate_exactly() {
    let mut planner = Planner::shipped();
    let ha = planner.model().prior_weight();
    let k = planner.config().pool_strength;
    let log = outcomes(1, 5_000, 19);
    planner.fold_outcomes(&log).unwrap();
    let mut counts = std::collections::HashMap::new();
    for x in &log {
        let entry = counts.entry((x.object, x.from, x.to)).or_insert((0u64, 0u64));
        entry.0 += 1;
        entry.1 += u64::from(x.success);
    }
    let mut checked = 0;
    for m in 0..19u32 {
        for from in 1..=33u8 {
            for to in 1..=33u8 {
                if from == to {
                    continue;
                }
                let (o, a, b) = (
                    ObjectId(m),
                    GraspId::new(from).unwrap(),
                    GraspId::new(to).unwrap(),
                );
                let (attempts, successes) = counts.get(&(o, a, b)).copied().unwrap_or((0, 0));
                assert_eq!(planner.model().observed(o, a, b), (attempts, successes));
                let p0 = planner.model().initial_probability(o, a, b);
                // The class's sums: every object of its pool, this one among them.
                let mut class = Tries::default();
                for &member in planner.model().pool_members(o) {
                    let (ma, ms) = counts.get(&(ObjectId(member), a, b)).copied().unwrap_or((0, 0));
                    class.attempts += ma;
                    class.successes += ms;
                }
                let own = Tries { attempts, successes };
                let mut expected = pooled_probability(ha, p0, class, own, k);
                // Every trial went to the first candidate action sequence; a later,
                // untried one keeps its prior (p0, or 0.2 when it is longer), and the
                // transition is worth its best candidate.
                let candidates = planner.model().actions().candidates(a.index(), b.index());
                for later in candidates.iter().skip(1) {
                    let prior = if later.len() > candidates[0].len() {
                        p0.min(0.2)
                    } else {
                        p0
                    };
                    expected = expected.max(prior);
                }
                assert_eq!(planner.model().probability(o, a, b).to_bits(), expected.to_bits());
                checked += usize::from(attempts > 0);
            }
        }
    }
    assert!(checked > 2_000, "only {checked} transitions were exercised");
}

#[test]
fn replaying_outcomes_gives_an_identical_model_in_any_order() {
    let log = outcomes(2, 3_000, 19);
    let mut first = Planner::shipped();
    let mut second = Planner::shipped();
    let mut shuffled = Planner::shipped();
    // One at a time (re-solving after each) and as one batch must agree.
    for o in &log[..300] {
        first.fold_outcome(*o).unwrap();
    }
    first.fold_outcomes(&log[300..]).unwrap();
    second.fold_outcomes(&log).unwrap();
    let mut reordered = log.clone();
    reordered.reverse();
    shuffled.fold_outcomes(&reordered).unwrap();
    assert_eq!(bits(&first), bits(&second));
    assert_eq!(bits(&first), bits(&shuffled));
    assert_ne!(bits(&first), bits(&Planner::shipped()));
    // The re-solved policies agree too.
    let mut scratch = first.scratch();
    for m in 0..19u32 {
        for (from, to) in [(8, 15), (9, 8), (1, 33), (24, 16)] {
            let request = PlanRequest::new(
                ObjectId(m),
                GraspId::new(from).unwrap(),
                GraspId::new(to).unwrap(),
            );
            let a = first.plan(&request, &mut scratch).unwrap();
            let b = shuffled.plan(&request, &mut scratch).unwrap();
            assert_eq!(
                (a.states(), a.probability().to_bits()),
                (b.states(), b.probability().to_bits())
            );
        }
    }
}

#[test]
fn failures_reroute_the_plan_and_successes_open_new_ways() {
    let mut planner = Planner::shipped();
    let can = planner.objects().resolve("can").unwrap();
    let request = PlanRequest::new(can, grasp_id!(9), grasp_id!(8));
    let mut scratch = planner.scratch();
    assert_eq!(
        (planner.plan(&request, &mut scratch).unwrap())
            .grasps()
            .collect::<Vec<_>>(),
        [grasp_id!(9), grasp_id!(8)]
    );
    for _ in 0..40 {
        planner
            .fold_outcome(Outcome {
                object: can,
                from: grasp_id!(9),
                to: grasp_id!(8),
                success: false,
            })
            .unwrap();
    }
    let p = planner.model().probability(can, grasp_id!(9), grasp_id!(8));
    assert_eq!(p, 8.0 / 50.0);
    let rerouted = planner.plan(&request, &mut scratch).unwrap();
    assert_eq!(
        rerouted.transitions(),
        2,
        "{:?}",
        rerouted.grasps().collect::<Vec<_>>()
    );
    // The reverse direction is its own transition and is unchanged.
    assert_eq!(planner.model().probability(can, grasp_id!(8), grasp_id!(9)), 0.8);
    // An impossible transition the robot keeps achieving becomes usable.
    let pen = planner.objects().resolve("pen").unwrap();
    assert_eq!(planner.model().probability(pen, grasp_id!(8), grasp_id!(15)), 0.0);
    for _ in 0..90 {
        planner
            .fold_outcome(Outcome {
                object: pen,
                from: grasp_id!(8),
                to: grasp_id!(15),
                success: true,
            })
            .unwrap();
    }
    let direct = planner
        .plan(&PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)), &mut scratch)
        .unwrap();
    assert_eq!(direct.grasps().collect::<Vec<_>>(), [grasp_id!(8), grasp_id!(15)]);
    assert_eq!(direct.probability(), 0.9);
}

#[test]
fn bad_outcomes_are_refused_and_change_nothing() {
    let mut planner = Planner::shipped();
    let before = bits(&planner);
    let bad = [
        Outcome {
            object: ObjectId(19),
            from: grasp_id!(1),
            to: grasp_id!(2),
            success: true,
        },
        Outcome {
            object: ObjectId(0),
            from: grasp_id!(5),
            to: grasp_id!(5),
            success: true,
        },
    ];
    for o in bad {
        assert!(planner.fold_outcome(o).is_err(), "{o:?}");
    }
    // Grasps outside 1-33 cannot be made, so cannot be folded.
    assert!(GraspId::new(0).is_err() && GraspId::new(34).is_err());
    assert_eq!(before, bits(&planner));
}

#[test]
fn prior_weight_is_validated() {
    let t = Taxonomy::shipped();
    let objects = ObjectCatalog::shipped(&t);
    for ha in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let config = PlannerConfig {
            prior_weight: ha,
            ..PlannerConfig::default()
        };
        assert!(
            Planner::new(t.clone(), objects.clone(), ExpertTable::shipped(), config).is_err(),
            "{ha}"
        );
    }
    for h in [0.0, -3.0, f64::NAN, f64::INFINITY, 2e9] {
        let config = PlannerConfig {
            policy_prior_weight: h,
            ..PlannerConfig::default()
        };
        assert_eq!(
            Planner::new(t.clone(), objects.clone(), ExpertTable::shipped(), config)
                .map(|_| ())
                .map_err(|e| e.to_string()),
            Err(format!(
                "policy prior weight {h} is not a finite number in (0, 1e9]"
            )),
        );
    }
    let config = PlannerConfig {
        horizon: 0,
        ..PlannerConfig::default()
    };
    assert!(Planner::new(t.clone(), objects.clone(), ExpertTable::shipped(), config).is_err());
    let bad_p = CategoryProbabilities {
        simple: 0.1,
        complex: 0.5,
    };
    let config = PlannerConfig {
        probabilities: bad_p,
        ..PlannerConfig::default()
    };
    assert!(Planner::new(t, objects, ExpertTable::shipped(), config).is_err());
}
