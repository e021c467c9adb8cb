//! `inhand report`: an executed transition, for the daemon's learner.

use super::posed::pose_of;
use super::slug;
use crate::args::ReportArgs;
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::{ActionLibrary, FoldError, GraspId, Outcome, PoseCatalog};
use inhand_schemas::ReportedOutcome;
use serde::Serialize;
use std::fmt;

/// The acknowledgement, echoing what was reported.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Reported {
    accepted: bool,
    generation: u64,
    object: String,
    from: GraspId,
    to: GraspId,
    success: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    actions: Option<Vec<String>>,
    /// The pose classes before and after, when named.
    #[serde(skip_serializing_if = "Option::is_none")]
    from_pose: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    to_pose: Option<String>,
}

impl fmt::Display for Reported {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "accepted: folded into model generation {}", self.generation)
    }
}

/// `inhand report --object O --from A[@POSE] --to B[@POSE] (--success|--failure)
/// [--actions A,B]`.
pub fn run(args: &ReportArgs, backend: &mut Backend) -> Result<Reported, Failure> {
    let outcome = Outcome {
        object: args.object,
        from: args.from.grasp,
        to: args.to.grasp,
        success: args.success,
    };
    let poses = PoseCatalog::shipped(backend.local().objects());
    let set = poses.of(args.object);
    let named = (pose_of(set, &args.from, "from")?, pose_of(set, &args.to, "to")?);
    let rotation = outcome.from == outcome.to;
    // A grasp change keeps its pose class: one named end names both.
    let pair = match named {
        (None, None) => None,
        (Some(a), Some(b)) => Some((a, b)),
        (Some(a), None) | (None, Some(a)) if !rotation => Some((a, a)),
        _ => return Err(Failure::refused(FoldError::RotationPoses(outcome.from))),
    };
    let reported = ReportedOutcome {
        outcome,
        actions: args.actions,
        poses: pair,
    };
    // Checked here first so a stay, a grasp the class cannot hold or a bad pair of
    // poses is named in words, in either mode (the daemon refuses them as well).
    reported
        .check(backend.local().catalog_size())
        .map_err(Failure::refused)?;
    if rotation && pair.is_some() {
        let class = backend.local().objects().class(outcome.object);
        if class.is_some_and(|c| !c.is_compatible(outcome.from)) {
            return Err(Failure::refused(FoldError::FromNotHeld {
                object: outcome.object,
                grasp: outcome.from,
            }));
        }
    } else {
        backend.local().check_outcome(outcome).map_err(Failure::refused)?;
        if let Some(actions) = &args.actions {
            backend
                .local()
                .find_candidate(outcome, actions)
                .map_err(|e| Failure::input(format!("--actions: {e}")).about("actions"))?;
        }
    }
    let library = ActionLibrary::shipped();
    let name = |k: usize| set.names()[k].clone();
    Ok(Reported {
        accepted: true,
        generation: backend.report(reported)?,
        actions: args.actions.map(|s| library.names(&s).collect()),
        object: slug(args.object),
        from: outcome.from,
        to: outcome.to,
        success: args.success,
        from_pose: pair.map(|(a, _)| name(a)),
        to_pose: pair.map(|(_, b)| name(b)),
    })
}
