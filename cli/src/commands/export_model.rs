//! `inhand export-model`: the model document (grasps, object classes, every transition
//! probability, and, from a robot's state, its own counts), which another robot imports
//! with `inhandd --import`.

use crate::args::taxonomy;
use crate::backend::Backend;
use crate::model_view::document;
use crate::output::Failure;
use inhand_state::ModelDocument;
use serde::Serialize;
use std::fmt;

/// The model document: compact JSON with `--json`, indented JSON otherwise.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Export(ModelDocument);

impl fmt::Display for Export {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let text = serde_json::to_string_pretty(&self.0).map_err(|_| fmt::Error)?;
        writeln!(f, "{text}")
    }
}

/// `inhand export-model`.
pub fn run(backend: &mut Backend) -> Result<Export, Failure> {
    let model = backend.model()?;
    Ok(Export(document(taxonomy(), backend.local().objects(), &model)))
}
