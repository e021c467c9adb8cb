//! Graphviz export of a transition graph.

use crate::taxonomy::Taxonomy;
use std::fmt::Write as _;

/// Writes the transition graph of a row-major n x n probability matrix as DOT: nodes
/// named "id name", one edge per transition with p > 0 labelled with p. Symmetric
/// matrices give an undirected `graph` (one edge per pair), others a `digraph`.
/// Grasps that take part in no transition are drawn grey.
///
/// # Arguments
/// * `title` - the graph's label, e.g. the object class.
/// * `taxonomy` - names for the n states (n = taxonomy size).
/// * `p` - the probabilities.
///
/// ```
/// use inhand_policies::*;
/// let t = Taxonomy::shipped();
/// let mut p = vec![0.0; 33 * 33];
/// p[8 * 33 + 7] = 0.8;
/// p[7 * 33 + 8] = 0.8;
/// let dot = transition_graph_dot("demo", &t, &p);
/// assert!(dot.contains("g9 -- g8 [label=\"0.8\"]") || dot.contains("g8 -- g9 [label=\"0.8\"]"));
/// ```
pub fn transition_graph_dot(title: &str, taxonomy: &Taxonomy, p: &[f64]) -> String {
    let n = taxonomy.len();
    let get = |i: usize, j: usize| p.get(i * n + j).copied().unwrap_or(0.0);
    let symmetric = (0..n).all(|i| (0..n).all(|j| get(i, j) == get(j, i)));
    let (kind, arrow) = if symmetric {
        ("graph", "--")
    } else {
        ("digraph", "->")
    };
    let mut out = String::new();
    let _ = writeln!(out, "{kind} \"{}\" {{", title.replace('"', "'"));
    let _ = writeln!(out, "  label=\"{}\";", title.replace('"', "'"));
    out.push_str("  node [shape=ellipse, fontname=\"Helvetica\"];\n");
    for (i, g) in taxonomy.grasps().iter().enumerate() {
        let linked = (0..n).any(|j| j != i && (get(i, j) > 0.0 || get(j, i) > 0.0));
        let style = if linked {
            ""
        } else {
            ", style=filled, fillcolor=grey85"
        };
        let _ = writeln!(out, "  g{} [label=\"{} {}\"{style}];", g.id, g.id, g.name);
    }
    for i in 0..n {
        for j in 0..n {
            if i == j || (symmetric && j < i) {
                continue;
            }
            let v = get(i, j);
            if v > 0.0 {
                let _ = writeln!(
                    out,
                    "  g{} {arrow} g{} [label=\"{}\"];",
                    i + 1,
                    j + 1,
                    format_p(v)
                );
            }
        }
    }
    out.push_str("}\n");
    out
}

fn format_p(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}
