//! `inhand demonstrate`: a human demonstration, for the daemon's learner.

use super::object_name;
use crate::args::DemonstrateArgs;
use crate::backend::Backend;
use crate::output::Failure;
use inhand_policies::GraspId;
use serde::Serialize;
use std::fmt;

/// The acknowledgement, echoing what was demonstrated.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Demonstrated {
    accepted: bool,
    generation: u64,
    object: String,
    sequence: Vec<GraspId>,
    transitions: usize,
}

impl fmt::Display for Demonstrated {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "accepted: {} transitions of {} counted into generation {}",
            self.transitions, self.object, self.generation
        )
    }
}

/// `inhand demonstrate --object O --sequence G,G,...`.
pub fn run(args: &DemonstrateArgs, backend: &mut Backend) -> Result<Demonstrated, Failure> {
    let sequence = &args.sequence.0;
    Ok(Demonstrated {
        accepted: true,
        generation: backend.demonstrate(args.object, sequence)?,
        object: object_name(args.object),
        sequence: sequence.clone(),
        transitions: sequence.len() - 1,
    })
}
