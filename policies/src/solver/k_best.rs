//! The k best distinct loopless sequences: Yen's algorithm over the backward induction.

use super::{MAX_ALTERNATIVES, MAX_PLAN_LEN, Mask, Query, Scratch, SolveError, Solved, plan_constrained};
use crate::plan::Plan;

/// The `k` best distinct loopless sequences from `from` to `to` with at most
/// `horizon` transitions, best first (Yen's algorithm; each spur path is one
/// backward induction with the root's states and the used deviations masked, when
/// the query carries the task's solved table only the cells the spur's walk needs
/// (`ValueTable::solve_spur`), or a repair of that table where they are more than a
/// third of it; with Lawler's refinement, a path's spurs start where it left its
/// parent, since the spurs before that share the parent's roots and were searched
/// from it; and a spur whose bound, from the solved table, is below enough
/// candidates already found is not searched, since its path could not be among the
/// `k`).
/// Writes them to `out[..returned]`; fewer than `k` when fewer sequences exist.
///
/// # Arguments
/// * `query` - as for [`plan_constrained`].
/// * `k` - how many (1..=[`MAX_ALTERNATIVES`], at most `out.len()`).
/// * `scratch` - working memory from [`Scratch::new`].
/// * `out` - receives the sequences.
///
/// # Real-time
/// No allocation or locking: candidates live in `scratch`, reserved at creation;
/// O(k * horizon) backward inductions.
///
/// ```
/// use inhand_policies::{ProbMatrix, Query, Scratch, Plan, k_best};
/// let p = [1.0, 0.9, 0.5,  0.0, 1.0, 0.9,  0.0, 0.0, 1.0];
/// let matrix = ProbMatrix::new(3, &p).unwrap();
/// let mut scratch = Scratch::new(3, 9);
/// let mut out = [Plan::UNREACHABLE; 3];
/// let query = Query { matrix, from: 0, to: 2, horizon: 9, excluded: &[], avoided: &[], solved: None };
/// let found = k_best(&query, 3, &mut scratch, &mut out).unwrap();
/// assert_eq!(found, 2);
/// assert_eq!(out[1].states(), &[0, 2]);
/// ```
pub fn k_best(
    query: &Query<'_>,
    k: usize,
    scratch: &mut Scratch,
    out: &mut [Plan],
) -> Result<usize, SolveError> {
    if k == 0 || k > MAX_ALTERNATIVES || k > out.len() {
        return Err(SolveError::Alternatives(k));
    }
    let &Query {
        matrix,
        from,
        to,
        horizon,
        ..
    } = query;
    let first = plan_constrained(query, scratch)?;
    let solved = scratch.usable(query);
    if first.is_unreachable() {
        return Ok(0);
    }
    out[0] = first;
    let mut found = 1;
    if from == to {
        return Ok(found);
    }
    scratch.candidates.clear();
    let mut deviation = [0u8; MAX_ALTERNATIVES];
    while found < k {
        let last = out[found - 1];
        let last_states = last.states();
        // Each spur's bound first (see [`spur_bound`]), then the spurs searched
        // best bound first: the pool fills with good paths early, and a spur whose
        // bound is below enough of them is not searched.
        let mut order = [(0.0f64, 0u8); MAX_PLAN_LEN];
        let mut spurs = 0;
        for r in usize::from(deviation[found - 1])..last_states.len() - 1 {
            spur_mask(&mut scratch.spur, &scratch.base, &out[..found], last_states, r);
            let bound = match solved {
                Some(solved) => spur_bound(&scratch.spur, solved, &last, r, horizon - r),
                None => f64::INFINITY,
            };
            order[spurs] = (bound, r as u8);
            spurs += 1;
        }
        order[..spurs].sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        for &(bound, r) in &order[..spurs] {
            let r = usize::from(r);
            let spur_node = usize::from(last_states[r]);
            let root = &last_states[..=r];
            let budget = horizon - r;
            let Scratch {
                table,
                base,
                spur,
                candidates,
                succ,
                memo,
                bits,
                words,
                ..
            } = &mut *scratch;
            // When the pool already holds enough paths clearly better than the bound
            // to fill the answer, this spur's path could never be picked.
            let better = candidates
                .iter()
                .filter(|c| c.0.probability() > bound * (1.0 + 1e-9))
                .count();
            if better >= k - found {
                continue;
            }
            spur_mask(spur, base, &out[..found], last_states, r);
            match solved {
                // Only the cells the spur's walk reads, each the plain solve's; when
                // that is much of the table, a repair of the task's solved table: the
                // query's sources (from the first plan) plus the root's predecessors
                // and the spur node.
                Some(solved) => {
                    if !table.solve_spur(solved, spur, spur_node, budget, memo) {
                        let (sources, rest) = bits.split_at_mut(*words);
                        let (spur_sources, work) = rest.split_at_mut(*words);
                        spur_sources.copy_from_slice(sources);
                        for &s in &root[..r] {
                            for (x, p) in spur_sources
                                .iter_mut()
                                .zip(solved.succ.predecessors(usize::from(s)))
                            {
                                *x |= p;
                            }
                        }
                        spur_sources[spur_node / 64] |= 1 << (spur_node % 64);
                        table.solve_from(solved.table, solved.succ, spur, spur_sources, budget, work);
                    }
                }
                // The lists already leave out the query's own constraints (the first
                // plan built them); the spur's extra ones are checked on the way.
                None => {
                    table.solve_sparse(succ, to, budget, Some(spur));
                }
            }
            let spur_plan = table.walk(matrix, spur_node);
            if spur_plan.is_unreachable() || spur_plan.transitions() == 0 {
                continue;
            }
            let mut states = [0u16; MAX_PLAN_LEN];
            states[..root.len()].copy_from_slice(root);
            let total_len = r + spur_plan.states().len();
            states[root.len()..total_len].copy_from_slice(&spur_plan.states()[1..]);
            let Some(candidate) = Plan::from_states(&states[..total_len], |i, j| matrix.get(i, j)) else {
                continue;
            };
            let known = candidates.iter().any(|c| c.0.states() == candidate.states())
                || out[..found].iter().any(|c| c.states() == candidate.states());
            if !known && candidates.len() < candidates.capacity() {
                candidates.push((candidate, r as u8));
            }
        }
        let candidates = &mut scratch.candidates;
        let Some(best) = (0..candidates.len()).min_by(|&a, &b| candidates[a].0.rank_cmp(&candidates[b].0))
        else {
            break;
        };
        (out[found], deviation[found]) = candidates.swap_remove(best);
        found += 1;
    }
    Ok(found)
}

/// The mask of the spur at position `r` of `path`: the query's constraints, the
/// root's grasps before the spur node, and every found path's next step from the
/// same root.
fn spur_mask(spur: &mut Mask, base: &Mask, found: &[Plan], path: &[u16], r: usize) {
    spur.copy_from(base);
    let (root, spur_node) = (&path[..=r], usize::from(path[r]));
    for &s in &root[..r] {
        spur.block_node(usize::from(s));
    }
    for plan in found {
        let states = plan.states();
        if states.len() > r + 1 && &states[..=r] == root {
            spur.block_edge(spur_node, usize::from(states[r + 1]));
        }
    }
}

/// An upper bound on the probability of any path the spur at position `r` of
/// `path` can add: the root's probability times the best first move `spur` allows
/// out of the spur node, valued by the unconstrained table with `budget - 1` steps
/// left (constraints only lower values, and fewer steps never raise them).
fn spur_bound(spur: &Mask, solved: Solved<'_>, path: &Plan, r: usize, budget: usize) -> f64 {
    let spur_node = usize::from(path.states()[r]);
    let mut best_move = 0.0f64;
    for (j, p) in solved.succ.of_state(spur_node) {
        if spur.allows(spur_node, j) {
            best_move = best_move.max(p * solved.table.value(j, budget - 1));
        }
    }
    path.step_probabilities()[..r].iter().product::<f64>() * best_move
}
