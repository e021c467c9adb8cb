//! `inhand sim`: a simulation farm that trains a running daemon before a real robot
//! does. Thousands of simulated hands execute the daemon's plans (read from its
//! policy tables in shared memory, no request per step) against a hidden ground
//! truth, and stream every outcome to the daemon (`P/outcome-stream`); at checkpoints
//! the daemon's learned model is compared with the truth.
//!
//! The truth of each object class is the daemon's prior with noise of standard
//! deviation `--spread` on every transition it allows and a share `--broken` of them
//! impossible for the simulated hand ([`SimulatedRobot`]). A hand holds an object in a
//! grasp and has a task grasp: it tries its plan's next step, or, with probability
//! `--explore`, another transition the prior allows from its grasp (without it, the
//! transitions no plan uses are never learned). A success moves it to the new grasp
//! (a new task once it reaches its task); a failure drops the object, and the hand
//! picks it up again in a random grasp with a new task.

use crate::args::SimArgs;
use crate::backend::{Backend, call_failure, stream_failure};
use crate::output::{Failure, progress_bar};
use inhand_client::StreamOptions;
use inhand_policies::sim::SimulatedRobot;
use inhand_policies::{CatalogSize, GraspId, ObjectId, Outcome, Planner};
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::fmt;
use std::time::Instant;

/// One checkpoint: outcomes folded so far and the model's distance to the truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SimPoint {
    /// Outcomes acknowledged (logged and folded) by the daemon.
    pub outcomes: u64,
    /// Mean |p - p_true| over every transition the prior allows, all objects.
    pub distance: f64,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimReport {
    /// Simulated hands.
    pub hands: u64,
    /// Outcomes streamed and acknowledged.
    pub outcomes: u64,
    /// Time spent streaming (checkpoints left out), s.
    pub seconds: f64,
    /// Acknowledged outcomes per second of streaming.
    pub events_per_s: f64,
    /// Successful trials among them.
    pub successes: u64,
    /// The distance at each checkpoint, the first before any outcome.
    pub points: Vec<SimPoint>,
    /// The figure written, if any.
    pub plot: Option<String>,
}

impl fmt::Display for SimReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} hands streamed {} outcomes ({} successes) in {:.1} s: {:.0} acked events/s",
            self.hands, self.outcomes, self.successes, self.seconds, self.events_per_s
        )?;
        writeln!(f, "{:>12}  distance to the truth", "outcomes")?;
        for p in &self.points {
            writeln!(f, "{:>12}  {:.4}", p.outcomes, p.distance)?;
        }
        if let Some(plot) = &self.plot {
            writeln!(f, "figure: {plot}")?;
        }
        Ok(())
    }
}

/// A simulated hand: the object it holds, its grasp, its task.
struct Hand {
    object: ObjectId,
    grasp: GraspId,
    task: GraspId,
}

/// Refuses the robot's own prefix before anything connects: the farm teaches the
/// daemon it talks to.
pub fn check_prefix(prefix: &str) -> Result<(), Failure> {
    if prefix == inhand_schemas::services::DEFAULT_PREFIX {
        return Err(Failure::input(format!(
            "inhand sim teaches the daemon it talks to, and prefix '{prefix}' is the robot's own: start a daemon for the farm (`inhandd --service-prefix sim --state-dir /tmp/inhand-sim`) and run `inhand --service-prefix sim sim`"
        ))
        .about("service-prefix"));
    }
    Ok(())
}

/// `inhand sim`.
pub fn run(args: &SimArgs, backend: &mut Backend, prefix: &str, json: bool) -> Result<SimReport, Failure> {
    check_prefix(prefix)?;
    let Backend::Daemon { client, local } = backend else {
        return Err(Failure::input(
            "inhand sim streams to a running daemon: drop --offline and name its --service-prefix",
        ));
    };
    let mut rng = rand::rngs::StdRng::seed_from_u64(args.seed);
    let truth: Vec<SimulatedRobot> = (0..local.objects().object_count())
        .map(|m| {
            let prior = local.model().matrix(ObjectId(m as u32)).unwrap_or(&[]);
            SimulatedRobot::new(prior, 33, args.spread, args.broken, &mut rng)
        })
        .collect();
    let held: Vec<Vec<GraspId>> = local
        .objects()
        .classes()
        .iter()
        .map(|c| c.compatible_grasps())
        .collect();
    let mut hands: Vec<Hand> = (0..args.hands)
        .map(|h| {
            let object = ObjectId((h % held.len() as u64) as u32);
            let (grasp, task) = start_and_task(&held[object.index()], &mut rng);
            Hand { object, grasp, task }
        })
        .collect();
    let mut view = client
        .policies()
        .map_err(|e| Failure::unreachable(format!("the daemon's policy tables: {e}")))?;
    let size = local.catalog_size();
    let measure = |client: &mut inhand_client::Client| -> Result<f64, Failure> {
        let model = client.model().map_err(call_failure)?.value;
        Ok(distance(local, &truth, &model.p, size))
    };
    let checkpoints = args.points.max(1);
    let mut points = vec![SimPoint {
        outcomes: 0,
        distance: measure(client)?,
    }];
    let bar = progress_bar(args.outcomes, json);
    let (mut sent, mut successes, mut streaming) = (0u64, 0u64, 0f64);
    let mut next_hand = 0usize;
    for c in 1..=checkpoints {
        let until = args.outcomes * c / checkpoints;
        let started = Instant::now();
        let mut stream = client
            .outcome_stream(StreamOptions::default())
            .map_err(stream_failure)?;
        while sent < until {
            let count = hands.len();
            let hand = &mut hands[next_hand];
            next_hand = (next_hand + 1) % count;
            let to = next_step(hand, &held, local, &mut view, args.explore, &mut rng);
            let Some(to) = to else {
                (hand.grasp, hand.task) = start_and_task(&held[hand.object.index()], &mut rng);
                continue;
            };
            let success = truth[hand.object.index()].attempt(hand.grasp.index(), to.index(), &mut rng);
            stream
                .send(Outcome {
                    object: hand.object,
                    from: hand.grasp,
                    to,
                    success,
                })
                .map_err(stream_failure)?;
            sent += 1;
            if success {
                successes += 1;
                hand.grasp = to;
                if to == hand.task {
                    hand.task = start_and_task(&held[hand.object.index()], &mut rng).1;
                }
            } else {
                // Dropped: picked up again in another grasp, with a new task.
                (hand.grasp, hand.task) = start_and_task(&held[hand.object.index()], &mut rng);
            }
            if sent.is_multiple_of(4096) {
                bar.set_position(sent);
                let rate = sent as f64 / (streaming + started.elapsed().as_secs_f64()).max(1e-9);
                bar.set_message(format!("{rate:.0} acked events/s"));
            }
        }
        let acked = stream.flush().map_err(stream_failure)?;
        drop(stream);
        streaming += started.elapsed().as_secs_f64();
        debug_assert_eq!(acked, sent - points.last().map_or(0, |p| p.outcomes));
        bar.set_position(sent);
        points.push(SimPoint {
            outcomes: sent,
            distance: measure(client)?,
        });
    }
    bar.finish_and_clear();
    let plot = args
        .plot
        .as_ref()
        .map(|path| draw(path, args, &points, sent, streaming))
        .transpose()?;
    Ok(SimReport {
        hands: args.hands,
        outcomes: sent,
        seconds: streaming,
        events_per_s: sent as f64 / streaming.max(1e-9),
        successes,
        points,
        plot,
    })
}

/// A random grasp the object can be held in and a different task grasp.
fn start_and_task(held: &[GraspId], rng: &mut impl Rng) -> (GraspId, GraspId) {
    let start = held[rng.random_range(0..held.len())];
    let mut task = held[rng.random_range(0..held.len())];
    if held.len() > 1 {
        while task == start {
            task = held[rng.random_range(0..held.len())];
        }
    }
    (start, task)
}

/// The transition a hand tries next: its plan's next step, or with probability
/// `explore` another one the prior allows; `None` when it has none (its task cannot
/// be reached from here and nothing leaves its grasp).
fn next_step(
    hand: &Hand,
    held: &[Vec<GraspId>],
    local: &Planner,
    view: &mut inhand_client::Policies,
    explore: f64,
    rng: &mut impl Rng,
) -> Option<GraspId> {
    let allowed = |to: &GraspId| {
        *to != hand.grasp && local.model().initial_probability(hand.object, hand.grasp, *to) > 0.0
    };
    if rng.random::<f64>() >= explore
        && let Ok(plan) = view.plan(hand.object, hand.grasp, hand.task)
        && let Some(next) = plan.value.grasps().nth(1)
    {
        return Some(next);
    }
    let options: Vec<GraspId> = held[hand.object.index()]
        .iter()
        .copied()
        .filter(allowed)
        .collect();
    (!options.is_empty()).then(|| options[rng.random_range(0..options.len())])
}

/// Mean |p - p_true| over every transition the prior allows (`p` in the model
/// export's layout).
fn distance(local: &Planner, truth: &[SimulatedRobot], p: &[f64], size: CatalogSize) -> f64 {
    let (mut total, mut n) = (0.0, 0u64);
    for (m, robot) in truth.iter().enumerate() {
        let object = ObjectId(m as u32);
        for from in GraspId::all() {
            for to in GraspId::all().filter(|&to| to != from) {
                if local.model().initial_probability(object, from, to) <= 0.0 {
                    continue;
                }
                let Some(cell) = size.transition_cell(object, from, to) else {
                    continue;
                };
                let learned = p.get(cell).copied().unwrap_or(0.0);
                total += (learned - robot.p[from.index() * 33 + to.index()]).abs();
                n += 1;
            }
        }
    }
    total / n.max(1) as f64
}

#[cfg(feature = "plots")]
fn draw(
    path: &str,
    args: &SimArgs,
    points: &[SimPoint],
    outcomes: u64,
    seconds: f64,
) -> Result<String, Failure> {
    use super::figure::{Panel, Series};
    let series = Series {
        name: format!("learned model ({} hands, seed {})", args.hands, args.seed),
        points: points.iter().map(|p| (p.outcomes as f64, p.distance)).collect(),
        band: Vec::new(),
    };
    let title = format!(
        "Simulation farm: {outcomes} outcomes streamed at {:.0} acked events/s",
        outcomes as f64 / seconds.max(1e-9)
    );
    super::plot::draw(
        path,
        &title,
        "outcomes folded by the daemon",
        &[Panel {
            y_label: "mean |p - p_true| (prior's transitions)".into(),
            from_zero: true,
            series: vec![series],
        }],
    )?;
    Ok(path.to_string())
}

#[cfg(not(feature = "plots"))]
fn draw(path: &str, _: &SimArgs, _: &[SimPoint], _: u64, _: f64) -> Result<String, Failure> {
    Err(Failure::input(format!(
        "--plot {path}: this inhand was built without the plots feature"
    )))
}
