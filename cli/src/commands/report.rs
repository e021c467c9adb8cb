//! `inhand report`: an executed transition, for the daemon's learner.

use super::slug;
use crate::args::ReportArgs;
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::{ActionLibrary, GraspId, Outcome};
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
}

impl fmt::Display for Reported {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "accepted: folded into model generation {}", self.generation)
    }
}

/// `inhand report --object O --from A --to B (--success|--failure) [--actions A,B]`.
pub fn run(args: &ReportArgs, backend: &mut Backend) -> Result<Reported, Failure> {
    let outcome = Outcome {
        object: args.object,
        from: args.from,
        to: args.to,
        success: args.success,
    };
    // Checked here first so a stay or a grasp the class cannot hold is named in words,
    // in either mode (the daemon refuses both as well).
    backend.local().check_outcome(outcome).map_err(Failure::refused)?;
    if let Some(actions) = &args.actions {
        backend
            .local()
            .find_candidate(outcome, actions)
            .map_err(|e| Failure::input(format!("--actions: {e}")).about("actions"))?;
    }
    let library = ActionLibrary::shipped();
    Ok(Reported {
        accepted: true,
        generation: backend.report(outcome, args.actions)?,
        actions: args.actions.map(|s| library.names(&s).collect()),
        object: slug(args.object),
        from: args.from,
        to: args.to,
        success: args.success,
    })
}
