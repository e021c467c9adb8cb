//! `inhand experiment`: the seed's learning experiments (5.1.1) and learning from the
//! robot's own trials, on simulated teachers and robots, as JSON and PNG plots.

use crate::backend::Failure;
use inhand_policies::sim::*;
use inhand_policies::*;
use plotters::prelude::*;
use rand::SeedableRng;
use serde_json::{Value, json};

/// A configuration of the teacher experiment.
pub struct TeacherRun {
    /// Batch or active selection.
    pub selection: Selection,
    /// Parent sets per round.
    pub set_size: usize,
    /// First or all transitions.
    pub observe: Observe,
    /// The teacher's behaviour.
    pub behaviour: TeacherBehaviour,
}

fn label(r: &TeacherRun) -> String {
    format!(
        "{} set {} {} {}",
        match r.selection {
            Selection::Batch => "batch",
            Selection::Active => "active",
        },
        r.set_size,
        match r.observe {
            Observe::First => "first",
            Observe::All => "all",
        },
        match r.behaviour {
            TeacherBehaviour::Stochastic => "stochastic",
            TeacherBehaviour::Greedy => "greedy",
        },
    )
}

/// The shipped planner, the object's prior matrix and its class slug.
fn shipped_object(object: ObjectId) -> Result<(Planner, Vec<f64>, String), Failure> {
    let planner = Planner::shipped();
    let prior = planner
        .model()
        .matrix(object)
        .ok_or_else(|| Failure::input("unknown object"))?
        .to_vec();
    let slug = planner
        .objects()
        .class(object)
        .map(|c| c.slug.clone())
        .unwrap_or_default();
    Ok((planner, prior, slug))
}

/// Runs every configuration on `object` and prints JSON or a summary; plots if asked.
pub fn teacher(
    object: ObjectId,
    runs: &[TeacherRun],
    transitions: u64,
    seed: u64,
    json_out: bool,
    plot: Option<&str>,
) -> Result<(), Failure> {
    let (planner, prior, slug) = shipped_object(object)?;
    let mut docs = Vec::new();
    let mut curves = Vec::new();
    let bar = inhand_cli::output::progress_bar(transitions * runs.len() as u64, json_out);
    for run in runs {
        // Every configuration meets the same teacher: the teacher is drawn first.
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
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
        bar.set_message(label(run));
        let done = bar.position();
        let curve = learn_from_teacher(&mut learner, &teacher, session, &mut rng, &mut |observed| {
            bar.set_position(done + observed.min(transitions))
        });
        bar.set_position(done + transitions);
        let first = curve[0];
        docs.push(json!({
            "object": slug, "configuration": label(run), "parent_sets": parent_sets,
            "initial": {"euclidean": first.euclidean, "bhattacharyya": first.bhattacharyya},
            "teacher_entropy": teacher.policy.total_entropy(),
            "points": curve.iter().map(|p| json!({"observed": p.observed, "euclidean": p.euclidean,
                "bhattacharyya": p.bhattacharyya, "entropy": p.entropy})).collect::<Vec<_>>(),
        }));
        curves.push((
            label(run),
            curve
                .iter()
                .map(|p| (p.observed as f64, p.euclidean))
                .collect::<Vec<_>>(),
        ));
    }
    bar.finish_and_clear();
    if let Some(path) = plot {
        draw(
            path,
            &format!("Learning from a simulated teacher ({slug})"),
            "observed transitions",
            "Euclidean distance to the teacher",
            &curves,
        )?;
    }
    let doc = if docs.len() == 1 {
        docs.remove(0)
    } else {
        json!({"runs": docs})
    };
    if json_out {
        inhand_cli::output::write(&format!("{doc}\n"))
    } else {
        let mut text = String::new();
        for d in doc
            .get("runs")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_else(|| vec![doc.clone()])
        {
            let last = d["points"]
                .as_array()
                .and_then(|p| p.last())
                .cloned()
                .unwrap_or_default();
            text.push_str(&format!(
                "{}: {} parent sets; distance {:.3} -> {:.3} (Bhattacharyya {:.2} -> {:.2}) after {} transitions; entropy {:.1}\n",
                d["configuration"].as_str().unwrap_or(""), d["parent_sets"], d["initial"]["euclidean"].as_f64().unwrap_or(0.0),
                last["euclidean"].as_f64().unwrap_or(0.0), d["initial"]["bhattacharyya"].as_f64().unwrap_or(0.0),
                last["bhattacharyya"].as_f64().unwrap_or(0.0), last["observed"], last["entropy"].as_f64().unwrap_or(0.0)
            ));
        }
        inhand_cli::output::write(&text)
    }
}

/// Learning P on a simulated robot with each strategy.
pub fn self_experience(
    object: ObjectId,
    trials: u64,
    seed: u64,
    json_out: bool,
    plot: Option<&str>,
) -> Result<(), Failure> {
    let (planner, prior, slug) = shipped_object(object)?;
    let mut strategies = Vec::new();
    let mut curves = Vec::new();
    let bar = inhand_cli::output::progress_bar(3 * trials, json_out);
    for (name, strategy) in [
        ("random", TrialStrategy::Random),
        ("active", TrialStrategy::Active),
        ("policy-counts", TrialStrategy::PolicyCounts),
    ] {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let robot = SimulatedRobot::new(&prior, 33, 0.3, 0.15, &mut rng);
        let run = TrialRun {
            strategy,
            trials,
            every: (trials / 24).max(1),
            horizon: planner.horizon(),
        };
        bar.set_message(name);
        let done = bar.position();
        let curve = learn_from_trials(planner.model(), object, &robot, run, &mut rng, &mut |made| {
            bar.set_position(done + made)
        });
        bar.set_position(done + trials);
        strategies.push(json!({"strategy": name, "points": curve.iter().map(|p| json!({"trials": p.trials, "relative_success": p.relative_success})).collect::<Vec<_>>()}));
        curves.push((
            name.to_string(),
            curve
                .iter()
                .map(|p| (p.trials as f64, p.relative_success))
                .collect::<Vec<_>>(),
        ));
    }
    bar.finish_and_clear();
    if let Some(path) = plot {
        draw(
            path,
            &format!("Learning from the robot's own trials ({slug})"),
            "physical trials",
            "success of the plans, relative to the true optimum",
            &curves,
        )?;
    }
    let doc = json!({"object": slug, "trials": trials, "strategies": strategies});
    if json_out {
        inhand_cli::output::write(&format!("{doc}\n"))
    } else {
        let mut text = String::new();
        for (name, c) in &curves {
            let (first, last) = (c.first().map_or(0.0, |p| p.1), c.last().map_or(0.0, |p| p.1));
            text.push_str(&format!(
                "{name}: relative success {first:.3} -> {last:.3} after {trials} trials\n"
            ));
        }
        inhand_cli::output::write(&text)
    }
}

const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// A titled line chart with labelled axes and a legend.
fn draw(
    path: &str,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[(String, Vec<(f64, f64)>)],
) -> Result<(), Failure> {
    let font = std::fs::read(FONT).map_err(|e| {
        Failure::other(format!(
            "--plot needs the DejaVu fonts ({FONT}: {e}); install fonts-dejavu-core"
        ))
    })?;
    let font: &'static [u8] = Box::leak(font.into_boxed_slice());
    plotters::style::register_font("sans-serif", FontStyle::Normal, font)
        .map_err(|_| Failure::other("the font could not be loaded"))?;
    let fail = |e: String| Failure::other(format!("--plot {path}: {e}"));
    let x_max = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.0))
        .fold(1.0, f64::max);
    let y_max = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.1))
        .fold(0.0, f64::max)
        * 1.05
        + 1e-9;
    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)
        .map_err(|e| fail(e.to_string()))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| fail(e.to_string()))?;
    for (i, (name, points)) in curves.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(points.iter().copied(), color.stroke_width(2)))
            .map_err(|e| fail(e.to_string()))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(|e| fail(e.to_string()))?;
    root.present().map_err(|e| fail(e.to_string()))
}
