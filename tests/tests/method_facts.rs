//! The facts of METHOD.md that the shipped prior must agree with, and the prior's
//! provenance (the shipped file is exactly what the documented rules derive).

use inhand_policies::{
    Category, ExpertTable, GraspId, OVERRIDES, PlanRequest, Planner, Taxonomy, derive_table, grasp_id,
};

const PRIOR_DOC: &str = include_str!("../../policies/data/PRIOR.md");

#[test]
fn shipped_table_is_the_rules_output() {
    assert_eq!(ExpertTable::shipped(), derive_table(&Taxonomy::shipped()));
}

#[test]
fn every_override_is_documented() {
    for (a, b, category, _) in OVERRIDES {
        let taxonomy = Taxonomy::shipped();
        let (ga, gb) = (
            taxonomy.grasp(GraspId::new(a).unwrap()).unwrap(),
            taxonomy.grasp(GraspId::new(b).unwrap()).unwrap(),
        );
        let row = format!("| {a} {} <-> {b} {} |", ga.name, gb.name);
        assert!(
            PRIOR_DOC.contains(&row),
            "PRIOR.md lacks an override row starting {row}"
        );
        assert_eq!(
            ExpertTable::shipped().get(GraspId::new(a).unwrap(), GraspId::new(b).unwrap()),
            category
        );
    }
    let counts = ExpertTable::shipped().counts();
    let line = format!("{} a, {} h, {} N", counts[0].1, counts[1].1, counts[2].1);
    assert!(
        PRIOR_DOC.contains(&line),
        "PRIOR.md should state the counts: {line}"
    );
}

#[test]
fn grasps_19_and_21_take_part_in_no_transition() {
    let table = ExpertTable::shipped();
    for g in 1..=33 {
        for excluded in [19, 21] {
            if g != excluded {
                assert_eq!(
                    table.get(GraspId::new(g).unwrap(), GraspId::new(excluded).unwrap()),
                    Category::Impossible
                );
            }
        }
    }
}

#[test]
fn table_and_prior_model_are_symmetric() {
    let planner = Planner::shipped();
    for a in 1..=33 {
        for b in 1..=33 {
            let (a, b) = (GraspId::new(a).unwrap(), GraspId::new(b).unwrap());
            assert_eq!(planner.prior_table().get(a, b), planner.prior_table().get(b, a));
            for m in 0..planner.objects().object_count() {
                let o = inhand_policies::ObjectId(m as u32);
                assert_eq!(
                    planner.model().probability(o, a, b),
                    planner.model().probability(o, b, a)
                );
            }
        }
    }
}

#[test]
fn coke_can_is_one_direct_transition() {
    let planner = Planner::shipped();
    let can = planner.objects().resolve("can").unwrap();
    let plan = planner
        .plan(
            &PlanRequest::new(can, grasp_id!(9), grasp_id!(8)),
            &mut planner.scratch(),
        )
        .unwrap();
    assert_eq!(
        plan.grasps().collect::<Vec<_>>(),
        vec![grasp_id!(9), grasp_id!(8)]
    );
    assert_eq!(plan.probability(), 0.8);
}

#[test]
fn pipette_sequence_is_feasible_and_is_the_plan() {
    let planner = Planner::shipped();
    let pen = planner.objects().resolve("test tube").unwrap();
    let seed_plan = [8, 6, 22, 2, 15].map(|g| GraspId::new(g).unwrap());
    for w in seed_plan.windows(2) {
        assert!(
            planner.model().probability(pen, w[0], w[1]) > 0.0,
            "{} -> {}",
            w[0],
            w[1]
        );
    }
    let plan = planner
        .plan(
            &PlanRequest::new(pen, grasp_id!(8), grasp_id!(15)),
            &mut planner.scratch(),
        )
        .unwrap();
    assert_eq!(plan.grasps().collect::<Vec<_>>(), seed_plan.to_vec());
}

#[test]
fn key_grasps_are_the_seeds() {
    let planner = Planner::shipped();
    let ranking: Vec<u8> = planner
        .key_grasps()
        .iter()
        .filter_map(|s| GraspId::from_index(s.state).map(GraspId::get))
        .collect();
    let seed = [9, 22, 24, 31, 33];
    let mut top5 = ranking[..5].to_vec();
    top5.sort_unstable();
    assert_eq!(top5, seed, "ranking {ranking:?}");
}

/// Fig. 4.12 as section 4.3.2 describes it: a hub (group A) linked to every other
/// group, one group (B) whose grasps are all linked to each other, and groups that
/// meet only through the hub.
#[test]
fn groups_meet_only_through_the_key_grasp_hub() {
    let table = ExpertTable::shipped();
    let hub = [9u8, 22, 24, 31, 33];
    let linked =
        |a: u8, b: u8| table.get(GraspId::new(a).unwrap(), GraspId::new(b).unwrap()) != Category::Impossible;
    // Connected components of the feasible graph without the hub and grasps 19, 21.
    let rest: Vec<u8> = (1..=33u8)
        .filter(|g| !hub.contains(g) && ![19, 21].contains(g))
        .collect();
    let mut groups: Vec<Vec<u8>> = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for &start in &rest {
        if !seen.insert(start) {
            continue;
        }
        let mut group = vec![start];
        let mut k = 0;
        while k < group.len() {
            let g = group[k];
            for &h in &rest {
                if linked(g, h) && seen.insert(h) {
                    group.push(h);
                }
            }
            k += 1;
        }
        group.sort_unstable();
        groups.push(group);
    }
    assert_eq!(
        groups,
        vec![
            vec![1, 2, 3, 4, 5, 10, 11, 15, 17, 30],
            vec![6, 7, 8, 12, 13, 14, 18, 26, 27, 28],
            vec![16, 20, 23, 25, 29, 32],
        ],
        "palm, pad and side groups"
    );
    let pad = &groups[1];
    for &a in pad {
        for &b in pad {
            assert!(a == b || linked(a, b), "group B (pad) is a clique: {a}-{b}");
        }
    }
    for &h in &hub {
        for group in &groups {
            assert!(
                group.iter().any(|&g| linked(h, g)),
                "hub grasp {h} reaches group {group:?}"
            );
        }
    }
}

#[test]
fn key_grasp_frequency_matches_a_long_random_walk() {
    let planner = Planner::shipped();
    let p = planner.prior_matrix();
    let steps = 400_000;
    let sampled_all = inhand_policies::sim::sampled_walk_frequency(33, &p, steps, 8, 7);
    for score in planner.key_grasps() {
        let sampled = sampled_all[score.state];
        assert!(
            (sampled - score.frequency).abs() < 0.3,
            "grasp {}: exact {} sampled {sampled}",
            score.state + 1,
            score.frequency
        );
    }
}
