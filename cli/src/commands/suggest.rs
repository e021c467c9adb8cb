//! `inhand suggest`: what to learn next, from a learned model: the parent sets to ask
//! a human to demonstrate (highest normalised entropy of the demonstrated policy), or
//! the transitions to try on the robot.

use super::object_name;
use crate::args::{SuggestArgs, catalog, taxonomy};
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::{ObjectId, rank_trials};
use serde::Serialize;
use std::fmt;

/// A transition to try, with its score and what is known of it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trial {
    from: usize,
    to: usize,
    score: f64,
    p: f64,
    attempts: u64,
    successes: u64,
}

/// A parent set to demonstrate: the grasp a person starts in and the task.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParentSet {
    state: usize,
    task: usize,
    normalised_entropy: f64,
    demonstrated: u64,
}

/// The suggestions.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Suggestions {
    /// Transitions to try on the robot.
    Trials {
        /// The object class.
        object: String,
        /// Best first.
        trials: Vec<Trial>,
    },
    /// Parent sets to ask a human to demonstrate.
    ParentSets {
        /// The object class.
        object: String,
        /// Best first.
        parent_sets: Vec<ParentSet>,
        /// Demonstrated transitions so far.
        demonstrated_transitions: u64,
    },
}

impl fmt::Display for Suggestions {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Suggestions::Trials { object, trials } => {
                writeln!(f, "{object}:")?;
                writeln!(f, "try next (transition, score, p, attempts/successes):")?;
                for t in trials {
                    writeln!(
                        f,
                        "  {:>2} -> {:<2}  {:.4}  p = {:.3}  {}/{}",
                        t.from, t.to, t.score, t.p, t.attempts, t.successes
                    )?;
                }
            }
            Suggestions::ParentSets {
                object,
                parent_sets,
                demonstrated_transitions,
            } => {
                writeln!(f, "{object}:")?;
                writeln!(
                    f,
                    "ask a human to demonstrate next (from grasp, task grasp, H', choices already shown; {demonstrated_transitions} demonstrated transitions so far):"
                )?;
                for s in parent_sets {
                    writeln!(
                        f,
                        "  {:>2} -> task {:<2}  {:.3}  {}",
                        s.state, s.task, s.normalised_entropy, s.demonstrated
                    )?;
                }
            }
        }
        Ok(())
    }
}

/// `inhand suggest --object O [--count N] [--trials]`.
pub fn run(args: &SuggestArgs, backend: &mut Backend) -> Result<Suggestions, Failure> {
    let object: ObjectId = args.object;
    // The model as counts on its prior, so posteriors are known.
    let core = backend
        .model()?
        .planner(taxonomy(), catalog())
        .map_err(|e| Failure::other(e.to_string()))?;
    let count = args.count as usize;
    if args.trials {
        let n = core.taxonomy().len();
        let model = core.model();
        let trials = rank_trials(model, object, core.horizon())
            .iter()
            .take(count)
            .map(|&(i, j, score)| {
                let (attempts, successes) = model.observed_at(object, i, j);
                Trial {
                    from: i + 1,
                    to: j + 1,
                    score,
                    p: model.matrix(object).map_or(0.0, |m| m[i * n + j]),
                    attempts,
                    successes,
                }
            })
            .collect();
        return Ok(Suggestions::Trials {
            object: object_name(object),
            trials,
        });
    }
    let policy = core
        .demonstrated_policy(object)
        .ok_or_else(|| Failure::input("unknown object").about("object"))?;
    let parent_sets = policy
        .most_uncertain(count)
        .iter()
        .map(|&(state, task)| ParentSet {
            state: state + 1,
            task: task + 1,
            normalised_entropy: policy.normalised_entropy(state, task),
            demonstrated: policy.demonstrations().total(state, task),
        })
        .collect();
    Ok(Suggestions::ParentSets {
        object: object_name(object),
        parent_sets,
        demonstrated_transitions: policy.demonstrations().transitions(),
    })
}
