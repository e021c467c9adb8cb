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
    /// Each state's grasp, its pose class name (with `--object`) and figures.
    ranking: Vec<(GraspId, Option<String>, KeyGraspScore)>,
    frequency_method: String,
    /// The object class whose augmented model was ranked.
    object: Option<String>,
}

#[derive(Serialize)]
struct Entry<'a> {
    state: Option<String>,
    grasp: GraspId,
    pose: Option<&'a str>,
    name: &'a str,
    linkability: f64,
    frequency: f64,
    score: f64,
}

#[derive(Serialize)]
struct KeyGraspsDocument<'a> {
    object: Option<&'a str>,
    ranking: Vec<Entry<'a>>,
    frequency_method: &'a str,
}

fn name(g: GraspId) -> &'static str {
    taxonomy().grasp(g).map(|g| g.name.as_str()).unwrap_or("")
}

impl Serialize for KeyGrasps {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        KeyGraspsDocument {
            object: self.object.as_deref(),
            ranking: self
                .ranking
                .iter()
                .map(|(g, pose, s)| Entry {
                    state: pose.as_ref().map(|p| format!("{}@{p}", g.get())),
                    grasp: *g,
                    pose: pose.as_deref(),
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
        if let Some(object) = &self.object {
            writeln!(f, "key states of the {object}'s grasps and poses")?;
        }
        let width = if self.object.is_some() { 36 } else { 24 };
        writeln!(
            f,
            "{:>4}  {:<width$} {:>11} {:>9} {:>7}",
            "rank", "grasp", "linkability", "frequency", "score"
        )?;
        for (k, (g, pose, s)) in self.ranking.iter().enumerate() {
            let label = match pose {
                Some(p) => format!("{:>2} {} @{p}", g, name(*g)),
                None => format!("{:>2} {}", g, name(*g)),
            };
            writeln!(
                f,
                "{:>4}  {:<width$} {:>11.2} {:>9.2} {:>7.2}",
                k + 1,
                label,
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
///
/// With `--object`, the states of that object's augmented model (grasp@pose, as
/// offline planning has it) take the grasps' place: the same two figures on its
/// matrix (section 4.3.2's key grasps, each in the pose where it links most).
pub fn run(backend: &mut Backend, args: &KeyGraspsArgs) -> Result<KeyGrasps, Failure> {
    let (n, p, poses, start, object) = match args.object {
        None => {
            let model = backend.model()?;
            let n = model.table.len();
            let start = GraspId::new(9).map_or(0, GraspId::index).min(n.saturating_sub(1));
            (n, model.prior_matrix(), None, start, None)
        }
        Some(object) => {
            let model = backend.offline_posed(object, "key-grasps --object", "object")?;
            let set = model.poses().clone();
            let start = model.index(inhand_policies::PosedState {
                grasp: GraspId::new(9).map_err(|e| Failure::other(e.to_string()))?,
                pose: set.default_pose(),
            });
            let names = set.names().to_vec();
            (
                model.states(),
                model.dense_matrix(),
                Some((model, names)),
                start,
                Some(super::object_name(object)),
            )
        }
    };
    let mut scores = key_grasps(n, &p);
    let frequency_method = match args.walk_steps {
        None => EXACT_FREQUENCY.to_string(),
        Some(steps) => {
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
        .filter_map(|s| match &poses {
            None => Some((GraspId::from_index(s.state)?, None, s)),
            Some((model, names)) => {
                let state = model.state(s.state)?;
                Some((state.grasp, Some(names.get(state.pose)?.clone()), s))
            }
        })
        .collect();
    Ok(KeyGrasps {
        ranking,
        frequency_method,
        object,
    })
}
