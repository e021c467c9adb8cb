//! Backward induction and k-best against brute-force enumeration on random small models.
#![allow(clippy::too_many_arguments)]

use inhand_policies::{
    GraspId, Mask, ObjectId, Outcome, Plan, PolicySet, ProbMatrix, Query, Scratch, Solved, Successors,
    TIE_TOLERANCE, TransitionModel, ValueTable, k_best, plan_constrained, solve_constrained,
};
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

/// The successor lists of `p` and task `to` solved over them without constraints.
fn solved_task(n: usize, p: &[f64], to: usize, horizon: usize) -> (Successors, ValueTable) {
    let succ = Successors::of(ProbMatrix::new(n, p).unwrap());
    let mut table = ValueTable::with_capacity(n, horizon);
    assert!(table.solve_sparse(&succ, to, horizon, None));
    (succ, table)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, failure_persistence: None, ..ProptestConfig::default() })]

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
        let (succ, base) = solved_task(n, &p, to, horizon + (seed % 3) as usize);
        let query = Query { matrix: ProbMatrix::new(n, &p).unwrap(), from, to, horizon, excluded: &excluded, avoided: &avoided, solved: None };
        let mut scratch = Scratch::new(n, 9);
        let plan = plan_constrained(&query, &mut scratch).unwrap();
        let repaired = Query { solved: Some(Solved { table: &base, succ: &succ }), ..query };
        prop_assert_eq!(plan_constrained(&repaired, &mut scratch).unwrap(), plan);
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

    /// The sparse induction (successor lists, constraints left out of them or checked
    /// on the way) equals the plain dense one exactly: every value, length and choice
    /// at every level, so every walk, on models up to 40 states with many exact ties.
    #[test]
    fn sparse_solve_equals_the_dense_solve(
        n in 2usize..=40,
        cells in prop::collection::vec(prop::sample::select(vec![0.0, 0.0, 0.0, 0.0, 0.2, 0.5, 0.8, 0.8, 1.0, 0.64]), 40 * 40),
        task_seed in any::<u64>(),
        horizon in 1usize..=12,
        blocked in prop::collection::vec((0..40usize, 0..40usize), 0..16),
        avoided in prop::collection::vec(0..40usize, 0..4),
        mask_in_lists in any::<bool>(),
    ) {
        let mut p = cells[..n * n].to_vec();
        for i in 0..n {
            p[i * n + i] = 1.0;
        }
        let matrix = ProbMatrix::new(n, &p).unwrap();
        let task = (task_seed % n as u64) as usize;
        let mut mask = Mask::new(n);
        for &(i, j) in &blocked {
            mask.block_edge(i % n, j % n);
        }
        for &a in &avoided {
            if a % n != task {
                mask.block_node(a % n);
            }
        }
        let mut dense = ValueTable::with_capacity(n, 12);
        prop_assert!(dense.solve(matrix, task, horizon, Some(&mask)));
        let mut succ = Successors::with_capacity(n);
        let mut sparse = ValueTable::with_capacity(n, 12);
        if mask_in_lists {
            succ.build(matrix, Some(&mask));
            prop_assert!(sparse.solve_sparse(&succ, task, horizon, None));
        } else {
            succ.build(matrix, None);
            prop_assert!(sparse.solve_sparse(&succ, task, horizon, Some(&mask)));
        }
        for steps in 0..=horizon {
            for s in 0..n {
                prop_assert_eq!(sparse.value(s, steps).to_bits(), dense.value(s, steps).to_bits());
            }
        }
        for from in 0..n {
            let (a, b) = (sparse.walk(matrix, from), dense.walk(matrix, from));
            prop_assert_eq!(a.states(), b.states());
            prop_assert_eq!(a.probability().to_bits(), b.probability().to_bits());
        }
    }

    /// Re-solving only the tasks whose tables a batch's changed rows can change gives
    /// exactly the tables of a full solve of the new model: every value, length and
    /// choice, after each of several batches of random outcomes on random models.
    #[test]
    fn resolving_only_changed_tasks_equals_a_full_solve(
        n in 3usize..=20,
        cells in prop::collection::vec(prop::sample::select(vec![0.0, 0.0, 0.0, 0.2, 0.5, 0.8, 0.8, 1.0]), 2 * 20 * 20),
        batches in prop::collection::vec(prop::collection::vec((0..2u32, 0..20usize, 0..20usize, any::<bool>()), 1..6), 1..5),
        horizon in 1usize..=9,
    ) {
        let initial: Vec<Vec<f64>> = (0..2).map(|m| cells[m * 400..m * 400 + n * n].to_vec()).collect();
        let mut model = TransitionModel::from_initial(n, 3.0, initial);
        let mut policies = PolicySet::solve(&model, horizon);
        for batch in &batches {
            let mut rows: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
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
                    rows[m as usize].push(from);
                }
            }
            for (m, rows) in rows.iter().enumerate() {
                if !rows.is_empty() {
                    policies.resolve_rows(&model, ObjectId(m as u32), rows);
                }
            }
            let full = PolicySet::solve(&model, horizon);
            for m in 0..2u32 {
                for task in 0..n {
                    let (a, b) = (policies.table(ObjectId(m), task).unwrap(), full.table(ObjectId(m), task).unwrap());
                    for steps in 0..=horizon {
                        for s in 0..n {
                            prop_assert_eq!(a.value(s, steps).to_bits(), b.value(s, steps).to_bits());
                        }
                    }
                    let matrix = ProbMatrix::new(n, model.matrix(ObjectId(m)).unwrap()).unwrap();
                    for from in 0..n {
                        let (wa, wb) = (a.walk(matrix, from), b.walk(matrix, from));
                        prop_assert_eq!(wa.states(), wb.states());
                    }
                }
            }
        }
    }

    /// Repairing the unconstrained table (only the cells the constraints can change
    /// recomputed) equals solving under the constraints from scratch: every value at
    /// every level and every walk, bit for bit, on models of 2-80 states (more than
    /// one word of bits), with many exact ties, random exclusions and avoided states
    /// (the start among them), and horizons up to the table's.
    #[test]
    fn repairing_the_solved_table_equals_a_constrained_solve(
        n in 2usize..=80,
        cells in prop::collection::vec(prop::sample::select(vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.2, 0.5, 0.8, 0.8, 1.0, 0.64]), 80 * 80),
        seed in any::<u64>(),
        horizon in 1usize..=12,
        extra in 0usize..=3,
        excluded in prop::collection::vec((0..80u16, 0..80u16), 0..16),
        avoided in prop::collection::vec(0..80u16, 0..4),
    ) {
        let mut p = cells[..n * n].to_vec();
        for i in 0..n {
            p[i * n + i] = 1.0;
        }
        let matrix = ProbMatrix::new(n, &p).unwrap();
        let (from, to) = ((seed % n as u64) as usize, ((seed >> 16) % n as u64) as usize);
        let excluded: Vec<(u16, u16)> = excluded.iter().map(|&(i, j)| (i % n as u16, j % n as u16)).collect();
        let avoided: Vec<u16> = avoided.iter().map(|&a| a % n as u16).filter(|&a| usize::from(a) != to).collect();
        let (succ, base) = solved_task(n, &p, to, (horizon + extra).min(12));
        let plain = Query { matrix, from, to, horizon, excluded: &excluded, avoided: &avoided, solved: None };
        let repaired = Query { solved: Some(Solved { table: &base, succ: &succ }), ..plain };
        let (mut a, mut b) = (Scratch::new(n, 12), Scratch::new(n, 12));
        let full = solve_constrained(&plain, &mut a).unwrap();
        let fixed = solve_constrained(&repaired, &mut b).unwrap();
        for steps in 0..=horizon {
            for s in 0..n {
                prop_assert_eq!(fixed.value(s, steps).to_bits(), full.value(s, steps).to_bits());
            }
        }
        for from in 0..n {
            let (x, y) = (fixed.walk(matrix, from), full.walk(matrix, from));
            prop_assert_eq!(x.states(), y.states());
            prop_assert_eq!(x.probability().to_bits(), y.probability().to_bits());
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
        let (succ, base) = solved_task(n, &p, to, horizon + (seed % 3) as usize);
        let query = Query { matrix: ProbMatrix::new(n, &p).unwrap(), from, to, horizon, excluded: &excluded, avoided: &avoided, solved: None };
        let mut scratch = Scratch::new(n, 9);
        let mut out = [Plan::UNREACHABLE; 8];
        let found = k_best(&query, k, &mut scratch, &mut out).unwrap();
        // The same sequences, bit for bit, when every spur repairs the solved table.
        let repaired = Query { solved: Some(Solved { table: &base, succ: &succ }), ..query };
        let mut again = [Plan::UNREACHABLE; 8];
        prop_assert_eq!(k_best(&repaired, k, &mut scratch, &mut again).unwrap(), found);
        prop_assert_eq!(&again[..found], &out[..found]);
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

proptest! {
    /// A splice of any changes is the lists built again from the edited rows, with
    /// the same predecessors, and says where each listed transition came from.
    #[test]
    fn a_splice_is_the_lists_built_again(
        n in 1usize..12,
        cells in proptest::collection::vec((0usize..12, 0usize..12, 0.0f64..1.0), 0..60),
        edits in proptest::collection::vec((0usize..12, 0usize..12, -0.5f64..1.0), 0..20),
    ) {
        let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for &(i, j, p) in &cells {
            if i < n && j < n && i != j && p > 0.0 && !rows[i].iter().any(|&(k, _)| k == j) {
                rows[i].push((j, p));
            }
        }
        rows.iter_mut().for_each(|r| r.sort_by_key(|&(j, _)| j));
        let mut succ = Successors::from_rows(n, &rows);
        let before: Vec<(usize, usize, f64)> = (0..n).flat_map(|s| succ.of_state(s).map(move |(j, p)| (s, j, p))).collect();
        let mut changes: Vec<(usize, usize, f64)> = edits;
        changes.sort_by_key(|&(i, j, _)| (i, j));
        changes.dedup_by_key(|c| (c.0, c.1));
        let moved = succ.splice(&changes);
        for &(i, j, p) in &changes {
            if i < n && j < n && i != j {
                rows[i].retain(|&(k, _)| k != j);
                if p > 0.0 {
                    rows[i].push((j, p));
                }
            }
        }
        rows.iter_mut().for_each(|r| r.sort_by_key(|&(j, _)| j));
        let expected = Successors::from_rows(n, &rows);
        let after: Vec<(usize, usize, f64)> = (0..n).flat_map(|s| succ.of_state(s).map(move |(j, p)| (s, j, p))).collect();
        for s in 0..n {
            prop_assert_eq!(succ.of_state(s).collect::<Vec<_>>(), expected.of_state(s).collect::<Vec<_>>());
            prop_assert_eq!(succ.predecessors(s), expected.predecessors(s));
        }
        prop_assert_eq!(moved.len(), after.len());
        for (m, &(s, j, p)) in moved.iter().zip(&after) {
            match *m {
                inhand_policies::Listed::Kept(k) => prop_assert_eq!((before[k].0, before[k].1), (s, j)),
                inhand_policies::Listed::Inserted(c) => prop_assert_eq!(changes[c], (s, j, p)),
            }
        }
    }
}

proptest! {
    /// Rows updated in place (or, when their transitions change, the lists built again)
    /// are the lists built from the edited matrix, with the same predecessors.
    #[test]
    fn updated_rows_are_the_lists_built_again(
        n in 1usize..12,
        cells in proptest::collection::vec(0.0f64..1.0, 144),
        edits in proptest::collection::vec((0usize..12, 0usize..12, -0.5f64..1.0), 0..20),
        keep_transitions in proptest::bool::ANY,
    ) {
        // About half the cells possible, as in the shipped objects.
        let mut p: Vec<f64> = (0..n * n).map(|k| if cells[k] > 0.5 { cells[k] } else { 0.0 }).collect();
        let mut succ = Successors::of(ProbMatrix::new(n, &p).unwrap());
        let mut rows = Vec::new();
        for &(i, j, v) in &edits {
            if i < n && j < n {
                // Keeping the transitions: only the probability of a listed one moves.
                if keep_transitions && (p[i * n + j] <= 0.0 || v <= 0.0) {
                    continue;
                }
                p[i * n + j] = v.max(0.0);
                rows.push(i);
            }
        }
        prop_assert!(succ.update_rows(ProbMatrix::new(n, &p).unwrap(), &rows));
        let expected = Successors::of(ProbMatrix::new(n, &p).unwrap());
        for s in 0..n {
            prop_assert_eq!(succ.of_state(s).collect::<Vec<_>>(), expected.of_state(s).collect::<Vec<_>>());
            prop_assert_eq!(succ.predecessors(s), expected.predecessors(s));
        }
    }
}
