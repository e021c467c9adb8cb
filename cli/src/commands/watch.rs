//! `inhand watch` and `inhand stats --watch`: the daemon's model updates
//! (`P/model-updates`) printed as they come, one line (or one JSON line) each.

use crate::args::WatchArgs;
use crate::backend::Backend;
use crate::output::{Failure, print};
use inhand_schemas::WireModelUpdate;
use serde::Serialize;
use std::fmt;
use std::time::{Duration, Instant};

/// One model update, as printed.
#[derive(Debug, Serialize)]
pub struct Update {
    generation: u64,
    previous_generation: u64,
    /// The changed object classes' slugs.
    changed: Vec<String>,
    events: u64,
    events_folded: u64,
    imports: u64,
    model_fingerprint: String,
    published_unix_ns: u64,
}

impl From<&WireModelUpdate> for Update {
    fn from(u: &WireModelUpdate) -> Update {
        Update {
            generation: u.generation,
            previous_generation: u.previous_generation,
            changed: u
                .changed_objects()
                .map(|i| super::object_name(inhand_policies::ObjectId(i as u32)))
                .collect(),
            events: u.events,
            events_folded: u.events_folded,
            imports: u.imports,
            model_fingerprint: format!("{:016x}", u.model_fingerprint),
            published_unix_ns: u.published_unix_ns,
        }
    }
}

impl fmt::Display for Update {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let changed = if self.changed.is_empty() {
            "no object".to_string()
        } else {
            self.changed.join(", ")
        };
        write!(
            f,
            "generation {} (after {}): {changed} changed; {} events",
            self.generation, self.previous_generation, self.events
        )?;
        if self.imports > 0 {
            write!(f, ", {} imports", self.imports)?;
        }
        writeln!(
            f,
            " ({} folded since start), fingerprint {}",
            self.events_folded, self.model_fingerprint
        )
    }
}

/// Prints updates until `--count` of them or `--for-s` seconds; with `stats`, the
/// daemon's statistics once at start and again after each update.
pub fn run(args: &WatchArgs, backend: &mut Backend, json: bool, stats: bool) -> Result<u8, Failure> {
    let updates = match &*backend {
        Backend::Daemon { client, .. } => client
            .subscribe_updates()
            .map_err(|e| Failure::unreachable(e.to_string()))?,
        Backend::Offline { .. } => {
            return Err(Failure::input(
                "watching needs the daemon: an offline model does not change (drop --offline)",
            ));
        }
    };
    let deadline = args.for_s.map(|s| Instant::now() + Duration::from_secs_f64(s));
    // Only what changes from now on: the generation served when the watch began.
    let mut last = if stats {
        let now = super::stats::run(backend)?;
        print(&now, json)?;
        now.generation()
    } else {
        backend.stats()?.0
    };
    let mut seen = 0u64;
    while args.count.is_none_or(|n| seen < n) {
        let wait = match deadline {
            Some(d) => match d.checked_duration_since(Instant::now()) {
                Some(left) => left.min(Duration::from_secs(1)),
                None => break,
            },
            None => Duration::from_secs(1),
        };
        let Some(update) = updates.next(wait).map_err(crate::backend::call_failure)? else {
            continue;
        };
        // History 1 hands a new subscriber the latest update, possibly one the
        // generation read at start already includes.
        if update.generation <= last {
            continue;
        }
        last = update.generation;
        seen += 1;
        if stats {
            print(&super::stats::run(backend)?, json)?;
        } else {
            print(&Update::from(&update), json)?;
        }
    }
    Ok(0)
}
