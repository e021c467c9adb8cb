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
            for m in 0..planner.objects().len() {
                let o = inhand_policies::ObjectId(m as u8);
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
    let top10 = &ranking[..10];
    let top5 = &ranking[..5];
    assert!(seed.iter().all(|g| top10.contains(g)), "top 10 {top10:?}");
    assert!(
        seed.iter().filter(|g| top5.contains(g)).count() >= 3,
        "top 5 {top5:?}"
    );
}

#[test]
fn key_grasp_frequency_matches_a_long_random_walk() {
    use rand::{Rng, SeedableRng};
    let planner = Planner::shipped();
    let p = planner.prior_matrix();
    let n = 33;
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let mut visits = [0u64; 33];
    let mut s = 8; // grasp 9
    let steps = 400_000;
    for _ in 0..steps {
        let weights: Vec<f64> = (0..n).map(|j| if j == s { 0.0 } else { p[s * n + j] }).collect();
        let total: f64 = weights.iter().sum();
        let mut x = rng.random::<f64>() * total;
        let mut next = 0;
        for (j, w) in weights.iter().enumerate() {
            if x < *w {
                next = j;
                break;
            }
            x -= w;
        }
        s = next;
        visits[s] += 1;
    }
    for score in planner.key_grasps() {
        let sampled = 100.0 * visits[score.state] as f64 / steps as f64;
        assert!(
            (sampled - score.frequency).abs() < 0.3,
            "grasp {}: exact {} sampled {sampled}",
            score.state + 1,
            score.frequency
        );
    }
}
