//! Graphviz export of a transition graph, laid out for a reader: one edge per pair of
//! grasps, the key-grasp hub and the groups it joins as clusters, and optional
//! emphasis on a plan or on where learning moved the model from its prior.

use crate::taxonomy::{Opposition, Taxonomy};
use std::fmt::Write as _;

/// What to draw besides the graph itself.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GraphStyle<'a> {
    /// Leave out pairs whose higher probability is below this.
    pub min_p: f64,
    /// 0-based states of a plan to draw in bold, in order.
    pub plan: Option<&'a [u16]>,
    /// The prior the matrix was learned from (row-major n x n): pairs whose p moved
    /// are drawn thicker the more they moved, blue where p rose and vermillion where it
    /// fell, and labelled with the prior's value.
    pub prior: Option<&'a [f64]>,
    /// 0-based states of the hub (the key grasps), drawn as one cluster; the rest is
    /// clustered into the groups that remain connected without it.
    pub hub: &'a [usize],
}

/// Colours of Okabe and Ito's colour-blind-safe palette.
const RISE: &str = "#0072B2";
const FALL: &str = "#D55E00";
const PLAN: &str = "#009E73";

/// The prior's values, drawn by line style instead of a label.
const SIMPLE: f64 = 0.8;
const COMPLEX: f64 = 0.2;

/// Writes the transition graph of a row-major n x n probability matrix as an
/// undirected DOT graph. Nodes are named "id name"; each pair with p > 0 either way is
/// one edge: solid at p >= 0.5, dashed below; labelled "p" when both directions agree
/// on a value other than the prior's 0.8 and 0.2, and "i>j p, j>i q" when they do not.
/// Grasps that take part in no transition are not drawn; the caption lists them.
///
/// # Arguments
/// * `title` - the graph's label, e.g. the object class.
/// * `taxonomy` - names for the n states (n = taxonomy size).
/// * `p` - the probabilities.
/// * `style` - threshold, plan, prior and hub.
///
/// ```
/// use inhand_policies::*;
/// let t = Taxonomy::shipped();
/// let mut p = vec![0.0; 33 * 33];
/// p[8 * 33 + 7] = 0.8;
/// p[7 * 33 + 8] = 0.5;
/// let dot = transition_graph_dot("demo", &t, &p, &GraphStyle::default());
/// assert!(dot.contains("g8 -- g9 [label=\"8>9 0.5, 9>8 0.8\""), "{dot}");
/// assert_eq!(dot.matches(" -- ").count(), 1);
/// ```
pub fn transition_graph_dot(title: &str, taxonomy: &Taxonomy, p: &[f64], style: &GraphStyle<'_>) -> String {
    let n = taxonomy.len();
    let get = |m: &[f64], i: usize, j: usize| m.get(i * n + j).copied().unwrap_or(0.0);
    let shown = |i: usize, j: usize| {
        let high = get(p, i, j).max(get(p, j, i));
        high > 0.0 && high >= style.min_p
    };
    let linked: Vec<bool> = (0..n).map(|i| (0..n).any(|j| j != i && shown(i, j))).collect();
    let title = title.replace('"', "'");
    let mut out = String::new();
    let _ = writeln!(out, "graph \"{title}\" {{");
    // fdp: a force layout that keeps clusters, so the hub sits between its groups (dot's
    // ranks spread them into one wide row). About 1600 px wide at 96 dpi at most.
    let unlinked: Vec<String> = (0..n)
        .filter(|&i| !linked[i])
        .map(|i| (i + 1).to_string())
        .collect();
    let mut caption = format!(
        "{title}\\nsolid: p = {}, dashed: p = {}, other values labelled",
        format_p(SIMPLE),
        format_p(COMPLEX)
    );
    if !unlinked.is_empty() {
        let _ = write!(caption, "; not drawn (no transition): {}", unlinked.join(", "));
    }
    let _ = writeln!(
        out,
        "  label=\"{caption}\"; labelloc=t; fontname=\"Helvetica\"; fontsize=20; layout=fdp; size=\"16.6,16.6\"; outputorder=edgesfirst;"
    );
    out.push_str("  node [shape=box, style=\"rounded,filled\", fillcolor=white, fontname=\"Helvetica\", fontsize=14];\n");
    out.push_str("  edge [fontname=\"Helvetica\", fontsize=13, color=grey45];\n");
    let node = |out: &mut String, i: usize, indent: &str| {
        let Some(g) = taxonomy.grasps().get(i) else { return };
        let _ = writeln!(out, "{indent}g{} [label=\"{} {}\"];", g.id, g.id, g.name);
    };
    // Clusters: the hub, then the groups that stay connected without it.
    let in_hub = |i: usize| style.hub.contains(&i);
    let mut group = vec![usize::MAX; n];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for start in (0..n).filter(|&i| linked[i] && !in_hub(i)) {
        if group[start] != usize::MAX {
            continue;
        }
        let id = groups.len();
        group[start] = id;
        let mut members = vec![start];
        let mut k = 0;
        while k < members.len() {
            let i = members[k];
            for j in 0..n {
                if group[j] == usize::MAX && linked[j] && !in_hub(j) && shown(i, j) {
                    group[j] = id;
                    members.push(j);
                }
            }
            k += 1;
        }
        groups.push(members);
    }
    let hub: Vec<usize> = style
        .hub
        .iter()
        .copied()
        .filter(|&i| i < n && linked[i])
        .collect();
    if !hub.is_empty() {
        out.push_str("  subgraph cluster_hub {\n    label=\"key grasps (the hub)\"; style=filled; fillcolor=\"#F0E442\"; color=\"#F0E442\";\n");
        for &i in &hub {
            node(&mut out, i, "    ");
        }
        out.push_str("  }\n");
    }
    for (k, members) in groups.iter().enumerate() {
        if members.len() < 2 {
            node(&mut out, members[0], "  ");
            continue;
        }
        let _ = writeln!(
            out,
            "  subgraph cluster_{k} {{\n    label=\"{}\"; style=rounded; color=grey60;",
            group_label(taxonomy, members)
        );
        for &i in members {
            node(&mut out, i, "    ");
        }
        out.push_str("  }\n");
    }
    let plan_steps: Vec<(usize, usize)> = style
        .plan
        .map(|s| {
            s.windows(2)
                .map(|w| (usize::from(w[0]), usize::from(w[1])))
                .collect()
        })
        .unwrap_or_default();
    for i in 0..n {
        for j in (i + 1)..n {
            if !shown(i, j) {
                continue;
            }
            let (pij, pji) = (get(p, i, j), get(p, j, i));
            let same = format_p(pij) == format_p(pji);
            let mut attributes = Vec::new();
            let mut label = if same && (pij == SIMPLE || pij == COMPLEX) {
                String::new()
            } else if same {
                format_p(pij)
            } else {
                format!(
                    "{}>{} {}, {}>{} {}",
                    i + 1,
                    j + 1,
                    format_p(pij),
                    j + 1,
                    i + 1,
                    format_p(pji)
                )
            };
            if pij.max(pji) < 0.5 {
                attributes.push("style=dashed".to_string());
            }
            if let Some(prior) = style.prior {
                let change = (pij - get(prior, i, j)).abs().max((pji - get(prior, j, i)).abs());
                if change > 0.005 {
                    let rose = pij + pji > get(prior, i, j) + get(prior, j, i);
                    attributes.push(format!("color=\"{}\"", if rose { RISE } else { FALL }));
                    attributes.push(format!("penwidth={:.1}", 1.5 + 10.0 * change));
                    if label.is_empty() {
                        label = format_p(pij);
                    }
                    let _ = write!(
                        label,
                        " (prior {})",
                        format_p(get(prior, i, j).max(get(prior, j, i)))
                    );
                }
            }
            if let Some(k) = plan_steps
                .iter()
                .position(|&(a, b)| (a, b) == (i, j) || (a, b) == (j, i))
            {
                attributes.retain(|a| !a.starts_with("color") && !a.starts_with("penwidth"));
                attributes.push(format!("color=\"{PLAN}\", penwidth=5"));
                label = if label.is_empty() {
                    format!("step {}", k + 1)
                } else {
                    format!("step {}: {label}", k + 1)
                };
            }
            if !label.is_empty() {
                attributes.insert(0, format!("label=\"{label}\""));
            }
            let _ = writeln!(out, "  g{} -- g{} [{}];", i + 1, j + 1, attributes.join(", "));
        }
    }
    if let Some(plan) = style.plan {
        for &s in plan {
            if let Some(g) = taxonomy.grasps().get(usize::from(s)) {
                let _ = writeln!(out, "  g{} [penwidth=4, color=\"{PLAN}\"];", g.id);
            }
        }
    }
    out.push_str("}\n");
    out
}

/// "pad grasps", "palm grasps", or the opposition types of a mixed group.
fn group_label(taxonomy: &Taxonomy, members: &[usize]) -> String {
    let mut kinds: Vec<&str> = Vec::new();
    for &i in members {
        if let Some(g) = taxonomy.grasps().get(i) {
            let name = match g.opposition {
                Opposition::Pad => "pad",
                Opposition::Palm => "palm",
                Opposition::Side => "side",
            };
            if !kinds.contains(&name) {
                kinds.push(name);
            }
        }
    }
    format!("{} opposition", kinds.join(" and "))
}

fn format_p(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}
