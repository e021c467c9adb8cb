//! Replanning under constraints: excluded transitions and avoided grasps, solved on the
//! fly by one backward induction over reserved scratch space.

use super::{Query, Scratch, SolveError, ValueTable, mark_sources};
use crate::plan::Plan;

/// The best plan under constraints, solved on the fly.
///
/// # Arguments
/// * `query` - model, start, task, horizon and constraints.
/// * `scratch` - working memory from [`Scratch::new`] for this model size.
///
/// # Real-time
/// No allocation or locking: one backward induction over `scratch`.
///
/// ```
/// use inhand_policies::{ProbMatrix, Query, Scratch, plan_constrained};
/// // 0 -> 1 -> 2 (0.9 * 0.9) beats 0 -> 2 (0.5) until 1 -> 2 is excluded.
/// let p = [1.0, 0.9, 0.5,  0.0, 1.0, 0.9,  0.0, 0.0, 1.0];
/// let matrix = ProbMatrix::new(3, &p).unwrap();
/// let mut scratch = Scratch::new(3, 9);
/// let query = Query { matrix, from: 0, to: 2, horizon: 9, excluded: &[], avoided: &[], solved: None };
/// assert_eq!(plan_constrained(&query, &mut scratch).unwrap().states(), &[0, 1, 2]);
/// let query = Query { excluded: &[(1, 2)], ..query };
/// assert_eq!(plan_constrained(&query, &mut scratch).unwrap().states(), &[0, 2]);
/// ```
pub fn plan_constrained(query: &Query<'_>, scratch: &mut Scratch) -> Result<Plan, SolveError> {
    Ok(solve_constrained(query, scratch)?.walk(query.matrix, query.from))
}

/// Solves the query's task under its constraints into `scratch` and returns the
/// table (its `from` is not used): the values a constrained policy acts on.
///
/// # Real-time
/// No allocation or locking: one backward induction over `scratch`.
///
/// ```
/// use inhand_policies::{ProbMatrix, Query, Scratch, solve_constrained};
/// let p = [1.0, 0.9, 0.5,  0.0, 1.0, 0.9,  0.0, 0.0, 1.0];
/// let matrix = ProbMatrix::new(3, &p).unwrap();
/// let mut scratch = Scratch::new(3, 9);
/// let query = Query { matrix, from: 0, to: 2, horizon: 9, excluded: &[], avoided: &[1], solved: None };
/// let table = solve_constrained(&query, &mut scratch).unwrap();
/// assert_eq!(table.value(0, 9), 0.5); // only 0 -> 2 is left
/// ```
pub fn solve_constrained<'s>(
    query: &Query<'_>,
    scratch: &'s mut Scratch,
) -> Result<&'s ValueTable, SolveError> {
    let &Query {
        matrix,
        from,
        to,
        horizon,
        excluded,
        avoided,
        ..
    } = query;
    scratch.check(matrix, from, to, horizon)?;
    if avoided.iter().any(|&a| usize::from(a) == to) && from != to {
        return Err(SolveError::TaskAvoided);
    }
    scratch.load_constraints(excluded, avoided);
    if let Some(solved) = scratch.usable(query) {
        let Scratch {
            table,
            base,
            bits,
            words,
            ..
        } = scratch;
        let (sources, rest) = bits.split_at_mut(*words);
        let work = &mut rest[*words..];
        mark_sources(sources, solved.succ, excluded, avoided);
        table.solve_from(solved.table, solved.succ, base, sources, horizon, work);
        return Ok(table);
    }
    let Scratch {
        table, base, succ, ..
    } = scratch;
    // The constraints are left out of the lists once, not checked at every level.
    succ.build(matrix, Some(base));
    table.solve_sparse(succ, to, horizon, None);
    Ok(table)
}
