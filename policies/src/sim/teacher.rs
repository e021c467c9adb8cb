//! The simulated human teacher of section 5.1.1 and the experiment of learning a
//! demonstrated policy from it, batch or active.

use crate::learning::{DemonstratedPolicy, bhattacharyya_distance, euclidean_distance};
use rand::Rng;

/// The seed's variance of the simulated teacher's noise.
pub const TEACHER_NOISE_VARIANCE: f64 = 0.02;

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

    /// A demonstration from `state` to `task`: the teacher's walk, each step drawn
    /// from its policy at (state reached, task), until it reaches the task. Every
    /// transition then follows the teacher's q exactly; a walk stopped at the
    /// horizon would leave demonstrations that never reach their task (about 40% of
    /// them), and drawing again until one fits the horizon would teach q given
    /// success instead of q. A walk may therefore be longer than the horizon (and
    /// than the daemon accepts from a person); [`LearningPoint::beyond_horizon`]
    /// counts those. `None` when no action is left or after
    /// [`MAX_DEMONSTRATION_STEPS`] transitions without reaching the task.
    pub fn demonstrate(&self, state: usize, task: usize, rng: &mut impl Rng) -> Option<Vec<(usize, usize)>> {
        let mut out = Vec::new();
        let mut s = state;
        while s != task {
            if out.len() >= MAX_DEMONSTRATION_STEPS {
                return None;
            }
            let a = self.choose(s, task, rng)?;
            out.push((s, a));
            s = a;
        }
        Some(out)
    }

    /// The horizon of the teacher's policy (its D).
    pub fn horizon(&self) -> usize {
        self.horizon
    }
}

/// Most transitions of one simulated demonstration before it is given up.
pub const MAX_DEMONSTRATION_STEPS: usize = 1_000;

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
    /// Demonstrations so far.
    pub demonstrations: u64,
    /// Of them, those longer than the teacher's horizon ([`Teacher::demonstrate`]).
    pub beyond_horizon: u64,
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
    let point = |l: &DemonstratedPolicy, observed, (demonstrations, beyond_horizon)| LearningPoint {
        observed,
        demonstrations,
        beyond_horizon,
        euclidean: euclidean_distance(l, &teacher.policy),
        bhattacharyya: bhattacharyya_distance(l, &teacher.policy),
        entropy: l.total_entropy(),
    };
    let sets = learner.parent_sets();
    let mut curve = vec![point(learner, 0, (0, 0))];
    let (mut observed, mut demos) = (0u64, (0u64, 0u64));
    while observed < transitions && !sets.is_empty() {
        let round: Vec<(usize, usize)> = match selection {
            Selection::Batch => (0..set_size)
                .map(|_| sets[rng.random_range(0..sets.len())])
                .collect(),
            Selection::Active => learner.most_uncertain(set_size),
        };
        let before = observed;
        for (state, task) in round {
            let Some(demo) = teacher.demonstrate(state, task, rng) else {
                continue;
            };
            demos.0 += 1;
            demos.1 += u64::from(demo.len() > teacher.horizon());
            let taken = match observe {
                Observe::First => &demo[..demo.len().min(1)],
                Observe::All => &demo[..],
            };
            for &(s, a) in taken {
                learner.observe(s, task, a);
                observed += 1;
            }
        }
        curve.push(point(learner, observed, demos));
        progress(observed);
        if observed == before {
            break; // nothing left to learn from these sets
        }
    }
    curve
}
