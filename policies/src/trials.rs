//! What to try next on the robot (active learning of P from its own trials): every
//! feasible transition scored by how many optimal plans use it times how uncertain its
//! success probability still is.

use crate::model::TransitionModel;
use crate::objects::ObjectId;
use crate::policy::PolicySet;

/// The transitions worth trying next, best first: (from, to, score) with score =
/// (optimal plans using it) x (Beta posterior variance of its p); 0-based states.
///
/// ```
/// use inhand_policies::*;
/// let planner = Planner::shipped();
/// let can = planner.objects().resolve("can").unwrap();
/// let ranked = rank_trials(planner.model(), can, planner.horizon());
/// assert!(ranked.windows(2).all(|w| w[0].2 >= w[1].2));
/// ```
pub fn rank_trials(model: &TransitionModel, object: ObjectId, horizon: usize) -> Vec<(usize, usize, f64)> {
    match model.matrix(object) {
        Some(p) => trial_scores(model, object, horizon, p),
        None => Vec::new(),
    }
}

/// Scores every feasible transition by (optimal plans using it under `plans_on`) x
/// (Beta posterior variance of its p under `model`).
pub(crate) fn trial_scores(
    model: &TransitionModel,
    object: ObjectId,
    horizon: usize,
    plans_on: &[f64],
) -> Vec<(usize, usize, f64)> {
    let n = model.states();
    let single = TransitionModel::from_initial(n, 1.0, vec![plans_on.to_vec()]);
    let policies = PolicySet::solve(&single, horizon);
    let mut usage = vec![0u64; n * n];
    for task in 0..n {
        for start in 0..n {
            let plan = policies.plan(&single, ObjectId(0), start, task);
            for w in plan.states().windows(2) {
                usage[usize::from(w[0]) * n + usize::from(w[1])] += 1;
            }
        }
    }
    let mut out: Vec<(usize, usize, f64)> = (0..n * n)
        .filter(|&k| k / n != k % n && model.initial_at(object, k / n, k % n) > 0.0)
        .map(|k| {
            let (alpha, beta) = beta_posterior(model, object, k / n, k % n);
            let variance = alpha * beta / ((alpha + beta).powi(2) * (alpha + beta + 1.0));
            (k / n, k % n, (usage[k] as f64 + 1e-3) * variance)
        })
        .collect();
    out.sort_by(|a, b| b.2.total_cmp(&a.2).then((a.0, a.1).cmp(&(b.0, b.1))));
    out
}

/// The Beta posterior of p(i -> j): alpha = ha p0 + Ns, beta = ha (1 - p0) + Na - Ns.
pub(crate) fn beta_posterior(model: &TransitionModel, object: ObjectId, i: usize, j: usize) -> (f64, f64) {
    let ha = model.prior_weight();
    let (na, ns) = model.observed_at(object, i, j);
    let p0 = model.initial_at(object, i, j);
    (ha * p0 + ns as f64, ha * (1.0 - p0) + (na - ns) as f64)
}
