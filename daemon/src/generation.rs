//! A generation: one immutable state of the planner that queries are answered from.
//! The learner makes a new one per batch of events and publishes it by atomic swap
//! (a "snapshot" is only the file of learned counts, in `inhand-state`).

use inhand_policies::{Planner, PoseCatalog, PosedModels};
use inhand_schemas::WireImportedOrigin;
use inhand_state::{Counts, Ledger, Origin};
use std::collections::BTreeMap;
use std::sync::Arc;

/// An immutable planner state queries are answered from.
#[derive(Debug)]
pub struct Generation {
    /// The durable sequence number it includes, plus one ([`Generation::number_for`]):
    /// so it grows with every published batch and across restarts, and an answer's
    /// generation names the same model after any restart.
    pub number: u64,
    /// Taxonomy, objects, model and solved policies of this generation.
    pub planner: Planner,
    /// Every object's augmented model (grasp and pose), following `planner`'s: each
    /// shared with the generations before until an outcome changes it.
    pub posed: PosedModels,
    /// The model's fingerprint ([`Generation::fingerprint`]): a hash of every count,
    /// about 50 us, so it is not on the way to the acknowledgements.
    fingerprint: std::sync::OnceLock<u64>,
    /// This robot's own counts (what an export carries).
    pub own: std::sync::Arc<Counts>,
    /// The last sequence number logged.
    pub last_seq: u64,
    /// The robots imported from, by origin id, as the imports endpoint answers.
    pub imports: Arc<[WireImportedOrigin]>,
    /// When it was made (published by the learner), ns since the Unix epoch: the
    /// policy tables carry it, so a reader can tell how long a generation took to
    /// reach it.
    pub made_unix_ns: u64,
}

impl Generation {
    /// The model's fingerprint, computed once per generation: by the learner right
    /// after it has acknowledged the batch, or by the first stats or model call that
    /// comes before that.
    pub fn fingerprint(&self) -> u64 {
        *self
            .fingerprint
            .get_or_init(|| self.planner.model().fingerprint())
    }

    /// The model's fingerprint if it was computed already (never computes it).
    ///
    /// # Real-time
    /// No allocation, no lock: one atomic load.
    pub fn known_fingerprint(&self) -> Option<u64> {
        self.fingerprint.get().copied()
    }

    /// The number of the generation that includes every event up to `last_seq`: 1 for
    /// the prior alone, then one past the last sequence number folded. Sequence
    /// numbers are durable and never reused (not even by `--salvage`), so numbers only
    /// grow, within a run and across restarts.
    pub fn number_for(last_seq: u64) -> u64 {
        last_seq + 1
    }

    /// Wraps a planner as generation `number`, with the ledger it was built from and
    /// when each origin was last imported during this run.
    pub fn new(
        number: u64,
        planner: Planner,
        posed: PosedModels,
        ledger: &Ledger,
        imported_at: &BTreeMap<Origin, u64>,
    ) -> Generation {
        Generation::of_view(number, planner, posed, &LedgerView::of(ledger, imported_at))
    }

    /// [`Generation::new`] from what a generation carries of the ledger.
    pub fn of_view(number: u64, planner: Planner, posed: PosedModels, ledger: &LedgerView) -> Generation {
        // Solved here, off the request thread, never by the first query.
        let _ = planner.policies();
        Generation {
            number,
            planner,
            posed,
            fingerprint: std::sync::OnceLock::new(),
            own: ledger.own.clone(),
            last_seq: ledger.last_seq,
            imports: ledger.imports.clone(),
            made_unix_ns: unix_ns(),
        }
    }
}

/// What a generation carries of the ledger, cheap to clone: the learner hands one
/// with every committed batch to the publisher, which owns no ledger.
#[derive(Debug, Clone, Default)]
pub struct LedgerView {
    /// This robot's own counts.
    pub own: Arc<Counts>,
    /// The last sequence number logged.
    pub last_seq: u64,
    /// The robots imported from (made again only when an import changes them).
    pub imports: Arc<[WireImportedOrigin]>,
}

impl LedgerView {
    /// The view of `ledger`, with when each origin was last imported during this run.
    pub fn of(ledger: &Ledger, imported_at: &BTreeMap<Origin, u64>) -> LedgerView {
        LedgerView {
            own: ledger.own.clone(),
            last_seq: ledger.last_seq,
            imports: imported_origins(ledger, imported_at),
        }
    }

    /// The view of `ledger` after a batch of events: `imports` as before.
    pub fn after_events(ledger: &Ledger, imports: &Arc<[WireImportedOrigin]>) -> LedgerView {
        LedgerView {
            own: ledger.own.clone(),
            last_seq: ledger.last_seq,
            imports: imports.clone(),
        }
    }
}

/// The robots imported from, by origin id, as the imports endpoint answers.
pub fn imported_origins(ledger: &Ledger, imported_at: &BTreeMap<Origin, u64>) -> Arc<[WireImportedOrigin]> {
    ledger
        .imports
        .iter()
        .map(|(origin, imported)| WireImportedOrigin {
            origin_hi: (origin.0 >> 64) as u64,
            origin_lo: origin.0 as u64,
            last: imported.last,
            imported_unix_ns: imported_at.get(origin).copied().unwrap_or(0),
            attempts: imported.counts.iter().map(|(_, t)| t.attempts).sum(),
            transitions: imported.counts.len() as u32,
            _reserved: 0,
        })
        .collect()
}

/// Now, in ns since the Unix epoch (0 before it).
pub fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The pose classes of `poses_file` (`planner.poses_file`), or the shipped ones.
pub fn pose_catalog(
    planner: &Planner,
    poses_file: Option<&std::path::Path>,
) -> Result<PoseCatalog, crate::DaemonError> {
    let Some(path) = poses_file else {
        return Ok(PoseCatalog::shipped(planner.objects()));
    };
    let failed = |message: String| crate::DaemonError::Poses {
        path: path.to_path_buf(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| failed(e.to_string()))?;
    PoseCatalog::parse(&text, planner.objects()).map_err(|e| failed(e.to_string()))
}

/// Adds rotation trials (a ledger's own and imported, [`Ledger::rotations`]) to
/// `posed` (at start, after the log's replay). A trial whose pose classes the current
/// poses file does not name was counted under another one: it is set aside, and said,
/// not moved to another pose.
pub fn restore_rotations(posed: &mut PosedModels, rotations: &inhand_state::RotationCounts) {
    let (known, unknown) = rotations.resolve(posed.poses());
    for (object, rotation, tally) in known {
        if let Err(error) = posed.add_rotation_trials(object, rotation, tally.attempts, tally.successes) {
            tracing::warn!(%error, object = object.0, "set aside logged rotation trials this model refuses");
        }
    }
    for named in &unknown {
        tracing::warn!(
            object = named.object.0,
            grasp = named.grasp.get(),
            from = %named.from,
            to = %named.to,
            "set aside logged rotation trials: the poses file has no such pose class"
        );
    }
}
