//! Fleet learning over Zenoh: this robot's own counts are published under
//! `KEY/<origin>` when they change and answered there to anyone who asks; the other
//! robots' counts, received by subscription, by asking every peer at start, when a
//! peer (re)appears and every resync interval, are handed to the daemon's import
//! endpoint, which logs them and adds only what is new. A liveliness token at
//! `KEY/<origin>` says the robot is present.
//!
//! What travels is counts, never raw events: an export of the robot's own trials,
//! cumulative up to a sequence number of its log (the content of `inhand
//! export-model`'s origin, sequence and counts), as one JSON document
//! ([`FleetExport`]). Counts per origin only grow and the daemon takes an export only
//! when it is newer than what it holds, so deliveries may repeat, come late or out of
//! order, and every robot still converges on the same model.

use crate::config::FleetConfig;
use crate::daemon::DaemonLink;
use inhand_client::prelude::ModelExport;
use inhand_schemas::{GRASPS, MODEL_CELLS, WireImportRequest};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime};
use zenoh::Session;
use zenoh::sample::SampleKind;

/// The format tag of [`FleetExport`].
pub const FORMAT: &str = "inhand-fleet-export/1";

/// One robot's own counts as the fleet carries them.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetExport {
    /// [`FORMAT`].
    pub format: String,
    /// The robot's name.
    pub robot: String,
    /// Its origin id, 32 hex digits.
    pub origin: String,
    /// The first sequence number of its log the counts cover.
    pub first: u64,
    /// The last (the counts are cumulative up to it).
    pub last: u64,
    /// Fingerprint of its taxonomy and object classes, 16 hex digits: counts of another
    /// catalog mean other things, and a daemon refuses them.
    pub catalog_fingerprint: String,
    /// Object classes in its catalog.
    pub object_count: u32,
    /// `[object, from, to, attempts, successes]` per transition it tried: object class
    /// index, grasp ids 1-33.
    pub counts: Vec<[u64; 5]>,
}

/// Why a received document was not used.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ExportError {
    /// Not JSON of this shape.
    #[error("not a fleet export: {0}")]
    Shape(String),
    /// Another format version.
    #[error("format {0:?} is not {FORMAT}")]
    Format(String),
    /// A bad id.
    #[error("{0}")]
    Field(String),
}

impl FleetExport {
    /// This robot's own counts from its daemon's model.
    pub fn of(robot: &str, model: &ModelExport) -> FleetExport {
        let size = model.size();
        let mut counts = Vec::new();
        for (cell, (&a, &s)) in model.own_attempts.iter().zip(&model.own_successes).enumerate() {
            if a > 0 {
                let (object, from, to) = inhand_schemas::cell_of(cell);
                counts.push([
                    u64::from(object.0),
                    u64::from(from.get()),
                    u64::from(to.get()),
                    u64::from(a),
                    u64::from(s),
                ]);
            }
        }
        FleetExport {
            format: FORMAT.into(),
            robot: robot.into(),
            origin: format!("{:032x}", model.source.origin),
            first: 1,
            last: model.source.last_sequence,
            catalog_fingerprint: format!("{:016x}", model.source.catalog_fingerprint),
            object_count: size.objects as u32,
            counts,
        }
    }

    /// Parses a received document.
    pub fn parse(bytes: &[u8]) -> Result<FleetExport, ExportError> {
        let e: FleetExport = serde_json::from_slice(bytes).map_err(|e| ExportError::Shape(e.to_string()))?;
        if e.format != FORMAT {
            return Err(ExportError::Format(e.format));
        }
        e.origin_id()?;
        e.fingerprint()?;
        Ok(e)
    }

    /// The origin id.
    pub fn origin_id(&self) -> Result<u128, ExportError> {
        u128::from_str_radix(&self.origin, 16)
            .ok()
            .filter(|_| self.origin.len() == 32)
            .ok_or_else(|| ExportError::Field(format!("origin {:?} is not 32 hex digits", self.origin)))
    }

    fn fingerprint(&self) -> Result<u64, ExportError> {
        u64::from_str_radix(&self.catalog_fingerprint, 16).map_err(|_| {
            ExportError::Field(format!(
                "catalog_fingerprint {:?} is not 16 hex digits",
                self.catalog_fingerprint
            ))
        })
    }

    /// The import request a daemon takes (it checks every value again).
    pub fn import_request(&self) -> Result<Box<WireImportRequest>, ExportError> {
        let origin = self.origin_id()?;
        let mut r: Box<WireImportRequest> = bytemuck::zeroed_box();
        r.origin_hi = (origin >> 64) as u64;
        r.origin_lo = origin as u64;
        r.first = self.first;
        r.last = self.last;
        r.catalog_fingerprint = self.fingerprint()?;
        r.object_count = self.object_count;
        r.grasp_count = GRASPS as u32;
        for (i, &[object, from, to, attempts, successes]) in self.counts.iter().enumerate() {
            let cell = usize::try_from(object)
                .ok()
                .zip(usize::try_from(from).ok().filter(|g| (1..=GRASPS).contains(g)))
                .zip(usize::try_from(to).ok().filter(|g| (1..=GRASPS).contains(g)))
                .map(|((o, f), t)| (o * GRASPS + f - 1) * GRASPS + t - 1)
                .filter(|&c| c < MODEL_CELLS)
                .ok_or_else(|| {
                    ExportError::Field(format!(
                        "counts entry {i}: [{object}, {from}, {to}] is not a transition"
                    ))
                })?;
            r.attempts[cell] = attempts;
            r.successes[cell] = successes;
        }
        Ok(r)
    }
}

/// What the bridge knows of one robot.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Peer {
    /// Its name, from its latest export ("" before one arrived).
    pub name: String,
    /// The last sequence number of its latest export received.
    pub published_last: u64,
    /// When it was last heard from, ns since the epoch.
    pub seen_unix_ns: u64,
    /// Its liveliness token is present.
    pub present: bool,
}

/// This robot and the others, as `P/fleet` answers them.
#[derive(Debug, Default)]
pub struct FleetView {
    /// This robot's origin (once read from the daemon), and what it published last.
    pub own: Option<(u128, Peer)>,
    /// The others, by origin.
    pub peers: BTreeMap<u128, Peer>,
    /// The daemon's generation as last read.
    pub generation: u64,
}

/// Shared between the Zenoh tasks and the `P/fleet` server.
pub type SharedView = Arc<Mutex<FleetView>>;

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// Runs the fleet until `stop` fires: publishes, answers, subscribes, imports.
pub async fn run(
    session: Session,
    config: FleetConfig,
    robot: String,
    daemon: DaemonLink,
    view: SharedView,
    mut stop: tokio::sync::watch::Receiver<bool>,
) -> Result<(), zenoh::Error> {
    let all = format!("{}/*", config.key);
    let subscriber = session.declare_subscriber(&all).await?;
    let presence = session
        .liveliness()
        .declare_subscriber(&all)
        .history(true)
        .await?;
    let latest: Arc<Mutex<Option<Vec<u8>>>> = Arc::new(Mutex::new(None));
    let mut own: Option<u128> = None;
    let mut queryable = None;
    let mut token = None;
    let mut published: Option<(u64, Vec<[u64; 5]>)> = None;
    let mut last_seq_seen = None;
    let mut daemon_up: Option<bool> = None;
    let mut publish = tokio::time::interval(config.publish_interval);
    publish.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut resync = tokio::time::interval(config.resync_interval);
    resync.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let importer = Importer {
        daemon: daemon.clone(),
        view: view.clone(),
        warned: Arc::new(Mutex::new(BTreeMap::new())),
    };
    loop {
        tokio::select! {
            _ = stop.changed() => break,
            _ = publish.tick() => {
                // Own counts: read the model only when the log moved.
                let stats = match daemon.stats().await {
                    Ok(s) => s,
                    Err(e) => {
                        if daemon_up != Some(false) {
                            tracing::warn!(error = %e, "the daemon does not answer; sharing and importing wait for it");
                            daemon_up = Some(false);
                        }
                        continue;
                    }
                };
                if daemon_up == Some(false) {
                    tracing::info!("the daemon answers again");
                }
                daemon_up = Some(true);
                view.lock().map(|mut v| v.generation = stats.header.generation).ok();
                if last_seq_seen == Some(stats.last_sequence) && own.is_some() {
                    continue;
                }
                let model = match daemon.model().await {
                    Ok(m) => m,
                    Err(e) => {
                        tracing::debug!(error = %e, "could not read the daemon's model");
                        continue;
                    }
                };
                last_seq_seen = Some(stats.last_sequence);
                let origin = model.source.origin;
                if own != Some(origin) {
                    // First contact, or a daemon on another state directory: announce
                    // under this origin from now on.
                    own = Some(origin);
                    let key = format!("{}/{origin:032x}", config.key);
                    token = Some(session.liveliness().declare_token(&key).await?);
                    queryable = Some(answer_queries(&session, &key, latest.clone()).await?);
                    published = None;
                    tracing::info!(robot, origin = %format!("{origin:032x}"), key, "announced in the fleet");
                }
                let export = FleetExport::of(&robot, &model);
                let changed = published.as_ref().is_none_or(|(_, counts)| *counts != export.counts);
                if let Ok(mut v) = view.lock() {
                    v.own = Some((origin, Peer { name: robot.clone(), published_last: export.last, seen_unix_ns: now_ns(), present: true }));
                }
                if changed {
                    let bytes = serde_json::to_vec(&export).unwrap_or_default();
                    *latest.lock().unwrap_or_else(|p| p.into_inner()) = Some(bytes.clone());
                    session.put(format!("{}/{origin:032x}", config.key), bytes).await?;
                    tracing::debug!(last = export.last, transitions = export.counts.len(), "published this robot's counts");
                    published = Some((export.last, export.counts));
                }
            }
            _ = resync.tick() => {
                ask_all(&session, &all, &importer, own).await;
            }
            sample = subscriber.recv_async() => {
                let Ok(sample) = sample else { break };
                importer.take(&sample.payload().to_bytes(), own).await;
            }
            change = presence.recv_async() => {
                let Ok(change) = change else { break };
                let key = change.key_expr().as_str().to_string();
                let Some(origin) = key.rsplit('/').next().and_then(|o| u128::from_str_radix(o, 16).ok()) else { continue };
                if Some(origin) == own {
                    continue;
                }
                let present = change.kind() == SampleKind::Put;
                if let Ok(mut v) = view.lock() {
                    let p = v.peers.entry(origin).or_default();
                    p.present = present;
                    p.seen_unix_ns = now_ns();
                }
                tracing::info!(origin = %format!("{origin:032x}"), present, "a robot {} the fleet", if present { "joined" } else { "left" });
                if present {
                    // A robot that (re)appears: ask it for what it has (a partition
                    // healed, or it restarted), instead of waiting for its next change.
                    ask_all(&session, &key, &importer, own).await;
                }
            }
        }
    }
    drop(queryable);
    drop(token);
    Ok(())
}

/// Answers `get`s on this robot's key with its latest export.
async fn answer_queries(
    session: &Session,
    key: &str,
    latest: Arc<Mutex<Option<Vec<u8>>>>,
) -> Result<zenoh::query::Queryable<()>, zenoh::Error> {
    let reply_key = key.to_string();
    session
        .declare_queryable(key)
        .callback(move |query| {
            let bytes = latest.lock().unwrap_or_else(|p| p.into_inner()).clone();
            if let Some(bytes) = bytes {
                use zenoh::Wait;
                if let Err(e) = query.reply(reply_key.clone(), bytes).wait() {
                    tracing::debug!(error = %e, "could not answer a fleet query");
                }
            }
        })
        .await
}

/// Asks every robot under `selector` for its latest export and imports the answers.
async fn ask_all(session: &Session, selector: &str, importer: &Importer, own: Option<u128>) {
    let replies = match session.get(selector).timeout(Duration::from_secs(5)).await {
        Ok(r) => r,
        Err(e) => {
            tracing::debug!(error = %e, "could not ask the fleet");
            return;
        }
    };
    while let Ok(reply) = replies.recv_async().await {
        if let Ok(sample) = reply.result() {
            importer.take(&sample.payload().to_bytes(), own).await;
        }
    }
}

/// Hands received exports to the daemon.
#[derive(Clone)]
struct Importer {
    daemon: DaemonLink,
    view: SharedView,
    /// Origins warned about, with the reason: one line per origin and reason.
    warned: Arc<Mutex<BTreeMap<u128, String>>>,
}

impl Importer {
    async fn take(&self, bytes: &[u8], own: Option<u128>) {
        let export = match FleetExport::parse(bytes) {
            Ok(e) => e,
            Err(e) => {
                tracing::warn!(error = %e, "ignored a message under the fleet key");
                return;
            }
        };
        let Ok(origin) = export.origin_id() else { return };
        if Some(origin) == own {
            return;
        }
        if let Ok(mut v) = self.view.lock() {
            let p = v.peers.entry(origin).or_default();
            p.name.clone_from(&export.robot);
            p.published_last = p.published_last.max(export.last);
            p.seen_unix_ns = now_ns();
        }
        let request = match export.import_request() {
            Ok(r) => r,
            Err(e) => return self.warn_once(origin, &export.robot, e.to_string()),
        };
        match self.daemon.import(request).await {
            Ok((generation, answer)) if answer.added == 1 => {
                tracing::info!(
                    robot = export.robot,
                    last = export.last,
                    transitions = answer.transitions,
                    generation,
                    "imported a robot's counts"
                );
                self.warned.lock().map(|mut w| w.remove(&origin)).ok();
            }
            Ok(_) => tracing::debug!(robot = export.robot, last = export.last, "already imported"),
            Err(e) => self.warn_once(origin, &export.robot, e.to_string()),
        }
    }

    fn warn_once(&self, origin: u128, robot: &str, why: String) {
        let mut warned = self.warned.lock().unwrap_or_else(|p| p.into_inner());
        if warned.get(&origin) != Some(&why) {
            tracing::warn!(robot, origin = %format!("{origin:032x}"), error = %why, "could not import a robot's counts");
            warned.insert(origin, why);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn export() -> FleetExport {
        FleetExport {
            format: FORMAT.into(),
            robot: "a".into(),
            origin: format!("{:032x}", 0xabcu128),
            first: 1,
            last: 20,
            catalog_fingerprint: format!("{:016x}", 7u64),
            object_count: 9,
            counts: vec![[8, 9, 8, 10, 7], [2, 8, 6, 5, 3]],
        }
    }

    #[test]
    fn an_export_becomes_the_import_request_of_its_cells() {
        let r = export().import_request().unwrap();
        assert_eq!(((u128::from(r.origin_hi) << 64) | u128::from(r.origin_lo)), 0xabc);
        assert_eq!(
            (r.first, r.last, r.catalog_fingerprint, r.object_count),
            (1, 20, 7, 9)
        );
        let cell = (8 * 33 + 8) * 33 + 7;
        assert_eq!((r.attempts[cell], r.successes[cell]), (10, 7));
        assert_eq!(r.attempts.iter().filter(|&&a| a > 0).count(), 2);
    }

    #[test]
    fn bad_documents_are_refused_with_what_was_wrong() {
        let bytes = serde_json::to_vec(&export()).unwrap();
        assert_eq!(FleetExport::parse(&bytes).unwrap(), export());
        let mut e = export();
        e.format = "inhand-fleet-export/9".into();
        assert!(matches!(
            FleetExport::parse(&serde_json::to_vec(&e).unwrap()),
            Err(ExportError::Format(_))
        ));
        let mut e = export();
        e.origin = "xyz".into();
        let err = FleetExport::parse(&serde_json::to_vec(&e).unwrap()).unwrap_err();
        assert_eq!(err.to_string(), "origin \"xyz\" is not 32 hex digits");
        let mut e = export();
        e.counts.push([8, 0, 8, 1, 1]);
        let err = e.import_request().unwrap_err();
        assert_eq!(err.to_string(), "counts entry 2: [8, 0, 8] is not a transition");
        assert!(matches!(
            FleetExport::parse(b"{\"format\": 1}"),
            Err(ExportError::Shape(_))
        ));
    }
}
