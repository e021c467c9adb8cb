//! Recovery at start: the newest valid snapshot, then the log after it. A torn last
//! record (a write cut short by a crash, never acknowledged) is truncated; damage
//! anywhere else refuses, naming the file and the byte, unless salvaging.

use crate::dir::{StoreError, io, numbered, sync_dir};
use crate::ledger::Ledger;
use crate::log::LOG_MAGIC;
use crate::record::{MAX_RECORD, MIN_PAYLOAD, Record};
use crate::snapshot::Snapshot;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// What recovery found and did, for the log.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Recovery {
    /// The snapshot loaded, if any.
    pub snapshot: Option<PathBuf>,
    /// Snapshots that were damaged and skipped (with why).
    pub skipped_snapshots: Vec<String>,
    /// Records replayed from the log.
    pub replayed: u64,
    /// Bytes of a torn last record dropped, and from which file.
    pub torn: Option<(PathBuf, u64)>,
    /// Files moved aside by `--salvage`.
    pub salvaged: Vec<PathBuf>,
}

/// A frame at `at` in `bytes`: Ok(Some((record, next offset))), Ok(None) at the end,
/// Err(reason) if damaged or incomplete.
fn frame(bytes: &[u8], at: usize) -> Result<Option<(Record, usize)>, (&'static str, bool)> {
    if at == bytes.len() {
        return Ok(None);
    }
    let incomplete = |why| Err((why, true));
    if bytes.len() - at < 8 {
        return incomplete("record header cut short");
    }
    let len = u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes")) as usize;
    let crc = u32::from_le_bytes(bytes[at + 4..at + 8].try_into().expect("4 bytes"));
    if !(MIN_PAYLOAD..=MAX_RECORD).contains(&len) {
        return Err(("record length out of range", false));
    }
    let Some(payload) = bytes.get(at + 8..at + 8 + len) else {
        return incomplete("record cut short");
    };
    if crc32c::crc32c(payload) != crc {
        return Err(("checksum mismatch", at + 8 + len == bytes.len()));
    }
    let record = Record::decode(payload).map_err(|e| (e, false))?;
    Ok(Some((record, at + 8 + len)))
}

/// True if any well-formed record starts after `at` (then damage at `at` is not a torn
/// tail: acknowledged records follow it).
fn valid_record_after(bytes: &[u8], at: usize) -> bool {
    (at + 1..bytes.len().saturating_sub(8)).any(|i| matches!(frame(bytes, i), Ok(Some(_))))
}

/// How recovery may change the state directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecoverMode {
    /// Truncate a torn tail; refuse on other damage (a daemon's normal start).
    Repair,
    /// Also move damaged log segments aside and keep what precedes the damage.
    Salvage,
    /// Change nothing (reading another robot's state, an offline export).
    ReadOnly,
}

/// Loads the newest valid snapshot and replays the log after it. A torn last record
/// is truncated (reported in [`Recovery::torn`]); damage anywhere else refuses, unless
/// `salvage`, which moves the damaged file aside and keeps what precedes the damage.
pub fn recover(
    dir: &Path,
    catalog_fingerprint: u64,
    mode: RecoverMode,
) -> Result<(Ledger, Recovery), StoreError> {
    let salvage = mode == RecoverMode::Salvage;
    let read_only = mode == RecoverMode::ReadOnly;
    let mut report = Recovery::default();
    let snapshots = numbered(dir, "snapshot-", ".bin")?;
    let segments = numbered(dir, "log-", ".log")?;
    let mut base: Option<Ledger> = None;
    for (_, path) in snapshots.iter().rev() {
        let bytes = std::fs::read(path).map_err(io(path))?;
        match Snapshot::decode(&bytes) {
            Ok(s) if s.catalog_fingerprint != catalog_fingerprint => {
                return Err(StoreError::Catalog {
                    path: path.clone(),
                    found: s.catalog_fingerprint,
                    expected: catalog_fingerprint,
                });
            }
            Ok(s) => {
                // Usable only if the log continues right after it.
                let covered =
                    segments.iter().any(|(first, _)| *first <= s.ledger.last_seq + 1) || segments.is_empty();
                if covered || s.ledger.last_seq == 0 {
                    report.snapshot = Some(path.clone());
                    base = Some(s.ledger);
                    break;
                }
                report
                    .skipped_snapshots
                    .push(format!("{}: the log after it is missing", path.display()));
            }
            Err((offset, why)) => report
                .skipped_snapshots
                .push(format!("{} at byte {offset}: {why}", path.display())),
        }
    }
    if base.is_none() && !report.skipped_snapshots.is_empty() && segments.first().is_none_or(|s| s.0 != 1) {
        let (_, newest) = snapshots.last().expect("snapshots were found");
        return Err(StoreError::Corrupt {
            path: newest.clone(),
            offset: 0,
            message: format!(
                "no usable snapshot ({}) and the log does not go back to the first event",
                report.skipped_snapshots.join("; ")
            ),
        });
    }
    let mut ledger = base.unwrap_or_default();
    let last_segment = segments.len().saturating_sub(1);
    for (i, (_, path)) in segments.iter().enumerate() {
        let bytes = std::fs::read(path).map_err(io(path))?;
        if bytes.len() < LOG_MAGIC.len() || &bytes[..LOG_MAGIC.len()] != LOG_MAGIC {
            if i == last_segment && LOG_MAGIC.starts_with(&bytes) {
                // A segment whose header write was cut short holds no records.
                if !read_only {
                    truncate(path, 0, &mut report, bytes.len() as u64)?;
                }
                continue;
            }
            return damaged(
                path,
                0,
                "not an inhand log segment (bad magic)",
                salvage,
                &mut report,
                &segments[i..],
            )
            .map(|()| (ledger.clone(), report.clone()));
        }
        let mut at = LOG_MAGIC.len();
        loop {
            match frame(&bytes, at) {
                Ok(None) => break,
                Ok(Some((record, next))) => {
                    let seq = record.seq();
                    if seq <= ledger.last_seq {
                        at = next; // covered by the snapshot
                        continue;
                    }
                    if seq != ledger.last_seq + 1 {
                        let why = "sequence numbers jump: records are missing";
                        damaged(path, at as u64, why, salvage, &mut report, &segments[i..])?;
                        return Ok((ledger, report));
                    }
                    ledger.apply(&record);
                    report.replayed += 1;
                    at = next;
                }
                Err((why, at_end)) => {
                    let torn = i == last_segment && (at_end || !valid_record_after(&bytes, at));
                    if torn {
                        if read_only {
                            report.torn = Some((path.clone(), (bytes.len() - at) as u64));
                        } else {
                            truncate(path, at as u64, &mut report, (bytes.len() - at) as u64)?;
                        }
                        break;
                    }
                    damaged(path, at as u64, why, salvage, &mut report, &segments[i..])?;
                    return Ok((ledger, report));
                }
            }
        }
    }
    Ok((ledger, report))
}

fn truncate(path: &Path, at: u64, report: &mut Recovery, dropped: u64) -> Result<(), StoreError> {
    let f = OpenOptions::new().write(true).open(path).map_err(io(path))?;
    f.set_len(at).and_then(|_| f.sync_all()).map_err(io(path))?;
    report.torn = Some((path.to_path_buf(), dropped));
    Ok(())
}

/// Refuses, or with `salvage` keeps the valid prefix of `segments[0]` and moves it and
/// every later segment aside.
fn damaged(
    path: &Path,
    offset: u64,
    why: &str,
    salvage: bool,
    report: &mut Recovery,
    segments: &[(u64, PathBuf)],
) -> Result<(), StoreError> {
    if !salvage {
        return Err(StoreError::Corrupt {
            path: path.to_path_buf(),
            offset,
            message: why.to_string(),
        });
    }
    for (k, (_, p)) in segments.iter().enumerate() {
        let aside = p.with_extension("log.damaged");
        if k == 0 {
            let bytes = std::fs::read(p).map_err(io(p))?;
            std::fs::rename(p, &aside).map_err(io(p))?;
            let keep = (offset as usize)
                .min(bytes.len())
                .max(LOG_MAGIC.len().min(bytes.len()));
            let mut f = File::create(p).map_err(io(p))?;
            f.write_all(&bytes[..keep])
                .and_then(|_| f.sync_all())
                .map_err(io(p))?;
        } else {
            std::fs::rename(p, &aside).map_err(io(p))?;
        }
        report.salvaged.push(aside);
    }
    if let Some(dir) = path.parent() {
        sync_dir(dir)?;
    }
    Ok(())
}
