//! Poses in the state: with no pose anywhere the augmented model answers exactly as
//! the grasp model over all 9 x 33 x 33 queries; its plans are the best sequences an
//! independent brute-force enumeration finds; and its pose transitions follow the
//! documented rule.

use inhand_policies::*;

fn models(planner: &Planner) -> Vec<PosedModel> {
    let poses = PoseCatalog::shipped(planner.objects());
    let hand = HandProfile::default_hand(planner.taxonomy());
    (0..planner.objects().object_count())
        .map(|m| PosedModel::build(planner, ObjectId(m as u32), poses.of(ObjectId(m as u32)), &hand))
        .collect()
}

#[test]
fn without_poses_every_answer_is_the_grasp_models() {
    let mut planner = Planner::shipped();
    // Learned a little, so the probabilities are not the prior's round numbers.
    let pen = planner.objects().resolve("pen").unwrap();
    for (from, to, success) in [(8, 6, false), (6, 22, true), (22, 2, false), (9, 8, true)] {
        let o = Outcome {
            object: pen,
            from: GraspId::new(from).unwrap(),
            to: GraspId::new(to).unwrap(),
            success,
        };
        planner.fold_outcome(o).unwrap();
    }
    let mut scratch = planner.scratch();
    let models = models(&planner);
    let mut compared = 0;
    for (m, model) in models.iter().enumerate() {
        let object = ObjectId(m as u32);
        let default = model.poses().default_pose();
        for to in GraspId::all() {
            let task = model.solve(to, None, 9).unwrap();
            for from in GraspId::all() {
                let expected = planner
                    .plan(&PlanRequest::new(object, from, to), &mut scratch)
                    .unwrap();
                let got = task
                    .plan_from(
                        model,
                        PosedState {
                            grasp: from,
                            pose: default,
                        },
                    )
                    .unwrap();
                let grasps: Vec<GraspId> = got.states.iter().map(|s| s.grasp).collect();
                assert_eq!(
                    grasps,
                    expected.grasps().collect::<Vec<_>>(),
                    "object {m}: {from} -> {to}"
                );
                assert!(
                    got.states.iter().all(|s| s.pose == default),
                    "object {m}: {from} -> {to} turned"
                );
                assert_eq!(
                    got.probability.to_bits(),
                    expected.probability().to_bits(),
                    "object {m}: {from} -> {to}"
                );
                assert_eq!(got.step_p, expected.step_probabilities());
                assert_eq!(got.actions, expected.step_actions());
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 19 * 33 * 33);
}

/// The best product over every sequence of at most `horizon` transitions with p > 0
/// from `start` into `goals`, by depth-first enumeration (no solver).
fn brute_force(matrix: &[f64], n: usize, start: usize, goals: &[usize], horizon: usize) -> f64 {
    fn go(matrix: &[f64], n: usize, s: usize, goals: &[usize], left: usize, p: f64, best: &mut f64) {
        if goals.contains(&s) {
            *best = best.max(p);
            return;
        }
        if left == 0 || p <= *best {
            return;
        }
        for j in 0..n {
            let q = matrix[s * n + j];
            if j != s && q > 0.0 {
                go(matrix, n, j, goals, left - 1, p * q, best);
            }
        }
    }
    let mut best = 0.0;
    go(matrix, n, start, goals, horizon, 1.0, &mut best);
    best
}

#[test]
fn posed_plans_are_the_best_sequences_a_brute_force_enumeration_finds() {
    let planner = Planner::shipped();
    let models = models(&planner);
    // Small cases: horizons up to 3 over the pen's 198 states and the phone's 792.
    let cases = [
        ("pen", (14, "along+"), (14, Some("across-"))),
        ("pen", (8, "across+"), (9, Some("along-"))),
        ("pen", (9, "normal+"), (8, None)),
        ("pen", (1, "along+"), (2, Some("across+"))),
        ("phone", (8, "normal+.along+"), (9, Some("along+.normal+"))),
        ("phone", (9, "across+.along+"), (9, Some("across-.along-"))),
        ("bottle", (2, "normal+"), (1, None)),
        ("orange", (9, "any"), (8, None)),
    ];
    let mut reachable = 0;
    for (object, (from, from_pose), (to, to_pose)) in cases {
        let id = planner.objects().resolve(object).unwrap();
        let model = &models[id.index()];
        let set = model.poses();
        let start = PosedState {
            grasp: GraspId::new(from).unwrap(),
            pose: set.parse(from_pose).unwrap(),
        };
        let target = to_pose.map(|p| set.parse(p).unwrap());
        let to = GraspId::new(to).unwrap();
        let goals: Vec<usize> = (0..set.len())
            .filter(|&k| target.is_none_or(|t| t == k))
            .map(|k| model.index(PosedState { grasp: to, pose: k }))
            .collect();
        for horizon in 1..=3 {
            let plan = model.plan(start, to, target, horizon).unwrap();
            let best = brute_force(
                &model.dense_matrix(),
                model.states(),
                model.index(start),
                &goals,
                horizon,
            );
            assert!(
                probability_tie(plan.probability, best),
                "{object} {from}@{from_pose} -> {to} within {horizon}: solver {} brute force {best}",
                plan.probability
            );
            if plan.states.is_empty() {
                assert_eq!(best, 0.0);
                continue;
            }
            reachable += 1;
            // The plan is a real sequence: it starts and ends where asked, within the
            // horizon, each step changes the grasp or the pose (not both) with the
            // model's probability, and the product is the plan's.
            assert_eq!(plan.states[0], start);
            assert!(goals.contains(&model.index(*plan.states.last().unwrap())));
            assert!(plan.states.len() <= horizon + 1);
            let mut product = 1.0;
            for (w, &p) in plan.states.windows(2).zip(&plan.step_p) {
                assert!((w[0].grasp == w[1].grasp) != (w[0].pose == w[1].pose), "{w:?}");
                assert_eq!(p, model.probability(model.index(w[0]), model.index(w[1])));
                product *= p;
            }
            assert_eq!(product.to_bits(), plan.probability.to_bits());
        }
    }
    assert!(reachable >= 12, "only {reachable} reachable cases");
}

#[test]
fn pose_transitions_follow_the_rule() {
    let planner = Planner::shipped();
    let models = models(&planner);
    let pen = planner.objects().resolve("pen").unwrap();
    let model = &models[pen.index()];
    let set = model.poses();
    let library = ActionLibrary::shipped();
    let at = |g: u8, pose: &str| {
        model.index(PosedState {
            grasp: GraspId::new(g).unwrap(),
            pose: set.parse(pose).unwrap(),
        })
    };
    let p = |a: usize, b: usize| model.probability(a, b);
    // A precision grasp turns the object a quarter in one action, half in two.
    assert_eq!(p(at(14, "along+"), at(14, "across+")), 0.8);
    assert_eq!(p(at(14, "along+"), at(14, "along-")), 0.2);
    // A power grasp does not (the geometry planner's rotations are for precision
    // grasps): the pen must be moved to one first.
    assert_eq!(p(at(1, "along+"), at(1, "across+")), 0.0);
    // Grasp and pose do not change in one transition.
    assert_eq!(p(at(8, "along+"), at(6, "across+")), 0.0);
    // A grasp change keeps the pose, at the grasp model's probability.
    assert_eq!(
        p(at(8, "across+"), at(6, "across+")),
        planner.model().probability(pen, grasp_id!(8), grasp_id!(6))
    );
    // In the palmar pinch gravity turns the object about x as well: two ways.
    let plan = model
        .plan(
            PosedState {
                grasp: grasp_id!(9),
                pose: set.parse("along+").unwrap(),
            },
            grasp_id!(9),
            Some(set.parse("normal+").unwrap()),
            9,
        )
        .unwrap();
    assert_eq!(plan.states.len(), 2);
    assert_eq!(library.describe(&plan.actions[0]), "rotate-x");
    // The orange has no poses: one state per grasp, the grasp model itself.
    let orange = planner.objects().resolve("orange").unwrap();
    assert_eq!(models[orange.index()].states(), 33);
    // Pose names are checked, with the classes listed.
    let err = set.parse("sideways").unwrap_err().to_string();
    assert!(
        err.contains("unknown pose 'sideways'") && err.contains("along+"),
        "{err}"
    );
    let err = model
        .plan(
            PosedState {
                grasp: grasp_id!(8),
                pose: 99,
            },
            grasp_id!(8),
            None,
            9,
        )
        .unwrap_err();
    assert_eq!(err, PosedError::Pose(99));
    assert_eq!(
        model
            .plan(
                PosedState {
                    grasp: grasp_id!(8),
                    pose: 0
                },
                grasp_id!(8),
                None,
                32
            )
            .unwrap_err(),
        PosedError::Horizon(32)
    );
}

#[test]
fn posed_replans_match_a_brute_force_enumeration_without_what_they_avoid() {
    let planner = Planner::shipped();
    let models = models(&planner);
    let pen = planner.objects().resolve("pen").unwrap();
    let model = &models[pen.index()];
    let set = model.poses();
    let n = model.states();
    let cases = [
        (
            Avoid {
                transitions: &[(grasp_id!(14), grasp_id!(9))],
                ..Avoid::default()
            },
            (14, "along+"),
            9,
        ),
        (
            Avoid {
                grasps: &[grasp_id!(6)],
                ..Avoid::default()
            },
            (8, "across+"),
            22,
        ),
        (
            Avoid {
                states: &[PosedState {
                    grasp: grasp_id!(14),
                    pose: set.parse("across+").unwrap(),
                }],
                ..Avoid::default()
            },
            (14, "along+"),
            14,
        ),
    ];
    for (avoid, (from, pose), to) in cases {
        let start = PosedState {
            grasp: GraspId::new(from).unwrap(),
            pose: set.parse(pose).unwrap(),
        };
        let to = GraspId::new(to).unwrap();
        // The matrix without what is avoided, by hand.
        let mut masked = model.dense_matrix();
        for s in 0..n {
            for j in 0..n {
                let (a, b) = (model.state(s).unwrap(), model.state(j).unwrap());
                let blocked = avoid.grasps.contains(&b.grasp)
                    || avoid.states.contains(&b)
                    || (a.pose == b.pose && avoid.transitions.contains(&(a.grasp, b.grasp)));
                if s != j && blocked {
                    masked[s * n + j] = 0.0;
                }
            }
        }
        let target = if from == to.get() {
            Some(set.parse("across-").unwrap())
        } else {
            None
        };
        let goals: Vec<usize> = (0..set.len())
            .filter(|&k| target.is_none_or(|t| t == k))
            .map(|k| model.index(PosedState { grasp: to, pose: k }))
            .collect();
        for horizon in 1..=3 {
            let plan = model
                .solve_avoiding(to, target, horizon, &avoid)
                .unwrap()
                .plan_from(model, start)
                .unwrap();
            let best = brute_force(&masked, n, model.index(start), &goals, horizon);
            assert!(
                probability_tie(plan.probability, best),
                "{avoid:?} within {horizon}: {} vs {best}",
                plan.probability
            );
            for w in plan.states.windows(2) {
                assert!(
                    masked[model.index(w[0]) * n + model.index(w[1])] > 0.0,
                    "{w:?} is avoided"
                );
            }
        }
    }
}

#[test]
fn a_posed_ranking_without_poses_is_the_grasp_ranking_and_with_poses_orders_by_the_brute_force_value() {
    let planner = Planner::shipped();
    let models = models(&planner);
    let methods = [
        MergeMethod::default(),
        MergeMethod::RelevanceFirst { threshold: 0.3 },
        MergeMethod::Weighted { quality_weight: 0.4 },
    ];
    let mut compared = 0;
    for (m, model) in models.iter().enumerate() {
        let object = ObjectId(m as u32);
        let default = model.poses().default_pose();
        // Every grasp once, with qualities that make thresholds and weights matter.
        let candidates: Vec<Candidate> = GraspId::all()
            .enumerate()
            .map(|(i, g)| Candidate {
                grasp: g,
                quality: (i % 3 != 0).then_some((i % 7) as f64 / 7.0),
                id: Some(i as u64),
            })
            .collect();
        let poses = vec![default; candidates.len()];
        for to in [grasp_id!(15), grasp_id!(9), grasp_id!(22)] {
            let task = model.solve(to, None, 9).unwrap();
            for method in methods {
                let mut expected = [RankedCandidate::EMPTY; 64];
                let n = planner
                    .rank(
                        &RankRequest {
                            method,
                            ..RankRequest::new(object, to, &candidates)
                        },
                        &mut expected,
                    )
                    .unwrap();
                let mut got = [RankedCandidate::EMPTY; 64];
                let k = model
                    .rank(&candidates, &poses, |s| task.value(model, s), method, &mut got)
                    .unwrap();
                assert_eq!(got[..k], expected[..n], "object {m}, task {to}, {method:?}");
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 19 * 3 * 3);

    // With poses: the pen's candidates in every pose of grasp 14 and 8, ranked for
    // 14 across+, each relevance the brute-force best product.
    let pen = planner.objects().resolve("pen").unwrap();
    let model = &models[pen.index()];
    let set = model.poses();
    let across = set.parse("across+").unwrap();
    let n = model.states();
    let matrix = model.dense_matrix();
    let task = model.solve(grasp_id!(14), Some(across), 3).unwrap();
    let mut candidates = Vec::new();
    let mut poses = Vec::new();
    for grasp in [grasp_id!(14), grasp_id!(8)] {
        for pose in 0..set.len() {
            candidates.push(Candidate {
                grasp,
                quality: None,
                id: None,
            });
            poses.push(pose);
        }
    }
    let mut out = [RankedCandidate::EMPTY; 64];
    let k = model
        .rank(
            &candidates,
            &poses,
            |s| task.walk(model, s).probability(),
            MergeMethod::default(),
            &mut out,
        )
        .unwrap();
    assert_eq!(k, candidates.len());
    let goal = model.index(PosedState {
        grasp: grasp_id!(14),
        pose: across,
    });
    for r in &out[..k] {
        let start = model.index(PosedState {
            grasp: r.candidate.grasp,
            pose: poses[r.index],
        });
        let best = brute_force(&matrix, n, start, &[goal], 3);
        assert!((r.relevance - best).abs() < 1e-12, "{r:?}: brute force {best}");
    }
    assert!(out[..k].windows(2).all(|w| w[0].relevance >= w[1].relevance));
    assert_eq!(
        (out[0].candidate.grasp, poses[out[0].index]),
        (grasp_id!(14), across)
    );
}

/// Every loopless sequence's product from `start` to `goal` within `horizon`, by
/// depth-first enumeration, highest first.
fn all_products(
    matrix: &[f64],
    n: usize,
    start: usize,
    goal: usize,
    horizon: usize,
    blocked: &dyn Fn(usize, usize) -> bool,
) -> Vec<f64> {
    struct Search<'a> {
        m: &'a [f64],
        n: usize,
        goal: usize,
        blocked: &'a dyn Fn(usize, usize) -> bool,
        out: Vec<f64>,
    }
    impl Search<'_> {
        fn walk(&mut self, path: &mut Vec<usize>, p: f64, left: usize) {
            let s = *path.last().unwrap();
            if s == self.goal {
                self.out.push(p);
                return;
            }
            if left == 0 {
                return;
            }
            for j in 0..self.n {
                let q = self.m[s * self.n + j];
                if j != s && q > 0.0 && !path.contains(&j) && !(self.blocked)(s, j) {
                    path.push(j);
                    self.walk(path, p * q, left - 1);
                    path.pop();
                }
            }
        }
    }
    let mut search = Search {
        m: matrix,
        n,
        goal,
        blocked,
        out: Vec::new(),
    };
    search.walk(&mut vec![start], 1.0, horizon);
    let mut out = search.out;
    out.sort_by(|a, b| b.total_cmp(a));
    out
}

#[test]
fn posed_alternatives_are_the_best_sequences_a_brute_force_enumeration_finds() {
    let planner = Planner::shipped();
    let models = models(&planner);
    let pen = planner.objects().resolve("pen").unwrap();
    let model = &models[pen.index()];
    let set = model.poses();
    let n = model.states();
    let matrix = model.dense_matrix();
    let state = |g: u8, pose: &str| PosedState {
        grasp: GraspId::new(g).unwrap(),
        pose: set.parse(pose).unwrap(),
    };
    for (from, to, horizon) in [
        (state(14, "along+"), state(14, "across+"), 3),
        (state(8, "along+"), state(2, "normal+"), 3),
        (state(9, "across+"), state(14, "along-"), 3),
    ] {
        let k = 8;
        let plans = model
            .alternatives(from, to.grasp, Some(to.pose), horizon, &Avoid::default(), k)
            .unwrap();
        let products = all_products(
            &matrix,
            n,
            model.index(from),
            model.index(to),
            horizon,
            &|_, _| false,
        );
        assert_eq!(plans.len(), k.min(products.len()), "{from:?} -> {to:?}");
        for (plan, best) in plans.iter().zip(&products) {
            assert!(
                (plan.probability - best).abs() < 1e-12,
                "{from:?} -> {to:?}: {} vs {best}",
                plan.probability
            );
            assert_eq!(plan.states.first(), Some(&from));
            assert_eq!(plan.states.last(), Some(&to));
            let product: f64 = plan.step_p.iter().product();
            assert!((product - plan.probability).abs() < 1e-12);
        }
        // Distinct sequences.
        for (i, a) in plans.iter().enumerate() {
            assert!(plans[..i].iter().all(|b| b.states != a.states));
        }
    }
    // Without what a replan avoids: the grasp 6 in every pose.
    let from = state(8, "along+");
    let to = state(2, "along+");
    let avoid = Avoid {
        grasps: &[grasp_id!(6)],
        ..Avoid::default()
    };
    let plans = model
        .alternatives(from, to.grasp, Some(to.pose), 3, &avoid, 5)
        .unwrap();
    let g = n / set.len();
    let products = all_products(&matrix, n, model.index(from), model.index(to), 3, &|_, j| {
        j % g == 5
    });
    assert_eq!(plans.len(), 5.min(products.len()));
    for (plan, best) in plans.iter().zip(&products) {
        assert!((plan.probability - best).abs() < 1e-12);
        assert!(plan.states.iter().all(|s| s.grasp != grasp_id!(6)));
    }
    // Any pose: the first is the posed plan's, and without poses the grasp plan's.
    let any = model
        .alternatives(from, grasp_id!(15), None, 9, &Avoid::default(), 4)
        .unwrap();
    assert_eq!(
        any[0].probability,
        model.plan(from, grasp_id!(15), None, 9).unwrap().probability
    );
    assert!(
        any.iter()
            .all(|p| p.states.last().unwrap().grasp == grasp_id!(15))
    );
}

#[test]
fn rotation_trials_move_their_cell_by_eq_4_19_and_plans_turn_away_from_a_failing_rotation() {
    let planner = Planner::shipped();
    let hand = HandProfile::default_hand(planner.taxonomy());
    let mut models = PosedModels::build(&planner, PoseCatalog::shipped(planner.objects()), hand.clone());
    let pen = planner.objects().resolve("pen").unwrap();
    let set = models.poses().of(pen).clone();
    let (along, across) = (set.parse("along+").unwrap(), set.parse("across+").unwrap());
    let tripod = GraspId::new(14).unwrap();
    let state = |pose| PosedState { grasp: tripod, pose };
    let before = models.get(pen).unwrap().0.clone();
    let direct = before.plan(state(along), tripod, Some(across), 9).unwrap();
    assert_eq!(direct.states, [state(along), state(across)]);
    // Twenty failed quarter turns: the cell follows eq. 4.19 and nothing else moves.
    let rotation = Rotation {
        grasp: tripod,
        from: along,
        to: across,
    };
    for _ in 0..20 {
        models
            .fold_rotation(RotationOutcome {
                object: pen,
                rotation,
                success: false,
            })
            .unwrap();
    }
    let after = models.get(pen).unwrap().0;
    let (a, b) = (after.index(state(along)), after.index(state(across)));
    let prior = before.probability(a, b);
    assert_eq!(
        after.probability(a, b),
        eq_4_19(planner.model().prior_weight(), prior, 20, 0)
    );
    let (m0, m1) = (before.dense_matrix(), after.dense_matrix());
    let n = after.states();
    let changed: Vec<usize> = (0..n * n).filter(|&k| m0[k] != m1[k]).collect();
    assert_eq!(changed, [a * n + b]);
    // The best way now avoids that turn, and it is what a brute force finds.
    let replanned = after.plan(state(along), tripod, Some(across), 9).unwrap();
    assert!(replanned.states.len() > 2, "{:?}", replanned.states);
    for horizon in 1..=3 {
        let plan = after.plan(state(along), tripod, Some(across), horizon).unwrap();
        let best = brute_force(&m1, n, a, &[b], horizon);
        assert!(
            probability_tie(plan.probability, best),
            "{horizon}: {} vs {best}",
            plan.probability
        );
    }
    // An import rebuilds every model and keeps what rotations taught.
    let mut rebuilt = models.clone();
    rebuilt.rebuild(&planner);
    assert_eq!(rebuilt.get(pen).unwrap().0.dense_matrix(), m1);
    assert_eq!(
        rebuilt.rotation_trials().collect::<Vec<_>>(),
        [(pen, rotation, 20, 0)]
    );
}

#[test]
fn a_rotation_the_prior_calls_impossible_is_learned_from_its_successes_and_bad_rotations_are_refused() {
    let planner = Planner::shipped();
    let hand = HandProfile::default_hand(planner.taxonomy());
    let mut models = PosedModels::build(&planner, PoseCatalog::shipped(planner.objects()), hand);
    let pen = planner.objects().resolve("pen").unwrap();
    let set = models.poses().of(pen).clone();
    let (along, across) = (set.parse("along+").unwrap(), set.parse("across+").unwrap());
    // A power grasp the pen can be held in: the prior offers it no turn.
    let model = models.get(pen).unwrap().0.clone();
    let power = (1..=33)
        .filter_map(|g| GraspId::new(g).ok())
        .find(|&g| {
            let (a, b) = (
                model.index(PosedState {
                    grasp: g,
                    pose: along,
                }),
                model.index(PosedState {
                    grasp: g,
                    pose: across,
                }),
            );
            model
                .check_rotation(Rotation {
                    grasp: g,
                    from: along,
                    to: across,
                })
                .is_ok()
                && model.probability(a, b) == 0.0
        })
        .expect("a held grasp without rotations");
    let rotation = Rotation {
        grasp: power,
        from: along,
        to: across,
    };
    models.add_rotation_trials(pen, rotation, 4, 3).unwrap();
    let learned = models.get(pen).unwrap().0;
    let (a, b) = (
        learned.index(PosedState {
            grasp: power,
            pose: along,
        }),
        learned.index(PosedState {
            grasp: power,
            pose: across,
        }),
    );
    assert_eq!(
        learned.probability(a, b),
        eq_4_19(planner.model().prior_weight(), 0.0, 4, 3)
    );
    assert!(learned.actions_of(a, b).is_empty());
    let plan = learned
        .plan(
            PosedState {
                grasp: power,
                pose: along,
            },
            power,
            Some(across),
            1,
        )
        .unwrap();
    assert_eq!(plan.states.len(), 2);

    let check = |rotation| {
        models.check_rotation(&RotationOutcome {
            object: pen,
            rotation,
            success: true,
        })
    };
    let poses = set.len();
    assert_eq!(
        check(Rotation {
            grasp: power,
            from: poses,
            to: 0
        }),
        Err(FoldError::FromPose(poses))
    );
    assert_eq!(
        check(Rotation {
            grasp: power,
            from: 0,
            to: poses + 3
        }),
        Err(FoldError::ToPose(poses + 3))
    );
    assert_eq!(
        check(Rotation {
            grasp: power,
            from: 1,
            to: 1
        }),
        Err(FoldError::SamePose {
            grasp: power,
            pose: 1
        })
    );
    let not_held = (1..=33)
        .filter_map(|g| GraspId::new(g).ok())
        .find(|&g| !planner.objects().class_of(pen).unwrap().is_compatible(g))
        .unwrap();
    assert_eq!(
        check(Rotation {
            grasp: not_held,
            from: 0,
            to: 1
        }),
        Err(FoldError::FromNotHeld {
            object: pen,
            grasp: not_held
        })
    );
    assert_eq!(
        models.check_rotation(&RotationOutcome {
            object: ObjectId(200),
            rotation,
            success: true
        }),
        Err(FoldError::Object(ObjectId(200)))
    );
    assert_eq!(
        models.add_rotation_trials(pen, rotation, 1, 2),
        Err(FoldError::Counts {
            attempts: 1,
            successes: 2
        })
    );
    assert_eq!(
        FoldError::SamePose {
            grasp: power,
            pose: 1
        }
        .to_string(),
        format!("from and to are both {power}@2: a trial changes the grasp or the pose class")
    );
}

#[cfg(feature = "key-grasps")]
#[test]
fn key_states_of_a_one_pose_model_are_the_key_grasps_of_its_grasp_model() {
    let planner = Planner::shipped();
    let models = models(&planner);
    let orange = planner.objects().resolve("orange").unwrap();
    let model = &models[orange.index()];
    assert_eq!(model.states(), 33);
    let grasp = key_grasps(33, planner.model().matrix(orange).unwrap());
    let posed = key_grasps(model.states(), &model.dense_matrix());
    assert_eq!(grasp, posed);
    // With poses, every state is ranked and each figure sums to 100.
    let pen = &models[planner.objects().resolve("pen").unwrap().index()];
    let ranked = key_grasps(pen.states(), &pen.dense_matrix());
    assert_eq!(ranked.len(), 198);
    let total = |f: fn(&KeyGraspScore) -> f64| ranked.iter().map(f).sum::<f64>();
    assert!((total(|s| s.linkability) - 100.0).abs() < 1e-9);
    assert!((total(|s| s.frequency) - 100.0).abs() < 1e-9);
}

#[test]
fn the_demonstrated_walk_over_one_pose_class_is_the_grasp_planners_and_with_poses_follows_the_demonstrations()
{
    let mut planner = Planner::shipped();
    let orange = planner.objects().resolve("orange").unwrap();
    let pen = planner.objects().resolve("pen").unwrap();
    let g = |id| GraspId::new(id).unwrap();
    // Demonstrations that leave the model's best way, for both objects.
    let held = planner.objects().class_of(orange).unwrap().compatible_grasps();
    let ball_demo = vec![held[1], held[4], held[2]];
    for (object, shown) in [(pen, vec![g(8), g(6), g(22), g(5), g(15)]), (orange, ball_demo)] {
        for _ in 0..6 {
            planner.demonstrate(object, &shown).unwrap();
        }
    }
    let weight = planner.config().policy_prior_weight;
    let models = models(&planner);
    let model = &models[orange.index()];
    let grasps = planner.objects().class_of(orange).unwrap().compatible_grasps();
    let mut compared = 0;
    for &from in grasps.iter().step_by(2) {
        for &to in grasps.iter().step_by(3).filter(|&&t| t != from) {
            let request = PlanRequest::new(orange, from, to);
            let grasp_walk = planner
                .plan_demonstrated(&request, &mut planner.scratch())
                .unwrap();
            let start = PosedState { grasp: from, pose: 0 };
            let posed = model
                .plan_demonstrated(
                    start,
                    to,
                    None,
                    planner.horizon(),
                    &Avoid::default(),
                    planner.demonstrations(orange).unwrap(),
                    weight,
                )
                .unwrap();
            let posed_grasps: Vec<GraspId> = posed.states.iter().map(|s| s.grasp).collect();
            assert_eq!(
                posed_grasps,
                grasp_walk.grasps().collect::<Vec<_>>(),
                "{from} -> {to}"
            );
            assert!(probability_tie(posed.probability, grasp_walk.probability()));
            compared += 1;
        }
    }
    assert!(compared > 20, "{compared}");

    // Over the pen's poses: the demonstrated grasps, in the start's pose; avoiding a
    // state on the way leaves it out, and each step is a transition of the model.
    let model = &models[pen.index()];
    let set = model.poses();
    let start = PosedState {
        grasp: g(8),
        pose: set.parse("along+").unwrap(),
    };
    let counts = planner.demonstrations(pen).unwrap();
    let walk = model
        .plan_demonstrated(start, g(15), None, 9, &Avoid::default(), counts, weight)
        .unwrap();
    assert_eq!(
        walk.states.iter().map(|s| s.grasp).collect::<Vec<_>>(),
        [g(8), g(6), g(22), g(5), g(15)]
    );
    assert!(walk.states.iter().all(|s| s.pose == start.pose));
    let avoided = [walk.states[2]];
    let around = model
        .plan_demonstrated(
            start,
            g(15),
            None,
            9,
            &Avoid {
                states: &avoided,
                ..Avoid::default()
            },
            counts,
            weight,
        )
        .unwrap();
    assert!(
        !around.states.is_empty() && !around.states.contains(&avoided[0]),
        "{:?}",
        around.states
    );
    for w in around.states.windows(2) {
        assert!(
            model.probability(model.index(w[0]), model.index(w[1])) > 0.0,
            "{w:?}"
        );
    }
    // A task in a pose the demonstrations never name: they bring it to grasp 15, the
    // rotations the rest of the way.
    let across = set.parse("across-").unwrap();
    let posed = model
        .plan_demonstrated(start, g(15), Some(across), 12, &Avoid::default(), counts, weight)
        .unwrap();
    assert_eq!(
        *posed.states.last().unwrap(),
        PosedState {
            grasp: g(15),
            pose: across
        }
    );
}

/// Every listed transition of a posed model: (from, to, p, actions).
fn listing(model: &PosedModel) -> Vec<(usize, usize, f64, ActionSequence)> {
    let n = model.states();
    let dense = model.dense_matrix();
    let mut out = Vec::new();
    for s in 0..n {
        for j in (0..n).filter(|&j| j != s && dense[s * n + j] > 0.0) {
            out.push((s, j, dense[s * n + j], model.actions_of(s, j)));
        }
    }
    out
}

#[test]
fn a_followed_model_is_the_model_built_again_after_every_outcome() {
    // update_from and update_cells alternate: both must give the model built again.
    let mut planner = Planner::shipped();
    let poses = PoseCatalog::shipped(planner.objects());
    let hand = HandProfile::default_hand(planner.taxonomy());
    let mut followed = models(&planner);
    let mut folded = 0;
    // A fixed walk over every object's transitions, the prior's zeros among them (an
    // outcome there makes a transition possible: the lists must be rebuilt).
    let mut state = 0x9e37_79b9_u64;
    for step in 0..200 {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let object = ObjectId(((state >> 33) % planner.objects().object_count() as u64) as u32);
        let grasps = planner.objects().class_of(object).unwrap().compatible_grasps();
        let from = grasps[((state >> 40) as usize) % grasps.len()];
        let to = grasps[((state >> 48) as usize) % grasps.len()];
        let outcome = Outcome {
            object,
            from,
            to,
            success: step % 3 != 0,
        };
        if from == to || planner.fold_outcome(outcome).is_err() {
            continue;
        }
        folded += 1;
        // Every row out of `from`, or only the cell the trial changed, of every
        // object the trial moved (its class pool).
        for &member in planner.model().pool_members(object) {
            let member = ObjectId(member);
            if step % 2 == 0 {
                followed[member.index()].update_from(&planner, from);
            } else {
                followed[member.index()].update_cells(&planner, from, [to]);
            }
            let rebuilt = PosedModel::build(&planner, member, poses.of(member), &hand);
            assert_eq!(
                listing(&followed[member.index()]),
                listing(&rebuilt),
                "{member} after {outcome:?}"
            );
        }
    }
    assert!(folded > 100, "{folded} outcomes folded");
}
