//! Backward induction and k-best against brute-force enumeration on random small models.
#![allow(clippy::too_many_arguments)]

use inhand_policies::{Plan, ProbMatrix, Query, Scratch, TIE_TOLERANCE, k_best, plan_constrained};
use proptest::prelude::*;

/// Every chain (revisits allowed) from `from` to `to` with at most `horizon`
/// transitions that respects the constraints, with its probability.
fn enumerate(
    n: usize,
    p: &[f64],
    from: usize,
    to: usize,
    horizon: usize,
    excluded: &[(u16, u16)],
    avoided: &[u16],
    simple_only: bool,
) -> Vec<Plan> {
    let allowed = |i: usize, j: usize| {
        p[i * n + j] > 0.0 && !excluded.contains(&(i as u16, j as u16)) && !avoided.contains(&(j as u16))
    };
    let mut out = Vec::new();
    let mut stack = vec![from as u16];
    fn go(
        n: usize,
        p: &[f64],
        to: usize,
        horizon: usize,
        simple_only: bool,
        allowed: &dyn Fn(usize, usize) -> bool,
        stack: &mut Vec<u16>,
        out: &mut Vec<Plan>,
    ) {
        let s = usize::from(*stack.last().unwrap());
        if s == to {
            out.push(Plan::from_states(stack, |i, j| p[i * n + j]).unwrap());
            return; // going on from the task and back can only lose probability
        }
        if stack.len() > horizon {
            return;
        }
        for j in 0..n {
            if j != s && allowed(s, j) && !(simple_only && stack.contains(&(j as u16))) {
                stack.push(j as u16);
                go(n, p, to, horizon, simple_only, allowed, stack, out);
                stack.pop();
            }
        }
    }
    go(n, p, to, horizon, simple_only, &allowed, &mut stack, &mut out);
    out
}

fn model(values: &[f64]) -> impl Strategy<Value = (usize, Vec<f64>)> + '_ {
    (3usize..=6).prop_flat_map(move |n| {
        (
            Just(n),
            prop::collection::vec(prop::sample::select(values.to_vec()), n * n),
        )
            .prop_map(|(n, mut p)| {
                for i in 0..n {
                    p[i * n + i] = 1.0;
                }
                (n, p)
            })
    })
}

fn constraints(n: usize) -> impl Strategy<Value = (Vec<(u16, u16)>, Vec<u16>)> {
    (
        prop::collection::vec((0..n as u16, 0..n as u16), 0..4),
        prop::collection::vec(0..n as u16, 0..2),
    )
}

/// Start and task from a seed, constraints restricted to the model's states; the task
/// is never avoided (that is an error, tested elsewhere).
fn endpoints(
    n: usize,
    seed: u64,
    excluded: Vec<(u16, u16)>,
    avoided: Vec<u16>,
) -> (usize, usize, Vec<(u16, u16)>, Vec<u16>) {
    let from = (seed % n as u64) as usize;
    let to = ((seed >> 8) % n as u64) as usize;
    let excluded = excluded
        .into_iter()
        .filter(|(a, b)| usize::from(*a) < n && usize::from(*b) < n)
        .collect();
    let avoided = avoided
        .into_iter()
        .filter(|a| usize::from(*a) < n && usize::from(*a) != to)
        .collect();
    (from, to, excluded, avoided)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, ..ProptestConfig::default() })]

    /// The DP's plan is the best chain by (probability, fewer transitions,
    /// lexicographically smaller), over all chains including ones that revisit grasps,
    /// and its probability is the product along it. The values include 1 and powers of
    /// one half so that exact ties across lengths are common.
    #[test]
    fn plan_equals_brute_force(
        (n, p) in model(&[0.0, 0.0, 0.25, 0.5, 0.5, 1.0, 0.8, 0.9]),
        horizon in 1usize..=5,
        seed in any::<u64>(),
        (excluded, avoided) in constraints(6),
    ) {
        let (from, to, excluded, avoided) = endpoints(n, seed, excluded, avoided);
        let query = Query { matrix: ProbMatrix::new(n, &p).unwrap(), from, to, horizon, excluded: &excluded, avoided: &avoided };
        let mut scratch = Scratch::new(n, 9);
        let plan = plan_constrained(&query, &mut scratch).unwrap();
        let all = enumerate(n, &p, from, to, horizon, &excluded, &avoided, false);
        let best = all.iter().min_by(|a, b| a.rank_cmp(b));
        match best {
            None => prop_assert!(plan.is_unreachable()),
            Some(best) => {
                prop_assert_eq!(plan.states(), best.states());
                let product: f64 = plan.step_probabilities().iter().product();
                prop_assert!((product - plan.probability()).abs() <= TIE_TOLERANCE * product);
                for chain in &all {
                    prop_assert!(chain.probability() <= plan.probability() * (1.0 + TIE_TOLERANCE));
                }
            }
        }
    }

    /// k-best equals all loopless chains sorted by the same order.
    #[test]
    fn k_best_equals_sorted_enumeration(
        (n, p) in model(&[0.0, 0.0, 0.13, 0.31, 0.47, 0.58, 0.66, 0.71, 0.83, 0.97]),
        horizon in 1usize..=5,
        k in 1usize..=8,
        seed in any::<u64>(),
        (excluded, avoided) in constraints(6),
    ) {
        let (from, to, excluded, avoided) = endpoints(n, seed, excluded, avoided);
        let query = Query { matrix: ProbMatrix::new(n, &p).unwrap(), from, to, horizon, excluded: &excluded, avoided: &avoided };
        let mut scratch = Scratch::new(n, 9);
        let mut out = [Plan::UNREACHABLE; 8];
        let found = k_best(&query, k, &mut scratch, &mut out).unwrap();
        let mut all = enumerate(n, &p, from, to, horizon, &excluded, &avoided, true);
        all.sort_by(|a, b| a.rank_cmp(b));
        prop_assert_eq!(found, all.len().min(k));
        for (got, want) in out[..found].iter().zip(&all) {
            // Products of equal factors tie; then the order within the tie is fixed
            // by length and sequence, the same for both.
            prop_assert!((got.probability() - want.probability()).abs() <= 1e-12);
            prop_assert_eq!(got.states(), want.states());
        }
    }
}
