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
    /// The seed's primitive method (thesis section 5.1.2): the robot carries out its
    /// policy's greedy walk for random (start, task) pairs, and each transition it
    /// tries raises (success) or lowers (failure) the policy's own count
    /// h_ij(g_i, g_f, o_m) = h q0 + N of that state, task and action by one, floored at
    /// 0; a failure ends the attempt. Plans are the greedy walks of those counts.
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
    // The policy's full counts h q0 + N per (task, state, action), as the seed raised
    // and lowered them; the walk the robot is carrying out, if any.
    let mut counts = FullCounts::of(&policy);
    let mut episode: Option<Episode> = None;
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
    let measure = |learned: &TransitionModel, counts: &FullCounts| -> f64 {
        if pairs.is_empty() {
            return 1.0;
        }
        let total: f64 = match strategy {
            TrialStrategy::PolicyCounts => pairs
                .iter()
                .map(|&(s, t, best)| {
                    let walk = walk_counts(counts, s, t, horizon);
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
        relative_success: measure(&learned, &counts),
    }];
    let tasks: Vec<(usize, usize)> = (0..n)
        .flat_map(|t| (0..n).map(move |s| (s, t)))
        .filter(|(s, t)| s != t)
        .collect();
    for trial in 1..=trials {
        if candidates.is_empty() {
            break;
        }
        let (i, j) = match strategy {
            TrialStrategy::PolicyCounts => {
                // The next transition of the walk being carried out (a new walk, for a
                // random start and task, when there is none or it has no next step).
                let mut step = None;
                for _ in 0..tasks.len() {
                    let e = *episode.get_or_insert_with(|| {
                        let (start, task) = tasks[rng.random_range(0..tasks.len())];
                        Episode {
                            task,
                            state: start,
                            steps: 0,
                        }
                    });
                    match (e.steps < horizon)
                        .then(|| counts.best(e.state, e.task))
                        .flatten()
                    {
                        Some(action) => {
                            step = Some((e, action));
                            break;
                        }
                        None => episode = None,
                    }
                }
                let Some((e, action)) = step else { break };
                let success = robot.attempt(e.state, action, rng);
                counts.add(e.state, e.task, action, if success { 1.0 } else { -1.0 });
                episode = (success && action != e.task).then_some(Episode {
                    task: e.task,
                    state: action,
                    steps: e.steps + 1,
                });
                if trial % every == 0 || trial == trials {
                    curve.push(TrialPoint {
                        trials: trial,
                        relative_success: measure(&learned, &counts),
                    });
                    progress(trial);
                }
                continue;
            }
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
        if let (Some(from), Some(to)) = (GraspId::from_index(i), GraspId::from_index(j)) {
            let _ = learned.fold_outcome(Outcome {
                object: ObjectId(0),
                from,
                to,
                success,
            });
        }
        if trial % every == 0 || trial == trials {
            curve.push(TrialPoint {
                trials: trial,
                relative_success: measure(&learned, &counts),
            });
            progress(trial);
        }
    }
    curve
}

/// A walk the robot is carrying out, in the seed's primitive method.
#[derive(Clone, Copy, Debug)]
struct Episode {
    task: usize,
    state: usize,
    steps: usize,
}

/// The seed's policy counts h_ij(g_i, g_f, o_m) = h q0 + N per (task, state, action),
/// raised and lowered as a whole by trials and floored at 0 (thesis section 5.1.2): a
/// failure can take away the prior's pseudo-count too, so a transition the robot
/// cannot make drops out of that task's policy.
struct FullCounts {
    n: usize,
    counts: Vec<f64>,
}

impl FullCounts {
    fn of(policy: &DemonstratedPolicy) -> FullCounts {
        let n = policy.states();
        let h = policy.weight();
        let counts = (0..n * n * n)
            .map(|k| {
                let (task, state, action) = (k / (n * n), (k / n) % n, k % n);
                h * policy.prior_q(state, task, action)
            })
            .collect();
        FullCounts { n, counts }
    }

    fn cell(&self, state: usize, task: usize, action: usize) -> usize {
        (task * self.n + state) * self.n + action
    }

    /// Raises or lowers one count, floored at 0.
    fn add(&mut self, state: usize, task: usize, action: usize, delta: f64) {
        let k = self.cell(state, task, action);
        self.counts[k] = (self.counts[k] + delta).max(0.0);
    }

    /// The greedy action at (state, task): the highest count (ties: the lowest index),
    /// none when every count is 0.
    fn best(&self, state: usize, task: usize) -> Option<usize> {
        (0..self.n)
            .filter(|&a| a != state)
            .map(|a| (a, self.counts[self.cell(state, task, a)]))
            .filter(|&(_, c)| c > 0.0)
            .fold(None, |best: Option<(usize, f64)>, (a, c)| match best {
                Some((_, b)) if b >= c => best,
                _ => Some((a, c)),
            })
            .map(|(a, _)| a)
    }
}

/// The counts as eq. 4.23's walk reads them: q = count / sum of the state's counts.
impl DemonstratedChoices for FullCounts {
    fn states(&self) -> usize {
        self.n
    }
    fn weight(&self) -> f64 {
        1.0
    }
    fn prior(&self, state: usize, task: usize, action: usize) -> f64 {
        self.counts[self.cell(state, task, action)]
    }
    fn prior_sum(&self, state: usize, task: usize) -> f64 {
        (0..self.n).map(|a| self.counts[self.cell(state, task, a)]).sum()
    }
    fn count(&self, _: usize, _: usize, _: usize) -> u64 {
        0
    }
    fn total(&self, _: usize, _: usize) -> u64 {
        0
    }
    fn allowed(&self, state: usize, action: usize) -> bool {
        state != action
    }
}

/// The greedy walk of the policy counts, as states.
fn walk_counts(counts: &FullCounts, from: usize, to: usize, max_steps: usize) -> Option<Vec<usize>> {
    let mut states = [0u16; MAX_PLAN_LEN];
    let len = greedy_walk(counts, from, to, max_steps, &mut states)?;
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
