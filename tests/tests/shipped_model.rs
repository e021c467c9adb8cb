//! Every plan of the shipped model (9 objects x 33 x 33) is a valid chain whose
//! product is the reported probability, and no chain of at most D transitions beats
//! it. The optimum is checked against an independent forward max-product closure
//! (all pairs, hop-limited), not against the solver's own tables.

use inhand_policies::{GraspId, ObjectId, PlanRequest, Planner, TIE_TOLERANCE};

/// best[k][i][j]: the highest product over chains i -> j of at most k transitions.
fn max_product_closure(n: usize, p: &[f64], horizon: usize) -> Vec<f64> {
    let mut best: Vec<f64> = (0..n * n)
        .map(|k| if k / n == k % n { 1.0 } else { 0.0 })
        .collect();
    for _ in 0..horizon {
        let mut next = best.clone();
        for i in 0..n {
            for m in 0..n {
                let head = best[i * n + m];
                if head == 0.0 {
                    continue;
                }
                for j in 0..n {
                    let v = head * p[m * n + j];
                    if v > next[i * n + j] {
                        next[i * n + j] = v;
                    }
                }
            }
        }
        best = next;
    }
    best
}

#[test]
fn every_shipped_plan_is_a_valid_optimal_chain() {
    let planner = Planner::shipped();
    let n = planner.taxonomy().len();
    let mut scratch = planner.scratch();
    let (mut reachable, mut unreachable) = (0, 0);
    for m in 0..planner.objects().object_count() {
        let object = ObjectId(m as u32);
        let p = planner.model().matrix(object).unwrap();
        let closure = max_product_closure(n, p, planner.horizon());
        for from in 1..=n as u8 {
            for to in 1..=n as u8 {
                let plan = planner
                    .plan(
                        &PlanRequest::new(object, GraspId::new(from).unwrap(), GraspId::new(to).unwrap()),
                        &mut scratch,
                    )
                    .unwrap();
                let optimum = closure[usize::from(from - 1) * n + usize::from(to - 1)];
                // The prior links every pair of grasps the class can take, except
                // the one grasp the rules leave isolated in its class (PRIOR.md): 25
                // Lateral Tripod for the mug handle.
                let class = planner.objects().class_of(object).unwrap();
                let isolated = |g: u8| class.slug == "mug-handle" && g == 25;
                let both_compatible = class.is_compatible(GraspId::new(from).unwrap())
                    && class.is_compatible(GraspId::new(to).unwrap())
                    && !isolated(from)
                    && !isolated(to);
                assert_eq!(
                    !plan.is_unreachable(),
                    from == to || both_compatible,
                    "object {m}: {from} -> {to}"
                );
                if plan.is_unreachable() {
                    assert_eq!(optimum, 0.0, "object {m}: {from} -> {to} reported unreachable");
                    assert_eq!(plan.probability(), 0.0);
                    unreachable += 1;
                    continue;
                }
                reachable += 1;
                let grasps = plan.grasps().collect::<Vec<_>>();
                assert_eq!(grasps.first(), Some(&GraspId::new(from).unwrap()));
                assert_eq!(grasps.last(), Some(&GraspId::new(to).unwrap()));
                assert!(plan.transitions() <= planner.horizon());
                let mut product = 1.0;
                for (w, step) in grasps.windows(2).zip(plan.step_probabilities()) {
                    let p_step = planner.model().probability(object, w[0], w[1]);
                    assert!(p_step > 0.0, "object {m}: step {} -> {} has p 0", w[0], w[1]);
                    assert_eq!(*step, p_step);
                    product *= p_step;
                }
                assert!((product - plan.probability()).abs() <= TIE_TOLERANCE * product);
                assert!(
                    (optimum - plan.probability()).abs() <= TIE_TOLERANCE * optimum,
                    "object {m}: {from} -> {to}: plan {} but a chain reaches {optimum}",
                    plan.probability()
                );
                if from == to {
                    assert_eq!((plan.probability(), plan.transitions()), (1.0, 0));
                }
            }
        }
    }
    assert_eq!(reachable + unreachable, 19 * 33 * 33);
    assert!(
        reachable > 3000 && unreachable > 6000,
        "{reachable} reachable, {unreachable} not"
    );
}
