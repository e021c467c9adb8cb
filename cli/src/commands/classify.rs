//! `inhand classify`: the object class of a cylinder.

use super::slug;
use crate::args::{ClassifyArgs, catalog};
use crate::backend::Backend;
use crate::output::Failure;
use indexmap::IndexMap;
use inhand_policies::Classification;
use serde::Serialize;
use std::fmt;

/// A classification.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassifyAnswer {
    diameter_mm: f64,
    length_mm: f64,
    classification: Classification,
}

impl ClassifyAnswer {
    fn posterior(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        catalog()
            .classes()
            .iter()
            .zip(&self.classification.posterior[..self.classification.count])
            .map(|(c, &p)| (c.slug.as_str(), p))
    }
}

#[derive(Serialize)]
struct ClassifyDocument {
    class: String,
    posterior: IndexMap<&'static str, f64>,
}

impl Serialize for ClassifyAnswer {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        ClassifyDocument {
            class: slug(self.classification.class),
            posterior: self.posterior().collect(),
        }
        .serialize(serializer)
    }
}

impl fmt::Display for ClassifyAnswer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = catalog()
            .class(self.classification.class)
            .map(|c| c.name.as_str())
            .unwrap_or("");
        writeln!(f, "cylinder {} x {} mm: {name}", self.diameter_mm, self.length_mm)?;
        for (slug, p) in self.posterior() {
            writeln!(f, "  {slug:<12} {p:>8.4}")?;
        }
        Ok(())
    }
}

/// `inhand classify --diameter-mm D --length-mm L`.
pub fn run(args: &ClassifyArgs, backend: &mut Backend) -> Result<ClassifyAnswer, Failure> {
    Ok(ClassifyAnswer {
        diameter_mm: args.diameter_mm,
        length_mm: args.length_mm,
        classification: backend.classify(args.diameter_mm, args.length_mm)?,
    })
}
