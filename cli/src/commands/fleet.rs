//! `inhand fleet`: the robots the fleet bridge beside the daemon sees, their last
//! published sequence number, and how far behind this robot's model is of each.

use crate::backend::Backend;
use crate::commands::stats::ago;
use crate::output::Failure;
use serde::Serialize;
use std::fmt;

/// One robot of the fleet, as printed.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct FleetRow {
    /// Its robot name.
    pub name: String,
    /// Its origin id, hex.
    pub origin: String,
    /// This robot itself.
    pub own: bool,
    /// Its liveliness token is present.
    pub present: bool,
    /// The last sequence number of its latest export the bridge received.
    pub published_last: u64,
    /// The last sequence number of it this daemon holds (its own last for itself).
    pub imported_last: u64,
    /// Sequence numbers published but not yet in this daemon's model.
    pub behind: u64,
    /// When the bridge last heard from it, ns since the epoch (null: never).
    pub seen_unix_ns: Option<u64>,
}

/// The fleet, this robot first.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(transparent)]
pub struct Fleet(pub Vec<FleetRow>);

impl fmt::Display for Fleet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:<16} {:<32} {:<8} {:>10} {:>10} {:>7}  heard",
            "robot", "origin", "present", "published", "imported", "behind"
        )?;
        for r in &self.0 {
            let name = if r.own {
                format!("{} (this)", r.name)
            } else {
                r.name.clone()
            };
            let heard = r.seen_unix_ns.map_or_else(|| "never".to_string(), ago);
            writeln!(
                f,
                "{:<16} {:<32} {:<8} {:>10} {:>10} {:>7}  {heard}",
                name,
                r.origin,
                if r.present { "yes" } else { "no" },
                r.published_last,
                r.imported_last,
                r.behind
            )?;
        }
        Ok(())
    }
}

/// `inhand fleet`.
pub fn run(backend: &mut Backend) -> Result<Fleet, Failure> {
    let peers = backend.fleet()?;
    let imports = backend.imports()?;
    let rows = peers
        .into_iter()
        .map(|p| {
            let imported_last = if p.own {
                p.published_last
            } else {
                imports
                    .iter()
                    .find(|o| o.origin == p.origin)
                    .map_or(0, |o| o.last)
            };
            FleetRow {
                name: p.name,
                origin: format!("{:032x}", p.origin),
                own: p.own,
                present: p.present,
                published_last: p.published_last,
                imported_last,
                behind: p.published_last.saturating_sub(imported_last),
                seen_unix_ns: (p.seen_unix_ns > 0).then_some(p.seen_unix_ns),
            }
        })
        .collect();
    Ok(Fleet(rows))
}
