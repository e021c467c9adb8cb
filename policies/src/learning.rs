//! Learning a policy from demonstrations (sections 4.5-4.6): a Dirichlet over next
//! grasps per parent set (state, task) of one object, initialised from Algorithm 1,
//! updated by counts (eq. 4.23); its normalised entropy (eq. 4.24-4.25) picks what to
//! ask a human next. [`greedy_walk`] is the one greedy walk of such a policy, used by
//! [`DemonstratedPolicy`], by [`crate::Planner::plan_demonstrated`] and by the
//! simulations in [`crate::sim`].

use crate::demonstrations::DemonstrationCounts;
use crate::model::TransitionModel;
use crate::objects::ObjectId;
use crate::policy::PolicySet;
use crate::solver::{MAX_HORIZON, MAX_PLAN_LEN};

/// The seed's prior weight h_i for demonstrated policies.
pub const DEFAULT_POLICY_PRIOR_WEIGHT: f64 = 30.0;

/// A policy of eq. 4.23 as a greedy walk sees it: at a state on the way to a task, the
/// prior's weight of each action (q0, up to a normalising sum), the demonstrated choices,
/// and which actions are allowed.
pub(crate) trait DemonstratedChoices {
    /// Number of states.
    fn states(&self) -> usize;
    /// h of eq. 4.23.
    fn weight(&self) -> f64;
    /// The prior's unnormalised weight of `action`; q0 = this / [`Self::prior_sum`].
    fn prior(&self, state: usize, task: usize, action: usize) -> f64;
    /// The sum the prior's weights are divided by (1 when they are q0 already).
    fn prior_sum(&self, state: usize, task: usize) -> f64;
    /// N_a: demonstrated choices of `action`.
    fn count(&self, state: usize, task: usize, action: usize) -> u64;
    /// N: all demonstrated choices at (state, task).
    fn total(&self, state: usize, task: usize) -> u64;
    /// Whether `action` may be taken from `state` (not staying, not excluded).
    fn allowed(&self, state: usize, action: usize) -> bool;
}

/// The greedy walk of a demonstrated policy (eq. 4.23) from `from` to `to`: at each
/// state, the allowed action of highest q = (h q0 + N_a) / (h + N) among those with
/// q0 > 0 or N_a > 0 (ties: the lowest index), never a state the walk has been in (a
/// deterministic walk that comes back loops for ever, which exact ties, from noise
/// clamped to 1, would otherwise cause), at most `max_steps` transitions (at most
/// [`MAX_HORIZON`]). Writes the states into `out` and returns how many, or `None` when
/// no action is left or the walk is too long.
///
/// # Real-time
/// No allocation: O(steps x states) calls into `choices`.
pub(crate) fn greedy_walk(
    choices: &impl DemonstratedChoices,
    from: usize,
    to: usize,
    max_steps: usize,
    out: &mut [u16; MAX_PLAN_LEN],
) -> Option<usize> {
    let (n, weight) = (choices.states(), choices.weight());
    let max_steps = max_steps.min(MAX_HORIZON);
    if from >= n || to >= n || n > usize::from(u16::MAX) {
        return None;
    }
    out[0] = from as u16;
    let (mut len, mut s) = (1, from);
    while s != to {
        if len > max_steps {
            return None;
        }
        let sum = choices.prior_sum(s, to);
        let total = choices.total(s, to) as f64;
        let mut best: Option<(usize, f64)> = None;
        let visited = &out[..len];
        for a in (0..n).filter(|&a| choices.allowed(s, a) && !visited.contains(&(a as u16))) {
            let q0 = if sum > 0.0 {
                choices.prior(s, to, a) / sum
            } else {
                0.0
            };
            let count = choices.count(s, to, a);
            if q0 <= 0.0 && count == 0 {
                continue;
            }
            let q = (weight * q0 + count as f64) / (weight + total);
            if best.is_none_or(|(_, b)| q > b) {
                best = Some((a, q));
            }
        }
        let (next, _) = best?;
        out[len] = next as u16;
        len += 1;
        s = next;
    }
    Some(len)
}

/// A stochastic policy for one object: for every (state, task), a distribution over the
/// next grasp, as prior pseudo-counts h * q0 plus observed demonstrations.
#[derive(Clone, Debug, PartialEq)]
pub struct DemonstratedPolicy {
    n: usize,
    weight: f64,
    /// q0 per (task, state, action), from Algorithm 1.
    prior: Vec<f64>,
    /// Observed choices.
    demonstrations: DemonstrationCounts,
}

impl DemonstratedPolicy {
    /// Algorithm 1 on a transition matrix: q0 proportional to Q* = p(s -> j) V*_{D-1}(j)
    /// over moves j != s; `weight` is h_i of eq. 4.23.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let orange = planner.objects().resolve("orange").unwrap();
    /// let policy = DemonstratedPolicy::from_matrix(planner.model().matrix(orange).unwrap(), 33, 9, 30.0);
    /// assert!(policy.parent_sets().len() > 100);
    /// ```
    pub fn from_matrix(p: &[f64], n: usize, horizon: usize, weight: f64) -> DemonstratedPolicy {
        let model = TransitionModel::from_initial(n, 1.0, vec![p.to_vec()]);
        let policies = PolicySet::solve(&model, horizon);
        DemonstratedPolicy::from_policies(&model, &policies, ObjectId(0), weight)
    }

    /// Algorithm 1 on an already solved model (no new solve), for one object.
    pub fn from_policies(
        model: &TransitionModel,
        policies: &PolicySet,
        object: ObjectId,
        weight: f64,
    ) -> DemonstratedPolicy {
        let n = model.states();
        let mut prior = vec![0.0; n * n * n];
        let mut q = vec![0.0; n];
        for task in 0..n {
            for state in 0..n {
                policies.action_distribution(model, object, state, task, &mut q);
                prior[(task * n + state) * n..(task * n + state + 1) * n].copy_from_slice(&q);
            }
        }
        DemonstratedPolicy {
            n,
            weight,
            prior,
            demonstrations: DemonstrationCounts::new(n),
        }
    }

    /// The policy of an object of a model.
    pub fn from_model(
        model: &TransitionModel,
        object: ObjectId,
        horizon: usize,
        weight: f64,
    ) -> Option<DemonstratedPolicy> {
        Some(DemonstratedPolicy::from_matrix(
            model.matrix(object)?,
            model.states(),
            horizon,
            weight,
        ))
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.n
    }

    /// q(action | state, task) = (h q0 + N_a) / (h + N), eq. 4.23.
    pub fn q(&self, state: usize, task: usize, action: usize) -> f64 {
        let total = self.demonstrations.total(state, task) as f64;
        let count = self.demonstrations.count(state, task, action) as f64;
        (self.weight * self.prior_q(state, task, action) + count) / (self.weight + total)
    }

    /// Writes the distribution at (state, task) into `out[..n]`.
    pub fn distribution(&self, state: usize, task: usize, out: &mut [f64]) {
        for (a, slot) in out.iter_mut().enumerate().take(self.n) {
            *slot = self.q(state, task, a);
        }
    }

    /// Counts one demonstrated choice.
    pub fn observe(&mut self, state: usize, task: usize, action: usize) {
        self.demonstrations.add(state, task, action, 1);
    }

    /// Replaces the observed choices (a daemon's, say); their size must match.
    pub fn with_demonstrations(mut self, demonstrations: DemonstrationCounts) -> DemonstratedPolicy {
        if demonstrations.states() == self.n {
            self.demonstrations = demonstrations;
        }
        self
    }

    /// The observed choices.
    pub fn demonstrations(&self) -> &DemonstrationCounts {
        &self.demonstrations
    }

    /// The feasible actions of (state, task): those with q0 > 0 or demonstrated.
    pub fn feasible(&self, state: usize, task: usize) -> impl Iterator<Item = usize> + '_ {
        let n = self.n;
        (0..n).filter(move |&a| {
            self.prior_q(state, task, a) > 0.0 || self.demonstrations.count(state, task, a) > 0
        })
    }

    /// Every (state, task) with at least one feasible action, in order.
    pub fn parent_sets(&self) -> Vec<(usize, usize)> {
        (0..self.n)
            .flat_map(|task| (0..self.n).map(move |state| (state, task)))
            .filter(|&(s, t)| self.feasible(s, t).next().is_some())
            .collect()
    }

    /// Entropy over the feasible actions, eq. 4.24.
    pub fn entropy(&self, state: usize, task: usize) -> f64 {
        self.feasible(state, task)
            .map(|a| self.q(state, task, a))
            .filter(|&q| q > 0.0)
            .map(|q| -q * q.ln())
            .sum()
    }

    /// Entropy normalised by that of the uniform distribution over the same feasible
    /// actions, eq. 4.25: in [0, 1], 0 for a single feasible action.
    pub fn normalised_entropy(&self, state: usize, task: usize) -> f64 {
        let fa = self.feasible(state, task).count();
        if fa < 2 {
            0.0
        } else {
            self.entropy(state, task) / (fa as f64).ln()
        }
    }

    /// The `count` parent sets of highest normalised entropy (ties by order): what to
    /// ask a human to demonstrate next.
    pub fn most_uncertain(&self, count: usize) -> Vec<(usize, usize)> {
        let mut sets: Vec<((usize, usize), f64)> = self
            .parent_sets()
            .into_iter()
            .map(|ps| (ps, self.normalised_entropy(ps.0, ps.1)))
            .collect();
        sets.sort_by(|a, b| b.1.total_cmp(&a.1));
        sets.into_iter().take(count).map(|(ps, _)| ps).collect()
    }

    /// Total entropy over all parent sets.
    pub fn total_entropy(&self) -> f64 {
        self.parent_sets().iter().map(|&(s, t)| self.entropy(s, t)).sum()
    }

    /// The greedy walk from `from` to `to` (the most probable action at each step), at
    /// most `max_steps` transitions (at most [`MAX_HORIZON`]); `None` if it does not
    /// reach `to`.
    ///
    /// ```
    /// use inhand_policies::*;
    /// let planner = Planner::shipped();
    /// let pen = planner.objects().resolve("pen").unwrap();
    /// let policy = planner.demonstrated_policy(pen).unwrap();
    /// let walk = policy.greedy_sequence(grasp_id!(8).index(), grasp_id!(15).index(), 9).unwrap();
    /// assert_eq!((walk[0], *walk.last().unwrap()), (7, 14));
    /// ```
    pub fn greedy_sequence(&self, from: usize, to: usize, max_steps: usize) -> Option<Vec<usize>> {
        let mut states = [0u16; MAX_PLAN_LEN];
        let len = greedy_walk(self, from, to, max_steps, &mut states)?;
        Some(states[..len].iter().map(|&s| usize::from(s)).collect())
    }

    /// h of eq. 4.23.
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// q0(action | state, task): the Algorithm 1 prior (0 outside the model).
    pub fn prior_q(&self, state: usize, task: usize, action: usize) -> f64 {
        let n = self.n;
        if state >= n || task >= n || action >= n {
            return 0.0;
        }
        self.prior[(task * n + state) * n + action]
    }
}

impl DemonstratedChoices for DemonstratedPolicy {
    fn states(&self) -> usize {
        self.n
    }
    fn weight(&self) -> f64 {
        self.weight
    }
    fn prior(&self, state: usize, task: usize, action: usize) -> f64 {
        self.prior_q(state, task, action)
    }
    fn prior_sum(&self, _: usize, _: usize) -> f64 {
        1.0
    }
    fn count(&self, state: usize, task: usize, action: usize) -> u64 {
        self.demonstrations.count(state, task, action)
    }
    fn total(&self, state: usize, task: usize) -> u64 {
        self.demonstrations.total(state, task)
    }
    fn allowed(&self, state: usize, action: usize) -> bool {
        state != action
    }
}

/// Euclidean distance between two policies over the parent sets of `a`.
pub fn euclidean_distance(a: &DemonstratedPolicy, b: &DemonstratedPolicy) -> f64 {
    let n = a.n;
    a.parent_sets()
        .iter()
        .map(|&(s, t)| (0..n).map(|j| (a.q(s, t, j) - b.q(s, t, j)).powi(2)).sum::<f64>())
        .sum::<f64>()
        .sqrt()
}

/// Bhattacharyya distance summed over the parent sets of `a`: -ln of the overlap
/// sum_j sqrt(q_a q_b) per set.
pub fn bhattacharyya_distance(a: &DemonstratedPolicy, b: &DemonstratedPolicy) -> f64 {
    let n = a.n;
    a.parent_sets()
        .iter()
        .map(|&(s, t)| {
            let overlap: f64 = (0..n).map(|j| (a.q(s, t, j) * b.q(s, t, j)).sqrt()).sum();
            -overlap.max(1e-300).ln()
        })
        .sum()
}
