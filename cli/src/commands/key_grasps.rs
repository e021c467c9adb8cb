//! `inhand key-grasps`: linkability and random-walk frequency of every grasp on the
//! object-independent prior.

use crate::args::{KeyGraspsArgs, taxonomy};
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::{GraspId, KeyGraspScore, key_grasps};
use serde::Serialize;
use std::fmt;

/// How the key-grasp frequency is computed by default, printed with the figures.
pub const EXACT_FREQUENCY: &str = "exact long-run frequency of the seed's random walk (next grasp chosen in \
proportion to p); on a symmetric prior it equals linkability, so the columns agree (--walk-steps samples the walk as the seed did)";

/// The ranking, best first.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyGrasps {
    ranking: Vec<(GraspId, KeyGraspScore)>,
    frequency_method: String,
}

#[derive(Serialize)]
struct Entry<'a> {
    grasp: GraspId,
    name: &'a str,
    linkability: f64,
    frequency: f64,
    score: f64,
}

#[derive(Serialize)]
struct KeyGraspsDocument<'a> {
    ranking: Vec<Entry<'a>>,
    frequency_method: &'a str,
}

fn name(g: GraspId) -> &'static str {
    taxonomy().grasp(g).map(|g| g.name.as_str()).unwrap_or("")
}

impl Serialize for KeyGrasps {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        KeyGraspsDocument {
            ranking: self
                .ranking
                .iter()
                .map(|(g, s)| Entry {
                    grasp: *g,
                    name: name(*g),
                    linkability: s.linkability,
                    frequency: s.frequency,
                    score: s.score,
                })
                .collect(),
            frequency_method: &self.frequency_method,
        }
        .serialize(serializer)
    }
}

impl fmt::Display for KeyGrasps {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:>4}  {:<24} {:>11} {:>9} {:>7}",
            "rank", "grasp", "linkability", "frequency", "score"
        )?;
        for (k, (g, s)) in self.ranking.iter().enumerate() {
            writeln!(
                f,
                "{:>4}  {:>2} {:<21} {:>11.2} {:>9.2} {:>7.2}",
                k + 1,
                g,
                name(*g),
                s.linkability,
                s.frequency,
                s.score
            )?;
        }
        writeln!(f, "frequency: {}", self.frequency_method)
    }
}

/// `inhand key-grasps`: on the prior of the backend's model; with `--walk-steps` the
/// frequency is sampled from a walk of that many steps and the ranking uses it.
pub fn run(backend: &mut Backend, args: &KeyGraspsArgs) -> Result<KeyGrasps, Failure> {
    let model = backend.model()?;
    let (n, p) = (model.table.len(), model.prior_matrix());
    let mut scores = key_grasps(n, &p);
    let frequency_method = match args.walk_steps {
        None => EXACT_FREQUENCY.to_string(),
        Some(steps) => {
            let start = GraspId::new(9).map_or(0, GraspId::index).min(n.saturating_sub(1));
            let sampled = inhand_policies::sim::sampled_walk_frequency(n, &p, steps, start, args.seed);
            for s in &mut scores {
                s.frequency = sampled[s.state];
                s.score = s.linkability + s.frequency;
            }
            scores.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.state.cmp(&b.state)));
            format!(
                "sampled random walk of {steps} steps from grasp 9, next grasp in proportion to p (seed {})",
                args.seed
            )
        }
    };
    let ranking = scores
        .into_iter()
        .filter_map(|s| Some((GraspId::from_index(s.state)?, s)))
        .collect();
    Ok(KeyGrasps {
        ranking,
        frequency_method,
    })
}
