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
        .plan(&PlanRequest::new(pen, GraspId(8), GraspId(8)), &mut scratch)
        .unwrap();
    assert_eq!((same.states().len(), same.probability()), (1, 1.0));
    // Grasp 1 (large diameter) is not compatible with a pen: nothing leads from it.
    let none = planner
        .plan(&PlanRequest::new(pen, GraspId(1), GraspId(15)), &mut scratch)
        .unwrap();
    assert!(none.is_unreachable());
    assert_eq!((none.probability(), none.states().len()), (0.0, 0));
    // A horizon too short for any sequence.
    let short = PlanRequest {
        horizon: Some(1),
        ..PlanRequest::new(pen, GraspId(8), GraspId(15))
    };
    assert!(planner.plan(&short, &mut scratch).unwrap().is_unreachable());
}

#[test]
fn replanning_respects_exclusions_and_avoided_grasps() {
    let planner = Planner::shipped();
    let mut scratch = planner.scratch();
    let pen = pen(&planner);
    let excluded = [(GraspId(6), GraspId(22))];
    let request = PlanRequest {
        excluded: &excluded,
        ..PlanRequest::new(pen, GraspId(8), GraspId(15))
    };
    let plan = planner.plan(&request, &mut scratch).unwrap();
    let grasps = planner.grasps(&plan);
    assert!(
        !grasps
            .windows(2)
            .any(|w| (w[0], w[1]) == (GraspId(6), GraspId(22))),
        "{grasps:?}"
    );
    assert!(
        (plan.probability() - 0.4096).abs() < 1e-12,
        "another route of four simple steps"
    );
    let avoided = [GraspId(22)];
    let request = PlanRequest {
        avoided: &avoided,
        ..PlanRequest::new(pen, GraspId(8), GraspId(15))
    };
    let plan = planner.plan(&request, &mut scratch).unwrap();
    assert!(!planner.grasps(&plan).contains(&GraspId(22)));
    assert!(plan.probability() < 0.4096 && plan.probability() > 0.0);
    // The task itself cannot be avoided; the start may be (the hand is there).
    let avoided = [GraspId(15)];
    let request = PlanRequest {
        avoided: &avoided,
        ..PlanRequest::new(pen, GraspId(8), GraspId(15))
    };
    assert_eq!(planner.plan(&request, &mut scratch), Err(PlanError::TaskAvoided));
    let avoided = [GraspId(8)];
    let request = PlanRequest {
        avoided: &avoided,
        ..PlanRequest::new(pen, GraspId(8), GraspId(15))
    };
    assert!(!planner.plan(&request, &mut scratch).unwrap().is_unreachable());
}

#[test]
fn bad_requests_name_the_bad_field() {
    let planner = Planner::shipped();
    let mut scratch = planner.scratch();
    let pen = pen(&planner);
    let base = PlanRequest::new(pen, GraspId(8), GraspId(15));
    let plan = |r: PlanRequest<'_>, s: &mut Scratch| planner.plan(&r, s);
    assert_eq!(
        plan(
            PlanRequest {
                object: ObjectId(9),
                ..base
            },
            &mut scratch
        ),
        Err(PlanError::Object(ObjectId(9)))
    );
    assert_eq!(
        plan(
            PlanRequest {
                from: GraspId(0),
                ..base
            },
            &mut scratch
        ),
        Err(PlanError::From(GraspId(0)))
    );
    assert_eq!(
        plan(
            PlanRequest {
                to: GraspId(34),
                ..base
            },
            &mut scratch
        ),
        Err(PlanError::To(GraspId(34)))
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
    let excluded = [(GraspId(1), GraspId(2)), (GraspId(1), GraspId(40))];
    assert_eq!(
        plan(
            PlanRequest {
                excluded: &excluded,
                ..base
            },
            &mut scratch
        ),
        Err(PlanError::Excluded { index: 1 })
    );
    let many = [(GraspId(1), GraspId(2)); MAX_EXCLUDED + 1];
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
    let avoided = [GraspId(200)];
    assert_eq!(
        plan(
            PlanRequest {
                avoided: &avoided,
                ..base
            },
            &mut scratch
        ),
        Err(PlanError::Avoided { index: 0 })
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
    let request = PlanRequest::new(pen, GraspId(8), GraspId(15));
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
    let excluded = [(GraspId(22), GraspId(2))];
    let constrained = PlanRequest {
        excluded: &excluded,
        ..request
    };
    let n = planner
        .alternatives(&constrained, 5, &mut scratch, &mut out)
        .unwrap();
    for a in &out[..n] {
        let g = planner.grasps(a);
        assert!(!g.windows(2).any(|w| (w[0], w[1]) == (GraspId(22), GraspId(2))));
    }
}

#[test]
fn ranking_follows_the_three_merge_methods() {
    let planner = Planner::shipped();
    let can = planner.objects().resolve("can").unwrap();
    let c = |g: u8, q: Option<f64>| Candidate {
        grasp: GraspId(g),
        quality: q,
        id: Some(u64::from(g)),
    };
    // Relevance to task 8 on a can: 9 -> 8 is 0.8, 1 -> 6 -> 8 is 0.16, 14 -> 8 0.8.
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
            .map(|r| (r.candidate.grasp.0, r.candidate.quality))
            .collect::<Vec<_>>()
    };

    planner
        .rank(can, GraspId(8), &candidates, MergeMethod::default(), &mut out)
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
    assert_eq!(planner.grasps(&out[0].plan), [9, 8].map(GraspId));

    planner
        .rank(
            can,
            GraspId(8),
            &candidates,
            MergeMethod::RelevanceFirst { threshold: 0.5 },
            &mut out,
        )
        .unwrap();
    // Relevance >= 0.5 first, by quality; 1 (0.16) last.
    assert_eq!(
        order(&out)[..3],
        [(9, Some(0.7)), (14, Some(0.6)), (9, Some(0.4))]
    );
    assert_eq!(out[4].candidate.grasp, GraspId(1));

    planner
        .rank(
            can,
            GraspId(8),
            &candidates,
            MergeMethod::Weighted { quality_weight: 0.9 },
            &mut out,
        )
        .unwrap();
    // Quality dominates: 0.9 * 0.95 + 0.1 * 0.16 = 0.871 beats 0.9 * 0.7 + 0.1 * 0.8 = 0.71.
    assert_eq!(out[0].candidate.grasp, GraspId(1));
    assert!((out[0].score - (0.9 * 0.95 + 0.1 * out[0].relevance)).abs() < 1e-12);

    for bad in [f64::NAN, -0.1, 1.5] {
        let candidates = [c(9, Some(bad))];
        assert!(
            planner
                .rank(can, GraspId(8), &candidates, MergeMethod::default(), &mut out)
                .is_err()
        );
    }
    assert!(
        planner
            .rank(can, GraspId(8), &[], MergeMethod::default(), &mut out)
            .is_err()
    );
    assert!(
        planner
            .rank(can, GraspId(8), &[c(34, None)], MergeMethod::default(), &mut out)
            .is_err()
    );
    let nan = MergeMethod::QualityFirst { threshold: f64::NAN };
    assert!(
        planner
            .rank(can, GraspId(8), &[c(9, None)], nan, &mut out)
            .is_err()
    );
}

#[test]
fn stochastic_policy_is_normalised_q_star() {
    let planner = Planner::shipped();
    let pen = pen(&planner);
    let n = 33;
    let mut q = vec![0.0; n];
    let (state, task) = (GraspId(8).index(), GraspId(15).index());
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
fn graph_export_labels_edges_and_nodes() {
    let planner = Planner::shipped();
    let dot = transition_graph_dot("prior", planner.taxonomy(), &planner.prior_matrix());
    assert!(dot.starts_with("graph \"prior\" {"));
    assert!(dot.contains("g9 [label=\"9 Palmar Pinch\"]"));
    assert!(dot.contains("g8 -- g9 [label=\"0.8\"]"));
    assert!(dot.contains("g19 [label=\"19 Distal Type\", style=filled"));
    let edges = dot.lines().filter(|l| l.contains(" -- ")).count();
    let counts = planner.prior_table().counts();
    assert_eq!(edges, counts[0].1 + counts[1].1);
}
