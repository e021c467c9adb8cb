//! `inhand graph`: the transition graph as Graphviz DOT.

use crate::args::{GraphArgs, catalog, taxonomy};
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::transition_graph_dot;
use serde::Serialize;
use std::fmt;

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

/// `inhand graph [--object O]`: an object's learned graph, or the prior's.
pub fn run(args: &GraphArgs, backend: &mut Backend) -> Result<Graph, Failure> {
    let model = backend.model()?;
    let (title, matrix) = match args.object {
        Some(object) => (
            catalog()
                .class(object)
                .map(|c| c.name.clone())
                .unwrap_or_default(),
            model.p.get(object.index()).cloned().unwrap_or_default(),
        ),
        None => ("object-independent prior".to_string(), model.prior_matrix()),
    };
    let dot = transition_graph_dot(&title, taxonomy(), &matrix);
    Ok(Graph { title, dot })
}
