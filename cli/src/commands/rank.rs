//! `inhand rank`: candidate initial grasps ranked for a task.

use super::{arrows, grasp_ids, grasp_label, object_name, write_row};
use crate::args::{Method, RankArgs};
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::{
    Candidate, GraspId, MAX_CANDIDATES, MergeMethod, ObjectId, Plan, RankRequest, RankedCandidate,
};
use serde::Serialize;
use std::fmt;

/// A ranking, best first.
#[derive(Debug, Clone, PartialEq)]
pub struct RankAnswer {
    object: ObjectId,
    task: GraspId,
    method: &'static str,
    ranked: Vec<(RankedCandidate, Plan)>,
}

#[derive(Serialize)]
struct Entry {
    grasp: GraspId,
    quality: Option<f64>,
    relevance: f64,
    sequence: Vec<u8>,
    selected: bool,
    score: f64,
    id: Option<u64>,
}

#[derive(Serialize)]
struct RankDocument {
    object: String,
    task: GraspId,
    method: &'static str,
    ranked: Vec<Entry>,
}

impl Serialize for RankAnswer {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        RankDocument {
            object: object_name(self.object),
            task: self.task,
            method: self.method,
            ranked: self
                .ranked
                .iter()
                .map(|(r, plan)| Entry {
                    grasp: r.candidate.grasp,
                    quality: r.candidate.quality,
                    relevance: r.relevance,
                    sequence: grasp_ids(plan),
                    selected: r.selected,
                    score: r.score,
                    id: r.candidate.id,
                })
                .collect(),
        }
        .serialize(serializer)
    }
}

impl fmt::Display for RankAnswer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: task {} ({})",
            object_name(self.object),
            grasp_label(self.task),
            self.method
        )?;
        writeln!(
            f,
            "{:>4}  {:<26} {:>7} {:>9} {:>7} {:>8} {:>6}  sequence",
            "rank", "grasp", "quality", "relevance", "score", "selected", "id"
        )?;
        for (k, (r, plan)) in self.ranked.iter().enumerate() {
            write_row(f, k, &grasp_label(r.candidate.grasp), 26, r, &arrows(plan))?;
        }
        Ok(())
    }
}

/// The merge method of the flags, and its name.
fn merge_method(args: &RankArgs) -> (MergeMethod, &'static str) {
    match args.method {
        Method::QualityFirst => (
            MergeMethod::QualityFirst {
                threshold: args.quality_threshold,
            },
            "quality-first",
        ),
        Method::RelevanceFirst => (
            MergeMethod::RelevanceFirst {
                threshold: args.relevance_threshold,
            },
            "relevance-first",
        ),
        Method::Weighted => (
            MergeMethod::Weighted {
                quality_weight: args.quality_weight,
            },
            "weighted",
        ),
    }
}

/// `inhand rank --object O --task G --candidate ...`.
pub fn run(args: &RankArgs, backend: &mut Backend) -> Result<RankOutput, Failure> {
    let mut all;
    let args = match &args.candidates {
        None => args,
        Some(path) => {
            all = args.clone();
            all.candidate.extend(read_candidates(path)?);
            &all
        }
    };
    if args.candidate.len() > MAX_CANDIDATES {
        return Err(Failure::input(format!(
            "--candidate given {} times; at most {MAX_CANDIDATES}",
            args.candidate.len()
        ))
        .about("candidate"));
    }
    let (method, name) = merge_method(args);
    let candidates: Vec<Candidate> = args.candidate.iter().map(|c| c.candidate).collect();
    let request = RankRequest {
        object: args.object,
        task: args.task.grasp,
        candidates: &candidates,
        method,
    };
    if args.task.pose.is_some() || args.candidate.iter().any(|c| c.pose.is_some()) {
        return super::posed::rank(args, &request, name, backend).map(RankOutput::Posed);
    }
    Ok(RankOutput::Grasps(RankAnswer {
        object: args.object,
        task: args.task.grasp,
        method: name,
        ranked: backend.rank(&request)?,
    }))
}

/// The candidates of `--candidates FILE` (`-`: stdin).
fn read_candidates(path: &std::path::Path) -> Result<Vec<crate::args::PosedCandidate>, Failure> {
    let name = path.display();
    let text = if path.as_os_str() == "-" {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin(), &mut text)
            .map_err(|e| Failure::input(format!("--candidates -: reading stdin: {e}")).about("candidates"))?;
        text
    } else {
        std::fs::read_to_string(path)
            .map_err(|e| Failure::input(format!("--candidates {name}: {e}")).about("candidates"))?
    };
    crate::candidates::parse(&text)
        .map_err(|e| Failure::input(format!("--candidates {name}: {e}")).about("candidates"))
}

/// A ranking over grasps, or over grasps and poses.
#[derive(Debug, Clone, PartialEq)]
pub enum RankOutput {
    /// Candidates without poses.
    Grasps(RankAnswer),
    /// Candidates or a task with a pose.
    Posed(super::posed::PosedRanking),
}

impl Serialize for RankOutput {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            RankOutput::Grasps(r) => r.serialize(serializer),
            RankOutput::Posed(r) => r.serialize(serializer),
        }
    }
}

impl fmt::Display for RankOutput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RankOutput::Grasps(r) => r.fmt(f),
            RankOutput::Posed(r) => r.fmt(f),
        }
    }
}
