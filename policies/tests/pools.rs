//! A model whose objects pool their evidence: its probabilities are ClassPool's, and
//! re-solving every member of a trial's pool keeps the tables those of a full solve.

use inhand_policies::*;
use proptest::prelude::*;

#[test]
fn a_pooled_model_estimates_as_class_pool_does() {
    let planner = Planner::shipped();
    let pen = planner.objects().resolve("pen").unwrap();
    let prior = planner.model().matrix(pen).unwrap().to_vec();
    let n = 33;
    let mut model = TransitionModel::from_initial(n, 10.0, vec![prior.clone(); 3])
        .with_pools(&[0, 0, 0], 10.0)
        .unwrap();
    let mut pool = ClassPool::new(&prior, 3, 10.0, 10.0);
    let grasps = planner.objects().class_of(pen).unwrap().compatible_grasps();
    let mut state = 7u64;
    for t in 0..3_000 {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let object = ((state >> 33) % 3) as usize;
        let (from, to) = (
            grasps[(state >> 40) as usize % grasps.len()],
            grasps[(state >> 50) as usize % grasps.len()],
        );
        if from == to {
            continue;
        }
        let success = t % 3 != 0;
        model
            .fold_outcome(Outcome {
                object: ObjectId(object as u32),
                from,
                to,
                success,
            })
            .unwrap();
        pool.fold(object, from.index(), to.index(), success);
        for o in 0..3 {
            let (a, b) = (
                model.probability(ObjectId(o as u32), from, to),
                pool.pooled(o, from.index(), to.index()),
            );
            assert_eq!(a.to_bits(), b.to_bits(), "trial {t}, object {o}");
        }
    }
    // A model without pools is the same model it always was.
    let mut alone = TransitionModel::from_initial(n, 10.0, vec![prior.clone(); 2]);
    let before = alone.fingerprint();
    let pooled_alone = TransitionModel::from_initial(n, 10.0, vec![prior; 2])
        .with_pools(&[0, 1], 10.0)
        .unwrap();
    assert_eq!(pooled_alone.fingerprint(), before);
    alone
        .fold_outcome(Outcome {
            object: ObjectId(0),
            from: grasps[0],
            to: grasps[1],
            success: false,
        })
        .unwrap();
    assert_eq!(
        alone.probability(ObjectId(0), grasps[0], grasps[1]),
        10.0 * 0.8 / 11.0
    );
}

#[test]
fn bad_pools_are_refused_with_a_sentence() {
    let model = || TransitionModel::from_initial(2, 10.0, vec![vec![1.0, 0.5, 0.5, 1.0]; 3]);
    let e = model().with_pools(&[0, 0], 10.0).unwrap_err().to_string();
    assert_eq!(
        e,
        "pools name 2 objects but the model has 3: give each object's pool"
    );
    let e = model().with_pools(&[0, 0, 1], f64::NAN).unwrap_err().to_string();
    assert_eq!(e, "pool strength NaN is not a finite number above 0");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Re-solving the rows of every member of each trial's pool equals a full solve
    /// of the pooled model: values and walks, after several batches.
    #[test]
    fn re_solving_a_pool_equals_a_full_solve(
        n in 3usize..=12,
        cells in prop::collection::vec(prop::sample::select(vec![0.0, 0.0, 0.2, 0.5, 0.8, 0.8, 1.0]), 12 * 12),
        batches in prop::collection::vec(prop::collection::vec((0..4u32, 0..12usize, 0..12usize, any::<bool>()), 1..6), 1..4),
        horizon in 1usize..=9,
    ) {
        let prior = cells[..n * n].to_vec();
        let mut model = TransitionModel::from_initial(n, 3.0, vec![prior; 4]).with_pools(&[0, 0, 1, 1], 5.0).unwrap();
        let mut policies = PolicySet::solve(&model, horizon);
        for batch in &batches {
            let mut tried: Vec<(u32, usize)> = Vec::new();
            for &(m, from, to, success) in batch {
                let (from, to) = (from % n, to % n);
                if from == to || model.matrix(ObjectId(m)).unwrap()[from * n + to] <= 0.0 {
                    continue;
                }
                let outcome = Outcome {
                    object: ObjectId(m),
                    from: GraspId::from_index(from).unwrap(),
                    to: GraspId::from_index(to).unwrap(),
                    success,
                };
                if model.fold_outcome(outcome).is_ok() {
                    tried.extend(model.pool_members(ObjectId(m)).iter().map(|&p| (p, from)));
                }
            }
            tried.sort_unstable();
            tried.dedup();
            for run in tried.chunk_by(|a, b| a.0 == b.0) {
                let rows: Vec<usize> = run.iter().map(|&(_, r)| r).collect();
                policies.resolve_rows(&model, ObjectId(run[0].0), &rows);
            }
            let full = PolicySet::solve(&model, horizon);
            for m in 0..4u32 {
                for task in 0..n {
                    let (a, b) = (policies.table(ObjectId(m), task).unwrap(), full.table(ObjectId(m), task).unwrap());
                    for steps in 0..=horizon {
                        for s in 0..n {
                            prop_assert_eq!(a.value(s, steps).to_bits(), b.value(s, steps).to_bits());
                        }
                    }
                }
            }
        }
    }
}

/// The measurement, now per object: forty failures of the pen's 8 -> 6 (its
/// first action sequence, the synergy gait). The spoon and the test tube, never tried,
/// plan from the class's evidence (with k = ha an untried object's estimate is eq.
/// 4.19 on its class-mates' counts: the pen's 0.16); an object of another class does
/// not move. Then the spoon's own twenty successes take over for the spoon alone,
/// where a per-class model would give every object of the class 0.4. (The
/// transition's p is its best candidate's, so it stays at the untried second
/// sequence's 0.2.)
#[test]
fn the_pens_failures_reach_its_class_mates_and_their_own_trials_take_over() {
    let mut planner = Planner::shipped();
    let objects = planner.objects();
    let [pen, spoon, tube, marker] =
        ["pen", "spoon", "test tube", "marker"].map(|n| objects.resolve(n).unwrap());
    let (from, to) = (grasp_id!(8), grasp_id!(6));
    let gait = |p: &Planner, o| p.model().sequence_probability(o, from, to, 0);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert_eq!(gait(&planner, pen), 0.8);
    let fail = Outcome {
        object: pen,
        from,
        to,
        success: false,
    };
    planner.fold_outcomes(&[fail; 40]).unwrap();
    for o in [pen, spoon, tube] {
        assert!(close(gait(&planner, o), 8.0 / 50.0), "{o}: {}", gait(&planner, o));
    }
    assert_eq!(
        planner.model().probability(pen, from, to),
        0.2,
        "the untried sequence's floor"
    );
    assert_eq!(gait(&planner, marker), 0.8, "another class is untouched");
    let succeed = Outcome {
        object: spoon,
        from,
        to,
        success: true,
    };
    planner.fold_outcomes(&[succeed; 20]).unwrap();
    // The spoon: its pool (the pen's 40 failures) at 0.16, weighing 10, and its own 20
    // successes. The tube: the class's 60 trials, as a per-class model. The pen: the
    // spoon's 20 successes as its pool, its own 40 failures.
    assert!(close(gait(&planner, spoon), (10.0 * 0.16 + 20.0) / 30.0));
    assert!(close(gait(&planner, tube), (8.0 + 20.0) / 70.0));
    assert!(close(gait(&planner, pen), (10.0 * (28.0 / 30.0)) / 50.0));
}
