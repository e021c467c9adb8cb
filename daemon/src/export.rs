//! Reading another robot's `inhand export-model --json` for `inhandd --import`.
//!
//! The export must speak of the same grasp types and object classes (names and
//! members), and carries the robot's origin id, its sequence range and its own counts:
//! `"observed": {"<class>": [{"from": a, "to": b, "attempts": n, "successes": s}, ...]}`.

use crate::store::{Counts, Export};
use inhand_policies::Planner;
use serde_json::Value;

/// Parses and checks an export against this planner's taxonomy and objects.
pub fn parse(text: &str, planner: &Planner) -> Result<Export, String> {
    let doc: Value = serde_json::from_str(text).map_err(|e| format!("not a JSON export: {e}"))?;
    let grasps = doc["grasps"]
        .as_array()
        .ok_or("no \"grasps\" list: not an export-model document")?;
    let ours = planner.taxonomy().grasps();
    if grasps.len() != ours.len() {
        return Err(format!(
            "the export has {} grasp types, this daemon {}",
            grasps.len(),
            ours.len()
        ));
    }
    for (g, mine) in grasps.iter().zip(ours) {
        if g["id"].as_u64() != Some(u64::from(mine.id.0)) || g["name"].as_str() != Some(mine.name.as_str()) {
            return Err(format!(
                "grasp {} is {} in the export but '{}' here: another taxonomy",
                mine.id, g["name"], mine.name
            ));
        }
    }
    let objects = doc["objects"].as_array().ok_or("no \"objects\" list")?;
    let classes = planner.objects().classes();
    if objects.len() != classes.len() {
        return Err(format!(
            "the export has {} object classes, this daemon {}",
            objects.len(),
            classes.len()
        ));
    }
    for (o, mine) in objects.iter().zip(classes) {
        let members: Vec<&str> = o["members"]
            .as_array()
            .map(|m| m.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        if o["name"].as_str() != Some(mine.slug.as_str())
            || members != mine.members.iter().map(String::as_str).collect::<Vec<_>>()
        {
            return Err(format!(
                "object class {} differs from this daemon's '{}': another object set",
                o["name"], mine.slug
            ));
        }
    }
    let origin = doc["origin"]
        .as_str()
        .ok_or("no \"origin\": export it from a daemon or with --state-dir")?;
    let origin =
        u128::from_str_radix(origin, 16).map_err(|_| format!("origin '{origin}' is not 32 hex digits"))?;
    let first = doc["sequence"]["first"]
        .as_u64()
        .ok_or("no \"sequence\": {\"first\", \"last\"}")?;
    let last = doc["sequence"]["last"]
        .as_u64()
        .ok_or("no \"sequence\": {\"first\", \"last\"}")?;
    if first > last.max(1) {
        return Err(format!("sequence range {first}..{last} is empty or reversed"));
    }
    let observed = doc["observed"].as_object().ok_or("no \"observed\" counts")?;
    let mut counts = Counts::new();
    for (slug, list) in observed {
        let object = planner
            .objects()
            .classes()
            .iter()
            .position(|c| &c.slug == slug)
            .ok_or(format!("unknown object class '{slug}'"))?;
        for entry in list.as_array().ok_or(format!("observed.{slug} is not a list"))? {
            let field = |k: &str| {
                entry[k].as_u64().ok_or(format!(
                    "observed.{slug}: entry without a whole-number \"{k}\": {entry}"
                ))
            };
            let (from, to, attempts, successes) = (
                field("from")?,
                field("to")?,
                field("attempts")?,
                field("successes")?,
            );
            let n = ours.len() as u64;
            if from == 0 || to == 0 || from > n || to > n || from == to || successes > attempts {
                return Err(format!("observed.{slug}: entry out of range: {entry}"));
            }
            counts.insert((object as u8, from as u8, to as u8), (attempts, successes));
        }
    }
    Ok(Export {
        origin,
        first,
        last,
        counts,
    })
}
