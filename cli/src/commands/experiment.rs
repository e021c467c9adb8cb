//! `inhand experiment`: the seed's learning experiments (5.1.1) and learning from the
//! robot's own trials, on simulated teachers and robots, as curves (JSON), summaries
//! and PNG plots.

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
}

/// The distances a curve starts from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Initial {
    euclidean: f64,
    bhattacharyya: f64,
}

/// One point of a teacher curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Point {
    observed: u64,
    euclidean: f64,
    bhattacharyya: f64,
    entropy: f64,
}

impl From<&LearningPoint> for Point {
    fn from(p: &LearningPoint) -> Point {
        Point {
            observed: p.observed,
            euclidean: p.euclidean,
            bhattacharyya: p.bhattacharyya,
            entropy: p.entropy,
        }
    }
}

/// One configuration's learning curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeacherCurve {
    object: String,
    configuration: String,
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
                "{}: {} parent sets; distance {:.3} -> {:.3} (Bhattacharyya {:.2} -> {:.2}) after {} transitions; entropy {:.1}",
                c.configuration,
                c.parent_sets,
                c.initial.euclidean,
                last.euclidean,
                c.initial.bhattacharyya,
                last.bhattacharyya,
                last.observed,
                last.entropy
            )?;
        }
        Ok(())
    }
}

/// The shipped planner, the object's prior matrix and its class slug.
fn shipped_object(object: ObjectId) -> Result<(Planner, Vec<f64>, String), Failure> {
    let planner = Planner::shipped();
    let prior = planner
        .model()
        .matrix(object)
        .ok_or_else(|| Failure::input("unknown object").about("object"))?
        .to_vec();
    let slug = planner
        .objects()
        .class(object)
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
    let mut curves = Vec::new();
    let bar = progress_bar(transitions * runs.len() as u64, json);
    for run in &runs {
        // Every configuration meets the same teacher: the teacher is drawn first.
        let mut rng = rand::rngs::StdRng::seed_from_u64(args.seed);
        let teacher = Teacher::new(
            &prior,
            33,
            planner.horizon(),
            TEACHER_NOISE_VARIANCE,
            run.behaviour,
            &mut rng,
        );
        let mut learner =
            DemonstratedPolicy::from_matrix(&prior, 33, planner.horizon(), DEFAULT_POLICY_PRIOR_WEIGHT);
        let parent_sets = learner.parent_sets().len();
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
        let first = curve[0];
        curves.push(TeacherCurve {
            object: slug.clone(),
            configuration: run.label(),
            parent_sets,
            initial: Initial {
                euclidean: first.euclidean,
                bhattacharyya: first.bhattacharyya,
            },
            teacher_entropy: teacher.policy.total_entropy(),
            points: curve.iter().map(Point::from).collect(),
        });
    }
    bar.finish_and_clear();
    if let Some(path) = &args.plot {
        let lines: Vec<(String, Vec<(f64, f64)>)> = curves
            .iter()
            .map(|c| {
                let points = c
                    .points
                    .iter()
                    .map(|p| (p.observed as f64, p.euclidean))
                    .collect();
                (c.configuration.clone(), points)
            })
            .collect();
        plot(
            path,
            &format!("Learning from a simulated teacher ({slug})"),
            "observed transitions",
            "Euclidean distance to the teacher",
            &lines,
        )?;
    }
    Ok(TeacherResult(curves))
}

/// One point of a self-experience curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrialPoint {
    trials: u64,
    relative_success: f64,
}

/// One strategy's curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrategyCurve {
    strategy: &'static str,
    points: Vec<TrialPoint>,
}

/// The self-experience experiment: one curve per strategy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SelfExperience {
    object: String,
    trials: u64,
    strategies: Vec<StrategyCurve>,
}

impl fmt::Display for SelfExperience {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in &self.strategies {
            let first = c.points.first().map_or(0.0, |p| p.relative_success);
            let last = c.points.last().map_or(0.0, |p| p.relative_success);
            writeln!(
                f,
                "{}: relative success {first:.3} -> {last:.3} after {} trials",
                c.strategy, self.trials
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
    let mut strategies = Vec::new();
    let bar = progress_bar(3 * trials, json);
    for (name, strategy) in [
        ("random", TrialStrategy::Random),
        ("active", TrialStrategy::Active),
        ("policy-counts", TrialStrategy::PolicyCounts),
    ] {
        let mut rng = rand::rngs::StdRng::seed_from_u64(args.seed);
        let robot = SimulatedRobot::new(&prior, 33, 0.3, 0.15, &mut rng);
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
        strategies.push(StrategyCurve {
            strategy: name,
            points: curve
                .iter()
                .map(|p| TrialPoint {
                    trials: p.trials,
                    relative_success: p.relative_success,
                })
                .collect(),
        });
    }
    bar.finish_and_clear();
    if let Some(path) = &args.plot {
        let lines: Vec<(String, Vec<(f64, f64)>)> = strategies
            .iter()
            .map(|c| {
                let points = c
                    .points
                    .iter()
                    .map(|p| (p.trials as f64, p.relative_success))
                    .collect();
                (c.strategy.to_string(), points)
            })
            .collect();
        plot(
            path,
            &format!("Learning from the robot's own trials ({slug})"),
            "physical trials",
            "success of the plans, relative to the true optimum",
            &lines,
        )?;
    }
    Ok(SelfExperience {
        object: slug,
        trials,
        strategies,
    })
}

/// Draws the curves into a PNG file.
#[cfg(feature = "plots")]
fn plot(
    path: &str,
    title: &str,
    x: &str,
    y: &str,
    curves: &[(String, Vec<(f64, f64)>)],
) -> Result<(), Failure> {
    super::plot::draw(path, title, x, y, curves)
}

/// Without the `plots` feature there is no plotting stack to draw with.
#[cfg(not(feature = "plots"))]
fn plot(path: &str, _: &str, _: &str, _: &str, _: &[(String, Vec<(f64, f64)>)]) -> Result<(), Failure> {
    Err(Failure::input(format!(
        "--plot {path}: this inhand was built without the plots feature; build it with `cargo build -p inhand-cli --features plots`"
    ))
    .about("plot"))
}
