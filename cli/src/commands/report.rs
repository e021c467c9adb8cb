//! `inhand report`: an executed transition, for the daemon's learner.

use super::slug;
use crate::args::ReportArgs;
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::{GraspId, Outcome};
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
}

impl fmt::Display for Reported {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "accepted: folded into model generation {}", self.generation)
    }
}

/// `inhand report --object O --from A --to B (--success|--failure)`.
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
    Ok(Reported {
        accepted: true,
        generation: backend.report(outcome)?,
        object: slug(args.object),
        from: args.from,
        to: args.to,
        success: args.success,
    })
}
