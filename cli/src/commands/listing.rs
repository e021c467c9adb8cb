//! `inhand grasps` and `inhand objects`: the taxonomy and the object classes.

use crate::args::{catalog, taxonomy};
use inhand_policies::{Grasp, GraspId, ObjectClass};
use serde::Serialize;
use std::fmt;

fn lower(d: &dyn fmt::Debug) -> String {
    format!("{d:?}").to_lowercase()
}

/// The grasp taxonomy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Grasps;

#[derive(Serialize)]
struct GraspEntry<'a> {
    id: GraspId,
    name: &'a str,
    slug: &'a str,
    #[serde(rename = "type")]
    kind: String,
    opposition: String,
    thumb: String,
    vf1: String,
    vf2: String,
    vf3: Option<String>,
}

impl<'a> From<&'a Grasp> for GraspEntry<'a> {
    fn from(g: &'a Grasp) -> GraspEntry<'a> {
        GraspEntry {
            id: g.id,
            name: &g.name,
            slug: &g.slug,
            kind: lower(&g.kind),
            opposition: lower(&g.opposition),
            thumb: lower(&g.thumb),
            vf1: g.vf1.to_string(),
            vf2: g.vf2.to_string(),
            vf3: g.vf3.map(|v| v.to_string()),
        }
    }
}

#[derive(Serialize)]
struct GraspsDocument<'a> {
    grasps: Vec<GraspEntry<'a>>,
    failure_state: &'static str,
}

impl Serialize for Grasps {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        GraspsDocument {
            grasps: taxonomy().grasps().iter().map(GraspEntry::from).collect(),
            failure_state: "phi",
        }
        .serialize(serializer)
    }
}

impl fmt::Display for Grasps {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:>2}  {:<23} {:<24} {:<12} {:<10} {:<9} {:<4} {:<4} vf3",
            "id", "name", "slug", "type", "opposition", "thumb", "vf1", "vf2"
        )?;
        for g in taxonomy().grasps().iter().map(GraspEntry::from) {
            writeln!(
                f,
                "{:>2}  {:<23} {:<24} {:<12} {:<10} {:<9} {:<4} {:<4} {}",
                g.id,
                g.name,
                g.slug,
                g.kind,
                g.opposition,
                g.thumb,
                g.vf1,
                g.vf2,
                g.vf3.unwrap_or_default()
            )?;
        }
        writeln!(
            f,
            "plus the failure state (phi): absorbing, reached when a transition fails"
        )
    }
}

/// The objects (name, class, cylinder), then the object classes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Objects;

#[derive(Serialize)]
struct KnownObjectEntry<'a> {
    id: u32,
    name: &'a str,
    class: &'a str,
    diameter_mm: f64,
    length_mm: f64,
}

#[derive(Serialize)]
struct Moments {
    mean: f64,
    variance: f64,
}

#[derive(Serialize)]
struct ObjectEntry<'a> {
    name: &'a str,
    title: &'a str,
    members: &'a [String],
    compatible: Vec<GraspId>,
    diameter_mm: Moments,
    length_mm: Moments,
}

impl<'a> From<&'a ObjectClass> for ObjectEntry<'a> {
    fn from(c: &'a ObjectClass) -> ObjectEntry<'a> {
        ObjectEntry {
            name: &c.slug,
            title: &c.name,
            members: &c.members,
            compatible: c.compatible_grasps(),
            diameter_mm: Moments {
                mean: c.diameter_mm.mean,
                variance: c.diameter_mm.variance,
            },
            length_mm: Moments {
                mean: c.length_mm.mean,
                variance: c.length_mm.variance,
            },
        }
    }
}

#[derive(Serialize)]
struct ObjectsDocument<'a> {
    objects: Vec<KnownObjectEntry<'a>>,
    classes: Vec<ObjectEntry<'a>>,
}

/// The slug of an object's class.
fn class_slug(class: inhand_policies::ClassId) -> &'static str {
    catalog().class(class).map_or("", |c| c.slug.as_str())
}

impl Serialize for Objects {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        ObjectsDocument {
            objects: catalog()
                .objects()
                .iter()
                .enumerate()
                .map(|(m, o)| KnownObjectEntry {
                    id: m as u32,
                    name: &o.name,
                    class: class_slug(o.class),
                    diameter_mm: o.diameter_mm,
                    length_mm: o.length_mm,
                })
                .collect(),
            classes: catalog().classes().iter().map(ObjectEntry::from).collect(),
        }
        .serialize(serializer)
    }
}

impl fmt::Display for Objects {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:>3}  {:<15} {:<11} {:>11} {:>9}",
            "id", "object", "class", "diameter mm", "length mm"
        )?;
        for (m, o) in catalog().objects().iter().enumerate() {
            writeln!(
                f,
                "{:>3}  {:<15} {:<11} {:>11} {:>9}",
                m,
                o.name,
                class_slug(o.class),
                o.diameter_mm,
                o.length_mm
            )?;
        }
        writeln!(f, "\nclasses:")?;
        for c in catalog().classes() {
            let grasps: Vec<String> = c.compatible_grasps().iter().map(|g| g.to_string()).collect();
            writeln!(
                f,
                "{:<11} {}\n            members: {}\n            grasps: {}",
                c.slug,
                c.name,
                c.members.join(", "),
                grasps.join(" ")
            )?;
        }
        Ok(())
    }
}
