//! `inhand key-grasps`: linkability and random-walk frequency of every grasp on the
//! object-independent prior.

use crate::args::taxonomy;
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::{GraspId, KeyGraspScore, key_grasps};
use serde::Serialize;
use std::fmt;

/// How the key-grasp frequency is computed, printed with the figures.
pub const FREQUENCY_METHOD: &str = "exact stationary distribution of the random walk choosing the next \
grasp in proportion to p (the seed sampled 10,000 steps); for a symmetric prior it is proportional to linkability";

/// The ranking, best first.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyGrasps {
    ranking: Vec<(GraspId, KeyGraspScore)>,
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
    frequency_method: &'static str,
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
            frequency_method: FREQUENCY_METHOD,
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
        writeln!(f, "frequency: {FREQUENCY_METHOD}")
    }
}

/// `inhand key-grasps`: on the prior of the backend's model.
pub fn run(backend: &mut Backend) -> Result<KeyGrasps, Failure> {
    let model = backend.model()?;
    let ranking = key_grasps(model.table.len(), &model.prior_matrix())
        .into_iter()
        .filter_map(|s| Some((GraspId::from_index(s.state)?, s)))
        .collect();
    Ok(KeyGrasps { ranking })
}
