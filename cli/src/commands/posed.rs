//! `inhand plan` with `GRASP@POSE`: a plan over the augmented model whose states are
//! (grasp type, hand-object pose class), offline or from the daemon's `posed-plan`
//! service; `--exclude` and `--avoid` apply to the grasps in every pose.

use super::{grasp_label, slug};
use crate::args::{PlanArgs, PolicyChoice, PosedGrasp};
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::{
    ActionLibrary, ObjectId, PlanRequest, PoseCatalog, PosedPlan, PosedRequest, PosedState,
};
use serde::Serialize;
use std::fmt;

/// A posed plan, with the names it was asked in.
#[derive(Debug, Clone, PartialEq)]
pub struct PosedAnswer {
    object: ObjectId,
    from: String,
    to: String,
    plan: PosedPlan,
    names: Vec<String>,
    horizon: usize,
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
            object: slug(self.object),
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
            poses: &self.names,
            policy: "model",
        }
        .serialize(serializer)
    }
}

impl fmt::Display for PosedAnswer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {} -> {} (pose classes: {})",
            slug(self.object),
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
    let unsupported = |flag: &str| {
        Failure::input(format!(
            "--{flag} with GRASP@POSE: alternatives and the demonstrated policy over poses are not served yet; plan without --{flag}"
        ))
        .about(flag)
    };
    if args.alternatives.is_some() {
        return Err(unsupported("alternatives"));
    }
    if args.policy == PolicyChoice::Demonstrated {
        return Err(unsupported("policy"));
    }
    let horizon = args.horizon.map_or(backend.horizon(), usize::from);
    let poses = PoseCatalog::shipped(backend.local().objects());
    let set = poses.of(object).clone();
    let pose = |g: &PosedGrasp, flag: &str| {
        g.pose
            .as_deref()
            .map(|name| {
                set.parse(name)
                    .map_err(|e| Failure::input(format!("--{flag} {}: {e}", g.grasp.get())).about(flag))
            })
            .transpose()
    };
    let from_pose = pose(from, "from")?;
    let target = pose(to, "to")?;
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
    let (start, plan) = backend.plan_posed(&request)?;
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
    })
}
