//! `inhand experiment pooling`: simulated objects of one class whose true transitions
//! differ, learned per object pooled with the class, per class only and per object
//! without pooling, from the same trials (docs/learning.md has the figure).

use super::experiment::{
    LEARNER_STREAM, Run, plot, seed_list, seeds_caption, series, shipped_object, summarise,
};
use super::figure::Panel;
use crate::args::PoolingArgs;
use crate::output::{Failure, progress_bar};
use inhand_policies::sim::{PoolingRun, SimulatedObjects, learn_objects};
use rand::SeedableRng;
use serde::Serialize;
use std::fmt;

/// The three estimates, in the order the curves are drawn.
const ESTIMATES: [(&str, &str); 4] = [
    ("pooled", "per object, pooled with the class"),
    ("class-only", "per class only"),
    ("own-only", "per object, without pooling"),
    ("fitted", "per object, pooled, strength fitted to the counts"),
];

/// One point of the curves (over several seeds: their means, and the range of the
/// pooled one's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoolingPointOut {
    trials: u64,
    pooled: f64,
    class_only: f64,
    own_only: f64,
    /// Pooled with the strength fitted to the counts (empirical Bayes).
    fitted: f64,
    /// That strength (mean over the seeds).
    fitted_strength: f64,
    /// Lowest and highest of the pooled distance over the seeds.
    pooled_range: Option<[f64; 2]>,
}

/// The experiment's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoolingResult {
    class: String,
    objects: u64,
    class_spread: f64,
    object_spread: f64,
    strength: f64,
    trials: u64,
    seeds: Vec<u64>,
    points: Vec<PoolingPointOut>,
    /// The measured trial counts (after the first) where pooling is not the closest.
    pooled_not_best_at: Vec<u64>,
}

impl fmt::Display for PoolingResult {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} objects of the {} class (class spread {}, object spread {}), pool strength {}, {}",
            self.objects,
            self.class,
            self.class_spread,
            self.object_spread,
            self.strength,
            seeds_caption(&self.seeds)
        )?;
        writeln!(
            f,
            "mean absolute distance to the truth over the feasible transitions of every object:"
        )?;
        writeln!(
            f,
            "{:>9}  {:>7}  {:>10}  {:>8}  {:>7} (k)",
            "trials", "pooled", "class-only", "own-only", "fitted"
        )?;
        let shown = (self.points.len() / 8).max(1);
        for (k, p) in self.points.iter().enumerate() {
            if k % shown == 0 || k + 1 == self.points.len() {
                writeln!(
                    f,
                    "{:>9}  {:>7.4}  {:>10.4}  {:>8.4}  {:>7.4} ({:.0})",
                    p.trials, p.pooled, p.class_only, p.own_only, p.fitted, p.fitted_strength
                )?;
            }
        }
        if self.pooled_not_best_at.is_empty() {
            return writeln!(f, "pooled is the closest at every measured trial count");
        }
        // Runs of consecutive measured points, as "600-6000".
        let measured: Vec<u64> = self.points.iter().skip(1).map(|p| p.trials).collect();
        let mut runs: Vec<String> = Vec::new();
        let mut k = 0;
        while k < measured.len() {
            if !self.pooled_not_best_at.contains(&measured[k]) {
                k += 1;
                continue;
            }
            let first = measured[k];
            while k + 1 < measured.len() && self.pooled_not_best_at.contains(&measured[k + 1]) {
                k += 1;
            }
            runs.push(if measured[k] == first {
                first.to_string()
            } else {
                format!("{first}-{}", measured[k])
            });
            k += 1;
        }
        writeln!(
            f,
            "pooled is not the closest at {} of {} measured trial counts: {} trials",
            self.pooled_not_best_at.len(),
            measured.len(),
            runs.join(", ")
        )
    }
}

/// `inhand experiment pooling`.
pub fn pooling(args: &PoolingArgs, json: bool) -> Result<PoolingResult, Failure> {
    let trials = if args.quick {
        args.trials.min(2_000)
    } else {
        args.trials
    };
    let (planner, prior, slug) = shipped_object(args.class)?;
    let seeds = seed_list(args.seed, args.seeds);
    let bar = progress_bar(trials * seeds.len() as u64, json);
    let mut per_seed: Vec<Run> = Vec::new();
    for &seed in &seeds {
        // Each seed draws its own objects and its own trials.
        let objects = SimulatedObjects::new(
            &prior,
            33,
            args.objects as usize,
            args.class_spread,
            args.object_spread,
            &mut rand::rngs::StdRng::seed_from_u64(seed),
        );
        let run = PoolingRun {
            trials,
            every: (trials / 48).max(1),
            prior_weight: planner.model().prior_weight(),
            strength: args.strength,
        };
        let done = bar.position();
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ LEARNER_STREAM);
        let curve = learn_objects(&prior, &objects, run, &mut rng, &mut |made| {
            bar.set_position(done + made)
        });
        per_seed.push(
            curve
                .iter()
                .map(|p| {
                    let metrics = vec![p.pooled, p.class_only, p.own_only, p.fitted, p.fitted_strength];
                    (p.trials as f64, metrics)
                })
                .collect(),
        );
    }
    bar.finish_and_clear();
    let summary = summarise(&per_seed);
    if let Some(path) = &args.plot {
        plot(
            path,
            &format!(
                "{} simulated objects of the {slug} class; {}",
                args.objects,
                seeds_caption(&seeds)
            ),
            "trials, over all the objects",
            &[Panel {
                y_label: "mean absolute distance to the true probabilities".into(),
                from_zero: true,
                series: ESTIMATES
                    .iter()
                    .enumerate()
                    .map(|(m, (_, name))| series(name, &summary, m, seeds.len()))
                    .collect(),
            }],
        )?;
    }
    let points: Vec<PoolingPointOut> = summary
        .iter()
        .map(|p| PoolingPointOut {
            trials: p.x as u64,
            pooled: p.mean[0],
            class_only: p.mean[1],
            own_only: p.mean[2],
            fitted: p.mean[3],
            fitted_strength: p.mean[4],
            pooled_range: (seeds.len() > 1).then(|| [p.low[0], p.high[0]]),
        })
        .collect();
    let pooled_not_best_at = points
        .iter()
        .skip(1)
        .filter(|p| p.pooled >= p.class_only || p.pooled >= p.own_only)
        .map(|p| p.trials)
        .collect();
    Ok(PoolingResult {
        class: slug,
        objects: args.objects,
        class_spread: args.class_spread,
        object_spread: args.object_spread,
        strength: args.strength,
        trials,
        seeds,
        points,
        pooled_not_best_at,
    })
}
