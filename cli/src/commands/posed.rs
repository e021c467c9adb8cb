//! `inhand plan` and `inhand rank` with `GRASP@POSE`: a plan over the augmented model
//! whose states are (grasp type, hand-object pose class), offline or from the
//! daemon's `posed-plan` service (`--exclude` and `--avoid` apply to the grasps in
//! every pose), and candidates in poses ranked by their posed plans.

use super::{grasp_label, object_name};
use crate::args::{PlanArgs, PolicyChoice, PosedGrasp, RankArgs};
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::{
    ActionLibrary, ObjectId, PlanRequest, PoseCatalog, PoseSet, PosedPlan, PosedRequest, PosedState,
    RankRequest, RankedCandidate,
};
use serde::Serialize;
use std::fmt;

/// The pose class `g` names (`--flag GRASP@POSE`) among `set`'s, if it names one.
pub(crate) fn pose_of(set: &PoseSet, g: &PosedGrasp, flag: &str) -> Result<Option<usize>, Failure> {
    g.pose
        .as_deref()
        .map(|name| {
            set.parse(name)
                .map_err(|e| Failure::input(format!("--{flag} {}: {e}", g.grasp.get())).about(flag))
        })
        .transpose()
}

/// A posed plan, with the names it was asked in.
#[derive(Debug, Clone, PartialEq)]
pub struct PosedAnswer {
    object: ObjectId,
    from: String,
    to: String,
    plan: PosedPlan,
    names: Vec<String>,
    horizon: usize,
    /// The k best distinct sequences, when asked.
    alternatives: Option<Vec<PosedPlan>>,
    /// Whose plan it is: the model's best sequence or the demonstrated policy's walk.
    policy: PolicyChoice,
}

#[derive(Serialize)]
struct Alternative {
    sequence: Vec<String>,
    probability: f64,
}

#[derive(Serialize)]
struct Step {
    from: String,
    to: String,
    p: f64,
    actions: Vec<String>,
}

#[derive(Serialize)]
struct Document<'a> {
    object: String,
    from: &'a str,
    to: &'a str,
    probability: f64,
    sequence: Vec<String>,
    steps: Vec<Step>,
    alternatives: Option<Vec<Alternative>>,
    poses: &'a [String],
    policy: &'a str,
}

impl PosedAnswer {
    fn label(&self, s: &PosedState) -> String {
        format!("{}@{}", s.grasp.get(), self.names[s.pose])
    }
}

impl Serialize for PosedAnswer {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let library = ActionLibrary::shipped();
        let states = &self.plan.states;
        Document {
            object: object_name(self.object),
            from: &self.from,
            to: &self.to,
            probability: self.plan.probability,
            sequence: states.iter().map(|s| self.label(s)).collect(),
            steps: states
                .windows(2)
                .zip(self.plan.step_p.iter().zip(&self.plan.actions))
                .map(|(w, (&p, a))| Step {
                    from: self.label(&w[0]),
                    to: self.label(&w[1]),
                    p,
                    actions: library.names(a).collect(),
                })
                .collect(),
            alternatives: self.alternatives.as_ref().map(|plans| {
                plans
                    .iter()
                    .map(|p| Alternative {
                        sequence: p.states.iter().map(|s| self.label(s)).collect(),
                        probability: p.probability,
                    })
                    .collect()
            }),
            poses: &self.names,
            policy: match self.policy {
                PolicyChoice::Model => "model",
                PolicyChoice::Demonstrated => "demonstrated",
            },
        }
        .serialize(serializer)
    }
}

impl fmt::Display for PosedAnswer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {} -> {} (pose classes: {})",
            object_name(self.object),
            self.from,
            self.to,
            self.names.join(", ")
        )?;
        if self.plan.states.is_empty() {
            return writeln!(
                f,
                "unreachable: no sequence with success probability above 0 within {} transitions",
                self.horizon
            );
        }
        let n = self.plan.step_p.len();
        writeln!(
            f,
            "success probability {:.4} in {n} transition{}",
            self.plan.probability,
            if n == 1 { "" } else { "s" }
        )?;
        let library = ActionLibrary::shipped();
        for (k, (w, (p, a))) in self
            .plan
            .states
            .windows(2)
            .zip(self.plan.step_p.iter().zip(&self.plan.actions))
            .enumerate()
        {
            let label = |s: &PosedState| format!("{}@{}", grasp_label(s.grasp), self.names[s.pose]);
            writeln!(
                f,
                "  {}. {:<34} -> {:<34} p = {:.3}  {}",
                k + 1,
                label(&w[0]),
                label(&w[1]),
                p,
                library.describe(a)
            )?;
        }
        if let Some(alternatives) = &self.alternatives {
            writeln!(f, "alternatives:")?;
            for (k, p) in alternatives.iter().enumerate() {
                let sequence: Vec<String> = p.states.iter().map(|s| self.label(s)).collect();
                writeln!(f, "  {}. {:.4}  {}", k + 1, p.probability, sequence.join(" -> "))?;
            }
        }
        if self.policy == PolicyChoice::Demonstrated {
            writeln!(
                f,
                "(the demonstrated policy's walk over grasps and poses; probabilities from the model)"
            )?;
        }
        Ok(())
    }
}

/// Plans from `from` to `to` over the object's augmented model.
pub fn run(
    args: &PlanArgs,
    object: ObjectId,
    from: &PosedGrasp,
    to: &PosedGrasp,
    backend: &mut Backend,
) -> Result<PosedAnswer, Failure> {
    let demonstrated = args.policy == PolicyChoice::Demonstrated;
    if demonstrated && args.alternatives.is_some() {
        return Err(Failure::input(
            "--alternatives ranks the model's sequences; the demonstrated policy gives one walk (use --policy model)",
        )
        .about("alternatives"));
    }
    let horizon = args.horizon.map_or(backend.horizon(), usize::from);
    let poses = PoseCatalog::shipped(backend.local().objects());
    let set = poses.of(object).clone();
    let from_pose = pose_of(&set, from, "from")?;
    let target = pose_of(&set, to, "to")?;
    let request = PosedRequest::new(
        PlanRequest {
            object,
            from: from.grasp,
            to: to.grasp,
            excluded: &args.exclude,
            avoided: &args.avoid,
            horizon: args.horizon.map(usize::from),
        },
        from_pose,
        target,
    );
    let (start, plan) = backend.plan_posed(&request, demonstrated)?;
    let alternatives = match args.alternatives {
        Some(k) => Some(backend.posed_alternatives(&request, usize::from(k))?),
        None => None,
    };
    let names = set.names().to_vec();
    Ok(PosedAnswer {
        object,
        from: format!("{}@{}", from.grasp.get(), names[start.pose]),
        to: match target {
            Some(k) => format!("{}@{}", to.grasp.get(), names[k]),
            None => to.grasp.get().to_string(),
        },
        plan,
        names,
        horizon,
        alternatives,
        policy: args.policy,
    })
}

/// Candidates in poses ranked for a task in a pose (or any), best first.
#[derive(Debug, Clone, PartialEq)]
pub struct PosedRanking {
    object: ObjectId,
    task: String,
    method: &'static str,
    names: Vec<String>,
    ranked: Vec<(RankedCandidate, PosedState, PosedPlan)>,
}

#[derive(Serialize)]
struct RankEntry {
    candidate: String,
    grasp: u8,
    pose: String,
    quality: Option<f64>,
    relevance: f64,
    sequence: Vec<String>,
    selected: bool,
    score: f64,
    id: Option<u64>,
}

#[derive(Serialize)]
struct RankDocument<'a> {
    object: String,
    task: &'a str,
    method: &'static str,
    poses: &'a [String],
    ranked: Vec<RankEntry>,
}

impl PosedRanking {
    fn label(&self, s: &PosedState) -> String {
        format!("{}@{}", s.grasp.get(), self.names[s.pose])
    }
}

impl Serialize for PosedRanking {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        RankDocument {
            object: object_name(self.object),
            task: &self.task,
            method: self.method,
            poses: &self.names,
            ranked: self
                .ranked
                .iter()
                .map(|(r, s, plan)| RankEntry {
                    candidate: self.label(s),
                    grasp: s.grasp.get(),
                    pose: self.names[s.pose].clone(),
                    quality: r.candidate.quality,
                    relevance: r.relevance,
                    sequence: plan.states.iter().map(|s| self.label(s)).collect(),
                    selected: r.selected,
                    score: r.score,
                    id: r.candidate.id,
                })
                .collect(),
        }
        .serialize(serializer)
    }
}

impl fmt::Display for PosedRanking {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: task {} ({}; pose classes: {})",
            object_name(self.object),
            self.task,
            self.method,
            self.names.join(", ")
        )?;
        writeln!(
            f,
            "{:>4}  {:<20} {:>7} {:>9} {:>7} {:>8} {:>6}  sequence",
            "rank", "candidate", "quality", "relevance", "score", "selected", "id"
        )?;
        for (k, (r, s, plan)) in self.ranked.iter().enumerate() {
            let sequence: Vec<String> = plan.states.iter().map(|s| self.label(s)).collect();
            let sequence = if sequence.is_empty() {
                "unreachable".to_string()
            } else {
                sequence.join(" -> ")
            };
            super::write_row(f, k, &self.label(s), 20, r, &sequence)?;
        }
        Ok(())
    }
}

/// `inhand rank` with a pose on the task or a candidate: the candidates' relevance is
/// their posed plan's probability (`Backend::rank_posed`), merged with quality as
/// without poses.
pub fn rank(
    args: &RankArgs,
    request: &RankRequest<'_>,
    method: &'static str,
    backend: &mut Backend,
) -> Result<PosedRanking, Failure> {
    let poses = PoseCatalog::shipped(backend.local().objects());
    let set = poses.of(request.object).clone();
    let parse = |name: &str, flag: &str, grasp: u8| {
        set.parse(name)
            .map_err(|e| Failure::input(format!("--{flag} {grasp}: {e}")).about(flag))
    };
    let to_pose = args
        .task
        .pose
        .as_deref()
        .map(|p| parse(p, "task", args.task.grasp.get()))
        .transpose()?;
    let candidate_poses = args
        .candidate
        .iter()
        .map(|c| match &c.pose {
            Some(p) => parse(p, "candidate", c.candidate.grasp.get()),
            None => Ok(set.default_pose()),
        })
        .collect::<Result<Vec<usize>, Failure>>()?;
    let ranked = backend.rank_posed(request, &candidate_poses, to_pose)?;
    let names = set.names().to_vec();
    Ok(PosedRanking {
        object: request.object,
        task: match to_pose {
            Some(k) => format!("{}@{}", request.task.get(), names[k]),
            None => request.task.get().to_string(),
        },
        method,
        names,
        ranked: ranked
            .into_iter()
            .map(|(r, plan)| {
                let state = PosedState {
                    grasp: r.candidate.grasp,
                    pose: candidate_poses[r.index],
                };
                (r, state, plan)
            })
            .collect(),
    })
}
