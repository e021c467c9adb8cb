//! A hand controller against a simulated robot, talking to a running `inhandd`, with
//! `inhand-client` as its one inhand dependency.
//!
//! The robot's true transition probabilities differ from the expert prior (seeded
//! noise, and a few transitions its hand cannot do at all). Each episode the
//! controller asks for a plan, has the low level check each transition (an
//! infeasible one is excluded and an alternative path asked for), executes it by a
//! draw from the true probabilities, reports every outcome, and after a slip replans
//! from the grasp it is in. Every few episodes it prints how the daemon's plan for a
//! fixed task changes as the model learns.
//!
//! It rides through daemon restarts: a call that finds the daemon gone (stopped,
//! restarting, busy) is retried until it answers, at most [`PATIENCE`], saying when
//! the daemon went away and when it came back; the library reconnects by itself.
//!
//! ```sh
//! inhandd --service-prefix demo &
//! cargo run -p inhand-client --example controller -- demo 300
//! ```

use inhand_client::prelude::*;
use rand::{Rng, SeedableRng};
use std::time::{Duration, Instant};

/// How long the controller waits for a daemon that went away before giving up.
const PATIENCE: Duration = Duration::from_secs(60);

/// Calls `call` until the daemon answers it. Unavailable, timeout, shutting down and
/// busy mean "not now" (a restart, a full queue): waited out, and said once per
/// outage. Anything else is the answer. A report retried after a timeout may be
/// counted twice if the daemon took it but its answer was lost: at least once, which
/// a learner of success rates tolerates better than losing the trial.
fn ride<T>(what: &str, mut call: impl FnMut() -> Result<T, CallError>) -> Result<T, CallError> {
    let mut down: Option<Instant> = None;
    loop {
        match call() {
            Ok(value) => {
                if let Some(since) = down {
                    println!(
                        "daemon back after {} ms; {what} answered",
                        since.elapsed().as_millis()
                    );
                }
                return Ok(value);
            }
            Err(
                e @ (CallError::Unavailable | CallError::Timeout | CallError::ShuttingDown | CallError::Busy),
            ) => {
                let since = *down.get_or_insert_with(|| {
                    println!("daemon unavailable during {what} ({e}); waiting for it");
                    Instant::now()
                });
                if since.elapsed() > PATIENCE {
                    return Err(e);
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            Err(e) => return Err(e),
        }
    }
}

/// The robot as it really is.
struct Robot {
    /// The true p of every transition, in the model's layout.
    p: Vec<f64>,
    size: CatalogSize,
    rng: rand::rngs::StdRng,
}

impl Robot {
    /// Noise of 0.15 around the prior, clamped to [0, 0.97]; one transition in eight
    /// that the prior allows is impossible for this hand.
    fn new(prior: &ModelExport, seed: u64) -> Robot {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let size = prior.size();
        let p = prior
            .p
            .iter()
            .enumerate()
            .map(|(cell, &p0)| {
                let stay = size.transition_at(cell).is_some_and(|(_, from, to)| from == to);
                if stay {
                    1.0
                } else if p0 > 0.0 && rng.random_bool(0.125) {
                    0.0
                } else if p0 > 0.0 {
                    (p0 + rng.random_range(-0.15..0.15)).clamp(0.0, 0.97)
                } else {
                    0.0
                }
            })
            .collect();
        Robot { p, size, rng }
    }

    fn p(&self, object: ObjectId, from: GraspId, to: GraspId) -> f64 {
        self.size
            .transition_cell(object, from, to)
            .map_or(0.0, |cell| self.p[cell])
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
    let ids: Vec<String> = plan.grasps().map(|g| g.to_string()).collect();
    if ids.is_empty() {
        "unreachable".into()
    } else {
        ids.join(" -> ")
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let prefix = args.next().unwrap_or_else(|| "inhand".into());
    let episodes: usize = args.next().map(|n| n.parse()).transpose()?.unwrap_or(200);
    let mut client = Client::connect(&prefix)?;
    let prior = client.model()?.value;
    let objects: Vec<ObjectId> = prior.catalog.objects.iter().map(|o| o.id).collect();
    let mut robot = Robot::new(&prior, 7);
    let mut tasks = rand::rngs::StdRng::seed_from_u64(11);
    // The task we watch: a test tube from a prismatic 2-finger grasp to a fixed hook.
    let watched = (
        client.object("test tube")?,
        client.grasp("prismatic-2-finger")?,
        client.grasp("fixed-hook")?,
    );
    let (mut reached, mut slips, mut infeasible) = (0, 0, 0);
    for episode in 0..episodes {
        if episode % (episodes / 5).max(1) == 0 {
            let answer = ride("plan", || {
                client.plan(&PlanRequest::new(watched.0, watched.1, watched.2))
            })?;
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
            objects[tasks.random_range(0..objects.len())]
        };
        // Grasps the prior allows on this object, with somewhere to go.
        let compatible: Vec<GraspId> = GraspId::all()
            .filter(|&g| {
                let p = |to| {
                    robot
                        .size
                        .transition_cell(object, g, to)
                        .map_or(0.0, |c| prior.p[c])
                };
                p(g) > 0.0 && GraspId::all().any(|h| h != g && p(h) > 0.0)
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
            let query = PlanRequest {
                excluded: &excluded,
                ..PlanRequest::new(object, at, task)
            };
            let plan = match ride("plan", || client.plan(&query)) {
                Ok(a) => a.value,
                Err(CallError::Refused(refusal)) => {
                    eprintln!("refused: {refusal}");
                    break;
                }
                Err(e) => return Err(e.into()),
            };
            let Some(next) = plan.grasps().nth(1) else { break };
            if !robot.feasible(object, at, next) {
                // The low level says no: ask for a path without this transition.
                infeasible += 1;
                let failed = Outcome {
                    object,
                    from: at,
                    to: next,
                    success: false,
                };
                ride("report", || client.report(failed))?;
                if excluded.len() < 16 {
                    excluded.push((at, next));
                }
                continue;
            }
            let success = robot.attempt(object, at, next);
            let outcome = Outcome {
                object,
                from: at,
                to: next,
                success,
            };
            ride("report", || client.report(outcome))?;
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
    let answer = ride("plan", || {
        client.plan(&PlanRequest::new(watched.0, watched.1, watched.2))
    })?;
    let stats = ride("stats", || client.stats())?.value;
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
