//! Learning a policy from demonstrations (sections 4.5-4.6): a Dirichlet over next
//! grasps per parent set (state, task) of one object, initialised from Algorithm 1,
//! updated by counts (eq. 4.23); its normalised entropy (eq. 4.24-4.25) picks what to
//! ask a human next; a simulated teacher (5.1.1) produces demonstrations.
//!
//! Seeded randomness only (`rand` with explicit seeds): experiments replay exactly.

use crate::demonstrations::DemonstrationCounts;
use crate::model::TransitionModel;
use crate::objects::ObjectId;
use crate::policy::PolicySet;
use rand::Rng;

/// The seed's prior weight h_i for demonstrated policies.
pub const DEFAULT_POLICY_PRIOR_WEIGHT: f64 = 30.0;

/// The seed's variance of the simulated teacher's noise.
pub const TEACHER_NOISE_VARIANCE: f64 = 0.02;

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
        let n = self.n;
        let k = (task * n + state) * n + action;
        let total = self.demonstrations.total(state, task) as f64;
        let count = self.demonstrations.count(state, task, action) as f64;
        (self.weight * self.prior[k] + count) / (self.weight + total)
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
            self.prior[(task * n + state) * n + a] > 0.0 || self.demonstrations.count(state, task, a) > 0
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
    /// most `max_steps` transitions; `None` if it does not reach `to`.
    pub fn greedy_sequence(&self, from: usize, to: usize, max_steps: usize) -> Option<Vec<usize>> {
        let mut sequence = vec![from];
        let mut s = from;
        while s != to {
            if sequence.len() > max_steps {
                return None;
            }
            let next = self
                .feasible(s, to)
                .max_by(|&a, &b| self.q(s, to, a).total_cmp(&self.q(s, to, b)).then(b.cmp(&a)))?;
            sequence.push(next);
            s = next;
        }
        Some(sequence)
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

/// How the simulated teacher chooses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TeacherBehaviour {
    /// Draws each action from its policy.
    Stochastic,
    /// Always takes its best action.
    Greedy,
}

/// The simulated human of 5.1.1: the prior with Gaussian noise on every feasible
/// transition probability, truncated to [0, 1], and the policy rebuilt from it.
#[derive(Clone, Debug)]
pub struct Teacher {
    /// Its policy (no observations: its q is Algorithm 1 on its own model).
    pub policy: DemonstratedPolicy,
    /// How it chooses.
    pub behaviour: TeacherBehaviour,
    horizon: usize,
}

impl Teacher {
    /// A teacher from the prior matrix `p` (n x n) with noise of `variance`.
    pub fn new(
        p: &[f64],
        n: usize,
        horizon: usize,
        variance: f64,
        behaviour: TeacherBehaviour,
        rng: &mut impl Rng,
    ) -> Teacher {
        let sd = variance.sqrt();
        let noisy: Vec<f64> = p
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                if k / n == k % n || v <= 0.0 {
                    v
                } else {
                    // Box-Muller: a standard normal from two uniforms.
                    let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
                    let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
                    (v + sd * z).clamp(0.0, 1.0)
                }
            })
            .collect();
        Teacher {
            policy: DemonstratedPolicy::from_matrix(&noisy, n, horizon, 1.0),
            behaviour,
            horizon,
        }
    }

    fn choose(&self, state: usize, task: usize, rng: &mut impl Rng) -> Option<usize> {
        let feasible: Vec<usize> = self.policy.feasible(state, task).collect();
        match self.behaviour {
            TeacherBehaviour::Greedy => feasible.iter().copied().max_by(|&a, &b| {
                self.policy
                    .q(state, task, a)
                    .total_cmp(&self.policy.q(state, task, b))
                    .then(b.cmp(&a))
            }),
            TeacherBehaviour::Stochastic => {
                let mut x = rng.random::<f64>();
                for &a in &feasible {
                    x -= self.policy.q(state, task, a);
                    if x <= 0.0 {
                        return Some(a);
                    }
                }
                feasible.last().copied()
            }
        }
    }

    /// A demonstration from `state` to `task`: the transitions (state, action) the
    /// teacher takes, at most its horizon of them.
    pub fn demonstrate(&self, state: usize, task: usize, rng: &mut impl Rng) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        let mut s = state;
        while s != task && out.len() < self.horizon {
            let Some(a) = self.choose(s, task, rng) else { break };
            out.push((s, a));
            s = a;
        }
        out
    }
}

/// Whether a demonstration teaches its first transition only or all of them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Observe {
    /// The first transition of each demonstrated sequence.
    First,
    /// Every transition of it.
    All,
}

/// How the next parent sets to demonstrate are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Selection {
    /// At random.
    Batch,
    /// The highest normalised entropy.
    Active,
}

/// One point of a learning curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LearningPoint {
    /// Transitions observed so far.
    pub observed: u64,
    /// Euclidean distance to the teacher.
    pub euclidean: f64,
    /// Bhattacharyya distance to the teacher.
    pub bhattacharyya: f64,
    /// The learner's total entropy.
    pub entropy: f64,
}

/// A teacher experiment: how parent sets are chosen, how many per round, which
/// transitions of each demonstration are observed, and how many in all.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TeacherSession {
    /// Batch (random parent sets) or active (highest normalised entropy).
    pub selection: Selection,
    /// What is observed of each demonstrated sequence.
    pub observe: Observe,
    /// Parent sets asked for per round.
    pub set_size: usize,
    /// Stop once this many transitions are observed.
    pub transitions: u64,
}

/// Learns from the teacher in rounds of `set_size` parent sets, until `transitions` are
/// observed; returns the curve (one point per round, the first before any).
/// `progress` is called after each round with the transitions observed so far.
pub fn learn_from_teacher(
    learner: &mut DemonstratedPolicy,
    teacher: &Teacher,
    session: TeacherSession,
    rng: &mut impl Rng,
    progress: &mut dyn FnMut(u64),
) -> Vec<LearningPoint> {
    let TeacherSession {
        selection,
        observe,
        set_size,
        transitions,
    } = session;
    let point = |l: &DemonstratedPolicy, observed| LearningPoint {
        observed,
        euclidean: euclidean_distance(l, &teacher.policy),
        bhattacharyya: bhattacharyya_distance(l, &teacher.policy),
        entropy: l.total_entropy(),
    };
    let sets = learner.parent_sets();
    let mut curve = vec![point(learner, 0)];
    let mut observed = 0u64;
    while observed < transitions && !sets.is_empty() {
        let round: Vec<(usize, usize)> = match selection {
            Selection::Batch => (0..set_size)
                .map(|_| sets[rng.random_range(0..sets.len())])
                .collect(),
            Selection::Active => learner.most_uncertain(set_size),
        };
        let before = observed;
        for (state, task) in round {
            let demo = teacher.demonstrate(state, task, rng);
            let taken = match observe {
                Observe::First => &demo[..demo.len().min(1)],
                Observe::All => &demo[..],
            };
            for &(s, a) in taken {
                learner.observe(s, task, a);
                observed += 1;
            }
        }
        curve.push(point(learner, observed));
        progress(observed);
        if observed == before {
            break; // nothing left to learn from these sets
        }
    }
    curve
}

/// A robot whose true transition probabilities differ from the prior: noise of
/// standard deviation `spread` on every feasible transition, and a share `broken` of
/// them impossible for its hand.
#[derive(Clone, Debug)]
pub struct SimulatedRobot {
    n: usize,
    /// True p, row-major n x n.
    pub p: Vec<f64>,
}

impl SimulatedRobot {
    /// A robot from a prior matrix.
    pub fn new(prior: &[f64], n: usize, spread: f64, broken: f64, rng: &mut impl Rng) -> SimulatedRobot {
        let p = prior
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                if k / n == k % n {
                    1.0
                } else if v <= 0.0 || rng.random::<f64>() < broken {
                    0.0
                } else {
                    (v + rng.random_range(-spread..spread)).clamp(0.0, 0.99)
                }
            })
            .collect();
        SimulatedRobot { n, p }
    }

    /// Tries `from -> to`: true with the transition's true probability.
    pub fn attempt(&self, from: usize, to: usize, rng: &mut impl Rng) -> bool {
        rng.random::<f64>() < self.p[from * self.n + to]
    }

    /// The true success probability of a state sequence.
    pub fn probability(&self, states: &[usize]) -> f64 {
        states.windows(2).map(|w| self.p[w[0] * self.n + w[1]]).product()
    }
}

/// How the next physical trial is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrialStrategy {
    /// A random transition the prior allows; learning P (eq. 4.19).
    Random,
    /// The transition whose outcome most changes the plans that matter: the number of
    /// optimal plans (over all start and task grasps) that use it, under a model drawn
    /// from the Beta posteriors (Thompson sampling), times the variance of its
    /// posterior; learning P.
    Active,
    /// Random trials counted into a demonstrated policy (success +1, failure -1,
    /// floored at 0), the seed's primitive method; plans are its greedy walks.
    PolicyCounts,
}

/// One point of a self-experience curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrialPoint {
    /// Physical trials so far.
    pub trials: u64,
    /// Mean over (start, task) pairs of the true success probability of the plan the
    /// strategy gives, relative to the true optimum.
    pub relative_success: f64,
}

/// The transitions worth trying next, best first: (from, to, score) with score =
/// (optimal plans using it) x (Beta posterior variance of its p).
pub fn rank_trials(model: &TransitionModel, object: ObjectId, horizon: usize) -> Vec<(usize, usize, f64)> {
    match model.matrix(object) {
        Some(p) => trial_scores(model, object, horizon, p),
        None => Vec::new(),
    }
}

/// Scores every feasible transition by (optimal plans using it under `plans_on`) x
/// (Beta posterior variance of its p under `model`).
fn trial_scores(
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
        .filter(|&k| {
            k / n != k % n && model.initial_probability(object, from_index(k / n), from_index(k % n)) > 0.0
        })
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
fn beta_posterior(model: &TransitionModel, object: ObjectId, i: usize, j: usize) -> (f64, f64) {
    let ha = model.prior_weight();
    let (na, ns) = model.observed(object, from_index(i), from_index(j));
    let p0 = model.initial_probability(object, from_index(i), from_index(j));
    (ha * p0 + ns as f64, ha * (1.0 - p0) + (na - ns) as f64)
}

/// Thompson sampling: every feasible p drawn from its Beta posterior.
fn sample_matrix(model: &TransitionModel, object: ObjectId, rng: &mut impl Rng) -> Vec<f64> {
    use rand_distr::Distribution;
    let n = model.states();
    (0..n * n)
        .map(|k| {
            let (i, j) = (k / n, k % n);
            if i == j {
                return 1.0;
            }
            let (alpha, beta) = beta_posterior(model, object, i, j);
            if model.initial_probability(object, from_index(i), from_index(j)) <= 0.0 && alpha <= 0.0 {
                return 0.0;
            }
            rand_distr::Beta::new(alpha.max(1e-6), beta.max(1e-6)).map_or(0.0, |d| d.sample(rng))
        })
        .collect()
}

fn from_index(i: usize) -> crate::taxonomy::GraspId {
    crate::taxonomy::GraspId::from_index(i)
}

/// A self-experience run: the strategy, how many trials, how often to measure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrialRun {
    /// How trials are chosen and learned from.
    pub strategy: TrialStrategy,
    /// Physical trials in all.
    pub trials: u64,
    /// Measure every this many trials.
    pub every: u64,
    /// The planning horizon.
    pub horizon: usize,
}

/// Learns from simulated physical trials on `robot` for one object of `model`.
/// `progress` is called at each measurement with the trials made so far.
pub fn learn_from_trials(
    model: &TransitionModel,
    object: ObjectId,
    robot: &SimulatedRobot,
    run: TrialRun,
    rng: &mut impl Rng,
    progress: &mut dyn FnMut(u64),
) -> Vec<TrialPoint> {
    let TrialRun {
        strategy,
        trials,
        every,
        horizon,
    } = run;
    let n = model.states();
    let prior = model.matrix(object).map(<[f64]>::to_vec).unwrap_or_default();
    let mut learned = TransitionModel::from_initial(n, model.prior_weight(), vec![prior.clone()]);
    let policy = DemonstratedPolicy::from_matrix(&prior, n, horizon, DEFAULT_POLICY_PRIOR_WEIGHT);
    let mut counts = vec![0i64; n * n]; // policy-counts: per transition, applied to every task
    let candidates: Vec<(usize, usize)> = (0..n * n)
        .filter(|&k| k / n != k % n && prior[k] > 0.0)
        .map(|k| (k / n, k % n))
        .collect();
    // The truth's optimum per (start, task), where the truth can reach the task at all.
    let truth_model = TransitionModel::from_initial(n, 1.0, vec![robot.p.clone()]);
    let truth = PolicySet::solve(&truth_model, horizon);
    let pairs: Vec<(usize, usize, f64)> = (0..n)
        .flat_map(|t| (0..n).map(move |s| (s, t)))
        .filter(|(s, t)| s != t)
        .filter_map(|(s, t)| {
            let best = truth.plan(&truth_model, ObjectId(0), s, t).probability();
            (best > 0.0).then_some((s, t, best))
        })
        .collect();
    let measure = |learned: &TransitionModel, policy: &DemonstratedPolicy, counts: &[i64]| -> f64 {
        if pairs.is_empty() {
            return 1.0;
        }
        let total: f64 = match strategy {
            TrialStrategy::PolicyCounts => pairs
                .iter()
                .map(|&(s, t, best)| {
                    let walk = greedy_with_counts(policy, counts, s, t, horizon);
                    walk.map_or(0.0, |w| robot.probability(&w)) / best
                })
                .sum(),
            _ => {
                let solved = PolicySet::solve(learned, horizon);
                pairs
                    .iter()
                    .map(|&(s, t, best)| {
                        let plan = solved.plan(learned, ObjectId(0), s, t);
                        let states: Vec<usize> = plan.states().iter().map(|&x| usize::from(x)).collect();
                        robot.probability(&states) / best
                    })
                    .sum()
            }
        };
        total / pairs.len() as f64
    };
    let mut curve = vec![TrialPoint {
        trials: 0,
        relative_success: measure(&learned, &policy, &counts),
    }];
    for trial in 1..=trials {
        if candidates.is_empty() {
            break;
        }
        let (i, j) = match strategy {
            TrialStrategy::Active => {
                let sampled = sample_matrix(&learned, ObjectId(0), rng);
                trial_scores(&learned, ObjectId(0), horizon, &sampled)
                    .first()
                    .map(|t| (t.0, t.1))
                    .unwrap_or(candidates[0])
            }
            _ => candidates[rng.random_range(0..candidates.len())],
        };
        let success = robot.attempt(i, j, rng);
        match strategy {
            TrialStrategy::PolicyCounts => {
                let c = &mut counts[i * n + j];
                *c = if success { *c + 1 } else { (*c - 1).max(0) };
            }
            _ => {
                let _ = learned.fold_outcome(crate::model::Outcome {
                    object: ObjectId(0),
                    from: from_index(i),
                    to: from_index(j),
                    success,
                });
            }
        }
        if trial % every == 0 || trial == trials {
            curve.push(TrialPoint {
                trials: trial,
                relative_success: measure(&learned, &policy, &counts),
            });
            progress(trial);
        }
    }
    curve
}

/// The greedy walk of a demonstrated policy whose counts are the per-transition robot
/// counts (the same for every task): q proportional to h q0 + N.
fn greedy_with_counts(
    policy: &DemonstratedPolicy,
    counts: &[i64],
    from: usize,
    to: usize,
    max_steps: usize,
) -> Option<Vec<usize>> {
    let n = policy.states();
    let mut sequence = vec![from];
    let mut s = from;
    while s != to {
        if sequence.len() > max_steps {
            return None;
        }
        let score = |a: usize| policy.weight * policy.prior[(to * n + s) * n + a] + counts[s * n + a] as f64;
        let next = policy
            .feasible(s, to)
            .max_by(|&a, &b| score(a).total_cmp(&score(b)).then(b.cmp(&a)))?;
        sequence.push(next);
        s = next;
    }
    Some(sequence)
}
