//! `inhand graph`: the transition graph as Graphviz DOT, with the key-grasp hub and
//! its groups as clusters, and optionally a plan or the learned changes drawn in.

use crate::args::{GraphArgs, catalog, taxonomy};
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::{GraphStyle, PlanRequest, key_grasps, transition_graph_dot};
use inhand_schemas::Policy;
use serde::Serialize;
use std::fmt;

/// How many top key grasps make the hub cluster (the seed's five).
const HUB_SIZE: usize = 5;

/// The graph: `{"title", "dot"}` with `--json`, the DOT text otherwise.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Graph {
    title: String,
    dot: String,
}

impl fmt::Display for Graph {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.dot)
    }
}

/// `inhand graph [--object O] [--min-p P] [--plan FROM TO] [--learned]`: an object's
/// learned graph, or the prior's.
pub fn run(args: &GraphArgs, backend: &mut Backend) -> Result<Graph, Failure> {
    let model = backend.model()?;
    let prior = model.prior_matrix();
    let n = model.table.len();
    let hub: Vec<usize> = key_grasps(n, &prior)
        .iter()
        .take(HUB_SIZE)
        .map(|s| s.state)
        .collect();
    let (mut title, matrix, object_prior) = match args.object {
        Some(object) => {
            let class = catalog().class_of(object);
            // The object's prior: the table, 0 for grasps the class cannot take.
            let compatible = |i: usize| {
                class.is_some_and(|c| {
                    inhand_policies::GraspId::from_index(i).is_some_and(|g| c.is_compatible(g))
                })
            };
            let object_prior: Vec<f64> = (0..n * n)
                .map(|k| {
                    let (i, j) = (k / n, k % n);
                    if i == j {
                        1.0
                    } else if compatible(i) && compatible(j) {
                        prior[k]
                    } else {
                        0.0
                    }
                })
                .collect();
            (
                class.map(|c| c.name.clone()).unwrap_or_default(),
                model.p.get(object.index()).cloned().unwrap_or_default(),
                Some(object_prior),
            )
        }
        None => ("object-independent prior".to_string(), prior.clone(), None),
    };
    let plan = match (&args.plan, args.object) {
        (Some(ends), Some(object)) if ends.len() == 2 => {
            let request = PlanRequest {
                object,
                from: ends[0],
                to: ends[1],
                excluded: &[],
                avoided: &[],
                horizon: None,
            };
            let (plan, _) = backend.plan(&request, None, Policy::Model)?;
            title = format!(
                "{title}: plan {} -> {}, p = {:.4}",
                ends[0],
                ends[1],
                plan.probability()
            );
            Some(plan)
        }
        _ => None,
    };
    if args.learned {
        title.push_str(": changes from the prior (blue up, vermillion down)");
    }
    let style = GraphStyle {
        min_p: args.min_p,
        plan: plan.as_ref().map(|p| p.states()),
        prior: if args.learned {
            object_prior.as_deref()
        } else {
            None
        },
        hub: &hub,
    };
    let dot = transition_graph_dot(&title, taxonomy(), &matrix, &style);
    Ok(Graph { title, dot })
}
