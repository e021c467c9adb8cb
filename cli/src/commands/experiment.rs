//! `inhand experiment`: the seed's learning experiments (5.1.1) and learning from the
//! robot's own trials, on simulated teachers and robots, as curves (JSON), summaries
//! and PNG plots.

pub use super::figure::{Panel, Series};
use crate::args::{ObserveArg, SelectionArg, SelfExperienceArgs, TeacherArg, TeacherArgs};
use crate::output::{Failure, progress_bar};
use inhand_policies::sim::{
    LearningPoint, Observe, Selection, SimulatedRobot, TEACHER_NOISE_VARIANCE, Teacher, TeacherBehaviour,
    TeacherSession, TrialRun, TrialStrategy, learn_from_teacher, learn_from_trials,
};
use inhand_policies::{DEFAULT_POLICY_PRIOR_WEIGHT, DemonstratedPolicy, ObjectId, Planner};
use rand::SeedableRng;
use serde::Serialize;
use std::fmt;

/// A configuration of the teacher experiment.
struct TeacherRun {
    selection: Selection,
    set_size: usize,
    observe: Observe,
    behaviour: TeacherBehaviour,
}

impl TeacherRun {
    fn label(&self) -> String {
        format!(
            "{} set {} {} {}",
            match self.selection {
                Selection::Batch => "batch",
                Selection::Active => "active",
            },
            self.set_size,
            match self.observe {
                Observe::First => "first",
                Observe::All => "all",
            },
            match self.behaviour {
                TeacherBehaviour::Stochastic => "stochastic",
                TeacherBehaviour::Greedy => "greedy",
            },
        )
    }

    /// The configuration in words, for legends.
    fn description(&self) -> String {
        let sets = match (self.selection, self.set_size) {
            (Selection::Batch, 1) => "random parent set, one per round".to_string(),
            (Selection::Batch, n) => format!("random parent sets, {n} per round"),
            (Selection::Active, 1) => "active: the most uncertain parent set".to_string(),
            (Selection::Active, n) => format!("active: the {n} most uncertain parent sets"),
        };
        let observed = match self.observe {
            Observe::First => "first transition",
            Observe::All => "every transition",
        };
        let teacher = match self.behaviour {
            TeacherBehaviour::Stochastic => "stochastic teacher",
            TeacherBehaviour::Greedy => "greedy teacher",
        };
        format!("{sets}; {observed}; {teacher}")
    }
}

/// Mixed into a run's seed for the learner's random stream, so that it is not the
/// stream the teacher (or robot) of the same seed was drawn from.
pub(super) const LEARNER_STREAM: u64 = 0x9E37_79B9_7F4A_7C15;

/// The seeds a run uses: `first` and the `count - 1` after it.
pub(super) fn seed_list(first: u64, count: u64) -> Vec<u64> {
    (0..count).map(|k| first.wrapping_add(k)).collect()
}

/// One run's curve as (x, metrics).
pub(super) type Run = Vec<(f64, Vec<f64>)>;

/// One point of the summary over seeds: x and, per metric, mean, lowest and highest.
pub(super) struct Summary {
    pub(super) x: f64,
    pub(super) mean: Vec<f64>,
    pub(super) low: Vec<f64>,
    pub(super) high: Vec<f64>,
}

/// The metrics of `run` at `x`, linearly between its points (its last values past it).
fn at(run: &Run, x: f64) -> Vec<f64> {
    let k = run.partition_point(|p| p.0 <= x);
    match (k.checked_sub(1).and_then(|i| run.get(i)), run.get(k)) {
        (Some(a), Some(b)) if b.0 > a.0 => {
            let t = (x - a.0) / (b.0 - a.0);
            a.1.iter().zip(&b.1).map(|(u, v)| u + t * (v - u)).collect()
        }
        (Some(a), _) => a.1.clone(),
        (None, Some(b)) => b.1.clone(),
        (None, None) => Vec::new(),
    }
}

/// One seed: its own points. Several: 101 points from 0 to where the shortest run
/// ends, each run read there by [`at`], then mean, lowest and highest per metric.
pub(super) fn summarise(runs: &[Run]) -> Vec<Summary> {
    if let [one] = runs {
        return one
            .iter()
            .map(|(x, m)| Summary {
                x: *x,
                mean: m.clone(),
                low: m.clone(),
                high: m.clone(),
            })
            .collect();
    }
    let end = runs
        .iter()
        .map(|r| r.last().map_or(0.0, |p| p.0))
        .fold(f64::INFINITY, f64::min);
    if !end.is_finite() {
        return Vec::new();
    }
    (0..=100)
        .map(|k| {
            let x = (end * f64::from(k) / 100.0).round();
            let values: Vec<Vec<f64>> = runs.iter().map(|r| at(r, x)).collect();
            let metrics = values.first().map_or(0, Vec::len);
            let column = |m: usize| values.iter().map(move |v| v[m]);
            Summary {
                x,
                mean: (0..metrics)
                    .map(|m| column(m).sum::<f64>() / values.len() as f64)
                    .collect(),
                low: (0..metrics)
                    .map(|m| column(m).fold(f64::INFINITY, f64::min))
                    .collect(),
                high: (0..metrics)
                    .map(|m| column(m).fold(f64::NEG_INFINITY, f64::max))
                    .collect(),
            }
        })
        .collect()
}

/// A plotted series of metric `m` from a summary: the mean line and, over several
/// seeds, the band.
pub(super) fn series(name: &str, summary: &[Summary], m: usize, seeds: usize) -> Series {
    Series {
        name: name.to_string(),
        points: summary.iter().map(|p| (p.x, p.mean[m])).collect(),
        band: if seeds > 1 {
            summary.iter().map(|p| (p.x, p.low[m], p.high[m])).collect()
        } else {
            Vec::new()
        },
    }
}

/// "seed 3" or "mean of runs with seeds 3-7; band: lowest to highest".
pub(super) fn seeds_caption(seeds: &[u64]) -> String {
    match seeds {
        [one] => format!("seed {one}"),
        [first, .., last] => format!("mean of runs {first}-{last}, band: lowest to highest"),
        [] => String::new(),
    }
}

/// The distances a curve starts from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Initial {
    euclidean: f64,
    bhattacharyya: f64,
}

/// One point of a teacher curve (over several seeds: their mean, and the ranges).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Point {
    observed: u64,
    euclidean: f64,
    bhattacharyya: f64,
    entropy: f64,
    /// Demonstrations so far.
    demonstrations: f64,
    /// Of them, those longer than the horizon (9 transitions).
    beyond_horizon: f64,
    /// Lowest and highest Euclidean distance over the seeds.
    euclidean_range: Option<[f64; 2]>,
    /// Lowest and highest Bhattacharyya distance over the seeds.
    bhattacharyya_range: Option<[f64; 2]>,
}

impl Point {
    fn metrics(p: &LearningPoint) -> Vec<f64> {
        vec![
            p.euclidean,
            p.bhattacharyya,
            p.entropy,
            p.demonstrations as f64,
            p.beyond_horizon as f64,
        ]
    }

    fn from_summary(s: &Summary, seeds: usize) -> Point {
        let range = |m: usize| (seeds > 1).then(|| [s.low[m], s.high[m]]);
        Point {
            observed: s.x as u64,
            euclidean: s.mean[0],
            bhattacharyya: s.mean[1],
            entropy: s.mean[2],
            demonstrations: s.mean[3],
            beyond_horizon: s.mean[4],
            euclidean_range: range(0),
            bhattacharyya_range: range(1),
        }
    }
}

/// One configuration's learning curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeacherCurve {
    object: String,
    configuration: String,
    /// The configuration in words.
    description: String,
    seeds: Vec<u64>,
    parent_sets: usize,
    initial: Initial,
    teacher_entropy: f64,
    points: Vec<Point>,
}

/// The teacher experiment: one curve per configuration (a single curve is the whole
/// document; several are `{"runs": [...]}`).
#[derive(Debug, Clone, PartialEq)]
pub struct TeacherResult(Vec<TeacherCurve>);

impl Serialize for TeacherResult {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Runs<'a> {
            runs: &'a [TeacherCurve],
        }
        match self.0.as_slice() {
            [one] => one.serialize(serializer),
            runs => Runs { runs }.serialize(serializer),
        }
    }
}

impl fmt::Display for TeacherResult {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in &self.0 {
            let Some(last) = c.points.last() else { continue };
            writeln!(
                f,
                "{} ({}): {} parent sets; distance {:.3} -> {:.3} (Bhattacharyya {:.2} -> {:.2}) after {} transitions; entropy {:.1}; {:.0} demonstrations, {:.1}% longer than the horizon",
                c.configuration,
                seeds_caption(&c.seeds),
                c.parent_sets,
                c.initial.euclidean,
                last.euclidean,
                c.initial.bhattacharyya,
                last.bhattacharyya,
                last.observed,
                last.entropy,
                last.demonstrations,
                100.0 * last.beyond_horizon / last.demonstrations.max(1.0)
            )?;
        }
        Ok(())
    }
}

/// The shipped planner, the object's prior matrix and its class slug.
pub(super) fn shipped_object(object: ObjectId) -> Result<(Planner, Vec<f64>, String), Failure> {
    let planner = Planner::shipped();
    let prior = planner
        .model()
        .matrix(object)
        .ok_or_else(|| Failure::input("unknown object").about("object"))?
        .to_vec();
    let slug = planner
        .objects()
        .class_of(object)
        .map(|c| c.slug.clone())
        .unwrap_or_default();
    Ok((planner, prior, slug))
}

/// `inhand experiment teacher`: every configuration of the flags, overlaid.
pub fn teacher(args: &TeacherArgs, json: bool) -> Result<TeacherResult, Failure> {
    let mut runs = Vec::new();
    for selection in &args.selection {
        for &set_size in &args.set_size {
            runs.push(TeacherRun {
                selection: match selection {
                    SelectionArg::Active => Selection::Active,
                    SelectionArg::Batch => Selection::Batch,
                },
                set_size: set_size as usize,
                observe: match args.observe {
                    ObserveArg::First => Observe::First,
                    ObserveArg::All => Observe::All,
                },
                behaviour: match args.teacher {
                    TeacherArg::Greedy => TeacherBehaviour::Greedy,
                    TeacherArg::Stochastic => TeacherBehaviour::Stochastic,
                },
            });
        }
    }
    let transitions = if args.quick {
        args.transitions.min(5_000)
    } else {
        args.transitions
    };
    let (planner, prior, slug) = shipped_object(args.object)?;
    let seeds = seed_list(args.seed, args.seeds);
    let mut curves = Vec::new();
    let bar = progress_bar(transitions * (runs.len() * seeds.len()) as u64, json);
    for run in &runs {
        let (mut per_seed, mut initial, mut teacher_entropy) = (Vec::new(), (0.0, 0.0), 0.0);
        let mut parent_sets = 0;
        for &seed in &seeds {
            // One teacher, drawn with --seed, for every configuration and run (as the
            // seed had one simulated human); each run's demonstrations come from its
            // own seed, so the band is the spread of learning, not of teachers.
            let teacher = Teacher::new(
                &prior,
                33,
                planner.horizon(),
                TEACHER_NOISE_VARIANCE,
                run.behaviour,
                &mut rand::rngs::StdRng::seed_from_u64(args.seed),
            );
            let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ LEARNER_STREAM);
            let mut learner =
                DemonstratedPolicy::from_matrix(&prior, 33, planner.horizon(), DEFAULT_POLICY_PRIOR_WEIGHT);
            parent_sets = learner.parent_sets().len();
            let session = TeacherSession {
                selection: run.selection,
                observe: run.observe,
                set_size: run.set_size,
                transitions,
            };
            bar.set_message(run.label());
            let done = bar.position();
            let curve = learn_from_teacher(&mut learner, &teacher, session, &mut rng, &mut |observed| {
                bar.set_position(done + observed.min(transitions))
            });
            bar.set_position(done + transitions);
            initial.0 += curve[0].euclidean / seeds.len() as f64;
            initial.1 += curve[0].bhattacharyya / seeds.len() as f64;
            teacher_entropy += teacher.policy.total_entropy() / seeds.len() as f64;
            per_seed.push(
                curve
                    .iter()
                    .map(|p| (p.observed as f64, Point::metrics(p)))
                    .collect::<Run>(),
            );
        }
        let summary = summarise(&per_seed);
        curves.push((
            TeacherCurve {
                object: slug.clone(),
                configuration: run.label(),
                description: run.description(),
                seeds: seeds.clone(),
                parent_sets,
                initial: Initial {
                    euclidean: initial.0,
                    bhattacharyya: initial.1,
                },
                teacher_entropy,
                points: summary
                    .iter()
                    .map(|p| Point::from_summary(p, seeds.len()))
                    .collect(),
            },
            summary,
        ));
    }
    bar.finish_and_clear();
    if let Some(path) = &args.plot {
        let panel = |m: usize, y_label: &str| Panel {
            y_label: y_label.to_string(),
            from_zero: m != 2,
            series: curves
                .iter()
                .map(|(curve, summary)| series(&curve.description, summary, m, seeds.len()))
                .collect(),
        };
        plot(
            path,
            &format!(
                "Simulated teacher, {slug}; teacher seed {}; {}",
                args.seed,
                seeds_caption(&seeds)
            ),
            "observed transitions",
            &[
                panel(0, "Euclidean distance to the teacher"),
                panel(1, "Bhattacharyya distance to the teacher"),
                panel(2, "total entropy of the learned policy (nats)"),
            ],
        )?;
    }
    Ok(TeacherResult(
        curves.into_iter().map(|(curve, _)| curve).collect(),
    ))
}

/// One point of a self-experience curve (over several seeds: their mean and range).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrialPoint {
    trials: u64,
    relative_success: f64,
    /// Lowest and highest over the seeds.
    relative_success_range: Option<[f64; 2]>,
}

/// One strategy's curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrategyCurve {
    strategy: &'static str,
    /// The strategy in words.
    description: &'static str,
    points: Vec<TrialPoint>,
}

/// The self-experience experiment: one curve per strategy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SelfExperience {
    object: String,
    trials: u64,
    seeds: Vec<u64>,
    strategies: Vec<StrategyCurve>,
}

impl fmt::Display for SelfExperience {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in &self.strategies {
            let first = c.points.first().map_or(0.0, |p| p.relative_success);
            let last = c.points.last().map_or(0.0, |p| p.relative_success);
            writeln!(
                f,
                "{} ({}): relative success {first:.3} -> {last:.3} after {} trials",
                c.strategy,
                seeds_caption(&self.seeds),
                self.trials
            )?;
        }
        Ok(())
    }
}

/// `inhand experiment self-experience`: learning P on a simulated robot with each
/// strategy.
pub fn self_experience(args: &SelfExperienceArgs, json: bool) -> Result<SelfExperience, Failure> {
    let trials = if args.quick {
        args.trials.min(200)
    } else {
        args.trials
    };
    let (planner, prior, slug) = shipped_object(args.object)?;
    let seeds = seed_list(args.seed, args.seeds);
    let mut strategies = Vec::new();
    let mut summaries = Vec::new();
    let bar = progress_bar(3 * trials * seeds.len() as u64, json);
    for (name, description, strategy) in [
        ("random", "random transitions", TrialStrategy::Random),
        (
            "active",
            "active: the most uncertain transitions",
            TrialStrategy::Active,
        ),
        (
            "policy-counts",
            "the seed's policy counts (success +1, failure -1)",
            TrialStrategy::PolicyCounts,
        ),
    ] {
        let mut per_seed = Vec::new();
        for &seed in &seeds {
            // One simulated robot, drawn with --seed; each run's trials from its seed.
            let robot = SimulatedRobot::new(
                &prior,
                33,
                0.3,
                0.15,
                &mut rand::rngs::StdRng::seed_from_u64(args.seed),
            );
            let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ LEARNER_STREAM);
            let run = TrialRun {
                strategy,
                trials,
                every: (trials / 24).max(1),
                horizon: planner.horizon(),
            };
            bar.set_message(name);
            let done = bar.position();
            let curve = learn_from_trials(planner.model(), args.object, &robot, run, &mut rng, &mut |made| {
                bar.set_position(done + made)
            });
            bar.set_position(done + trials);
            per_seed.push(
                curve
                    .iter()
                    .map(|p| (p.trials as f64, vec![p.relative_success]))
                    .collect::<Run>(),
            );
        }
        let summary = summarise(&per_seed);
        strategies.push(StrategyCurve {
            strategy: name,
            description,
            points: summary
                .iter()
                .map(|p| TrialPoint {
                    trials: p.x as u64,
                    relative_success: p.mean[0],
                    relative_success_range: (seeds.len() > 1).then(|| [p.low[0], p.high[0]]),
                })
                .collect(),
        });
        summaries.push((description, summary));
    }
    bar.finish_and_clear();
    if let Some(path) = &args.plot {
        plot(
            path,
            &format!(
                "The robot's own trials, {slug}; robot seed {}; {}",
                args.seed,
                seeds_caption(&seeds)
            ),
            "physical trials",
            &[Panel {
                y_label: "success of the plans, relative to the true optimum".into(),
                from_zero: true,
                series: summaries
                    .iter()
                    .map(|(name, summary)| series(name, summary, 0, seeds.len()))
                    .collect(),
            }],
        )?;
    }
    Ok(SelfExperience {
        object: slug,
        trials,
        seeds,
        strategies,
    })
}

/// Draws the panels into a PNG or SVG file.
#[cfg(feature = "plots")]
pub(super) fn plot(path: &str, title: &str, x: &str, panels: &[Panel]) -> Result<(), Failure> {
    super::plot::draw(path, title, x, panels)
}

/// Without the `plots` feature there is no plotting stack to draw with.
#[cfg(not(feature = "plots"))]
pub(super) fn plot(path: &str, _: &str, _: &str, _: &[Panel]) -> Result<(), Failure> {
    Err(Failure::input(format!(
        "--plot {path}: this inhand was built without the plots feature; build it with `cargo build -p inhand-cli --features plots`"
    ))
    .about("plot"))
}
