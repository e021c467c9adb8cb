//! A simulated robot whose hand differs from the prior, and the experiment of learning
//! from its trials: random or active (Thompson-sampled) trials folded into P, or the
//! seed's policy counts.

use crate::learning::{DEFAULT_POLICY_PRIOR_WEIGHT, DemonstratedChoices, DemonstratedPolicy, greedy_walk};
use crate::model::{Outcome, TransitionModel};
use crate::objects::ObjectId;
use crate::policy::PolicySet;
use crate::solver::MAX_PLAN_LEN;
use crate::taxonomy::GraspId;
use crate::trials::{beta_posterior, trial_scores};
use rand::Rng;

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
                    let walk = walk_counts(policy, counts, s, t, horizon);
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
                if let (Some(from), Some(to)) = (GraspId::from_index(i), GraspId::from_index(j)) {
                    let _ = learned.fold_outcome(Outcome {
                        object: ObjectId(0),
                        from,
                        to,
                        success,
                    });
                }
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

/// The seed's policy counts as eq. 4.23 sees them: the Algorithm 1 policy with one
/// count per transition (the same for every task), raised by a success and lowered by
/// a failure.
struct PolicyCounts<'a> {
    policy: &'a DemonstratedPolicy,
    /// Per transition `i * n + j`.
    counts: &'a [i64],
}

impl DemonstratedChoices for PolicyCounts<'_> {
    fn states(&self) -> usize {
        self.policy.states()
    }
    fn weight(&self) -> f64 {
        self.policy.weight()
    }
    fn prior(&self, state: usize, task: usize, action: usize) -> f64 {
        self.policy.prior_q(state, task, action)
    }
    fn prior_sum(&self, _: usize, _: usize) -> f64 {
        1.0
    }
    fn count(&self, state: usize, _: usize, action: usize) -> u64 {
        let n = self.policy.states();
        self.counts
            .get(state * n + action)
            .map_or(0, |&c| c.max(0) as u64)
    }
    fn total(&self, state: usize, task: usize) -> u64 {
        (0..self.policy.states())
            .map(|a| self.count(state, task, a))
            .sum()
    }
    fn allowed(&self, state: usize, action: usize) -> bool {
        state != action
    }
}

/// The greedy walk of the policy counts, as states.
fn walk_counts(
    policy: &DemonstratedPolicy,
    counts: &[i64],
    from: usize,
    to: usize,
    max_steps: usize,
) -> Option<Vec<usize>> {
    let mut states = [0u16; MAX_PLAN_LEN];
    let len = greedy_walk(&PolicyCounts { policy, counts }, from, to, max_steps, &mut states)?;
    Some(states[..len].iter().map(|&s| usize::from(s)).collect())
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
            if model.initial_at(object, i, j) <= 0.0 && alpha <= 0.0 {
                return 0.0;
            }
            rand_distr::Beta::new(alpha.max(1e-6), beta.max(1e-6)).map_or(0.0, |d| d.sample(rng))
        })
        .collect()
}
