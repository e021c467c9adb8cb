//! Recovery at start: the newest valid snapshot, then the log after it.
//!
//! - A torn last record (a write cut short by a crash: the tail is shorter than the
//!   record it starts, and nothing valid follows) was never acknowledged, because a
//!   record is acknowledged only once it is written whole: it is truncated.
//! - A complete record that fails its checksum is damage (a bad disk, a power cut
//!   with the drive's cache on), even as the last record: it may have been
//!   acknowledged, so it refuses like damage anywhere else, unless salvaging.
//! - Damage in an older segment whose records the loaded snapshot all covers loses
//!   nothing: that segment is moved aside with a warning.
//! - No usable snapshot and a log that does not go back to the first event: refused;
//!   with `--salvage`, the damaged files are moved aside and learning starts again
//!   from the prior, the sequence numbers continuing, with the lost count reported.

use crate::dir::{Lost, StoreError, io, numbered, read, sync_dir};
use crate::ledger::Ledger;
use crate::log::{LOG_MAGIC, segment_format, upgrade_segment};
use crate::record::{FRAME_HEADER, FRAME_HEADER_V1, MAX_RECORD, MIN_PAYLOAD, Record};
use crate::snapshot::Snapshot;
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
    /// Damaged older segments the loaded snapshot fully covers, moved aside.
    pub covered_damage: Vec<PathBuf>,
    /// Records `--salvage` dropped: the damaged one and every whole record after it.
    pub dropped: u64,
    /// Format 1 segments rewritten in format 2.
    pub upgraded: Vec<PathBuf>,
    /// `--salvage` with nothing to rebuild from: the events lost (up to this
    /// sequence number) and the files moved aside; learning restarted from the prior.
    pub restarted_from_prior: Option<(u64, Vec<PathBuf>)>,
}

/// A frame at `at` in `bytes` of a segment in log `format` (1 or 2):
/// Ok(Some((record, next offset))), Ok(None) at the end, Err((reason, incomplete)) if
/// damaged, `incomplete` when the bytes end before the record does (what a write cut
/// short leaves: a prefix of the right bytes).
///
/// In format 2 every byte of a whole record is checked: the header (length and payload
/// checksum) by its own checksum, the payload (sequence number, kind, body) by its. A
/// damaged length therefore reads as damage, never as a record that runs past the end.
/// Format 1 had no header checksum: a damaged length there can look like a torn write.
pub(crate) fn frame(
    bytes: &[u8],
    at: usize,
    format: u8,
) -> Result<Option<(Record, usize)>, (&'static str, bool)> {
    if at == bytes.len() {
        return Ok(None);
    }
    let incomplete = |why| Err((why, true));
    let header = if format == 1 {
        FRAME_HEADER_V1
    } else {
        FRAME_HEADER
    };
    if bytes.len() - at < header {
        return incomplete("record header cut short");
    }
    let word = |k: usize| {
        u32::from_le_bytes([
            bytes[at + k],
            bytes[at + k + 1],
            bytes[at + k + 2],
            bytes[at + k + 3],
        ])
    };
    let (len, crc) = (word(0) as usize, word(4));
    if format != 1 && crc32c::crc32c(&bytes[at..at + 8]) != word(8) {
        // A whole header that does not check: damage, never a torn write.
        return Err((
            "checksum mismatch in a record header (its length or payload checksum)",
            false,
        ));
    }
    if !(MIN_PAYLOAD..=MAX_RECORD).contains(&len) {
        return Err(("record length out of range", false));
    }
    let Some(payload) = bytes.get(at + header..at + header + len) else {
        return incomplete("record cut short");
    };
    if crc32c::crc32c(payload) != crc {
        // Whole but wrong: damage, never a torn write.
        return Err(("checksum mismatch in a complete record", false));
    }
    let record = Record::decode(payload).map_err(|e| (e, false))?;
    Ok(Some((record, at + header + len)))
}

/// The well-formed records that start after `at`, found by trying every offset (a
/// record after damage cannot be found by its predecessor's length): their count and
/// sequence numbers' range.
fn records_after(bytes: &[u8], at: usize, format: u8) -> (u64, Option<(u64, u64)>) {
    let (mut count, mut range) = (0u64, None::<(u64, u64)>);
    let mut i = at + 1;
    while i + MIN_PAYLOAD < bytes.len() {
        match frame(bytes, i, format) {
            Ok(Some((record, next))) => {
                count += 1;
                let seq = record.seq();
                range = Some(range.map_or((seq, seq), |(a, b)| (a.min(seq), b.max(seq))));
                i = next;
            }
            _ => i += 1,
        }
    }
    (count, range)
}

/// True if any well-formed record starts after `at` (then damage at `at` is not a torn
/// tail: acknowledged records follow it).
fn valid_record_after(bytes: &[u8], at: usize, format: u8) -> bool {
    (at + 1..bytes.len().saturating_sub(8)).any(|i| matches!(frame(bytes, i, format), Ok(Some(_))))
}

/// What salvaging damage at `at` of `segments[0]` (its bytes `bytes`, in `format`)
/// would drop: the damaged record and every record after it, there and in the later
/// segments.
fn what_would_be_lost(bytes: &[u8], at: usize, format: u8, later: &[(u64, PathBuf)]) -> Lost {
    let (mut records, mut range) = records_after(bytes, at, format);
    for (_, path) in later {
        let Ok(b) = read(path) else { continue };
        let Some(f) = segment_format(&b) else { continue };
        let (n, r) = records_after(&b, LOG_MAGIC.len() - 1, f);
        records += n;
        if let Some((a, z)) = r {
            range = Some(range.map_or((a, z), |(x, y)| (x.min(a), y.max(z))));
        }
    }
    Lost { records, range }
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
        let bytes = read(path)?;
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
        let (newest_seq, newest) = snapshots.last().expect("snapshots were found");
        let lost = newest_seq.max(&last_logged_seq(&segments)).to_owned();
        if !salvage {
            return Err(StoreError::Unrecoverable {
                path: newest.clone(),
                why: report.skipped_snapshots.join("; "),
                lost,
            });
        }
        return restart_from_prior(dir, catalog_fingerprint, lost, &snapshots, &segments, report);
    }
    let mut ledger = base.unwrap_or_default();
    let last_segment = segments.len().saturating_sub(1);
    for (i, (_, path)) in segments.iter().enumerate() {
        let bytes = read(path)?;
        // Every record of this segment precedes the next segment's first.
        let covered = segments
            .get(i + 1)
            .is_some_and(|(next, _)| next.saturating_sub(1) <= ledger.last_seq);
        if covered && segment_damage(&bytes).is_some() {
            if !read_only {
                let aside = path.with_extension("log.damaged");
                std::fs::rename(path, &aside).map_err(io(path))?;
                sync_dir(dir)?;
                report.covered_damage.push(aside);
            }
            continue;
        }
        let Some(format) = segment_format(&bytes) else {
            if i == last_segment && LOG_MAGIC.starts_with(&bytes) {
                // A segment whose header write was cut short holds no records.
                if !read_only {
                    truncate(path, 0, &mut report, bytes.len() as u64)?;
                }
                continue;
            }
            let lost = what_would_be_lost(&bytes, 0, 2, &segments[i + 1..]);
            let why = "not an inhand log segment (bad magic)";
            damaged(path, 0, why, lost, salvage, &mut report, &segments[i..])?;
            skip_past_salvaged(dir, catalog_fingerprint, &mut ledger, &report)?;
            return Ok((ledger, report));
        };
        let mut at = LOG_MAGIC.len();
        loop {
            match frame(&bytes, at, format) {
                Ok(None) => break,
                Ok(Some((record, next))) => {
                    let seq = record.seq();
                    if seq <= ledger.last_seq {
                        at = next; // covered by the snapshot
                        continue;
                    }
                    if seq != ledger.last_seq + 1 {
                        let why = "sequence numbers jump: records are missing";
                        let lost = what_would_be_lost(&bytes, at, format, &segments[i + 1..]);
                        damaged(path, at as u64, why, lost, salvage, &mut report, &segments[i..])?;
                        skip_past_salvaged(dir, catalog_fingerprint, &mut ledger, &report)?;
                        return Ok((ledger, report));
                    }
                    ledger.apply(&record);
                    report.replayed += 1;
                    at = next;
                }
                Err((why, incomplete)) => {
                    let torn = i == last_segment && incomplete && !valid_record_after(&bytes, at, format);
                    if torn {
                        if read_only {
                            report.torn = Some((path.clone(), (bytes.len() - at) as u64));
                        } else {
                            truncate(path, at as u64, &mut report, (bytes.len() - at) as u64)?;
                        }
                        break;
                    }
                    let lost = what_would_be_lost(&bytes, at, format, &segments[i + 1..]);
                    damaged(path, at as u64, why, lost, salvage, &mut report, &segments[i..])?;
                    skip_past_salvaged(dir, catalog_fingerprint, &mut ledger, &report)?;
                    return Ok((ledger, report));
                }
            }
        }
        if format == 1 && !read_only {
            // Read whole (a torn tail cut): rewritten in format 2, record for record.
            upgrade_segment(path, &bytes[..at.min(bytes.len())])?;
            report.upgraded.push(path.clone());
        }
    }
    Ok((ledger, report))
}

fn truncate(path: &Path, at: u64, report: &mut Recovery, dropped: u64) -> Result<(), StoreError> {
    let f = crate::dir::nofollow().write(true).open(path).map_err(io(path))?;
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
    lost: Lost,
    salvage: bool,
    report: &mut Recovery,
    segments: &[(u64, PathBuf)],
) -> Result<(), StoreError> {
    if !salvage {
        return Err(StoreError::DamagedLog {
            path: path.to_path_buf(),
            offset,
            why: why.to_string(),
            lost,
        });
    }
    report.dropped += 1 + lost.records;
    for (k, (_, p)) in segments.iter().enumerate() {
        let aside = p.with_extension("log.damaged");
        if k == 0 {
            let bytes = read(p)?;
            std::fs::rename(p, &aside).map_err(io(p))?;
            let keep = (offset as usize)
                .min(bytes.len())
                .max(LOG_MAGIC.len().min(bytes.len()));
            let mut f = crate::dir::create_new(p)?;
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

/// Where a segment is damaged, if it is (any frame that does not decode).
fn segment_damage(bytes: &[u8]) -> Option<usize> {
    let Some(format) = segment_format(bytes) else {
        return Some(0);
    };
    let mut at = LOG_MAGIC.len();
    loop {
        match frame(bytes, at, format) {
            Ok(None) => return None,
            Ok(Some((_, next))) => at = next,
            Err(_) => return Some(at),
        }
    }
}

/// The highest sequence number any readable record of the log holds (0 if none).
fn last_logged_seq(segments: &[(u64, PathBuf)]) -> u64 {
    let mut last = 0;
    for (_, path) in segments {
        let Ok(bytes) = read(path) else { continue };
        let Some(format) = segment_format(&bytes) else {
            continue;
        };
        let mut at = LOG_MAGIC.len();
        while let Ok(Some((record, next))) = frame(&bytes, at, format) {
            last = last.max(record.seq());
            at = next;
        }
    }
    last
}

/// `--salvage` with no snapshot to start from and a log that does not reach back to
/// the first event: moves every snapshot and segment aside, and writes an empty
/// snapshot at sequence `lost`, so learning restarts from the prior and sequence
/// numbers (and the generations derived from them) keep growing.
fn restart_from_prior(
    dir: &Path,
    catalog_fingerprint: u64,
    lost: u64,
    snapshots: &[(u64, PathBuf)],
    segments: &[(u64, PathBuf)],
    mut report: Recovery,
) -> Result<(Ledger, Recovery), StoreError> {
    let mut aside = Vec::new();
    for (_, path) in snapshots {
        let to = path.with_extension("bin.damaged");
        std::fs::rename(path, &to).map_err(io(path))?;
        aside.push(to);
    }
    for (_, path) in segments {
        let to = path.with_extension("log.damaged");
        std::fs::rename(path, &to).map_err(io(path))?;
        aside.push(to);
    }
    sync_dir(dir)?;
    let ledger = Ledger {
        last_seq: lost,
        ..Ledger::default()
    };
    Snapshot {
        catalog_fingerprint,
        ledger: ledger.clone(),
    }
    .write(dir)?;
    report.restarted_from_prior = Some((lost, aside));
    Ok((ledger, report))
}

/// After `--salvage` moved damaged records aside: sequence numbers continue after
/// every number the damaged part may have used (the highest readable one in the files
/// moved aside, and at least one past the last kept), made durable by a snapshot.
/// So a number is never given to two events: generations derived from it stay
/// monotonic, and another robot that imported the lost events does not skip new ones.
fn skip_past_salvaged(
    dir: &Path,
    catalog_fingerprint: u64,
    ledger: &mut Ledger,
    report: &Recovery,
) -> Result<(), StoreError> {
    let mut high = ledger.last_seq + 1;
    for path in &report.salvaged {
        let Ok(bytes) = read(path) else { continue };
        let format = segment_format(&bytes).unwrap_or(2);
        for at in LOG_MAGIC.len().min(bytes.len())..bytes.len() {
            if let Ok(Some((record, _))) = frame(&bytes, at, format) {
                high = high.max(record.seq());
            }
        }
    }
    ledger.last_seq = high;
    Snapshot {
        catalog_fingerprint,
        ledger: ledger.clone(),
    }
    .write(dir)?;
    Ok(())
}
