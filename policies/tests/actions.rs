//! The action library and the sequences hands offer: each counted action of the prior
//! has a name, the table the Shadow hand's sequences imply differs from the shipped
//! one exactly where PRIOR.md says, every transition the shipped table allows has a
//! sequence to name, and a four-fingered hand never names a finger it lacks.

use inhand_policies::*;

const PRIOR_MD: &str = include_str!("../data/PRIOR.md");

/// The pairs where the sequences, at the prior's R3 limit of two actions, disagree
/// with the shipped table: a pinch to the hook is a finger change, a thumb release
/// and the slide onto the hooked fingers (three actions), which R4 keeps complex.
const DISAGREEMENTS: [(u8, u8); 4] = [(9, 15), (15, 24), (15, 31), (15, 33)];

#[test]
fn the_derived_table_differs_from_the_shipped_one_where_prior_md_says() {
    let t = Taxonomy::shipped();
    let library = ActionLibrary::shipped();
    let derived =
        TransitionActions::derive(&t, &library, u64::MAX, DEFAULT_MAX_ACTIONS.into()).derived_table();
    let shipped = ExpertTable::shipped();
    let mut differ = Vec::new();
    for a in 1..=33u8 {
        for b in a + 1..=33 {
            let (ga, gb) = (GraspId::new(a).unwrap(), GraspId::new(b).unwrap());
            assert_eq!(derived.get(ga, gb), derived.get(gb, ga), "{a}-{b} not symmetric");
            if derived.get(ga, gb) != shipped.get(ga, gb) {
                assert_eq!(
                    (shipped.get(ga, gb), derived.get(ga, gb)),
                    (Category::Complex, Category::Impossible),
                    "{a}-{b}"
                );
                differ.push((a, b));
            }
        }
    }
    assert_eq!(differ, DISAGREEMENTS);
    for (a, b) in DISAGREEMENTS {
        assert!(
            PRIOR_MD.contains(&format!("{a}-{b}")),
            "PRIOR.md does not list {a}-{b}"
        );
    }
}

#[test]
fn the_shortest_sequence_names_the_actions_the_prior_counts() {
    let t = Taxonomy::shipped();
    let library = ActionLibrary::shipped();
    let shadow = HandProfile::default_hand(&t).transition_actions(&t, &library);
    let shipped = ExpertTable::shipped();
    for a in t.grasps() {
        for b in t.grasps().iter().filter(|b| b.id != a.id) {
            let d = derive_pair(a, b);
            let candidates = shadow.candidates(a.id.index(), b.id.index());
            let hook = |g: &Grasp| HOOK_GRASPS.contains(&g.id.get());
            let entering_hook = (hook(a) && b.opposition != Opposition::Palm)
                || (hook(b) && a.opposition != Opposition::Palm);
            let counted = d.actions as usize + usize::from(entering_hook);
            match candidates.first() {
                Some(first) => assert_eq!(first.len(), counted, "{} -> {}", a.id, b.id),
                None => assert!(
                    d.category == Category::Impossible && (d.actions == 0 || counted > 3),
                    "{} -> {}: no sequence for a {:?} transition",
                    a.id,
                    b.id,
                    d.category
                ),
            }
            // Every transition the shipped table allows has a sequence to name.
            if shipped.get(a.id, b.id) != Category::Impossible {
                assert!(!candidates.is_empty(), "{} -> {}", a.id, b.id);
            }
            // Shortest first, each at most the hand's limit, all distinct.
            for w in candidates.windows(2) {
                assert!(w[0].len() <= w[1].len() && w[0] != w[1]);
            }
            assert!(candidates.iter().all(|s| (1..=3).contains(&s.len())));
        }
    }
}

#[test]
fn a_four_fingered_hand_names_no_finger_it_lacks() {
    let t = Taxonomy::shipped();
    let library = ActionLibrary::shipped();
    let allegro = HandProfile::shipped("allegro", &t).unwrap();
    let little = library.code("finger-gait-little").unwrap();
    assert!(!allegro.offers(little));
    let actions = allegro.transition_actions(&t, &library);
    let mut alternatives = 0;
    for i in 0..33 {
        for j in 0..33 {
            let candidates = actions.candidates(i, j);
            let held = |s: usize| allegro.can_hold(GraspId::from_index(s).unwrap());
            if !held(i) || !held(j) {
                assert!(candidates.is_empty(), "{i} -> {j}");
            }
            assert!(
                candidates
                    .iter()
                    .all(|s| !s.codes().contains(&little) && s.len() <= 2)
            );
            alternatives += usize::from(candidates.len() > 1);
        }
    }
    assert!(alternatives > 0, "some transitions have two ways");
    // A profile that removes an action loses the sequences that need it.
    let text = "name = \"no-synergy\"\nparts = [\"palm\", \"thumb\", \"index\", \"middle\", \"ring\", \"little\"]\n\
                [actions]\nremove = [\"synergy-gait\"]\nmax = 3\n";
    let hand = HandProfile::parse(text, &t).unwrap();
    let without = hand.transition_actions(&t, &library);
    let fingers = library
        .parse_sequence("finger-gait-ring,finger-gait-little")
        .unwrap();
    assert_eq!(without.candidates(7, 5), [fingers]);
    let bad = HandProfile::parse(&text.replace("synergy-gait", "juggle"), &t).unwrap_err();
    assert!(bad.to_string().contains("unknown action 'juggle'"), "{bad}");
    let bad = HandProfile::parse(&text.replace("max = 3", "max = 9"), &t).unwrap_err();
    assert!(bad.to_string().contains("actions.max 9"), "{bad}");
}

#[test]
fn learning_per_sequence_matches_eq_4_19_for_each_and_a_transition_is_worth_its_best() {
    let mut planner = Planner::shipped();
    let pen = planner.objects().resolve("pen").unwrap();
    let (from, to) = (grasp_id!(8), grasp_id!(6));
    let trial = |success| Outcome {
        object: pen,
        from,
        to,
        success,
    };
    let mut candidates = Vec::new();
    // Reports without actions go to the named candidate, which changes as it fails.
    let failures = vec![(trial(false), None); 40];
    planner.fold_reported(&failures, &mut candidates).unwrap();
    planner.resolve_outcomes(failures.iter().map(|f| f.0));
    let model = planner.model();
    let ha = model.prior_weight();
    // By hand: each failure goes to the candidate of higher p (ties: the first); the
    // synergy gait starts at 0.8, finger by finger (two actions) at 0.2.
    let (mut n0, mut n1) = (0u64, 0u64);
    let mut expected = Vec::new();
    for _ in 0..40 {
        let c = usize::from(eq_4_19(ha, 0.2, n1, 0) > eq_4_19(ha, 0.8, n0, 0));
        expected.push(c);
        if c == 0 { n0 += 1 } else { n1 += 1 }
    }
    assert_eq!(candidates, expected);
    // 0.8 at 10 imaginary trials falls below 0.2 after 31 failures; then they alternate.
    assert_eq!(expected.iter().position(|&c| c == 1), Some(31));
    assert_eq!(model.sequence_observed(pen, from, to, 0), (n0, 0));
    assert_eq!(model.sequence_observed(pen, from, to, 1), (n1, 0));
    let p0 = eq_4_19(ha, 0.8, n0, 0);
    let p1 = eq_4_19(ha, 0.2, n1, 0);
    assert_eq!(model.probability(pen, from, to), p0.max(p1));
    assert_eq!(model.observed(pen, from, to), (40, 0));
    // Every step of a plan carries its transition's best candidate.
    let plan = planner
        .plan(
            &PlanRequest::new(pen, from, grasp_id!(15)),
            &mut planner.scratch(),
        )
        .unwrap();
    let model = planner.model();
    assert!(plan.transitions() > 0);
    for step in plan.steps() {
        let (i, j) = (usize::from(step.states().0), usize::from(step.states().1));
        let best = (0..model.actions().candidates(i, j).len())
            .max_by(|&a, &b| {
                let p = |c| model.sequence_probability(pen, step.from().unwrap(), step.to().unwrap(), c);
                p(a).partial_cmp(&p(b)).unwrap().then(b.cmp(&a))
            })
            .unwrap();
        assert_eq!(step.actions(), &model.actions().candidates(i, j)[best]);
        assert_eq!(
            step.probability(),
            model.sequence_probability(pen, step.from().unwrap(), step.to().unwrap(), best)
        );
    }
}
