//! A hand controller against a simulated robot, talking to a running `inhandd`.
//!
//! The robot's true transition probabilities differ from the expert prior (seeded
//! noise, and a few transitions its hand cannot do at all). Each episode the
//! controller asks for a plan, has the low level check each transition (an
//! infeasible one is excluded and an alternative path asked for), executes it by a
//! draw from the true probabilities, reports every outcome, and after a slip replans
//! from the grasp it is in. Every few episodes it prints how the daemon's plan for a
//! fixed task changes as the model learns.
//!
//! ```sh
//! inhandd --service-prefix demo &
//! cargo run -p inhand-client --example controller -- demo 300
//! ```

use inhand_client::{CallError, PlanQuery, Planner};
use inhand_policies::grasp_id;
use inhand_policies::{GraspId, ObjectId, Outcome, Plan};
use rand::{Rng, SeedableRng};

const GRASPS: usize = 33;

/// The robot as it really is.
struct Robot {
    /// p_true[object][from][to].
    p: Vec<Vec<f64>>,
    rng: rand::rngs::StdRng,
}

impl Robot {
    /// Noise of 0.15 around the prior, clamped to [0, 0.97]; one transition in eight
    /// that the prior allows is impossible for this hand.
    fn new(prior: &[Vec<f64>], seed: u64) -> Robot {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let p = prior
            .iter()
            .map(|m| {
                m.iter()
                    .enumerate()
                    .map(|(k, &p0)| {
                        if k / GRASPS == k % GRASPS {
                            1.0
                        } else if p0 > 0.0 && rng.random_bool(0.125) {
                            0.0
                        } else if p0 > 0.0 {
                            (p0 + rng.random_range(-0.15..0.15)).clamp(0.0, 0.97)
                        } else {
                            0.0
                        }
                    })
                    .collect()
            })
            .collect();
        Robot { p, rng }
    }

    fn p(&self, object: ObjectId, from: GraspId, to: GraspId) -> f64 {
        self.p[object.index()][from.index() * GRASPS + to.index()]
    }

    /// The low level's feasibility check before trying a transition.
    fn feasible(&self, object: ObjectId, from: GraspId, to: GraspId) -> bool {
        self.p(object, from, to) > 0.0
    }

    fn attempt(&mut self, object: ObjectId, from: GraspId, to: GraspId) -> bool {
        let p = self.p(object, from, to);
        self.rng.random_bool(p)
    }

    /// Success probability of a plan under the true model.
    fn true_probability(&self, object: ObjectId, plan: &Plan) -> f64 {
        let grasps: Vec<GraspId> = plan.grasps().collect();
        grasps.windows(2).map(|w| self.p(object, w[0], w[1])).product()
    }
}

fn ids(plan: &Plan) -> String {
    let v: Vec<String> = plan.states().iter().map(|s| (s + 1).to_string()).collect();
    if v.is_empty() {
        "unreachable".into()
    } else {
        v.join(" -> ")
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let prefix = args.next().unwrap_or_else(|| "inhand".into());
    let episodes: usize = args.next().map(|n| n.parse()).transpose()?.unwrap_or(200);
    let mut planner = Planner::connect(&prefix)?;
    let model = planner.model()?.value;
    let prior: Vec<Vec<f64>> = model.p.chunks(GRASPS * GRASPS).map(<[f64]>::to_vec).collect();
    let mut robot = Robot::new(&prior, 7);
    let mut tasks = rand::rngs::StdRng::seed_from_u64(11);
    // The task we watch: a test tube from a prismatic 2-finger grasp to a fixed hook.
    let watched = (ObjectId(2), grasp_id!(8), grasp_id!(15));
    let (mut reached, mut slips, mut infeasible) = (0, 0, 0);
    for episode in 0..episodes {
        if episode % (episodes / 5).max(1) == 0 {
            let answer = planner.plan(&PlanQuery::new(watched.0, watched.1, watched.2))?;
            println!(
                "episode {episode:>4}, generation {:>4}: watched plan {:<28} model p = {:.3}, true p = {:.3}",
                answer.generation,
                ids(&answer.value),
                answer.value.probability(),
                robot.true_probability(watched.0, &answer.value)
            );
        }
        let object = if tasks.random_bool(0.5) {
            watched.0
        } else {
            ObjectId(tasks.random_range(0..9))
        };
        let compatible: Vec<GraspId> = GraspId::all()
            .filter(|g| prior[object.index()][g.index() * GRASPS + g.index()] > 0.0)
            .filter(|g| {
                (1..=GRASPS as u8).any(|h| {
                    h != g.get() && prior[object.index()][g.index() * GRASPS + usize::from(h - 1)] > 0.0
                })
            })
            .collect();
        let (mut at, task) = if object == watched.0 && tasks.random_bool(0.5) {
            (watched.1, watched.2)
        } else {
            (
                compatible[tasks.random_range(0..compatible.len())],
                compatible[tasks.random_range(0..compatible.len())],
            )
        };
        let mut excluded: Vec<(GraspId, GraspId)> = Vec::new();
        let mut steps = 0;
        while at != task && steps < 20 {
            steps += 1;
            let query = PlanQuery {
                excluded: &excluded,
                ..PlanQuery::new(object, at, task)
            };
            let plan = match planner.plan(&query) {
                Ok(a) => a.value,
                Err(CallError::Rejected { .. }) => break,
                Err(e) => return Err(e.into()),
            };
            if plan.is_unreachable() {
                break;
            }
            let Some(next) = plan.grasps().nth(1) else { break };
            if !robot.feasible(object, at, next) {
                // The low level says no: ask for a path without this transition.
                infeasible += 1;
                planner.report(Outcome {
                    object,
                    from: at,
                    to: next,
                    success: false,
                })?;
                if excluded.len() < 16 {
                    excluded.push((at, next));
                }
                continue;
            }
            let success = robot.attempt(object, at, next);
            planner.report(Outcome {
                object,
                from: at,
                to: next,
                success,
            })?;
            if success {
                at = next;
            } else {
                // The object slipped; the hand regrasps where it was and replans.
                slips += 1;
            }
        }
        if at == task {
            reached += 1;
        }
    }
    let answer = planner.plan(&PlanQuery::new(watched.0, watched.1, watched.2))?;
    let stats = planner.stats()?.value;
    println!(
        "after {episodes} episodes (generation {}): watched plan {} model p = {:.3}, true p = {:.3}",
        answer.generation,
        ids(&answer.value),
        answer.value.probability(),
        robot.true_probability(watched.0, &answer.value)
    );
    println!(
        "tasks reached {reached}/{episodes}, slips {slips}, infeasible transitions met {infeasible}, events folded {}",
        stats.events_folded
    );
    Ok(())
}
