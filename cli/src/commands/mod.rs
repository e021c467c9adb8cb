//! One command per file: each parses nothing (clap did), does its work on a
//! [`crate::backend::Backend`] or on the shipped data, and returns a typed result that
//! is `Serialize` for `--json` and `Display` for the table.

pub mod bench;
pub mod classify;
pub mod demonstrate;
pub mod experiment;
pub mod export_model;
mod figure;
pub mod fleet;
pub mod graph;
pub mod hands;
pub mod key_grasps;
pub mod listing;
pub mod plan;
#[cfg(feature = "plots")]
mod plot;
pub mod pooling;
pub mod posed;
pub mod prior;
pub mod rank;
pub mod report;
pub mod sim;
pub mod stats;
pub mod suggest;
pub mod watch;

use crate::args::{catalog, taxonomy};
use inhand_policies::{GraspId, ObjectId, Plan, RankedCandidate};
use std::fmt;

/// An object's name ("" for an id the catalog does not have).
pub(crate) fn object_name(object: ObjectId) -> String {
    catalog()
        .known(object)
        .map(|o| o.name.clone())
        .unwrap_or_default()
}

/// "8 Prismatic 2 Finger".
pub(crate) fn grasp_label(g: GraspId) -> String {
    format!(
        "{} {}",
        g,
        taxonomy().grasp(g).map(|g| g.name.as_str()).unwrap_or("?")
    )
}

/// A plan's grasp ids.
pub(crate) fn grasp_ids(plan: &Plan) -> Vec<u8> {
    plan.grasps().map(GraspId::get).collect()
}

/// "8 -> 6 -> 22", or "unreachable".
pub(crate) fn arrows(plan: &Plan) -> String {
    let ids: Vec<String> = plan.grasps().map(|g| g.to_string()).collect();
    if ids.is_empty() {
        "unreachable".into()
    } else {
        ids.join(" -> ")
    }
}

/// One row of a ranking table: rank, the candidate's label in a column of `width`,
/// quality, relevance, the method's score, whether it passed the method's threshold,
/// id and sequence.
pub(crate) fn write_row(
    f: &mut fmt::Formatter<'_>,
    k: usize,
    label: &str,
    width: usize,
    r: &RankedCandidate,
    sequence: &str,
) -> fmt::Result {
    writeln!(
        f,
        "{:>4}  {:<width$} {:>7} {:>9.4} {:>7.4} {:>8} {:>6}  {}",
        k + 1,
        label,
        r.candidate
            .quality
            .map(|q| format!("{q:.3}"))
            .unwrap_or_else(|| "-".into()),
        r.relevance,
        r.score,
        if r.selected { "yes" } else { "no" },
        r.candidate
            .id
            .map(|i| i.to_string())
            .unwrap_or_else(|| "-".into()),
        sequence,
    )
}
