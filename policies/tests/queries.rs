//! Plan, replan, alternatives, rank and the stochastic policy on the shipped model.

use inhand_policies::*;

fn pen(planner: &Planner) -> ObjectId {
    planner.objects().resolve("pen").unwrap()
}

#[test]
fn from_equal_to_is_one_grasp_and_unreachable_is_not_an_error() {
    let planner = Planner::shipped();
    let mut scratch = planner.scratch();
    let pen = pen(&planner);
    let same = planner
        .plan(&PlanRequest::new(pen, grasp_id!(8), grasp_id!(8)), &mut scratch)
        .unwrap();
    assert_eq!((same.states().len(), same.probability()), (1, 1.0));
    // Grasp 1 (large diameter) is not compatible with a pen: nothing leads from it.
    let none = planner
        .plan(&PlanRequest::new(pen, grasp_id!(1), grasp_id!(15)), &mut scratch)
        .unwrap();
    assert!(none.is_unreachable());
    assert_eq!((none.probability(), none.states().len()), (0.0, 0));
    // A horizon too short for any sequence.
    let short = PlanRequest {
        horizon: Some(1),
        ..PlanRequest::new(pen, grasp_id!(8), grasp_id!(15))
    };
    assert!(planner.plan(&short, &mut scratch).unwrap().is_unreachable());
}

#[test]
fn replanning_respects_exclusions_and_avoided_grasps() {
    let planner = Planner::shipped();
    let mut scratch = planner.scratch();
    let pen = pen(&planner);
    let excluded = [(grasp_id!(6), grasp_id!(22))];
    let request = PlanRequest {
        excluded: &excluded,
        ..PlanRequest::new(pen, grasp_id!(8), grasp_id!(15))
    };
    let plan = planner.plan(&request, &mut scratch).unwrap();
    let grasps = plan.grasps().collect::<Vec<_>>();
    assert!(
        !grasps
            .windows(2)
            .any(|w| (w[0], w[1]) == (grasp_id!(6), grasp_id!(22))),
        "{grasps:?}"
    );
    assert!(
        (plan.probability() - 0.4096).abs() < 1e-12,
        "another route of four simple steps"
    );
    let avoided = [grasp_id!(22)];
    let request = PlanRequest {
        avoided: &avoided,
        ..PlanRequest::new(pen, grasp_id!(8), grasp_id!(15))
    };
    let plan = planner.plan(&request, &mut scratch).unwrap();
    assert!(!plan.grasps().collect::<Vec<_>>().contains(&grasp_id!(22)));
    assert!(plan.probability() < 0.4096 && plan.probability() > 0.0);
    // The task itself cannot be avoided; the start may be (the hand is there).
    let avoided = [grasp_id!(15)];
    let request = PlanRequest {
        avoided: &avoided,
        ..PlanRequest::new(pen, grasp_id!(8), grasp_id!(15))
    };
    assert_eq!(
        planner.plan(&request, &mut scratch),
        Err(PlanError::TaskAvoided {
            index: 0,
            grasp: grasp_id!(15)
        })
    );
    let avoided = [grasp_id!(8)];
    let request = PlanRequest {
        avoided: &avoided,
        ..PlanRequest::new(pen, grasp_id!(8), grasp_id!(15))
    };
    assert!(!planner.plan(&request, &mut scratch).unwrap().is_unreachable());
}

#[test]
fn bad_requests_name_the_bad_field() {
    let planner = Planner::shipped();
    let mut scratch = planner.scratch();
    let pen = pen(&planner);
    let base = PlanRequest::new(pen, grasp_id!(8), grasp_id!(15));
    let plan = |r: PlanRequest<'_>, s: &mut Scratch| planner.plan(&r, s);
    assert_eq!(
        plan(
            PlanRequest {
                object: ObjectId(19),
                ..base
            },
            &mut scratch
        ),
        Err(PlanError::Object(ObjectId(19)))
    );
    // Ids outside 1-33 cannot be made at all; grasps beyond a smaller taxonomy are
    // named by the check a planner runs.
    assert!(GraspId::new(0).is_err() && GraspId::new(34).is_err());
    let small = CatalogSize {
        grasps: 30,
        objects: 9,
    };
    assert_eq!(
        PlanRequest {
            from: grasp_id!(31),
            ..base
        }
        .check(small, 0),
        Err(PlanError::From(grasp_id!(31)))
    );
    assert_eq!(
        PlanRequest {
            to: grasp_id!(33),
            ..base
        }
        .check(small, 0),
        Err(PlanError::To(grasp_id!(33)))
    );
    assert_eq!(
        plan(
            PlanRequest {
                horizon: Some(0),
                ..base
            },
            &mut scratch
        ),
        Err(PlanError::Horizon(0))
    );
    assert_eq!(
        plan(
            PlanRequest {
                horizon: Some(33),
                ..base
            },
            &mut scratch
        ),
        Err(PlanError::Horizon(33))
    );
    let excluded = [(grasp_id!(1), grasp_id!(2)), (grasp_id!(1), grasp_id!(31))];
    assert_eq!(
        PlanRequest {
            excluded: &excluded,
            ..base
        }
        .check(small, 0),
        Err(PlanError::Excluded {
            index: 1,
            from: grasp_id!(1),
            to: grasp_id!(31)
        })
    );
    let excluded = [(grasp_id!(1), grasp_id!(2)), (grasp_id!(5), grasp_id!(5))];
    assert_eq!(
        plan(
            PlanRequest {
                excluded: &excluded,
                ..base
            },
            &mut scratch
        ),
        Err(PlanError::ExcludedStay {
            index: 1,
            grasp: grasp_id!(5)
        })
    );
    let many = [(grasp_id!(1), grasp_id!(2)); MAX_EXCLUDED + 1];
    assert_eq!(
        plan(
            PlanRequest {
                excluded: &many,
                ..base
            },
            &mut scratch
        ),
        Err(PlanError::TooManyExcluded(MAX_EXCLUDED + 1))
    );
    let avoided = [grasp_id!(32)];
    assert_eq!(
        PlanRequest {
            avoided: &avoided,
            ..base
        }
        .check(small, 0),
        Err(PlanError::Avoided {
            index: 0,
            grasp: grasp_id!(32)
        })
    );
    let mut out = [Plan::UNREACHABLE; MAX_ALTERNATIVES + 1];
    for k in [0, MAX_ALTERNATIVES + 1] {
        assert_eq!(
            planner.alternatives(&base, k, &mut scratch, &mut out),
            Err(PlanError::Alternatives(k))
        );
    }
}

#[test]
fn alternatives_are_distinct_ordered_and_start_with_the_plan() {
    let planner = Planner::shipped();
    let mut scratch = planner.scratch();
    let pen = pen(&planner);
    let request = PlanRequest::new(pen, grasp_id!(8), grasp_id!(15));
    let mut out = [Plan::UNREACHABLE; 10];
    let n = planner
        .alternatives(&request, 10, &mut scratch, &mut out)
        .unwrap();
    assert_eq!(n, 10);
    let plan = planner.plan(&request, &mut scratch).unwrap();
    assert_eq!(out[0].states(), plan.states());
    for w in out[..n].windows(2) {
        assert!(w[0].rank_cmp(&w[1]).is_lt());
        assert_ne!(w[0].states(), w[1].states());
    }
    for a in &out[..n] {
        let mut seen = a.states().to_vec();
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), a.states().len(), "loopless");
    }
    // With an exclusion, no alternative uses it.
    let excluded = [(grasp_id!(22), grasp_id!(2))];
    let constrained = PlanRequest {
        excluded: &excluded,
        ..request
    };
    let n = planner
        .alternatives(&constrained, 5, &mut scratch, &mut out)
        .unwrap();
    for a in &out[..n] {
        let g = a.grasps().collect::<Vec<_>>();
        assert!(
            !g.windows(2)
                .any(|w| (w[0], w[1]) == (grasp_id!(22), grasp_id!(2)))
        );
    }
}

#[test]
fn ranking_follows_the_three_merge_methods() {
    let planner = Planner::shipped();
    let can = planner.objects().resolve("can").unwrap();
    let c = |g: u8, q: Option<f64>| Candidate {
        grasp: GraspId::new(g).unwrap(),
        quality: q,
        id: Some(u64::from(g)),
    };
    // Relevance to task 8 on a can: 9 -> 8 is 0.8, 1 -> 22 -> 6 -> 8 is 0.512, 14 -> 8 0.8.
    let candidates = [
        c(1, Some(0.95)),
        c(9, Some(0.4)),
        c(9, Some(0.7)),
        c(14, Some(0.6)),
        c(13, None),
    ];
    let mut out = [RankedCandidate::EMPTY; 5];
    let order = |out: &[RankedCandidate]| {
        out.iter()
            .map(|r| (r.candidate.grasp.get(), r.candidate.quality))
            .collect::<Vec<_>>()
    };

    planner
        .rank(
            &RankRequest {
                object: can,
                task: grasp_id!(8),
                candidates: &candidates,
                method: MergeMethod::default(),
            },
            &mut out,
        )
        .unwrap();
    // Quality >= 0.5 (or unknown) first, by relevance, ties by quality; then the rest.
    assert_eq!(
        order(&out),
        vec![
            (9, Some(0.7)),
            (14, Some(0.6)),
            (13, None),
            (1, Some(0.95)),
            (9, Some(0.4))
        ]
    );
    assert!(out[..4].iter().all(|r| r.selected) && !out[4].selected);
    let request = RankRequest::new(can, grasp_id!(8), &candidates);
    let plan = planner.ranked_plan(&request, &out[0]);
    assert_eq!(plan.grasps().collect::<Vec<_>>(), [grasp_id!(9), grasp_id!(8)]);
    for r in &out {
        let p = planner.ranked_plan(&request, r).probability();
        assert!(probability_tie(p, r.relevance), "{p} against {}", r.relevance);
    }

    planner
        .rank(
            &RankRequest {
                object: can,
                task: grasp_id!(8),
                candidates: &candidates,
                method: MergeMethod::RelevanceFirst { threshold: 0.6 },
            },
            &mut out,
        )
        .unwrap();
    // Relevance >= 0.6 first, by quality; 1 (0.512) last.
    assert_eq!(
        order(&out)[..3],
        [(9, Some(0.7)), (14, Some(0.6)), (9, Some(0.4))]
    );
    assert_eq!(out[4].candidate.grasp, grasp_id!(1));

    planner
        .rank(
            &RankRequest {
                object: can,
                task: grasp_id!(8),
                candidates: &candidates,
                method: MergeMethod::Weighted { quality_weight: 0.9 },
            },
            &mut out,
        )
        .unwrap();
    // Quality dominates: 0.9 * 0.95 + 0.1 * 0.512 = 0.906 beats 0.9 * 0.7 + 0.1 * 0.8 = 0.71.
    assert_eq!(out[0].candidate.grasp, grasp_id!(1));
    assert!((out[0].score - (0.9 * 0.95 + 0.1 * out[0].relevance)).abs() < 1e-12);

    for bad in [f64::NAN, -0.1, 1.5] {
        let candidates = [c(9, Some(bad))];
        assert!(
            planner
                .rank(
                    &RankRequest {
                        object: can,
                        task: grasp_id!(8),
                        candidates: &candidates,
                        method: MergeMethod::default()
                    },
                    &mut out
                )
                .is_err()
        );
    }
    assert!(
        planner
            .rank(
                &RankRequest {
                    object: can,
                    task: grasp_id!(8),
                    candidates: &[],
                    method: MergeMethod::default()
                },
                &mut out
            )
            .is_err()
    );
    // A candidate grasp beyond the taxonomy is named with its position.
    let far = [c(9, None), c(32, None)];
    assert_eq!(
        RankRequest::new(can, grasp_id!(8), &far).check(CatalogSize {
            grasps: 30,
            objects: 19
        }),
        Err(RankError::CandidateGrasp {
            index: 1,
            grasp: grasp_id!(32)
        })
    );
    let nan = MergeMethod::QualityFirst { threshold: f64::NAN };
    assert!(
        planner
            .rank(
                &RankRequest {
                    object: can,
                    task: grasp_id!(8),
                    candidates: &[c(9, None)],
                    method: nan
                },
                &mut out
            )
            .is_err()
    );
}

#[test]
fn stochastic_policy_is_normalised_q_star() {
    let planner = Planner::shipped();
    let pen = pen(&planner);
    let n = 33;
    let mut q = vec![0.0; n];
    let (state, task) = (grasp_id!(8).index(), grasp_id!(15).index());
    let total = planner
        .policies()
        .action_distribution(planner.model(), pen, state, task, &mut q);
    assert!(total > 0.0);
    assert!((q.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    // The greedy action is the plan's first step.
    let best = (0..n).max_by(|&a, &b| q[a].total_cmp(&q[b])).unwrap();
    let table = planner.policies().table(pen, task).unwrap();
    let matrix = ProbMatrix::new(n, planner.model().matrix(pen).unwrap()).unwrap();
    assert!(probability_tie(
        q[best] * total,
        table.value(state, planner.horizon())
    ));
    for (j, qj) in q.iter().enumerate() {
        let expected = table.action_value(matrix, state, j, planner.horizon()) / total;
        assert!((qj - if j == state { 0.0 } else { expected }).abs() < 1e-15);
    }
    // At the task the policy is to stay.
    assert_eq!(
        planner
            .policies()
            .action_distribution(planner.model(), pen, task, task, &mut q),
        0.0
    );
    assert!(q.iter().all(|&x| x == 0.0));
}

#[test]
fn graph_export_draws_each_pair_once_with_clusters_plan_and_changes() {
    let planner = Planner::shipped();
    let prior = planner.prior_matrix();
    // The seed's key grasps 9, 22, 24, 31, 33 (0-based), which `key-grasps` ranks first.
    let hub = [8usize, 21, 23, 30, 32];
    let style = GraphStyle {
        hub: &hub,
        ..GraphStyle::default()
    };
    let dot = transition_graph_dot("prior", planner.taxonomy(), &prior, &style);
    assert!(dot.starts_with("graph \"prior\" {"));
    assert!(dot.contains("g9 [label=\"9 Palmar Pinch\"]"));
    // Simple and complex pairs are drawn by style, not labelled; 19 and 21 not at all.
    assert!(dot.contains("g8 -- g9 [];"), "{dot}");
    assert!(dot.contains("style=dashed"));
    assert!(!dot.contains("g19 [") && dot.contains("not drawn (no transition): 19, 21"));
    let edges = dot.lines().filter(|l| l.contains(" -- ")).count();
    let counts = planner.prior_table().counts();
    assert_eq!(edges, counts[0].1 + counts[1].1, "one edge per feasible pair");
    // The hub and the three groups are clusters.
    assert!(dot.contains("subgraph cluster_hub"));
    assert_eq!(dot.matches("subgraph cluster_").count(), 4, "{dot}");
    // --min-p leaves out the complex pairs.
    let simple = transition_graph_dot(
        "prior",
        planner.taxonomy(),
        &prior,
        &GraphStyle { min_p: 0.5, ..style },
    );
    assert_eq!(simple.lines().filter(|l| l.contains(" -- ")).count(), counts[0].1);

    // A learned, asymmetric model: the pair is one edge with both values, and
    // --learned marks it; the plan is drawn step by step.
    let pen = planner.objects().resolve("pen").unwrap();
    let object_prior = planner.model().matrix(pen).unwrap().to_vec();
    let mut learned = object_prior.clone();
    learned[5 * 33 + 21] = 0.381; // 6 -> 22
    let plan = [7u16, 5, 21, 1, 14];
    let dot = transition_graph_dot(
        "pen",
        planner.taxonomy(),
        &learned,
        &GraphStyle {
            plan: Some(&plan),
            prior: Some(&object_prior),
            ..style
        },
    );
    let line = dot.lines().find(|l| l.contains("g6 -- g22")).unwrap();
    assert!(line.contains("6>22 0.381, 22>6 0.8 (prior 0.8)"), "{line}");
    assert!(line.contains("step 2"), "{line}");
    assert_eq!(
        dot.matches("g6 -- g22").count() + dot.matches("g22 -- g6").count(),
        1
    );
    let moved = transition_graph_dot(
        "pen",
        planner.taxonomy(),
        &learned,
        &GraphStyle {
            prior: Some(&object_prior),
            ..style
        },
    );
    let line = moved.lines().find(|l| l.contains("g6 -- g22")).unwrap();
    assert!(
        line.contains("#D55E00") && line.contains("penwidth=5.7"),
        "{line}"
    );
}
