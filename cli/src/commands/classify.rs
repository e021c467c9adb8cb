//! `inhand classify`: the object class of a cylinder, given or fitted to a point cloud.

use crate::args::{ClassifyArgs, CloudUnits, catalog};
use crate::backend::Backend;
use crate::output::Failure;
use indexmap::IndexMap;
use inhand_cloud::{CylinderFit, read_points};
use inhand_policies::Classification;
use serde::Serialize;
use std::fmt;

/// A classification, and the cylinder fitted when it came from a cloud.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassifyAnswer {
    diameter_mm: f64,
    length_mm: f64,
    classification: Classification,
    fit: Option<(CylinderFit, usize)>,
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
    fit: Option<FitDocument>,
}

#[derive(Serialize)]
struct FitDocument {
    method: &'static str,
    points: usize,
    diameter_mm: f64,
    length_mm: f64,
    axis: [f64; 3],
    centre_mm: [f64; 3],
    rms_mm: f64,
    inlier_fraction: f64,
    arc_degrees: f64,
}

impl Serialize for ClassifyAnswer {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        ClassifyDocument {
            class: catalog()
                .class(self.classification.class)
                .map(|c| c.slug.clone())
                .unwrap_or_default(),
            posterior: self.posterior().collect(),
            fit: self.fit.map(|(f, points)| FitDocument {
                method: f.method.name(),
                points,
                diameter_mm: f.diameter_mm,
                length_mm: f.length_mm,
                axis: f.axis,
                centre_mm: f.centre,
                rms_mm: f.rms_mm,
                inlier_fraction: f.inlier_fraction,
                arc_degrees: f.arc_degrees,
            }),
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
        if let Some((fit, points)) = &self.fit {
            writeln!(
                f,
                "{points} points: {} {:.1} x {:.1} mm (RMS {:.2} mm, {:.0}% inliers, {:.0} degrees of arc)",
                fit.method.name(),
                fit.diameter_mm,
                fit.length_mm,
                fit.rms_mm,
                100.0 * fit.inlier_fraction,
                fit.arc_degrees
            )?;
            writeln!(
                f,
                "cylinder {:.1} x {:.1} mm: {name}",
                self.diameter_mm, self.length_mm
            )?;
        } else {
            writeln!(f, "cylinder {} x {} mm: {name}", self.diameter_mm, self.length_mm)?;
        }
        for (slug, p) in self.posterior() {
            writeln!(f, "  {slug:<12} {p:>8.4}")?;
        }
        Ok(())
    }
}

/// `inhand classify --diameter-mm D --length-mm L`, or `--cloud FILE`: the cloud is
/// fitted and classified in this process or by the daemon's classify-cloud service
/// (the same function).
pub fn run(args: &ClassifyArgs, backend: &mut Backend) -> Result<ClassifyAnswer, Failure> {
    let (diameter_mm, length_mm, fit) = match (&args.cloud, args.diameter_mm, args.length_mm) {
        (Some(path), _, _) => {
            let shown = path.display();
            let bytes = std::fs::read(path)
                .map_err(|e| Failure::input(format!("cannot read {shown}: {e}")).about("cloud"))?;
            let scale = match args.units {
                CloudUnits::M => 1000.0,
                CloudUnits::Mm => 1.0,
            };
            let points = read_points(&bytes, scale)
                .map_err(|e| Failure::input(format!("{shown}, {e}")).about("cloud"))?;
            let (fit, classification) = backend.classify_cloud(&points).map_err(|mut e| {
                e.message = format!("{shown}: {}", e.message);
                e
            })?;
            return Ok(ClassifyAnswer {
                diameter_mm: fit.diameter_mm,
                length_mm: fit.length_mm,
                classification,
                fit: Some((fit, points.len())),
            });
        }
        (None, Some(d), Some(l)) => (d, l, None),
        _ => {
            return Err(Failure::input("give --diameter-mm and --length-mm, or --cloud FILE").about("cloud"));
        }
    };
    Ok(ClassifyAnswer {
        diameter_mm,
        length_mm,
        classification: backend.classify(diameter_mm, length_mm)?,
        fit,
    })
}
