//! Durable learning: the state directory, its append-only event log, snapshots of
//! the learned counts, and recovery.
//!
//! Layout of a state directory (owner-only, one daemon at a time):
//!
//! ```text
//! LOCK                         exclusive lock, holds the owner's pid
//! ORIGIN                       this robot's 128-bit origin id, hex
//! log-<first seq>.log          segments of the event log, "INHLOG\0\x01" then records
//! snapshot-<last seq>.bin      learned counts up to a sequence number (newest two kept)
//! ```
//!
//! A record is `len: u32 | crc32c(payload): u32 | payload`, little-endian; the payload
//! starts with `seq: u64, kind: u16, schema version: u16`. Outcome payloads then hold
//! object, from, to and success as one byte each (16 bytes in all); import payloads hold
//! the exporting robot's origin, its sequence range and the counts added; demonstration
//! payloads hold the object, the number of grasps and the grasps, one byte each.
//!
//! Snapshots of format 2 add the demonstration counts after the imports; format 1
//! snapshots (written before demonstrations existed) are still read.

use inhand_policies::{
    DemonstratedCount, GraspId, MAX_PLAN_LEN, ObjectId, Observed, Outcome, check_sequence,
};
use inhand_schemas::decode::Demonstration;
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

const LOG_MAGIC: &[u8; 8] = b"INHLOG\0\x01";
const SNAPSHOT_MAGIC: &[u8; 8] = b"INHSNAP\x01";
/// Version of the record format (a new kind of record does not change it: older
/// daemons refuse an unknown kind by name).
pub const RECORD_VERSION: u16 = 1;
/// Version of the snapshot format written (1 and 2 are read).
pub const SNAPSHOT_VERSION: u32 = 2;
const KIND_OUTCOME: u16 = 1;
const KIND_IMPORT: u16 = 2;
const KIND_DEMONSTRATION: u16 = 3;
const MAX_RECORD: usize = 1 << 20;
/// The shortest payload: an outcome (16 bytes), or a two-grasp demonstration.
const MIN_PAYLOAD: usize = 16;

/// How outcome records reach the disk before an event is acknowledged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Durability {
    /// `fdatasync` before acknowledging: an acknowledged event survives a power cut.
    Fsync,
    /// Written to the OS only: survives a crash or `kill -9` of the daemon, but the
    /// last events may be lost if the machine loses power.
    Os,
}

/// Counts per transition: (object, from, to) as 0-based object and 1-based grasp ids.
pub type Counts = BTreeMap<(u8, u8, u8), (u64, u64)>;

/// Demonstrated choices: (object, state, task, action) as 0-based object and 1-based
/// grasp ids, and how often.
pub type DemonstrationCounts = BTreeMap<(u8, u8, u8, u8), u64>;

/// What another robot's imports added, per origin.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Imported {
    /// The highest sequence number of that robot's log imported so far.
    pub last: u64,
    /// The counts imported from it, in total.
    pub counts: Counts,
}

/// Everything learned, as counts: this robot's own trials and what was imported.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Ledger {
    /// The last sequence number applied.
    pub last_seq: u64,
    /// Counts of this robot's own outcome events.
    pub own: Counts,
    /// Imports, by origin id.
    pub imports: BTreeMap<u128, Imported>,
    /// Human demonstrations, as choice counts.
    pub demonstrations: DemonstrationCounts,
}

impl Ledger {
    /// Every count the model holds: own plus imported, as core values.
    pub fn observed(&self) -> Vec<Observed> {
        let mut all = self.own.clone();
        for imported in self.imports.values() {
            for (k, (a, s)) in &imported.counts {
                let e = all.entry(*k).or_insert((0, 0));
                e.0 += a;
                e.1 += s;
            }
        }
        all.into_iter()
            .map(|((o, f, t), (a, s))| Observed {
                object: ObjectId(o),
                from: GraspId(f),
                to: GraspId(t),
                attempts: a,
                successes: s,
            })
            .collect()
    }

    /// The demonstration counts as core values.
    pub fn demonstrated(&self) -> Vec<DemonstratedCount> {
        self.demonstrations
            .iter()
            .map(|(&(o, s, t, a), &count)| DemonstratedCount {
                object: ObjectId(o),
                state: GraspId(s),
                task: GraspId(t),
                action: GraspId(a),
                count,
            })
            .collect()
    }

    /// Applies one record (in sequence order).
    pub fn apply(&mut self, record: &Record) {
        self.last_seq = record.seq();
        match record {
            Record::Outcome { outcome, .. } => {
                let e = self
                    .own
                    .entry((outcome.object.0, outcome.from.0, outcome.to.0))
                    .or_insert((0, 0));
                e.0 += 1;
                e.1 += u64::from(outcome.success);
            }
            Record::Import {
                origin, last, counts, ..
            } => {
                let imported = self.imports.entry(*origin).or_default();
                imported.last = imported.last.max(*last);
                for (k, (a, s)) in counts {
                    let e = imported.counts.entry(*k).or_insert((0, 0));
                    e.0 += a;
                    e.1 += s;
                }
            }
            Record::Demonstration { demonstration, .. } => {
                let sequence = demonstration.sequence();
                let task = sequence[sequence.len() - 1].0;
                for pair in sequence.windows(2) {
                    *self
                        .demonstrations
                        .entry((demonstration.object.0, pair[0].0, task, pair[1].0))
                        .or_insert(0) += 1;
                }
            }
        }
    }
}

/// One log record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Record {
    /// A trial of this robot.
    Outcome {
        /// Sequence number.
        seq: u64,
        /// The trial.
        outcome: Outcome,
    },
    /// Counts added from another robot's export.
    Import {
        /// Sequence number.
        seq: u64,
        /// The exporting robot.
        origin: u128,
        /// The export's sequence range.
        first: u64,
        /// The export's last sequence number.
        last: u64,
        /// The counts added by this import (the difference to what was imported before).
        counts: Counts,
    },
    /// A human demonstration.
    Demonstration {
        /// Sequence number.
        seq: u64,
        /// The object and the grasps, validated.
        demonstration: Demonstration,
    },
}

impl Record {
    /// Its sequence number.
    pub fn seq(&self) -> u64 {
        match self {
            Record::Outcome { seq, .. } | Record::Import { seq, .. } | Record::Demonstration { seq, .. } => {
                *seq
            }
        }
    }

    /// The framed bytes, appended to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) {
        let mut payload = Vec::with_capacity(MIN_PAYLOAD);
        payload.extend_from_slice(&self.seq().to_le_bytes());
        match self {
            Record::Outcome { outcome, .. } => {
                payload.extend_from_slice(&KIND_OUTCOME.to_le_bytes());
                payload.extend_from_slice(&RECORD_VERSION.to_le_bytes());
                payload.extend_from_slice(&[
                    outcome.object.0,
                    outcome.from.0,
                    outcome.to.0,
                    u8::from(outcome.success),
                ]);
            }
            Record::Import {
                origin,
                first,
                last,
                counts,
                ..
            } => {
                payload.extend_from_slice(&KIND_IMPORT.to_le_bytes());
                payload.extend_from_slice(&RECORD_VERSION.to_le_bytes());
                payload.extend_from_slice(&origin.to_le_bytes());
                payload.extend_from_slice(&first.to_le_bytes());
                payload.extend_from_slice(&last.to_le_bytes());
                encode_counts(counts, &mut payload);
            }
            Record::Demonstration { demonstration, .. } => {
                payload.extend_from_slice(&KIND_DEMONSTRATION.to_le_bytes());
                payload.extend_from_slice(&RECORD_VERSION.to_le_bytes());
                payload.extend_from_slice(&[demonstration.object.0, demonstration.len as u8]);
                payload.extend(demonstration.sequence().iter().map(|g| g.0));
            }
        }
        out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
        out.extend_from_slice(&crc32c::crc32c(&payload).to_le_bytes());
        out.extend_from_slice(&payload);
    }

    fn decode(payload: &[u8]) -> Result<Record, &'static str> {
        let mut r = Reader(payload);
        let seq = r.u64()?;
        let kind = r.u16()?;
        let version = r.u16()?;
        if version != RECORD_VERSION {
            return Err("unknown record format version");
        }
        let record = match kind {
            KIND_OUTCOME => {
                let [o, f, t, s] = r.bytes::<4>()?;
                if s > 1 || f == t || f == 0 || t == 0 || f > 33 || t > 33 {
                    return Err("outcome record out of range");
                }
                Record::Outcome {
                    seq,
                    outcome: Outcome {
                        object: ObjectId(o),
                        from: GraspId(f),
                        to: GraspId(t),
                        success: s == 1,
                    },
                }
            }
            KIND_IMPORT => Record::Import {
                seq,
                origin: u128::from_le_bytes(r.bytes::<16>()?),
                first: r.u64()?,
                last: r.u64()?,
                counts: decode_counts(&mut r)?,
            },
            KIND_DEMONSTRATION => {
                let [object, len] = r.bytes::<2>()?;
                let len = usize::from(len);
                if !(2..=MAX_PLAN_LEN).contains(&len) || r.0.len() != len {
                    return Err("demonstration record of a bad length");
                }
                let mut grasps = [GraspId(0); MAX_PLAN_LEN];
                for slot in grasps[..len].iter_mut() {
                    *slot = GraspId(r.bytes::<1>()?[0]);
                }
                if check_sequence(&grasps[..len], |g| (1..=33).contains(&g.0)).is_err() {
                    return Err("demonstration record out of range");
                }
                Record::Demonstration {
                    seq,
                    demonstration: Demonstration {
                        object: ObjectId(object),
                        len,
                        grasps,
                    },
                }
            }
            _ => return Err("unknown record kind"),
        };
        if !r.0.is_empty() {
            return Err("trailing bytes in a record");
        }
        Ok(record)
    }
}

fn encode_counts(counts: &Counts, out: &mut Vec<u8>) {
    out.extend_from_slice(&(counts.len() as u32).to_le_bytes());
    for ((o, f, t), (a, s)) in counts {
        out.extend_from_slice(&[*o, *f, *t, 0]);
        out.extend_from_slice(&a.to_le_bytes());
        out.extend_from_slice(&s.to_le_bytes());
    }
}

fn decode_counts(r: &mut Reader<'_>) -> Result<Counts, &'static str> {
    let n = r.u32()? as usize;
    if n > 33 * 33 * 64 {
        return Err("too many counts");
    }
    let mut counts = Counts::new();
    for _ in 0..n {
        let [o, f, t, _] = r.bytes::<4>()?;
        let (a, s) = (r.u64()?, r.u64()?);
        if s > a || f == t || f == 0 || t == 0 || f > 33 || t > 33 {
            return Err("counts out of range");
        }
        counts.insert((o, f, t), (a, s));
    }
    Ok(counts)
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn bytes<const N: usize>(&mut self) -> Result<[u8; N], &'static str> {
        if self.0.len() < N {
            return Err("record too short");
        }
        let (head, tail) = self.0.split_at(N);
        self.0 = tail;
        Ok(head.try_into().expect("N bytes"))
    }
    fn u16(&mut self) -> Result<u16, &'static str> {
        self.bytes::<2>().map(u16::from_le_bytes)
    }
    fn u32(&mut self) -> Result<u32, &'static str> {
        self.bytes::<4>().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Result<u64, &'static str> {
        self.bytes::<8>().map(u64::from_le_bytes)
    }
}

/// Why the state could not be opened or recovered.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// Another process holds the state directory.
    #[error(
        "state directory {dir} is in use by process {pid} (another inhandd?); stop it or use another --state-dir"
    )]
    Locked {
        /// The directory.
        dir: PathBuf,
        /// The holder's pid as it wrote it.
        pid: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        error: std::io::Error,
    },
    /// Damage that cannot be skipped safely.
    #[error(
        "{path} is damaged at byte {offset}: {message}; acknowledged events would be lost, so inhandd does not start. To start anyway, keeping the damaged file aside as *.damaged, run inhandd with --salvage"
    )]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Where.
        offset: u64,
        /// What.
        message: String,
    },
    /// The state was made for another taxonomy or object set.
    #[error(
        "{path} was written for other grasp types or object classes (catalog fingerprint {found:016x}, this daemon's {expected:016x}); use another --state-dir"
    )]
    Catalog {
        /// The snapshot.
        path: PathBuf,
        /// Its fingerprint.
        found: u64,
        /// Ours.
        expected: u64,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> StoreError + '_ {
    move |error| StoreError::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// Writes `bytes` to `path` so that after a crash either the old file or the whole
/// new one is there: a temporary file (owner-only), fsync, rename, fsync of the
/// directory.
fn write_durably(dir: &Path, tmp_name: &str, path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    use std::os::unix::fs::OpenOptionsExt;
    let tmp = dir.join(tmp_name);
    let mut f = OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o600)
        .open(&tmp)
        .map_err(io(&tmp))?;
    f.write_all(bytes).and_then(|_| f.sync_all()).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))?;
    sync_dir(dir)
}

/// Fsyncs a directory so a rename or a new file in it is durable.
fn sync_dir(dir: &Path) -> Result<(), StoreError> {
    File::open(dir).and_then(|d| d.sync_all()).map_err(io(dir))
}

/// The open state directory: holds the lock for as long as it lives.
pub struct StateDir {
    dir: PathBuf,
    _lock: File,
    /// This robot's origin id.
    pub origin: u128,
}

impl StateDir {
    /// Opens an existing state directory to read it, sharing its lock (so not while a
    /// daemon owns it). Returns the directory and its origin id.
    pub fn open_read_only(dir: &Path) -> Result<(PathBuf, u128), StoreError> {
        let lock_path = dir.join("LOCK");
        let mut lock = File::open(&lock_path).map_err(io(&lock_path))?;
        if lock.try_lock_shared().is_err() {
            let mut pid = String::new();
            let _ = lock.read_to_string(&mut pid);
            return Err(StoreError::Locked {
                dir: dir.to_path_buf(),
                pid: pid.trim().to_string(),
            });
        }
        let origin_path = dir.join("ORIGIN");
        let text = std::fs::read_to_string(&origin_path).map_err(io(&origin_path))?;
        Ok((dir.to_path_buf(), parse_origin(&origin_path, &text)?))
    }

    /// Creates (0700) or opens `dir`, takes its exclusive lock and reads or makes the
    /// origin id.
    pub fn open(dir: &Path) -> Result<StateDir, StoreError> {
        use std::os::unix::fs::{DirBuilderExt, OpenOptionsExt};
        std::fs::DirBuilder::new()
            .recursive(true)
            .mode(0o700)
            .create(dir)
            .map_err(io(dir))?;
        let lock_path = dir.join("LOCK");
        let mut lock = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .mode(0o600)
            .open(&lock_path)
            .map_err(io(&lock_path))?;
        if lock.try_lock().is_err() {
            let mut pid = String::new();
            let _ = lock.read_to_string(&mut pid);
            return Err(StoreError::Locked {
                dir: dir.to_path_buf(),
                pid: pid.trim().to_string(),
            });
        }
        lock.set_len(0).map_err(io(&lock_path))?;
        writeln!(lock, "{}", std::process::id()).map_err(io(&lock_path))?;
        let origin_path = dir.join("ORIGIN");
        let origin = match std::fs::read_to_string(&origin_path) {
            Ok(text) => parse_origin(&origin_path, &text)?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let origin: u128 = rand::random::<u128>() | 1;
                write_durably(
                    dir,
                    "ORIGIN.tmp",
                    &origin_path,
                    format!("{origin:032x}\n").as_bytes(),
                )?;
                origin
            }
            Err(e) => return Err(io(&origin_path)(e)),
        };
        Ok(StateDir {
            dir: dir.to_path_buf(),
            _lock: lock,
            origin,
        })
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.dir
    }
}

fn parse_origin(path: &Path, text: &str) -> Result<u128, StoreError> {
    u128::from_str_radix(text.trim(), 16).map_err(|_| StoreError::Corrupt {
        path: path.to_path_buf(),
        offset: 0,
        message: "not a 32-digit hex origin id".into(),
    })
}

fn numbered(dir: &Path, prefix: &str, suffix: &str) -> Result<Vec<(u64, PathBuf)>, StoreError> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io(dir))? {
        let entry = entry.map_err(io(dir))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        if let Some(n) = name
            .strip_prefix(prefix)
            .and_then(|r| r.strip_suffix(suffix))
            .and_then(|n| n.parse().ok())
        {
            out.push((n, entry.path()));
        }
    }
    out.sort();
    Ok(out)
}

/// A snapshot's content.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// The catalog it was written for.
    pub catalog_fingerprint: u64,
    /// The learned counts.
    pub ledger: Ledger,
}

fn encode_snapshot(snapshot: &Snapshot) -> Vec<u8> {
    let mut body = Vec::new();
    body.extend_from_slice(&SNAPSHOT_VERSION.to_le_bytes());
    body.extend_from_slice(&snapshot.catalog_fingerprint.to_le_bytes());
    body.extend_from_slice(&snapshot.ledger.last_seq.to_le_bytes());
    encode_counts(&snapshot.ledger.own, &mut body);
    body.extend_from_slice(&(snapshot.ledger.imports.len() as u32).to_le_bytes());
    for (origin, imported) in &snapshot.ledger.imports {
        body.extend_from_slice(&origin.to_le_bytes());
        body.extend_from_slice(&imported.last.to_le_bytes());
        encode_counts(&imported.counts, &mut body);
    }
    body.extend_from_slice(&(snapshot.ledger.demonstrations.len() as u32).to_le_bytes());
    for ((o, s, t, a), count) in &snapshot.ledger.demonstrations {
        body.extend_from_slice(&[*o, *s, *t, *a]);
        body.extend_from_slice(&count.to_le_bytes());
    }
    let mut out = Vec::with_capacity(body.len() + 16);
    out.extend_from_slice(SNAPSHOT_MAGIC);
    out.extend_from_slice(&(body.len() as u32).to_le_bytes());
    out.extend_from_slice(&crc32c::crc32c(&body).to_le_bytes());
    out.extend_from_slice(&body);
    out
}

fn decode_snapshot(bytes: &[u8]) -> Result<Snapshot, (u64, &'static str)> {
    if bytes.len() < 16 || &bytes[..8] != SNAPSHOT_MAGIC {
        return Err((0, "not an inhand snapshot (bad magic or too short)"));
    }
    let len = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes")) as usize;
    let crc = u32::from_le_bytes(bytes[12..16].try_into().expect("4 bytes"));
    let body = bytes.get(16..16 + len).ok_or((16, "truncated"))?;
    if bytes.len() != 16 + len {
        return Err((16 + len as u64, "trailing bytes"));
    }
    if crc32c::crc32c(body) != crc {
        return Err((16, "checksum mismatch"));
    }
    let mut r = Reader(body);
    let at = |e| (16, e);
    let version = r.u32().map_err(at)?;
    if !(1..=SNAPSHOT_VERSION).contains(&version) {
        return Err((16, "unknown snapshot format version"));
    }
    let catalog_fingerprint = r.u64().map_err(at)?;
    let last_seq = r.u64().map_err(at)?;
    let own = decode_counts(&mut r).map_err(at)?;
    let mut imports = BTreeMap::new();
    for _ in 0..r.u32().map_err(at)? {
        let origin = u128::from_le_bytes(r.bytes::<16>().map_err(at)?);
        let last = r.u64().map_err(at)?;
        imports.insert(
            origin,
            Imported {
                last,
                counts: decode_counts(&mut r).map_err(at)?,
            },
        );
    }
    let mut demonstrations = DemonstrationCounts::new();
    if version >= 2 {
        let n = r.u32().map_err(at)? as usize;
        if n > 33 * 33 * 33 * 64 {
            return Err((16, "too many demonstration counts"));
        }
        for _ in 0..n {
            let [o, s, t, a] = r.bytes::<4>().map_err(at)?;
            let count = r.u64().map_err(at)?;
            let grasp = |g: u8| (1..=33).contains(&g);
            if !(grasp(s) && grasp(t) && grasp(a)) || s == t || s == a {
                return Err((16, "demonstration counts out of range"));
            }
            demonstrations.insert((o, s, t, a), count);
        }
    }
    if !r.0.is_empty() {
        return Err((16, "trailing bytes in the snapshot body"));
    }
    Ok(Snapshot {
        catalog_fingerprint,
        ledger: Ledger {
            last_seq,
            own,
            imports,
            demonstrations,
        },
    })
}

/// Writes a snapshot durably: a temporary file, fsync, rename, fsync of the directory.
pub fn write_snapshot(dir: &Path, snapshot: &Snapshot) -> Result<PathBuf, StoreError> {
    let path = dir.join(format!("snapshot-{:020}.bin", snapshot.ledger.last_seq));
    write_durably(dir, "snapshot.tmp", &path, &encode_snapshot(snapshot))?;
    Ok(path)
}

/// The log writer: appends framed records to the current segment.
pub struct LogWriter {
    dir: PathBuf,
    path: PathBuf,
    file: File,
    durability: Durability,
    buffer: Vec<u8>,
    /// Bytes of whole records in the segment: a failed append is cut back to it, so
    /// a half-written batch never sits before later good records.
    len: u64,
}

impl LogWriter {
    /// Opens the segment that starts at `first_seq` for appending (creating it with its
    /// header, durably, if new).
    pub fn open(dir: &Path, first_seq: u64, durability: Durability) -> Result<LogWriter, StoreError> {
        let path = dir.join(format!("log-{first_seq:020}.log"));
        let exists = path.exists();
        use std::os::unix::fs::OpenOptionsExt;
        let mut file = OpenOptions::new()
            .create(true)
            .append(true)
            .mode(0o600)
            .open(&path)
            .map_err(io(&path))?;
        if !exists || file.metadata().map_err(io(&path))?.len() == 0 {
            file.write_all(LOG_MAGIC)
                .and_then(|_| file.sync_all())
                .map_err(io(&path))?;
            sync_dir(dir)?;
        }
        let len = file.metadata().map_err(io(&path))?.len();
        Ok(LogWriter {
            dir: dir.to_path_buf(),
            path,
            file,
            durability,
            buffer: Vec::with_capacity(4096),
            len,
        })
    }

    /// Appends records with one write and, in `fsync` mode, one `fdatasync`: the group
    /// commit of a learner batch.
    pub fn append(&mut self, records: &[Record]) -> Result<(), StoreError> {
        self.buffer.clear();
        for r in records {
            r.encode(&mut self.buffer);
        }
        let written = self.file.write_all(&self.buffer).and_then(|_| {
            if self.durability == Durability::Fsync {
                self.file.sync_data()
            } else {
                Ok(())
            }
        });
        if let Err(error) = written {
            // Best effort: if even this fails, recovery sees a torn tail or damage.
            let _ = self.file.set_len(self.len);
            return Err(io(&self.path)(error));
        }
        self.len += self.buffer.len() as u64;
        Ok(())
    }

    /// The first sequence number of the newest segment, to append to after recovery
    /// (`None` when there is no segment yet).
    pub fn newest_segment(dir: &Path) -> Result<Option<u64>, StoreError> {
        Ok(numbered(dir, "log-", ".log")?.last().map(|s| s.0))
    }

    /// Starts a new segment after a snapshot at `last_seq`, and removes what the two
    /// newest snapshots no longer need.
    pub fn rotate(&mut self, last_seq: u64) -> Result<(), StoreError> {
        self.file.sync_all().map_err(io(&self.path))?;
        *self = LogWriter::open(&self.dir, last_seq + 1, self.durability)?;
        prune(&self.dir)
    }
}

/// Keeps the two newest snapshots and the log segments needed to replay from the
/// older of them.
fn prune(dir: &Path) -> Result<(), StoreError> {
    let snapshots = numbered(dir, "snapshot-", ".bin")?;
    if snapshots.len() <= 2 {
        return Ok(());
    }
    let keep_from = snapshots[snapshots.len() - 2].0;
    for (_, path) in &snapshots[..snapshots.len() - 2] {
        std::fs::remove_file(path).map_err(io(path))?;
    }
    let segments = numbered(dir, "log-", ".log")?;
    // A segment is needed if a later one does not start at or before keep_from + 1.
    for (i, (_, path)) in segments.iter().enumerate() {
        let next_start = segments.get(i + 1).map(|s| s.0);
        if next_start.is_some_and(|n| n <= keep_from + 1) {
            std::fs::remove_file(path).map_err(io(path))?;
        }
    }
    sync_dir(dir)
}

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
        match decode_snapshot(&bytes) {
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

/// The learned counts another robot exported, as `inhandd --import` reads them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Export {
    /// The exporting robot.
    pub origin: u128,
    /// The first sequence number its export covers.
    pub first: u64,
    /// The last.
    pub last: u64,
    /// Its own counts up to `last`.
    pub counts: Counts,
}

/// What importing an export would do.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ImportPlan {
    /// Nothing: counts up to this sequence number of that robot are already in.
    AlreadyImported {
        /// The last sequence number already imported from it.
        last: u64,
    },
    /// Log and apply this record (the counts the export adds to what was imported).
    Apply(Record),
}

/// Decides what an import adds: exports are cumulative, so a newer export of the same
/// robot adds only its difference, and the same export twice adds nothing.
pub fn plan_import(ledger: &Ledger, own_origin: u128, export: &Export) -> Result<ImportPlan, String> {
    if export.origin == own_origin {
        return Err("this export was made by this robot itself".into());
    }
    let before = ledger.imports.get(&export.origin);
    if let Some(before) = before
        && export.last <= before.last
    {
        return Ok(ImportPlan::AlreadyImported { last: before.last });
    }
    let mut delta = Counts::new();
    for (k, (a, s)) in &export.counts {
        let (a0, s0) = before.and_then(|b| b.counts.get(k)).copied().unwrap_or((0, 0));
        if *a < a0 || *s < s0 {
            return Err(format!(
                "object {} {}->{} has fewer counts ({a}/{s}) than already imported from this robot ({a0}/{s0})",
                k.0, k.1, k.2
            ));
        }
        if (a - a0, s - s0) != (0, 0) {
            delta.insert(*k, (a - a0, s - s0));
        }
    }
    if let Some(before) = before
        && let Some(k) = before.counts.keys().find(|k| !export.counts.contains_key(k))
    {
        return Err(format!(
            "object {} {}->{} was imported before but is missing from this export",
            k.0, k.1, k.2
        ));
    }
    Ok(ImportPlan::Apply(Record::Import {
        seq: ledger.last_seq + 1,
        origin: export.origin,
        first: export.first,
        last: export.last,
        counts: delta,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcome(seq: u64) -> Record {
        Record::Outcome {
            seq,
            outcome: Outcome {
                object: ObjectId(1),
                from: GraspId(9),
                to: GraspId(8),
                success: seq.is_multiple_of(2),
            },
        }
    }

    #[test]
    fn records_round_trip_and_recover_in_order() {
        let dir = tempfile::tempdir().unwrap();
        let mut log = LogWriter::open(dir.path(), 1, Durability::Os).unwrap();
        let mut counts = Counts::new();
        counts.insert((2, 8, 6), (5, 3));
        let import = Record::Import {
            seq: 3,
            origin: 77,
            first: 1,
            last: 9,
            counts,
        };
        log.append(&[outcome(1), outcome(2), import.clone()]).unwrap();
        let (ledger, report) = recover(dir.path(), 0, RecoverMode::ReadOnly).unwrap();
        assert_eq!((ledger.last_seq, report.replayed), (3, 3));
        assert_eq!(ledger.own.get(&(1, 9, 8)), Some(&(2, 1)));
        assert_eq!(ledger.imports[&77].counts.get(&(2, 8, 6)), Some(&(5, 3)));
    }

    fn demonstration(seq: u64, grasps: &[u8]) -> Record {
        let mut d = Demonstration {
            object: ObjectId(2),
            len: grasps.len(),
            grasps: [GraspId(0); MAX_PLAN_LEN],
        };
        for (slot, &g) in d.grasps.iter_mut().zip(grasps) {
            *slot = GraspId(g);
        }
        Record::Demonstration {
            seq,
            demonstration: d,
        }
    }

    #[test]
    fn demonstrations_round_trip_through_the_log_and_snapshots() {
        let dir = tempfile::tempdir().unwrap();
        let mut log = LogWriter::open(dir.path(), 1, Durability::Os).unwrap();
        log.append(&[
            demonstration(1, &[8, 6, 22, 2, 15]),
            outcome(2),
            demonstration(3, &[8, 6, 15]),
        ])
        .unwrap();
        let (ledger, _) = recover(dir.path(), 0, RecoverMode::ReadOnly).unwrap();
        assert_eq!(ledger.last_seq, 3);
        assert_eq!(ledger.demonstrations.get(&(2, 8, 15, 6)), Some(&2));
        assert_eq!(ledger.demonstrations.get(&(2, 22, 15, 2)), Some(&1));
        assert_eq!(ledger.demonstrations.values().sum::<u64>(), 6);
        let snapshot = Snapshot {
            catalog_fingerprint: 9,
            ledger: ledger.clone(),
        };
        assert_eq!(decode_snapshot(&encode_snapshot(&snapshot)).unwrap(), snapshot);
    }

    #[test]
    fn snapshots_of_format_1_are_still_read() {
        let mut ledger = Ledger {
            last_seq: 4,
            ..Ledger::default()
        };
        ledger.own.insert((1, 9, 8), (4, 3));
        let snapshot = Snapshot {
            catalog_fingerprint: 5,
            ledger,
        };
        // Format 1: version, fingerprint, last seq, own counts, imports; nothing after.
        let mut body = Vec::new();
        body.extend_from_slice(&1u32.to_le_bytes());
        body.extend_from_slice(&5u64.to_le_bytes());
        body.extend_from_slice(&4u64.to_le_bytes());
        encode_counts(&snapshot.ledger.own, &mut body);
        body.extend_from_slice(&0u32.to_le_bytes());
        let mut bytes = SNAPSHOT_MAGIC.to_vec();
        bytes.extend_from_slice(&(body.len() as u32).to_le_bytes());
        bytes.extend_from_slice(&crc32c::crc32c(&body).to_le_bytes());
        bytes.extend_from_slice(&body);
        assert_eq!(decode_snapshot(&bytes).unwrap(), snapshot);
    }

    #[test]
    fn bad_demonstration_records_are_refused() {
        for grasps in [&[8u8, 8, 15][..], &[8, 15, 6, 15], &[8, 0, 15], &[8, 34], &[8]] {
            let mut bytes = Vec::new();
            demonstration(1, grasps).encode(&mut bytes);
            assert!(Record::decode(&bytes[8..]).is_err(), "{grasps:?}");
        }
        let mut bytes = Vec::new();
        demonstration(1, &[8, 6, 15]).encode(&mut bytes);
        assert_eq!(
            Record::decode(&bytes[8..]).unwrap(),
            demonstration(1, &[8, 6, 15])
        );
    }

    #[test]
    fn a_failed_append_is_cut_back_so_later_records_stay_readable() {
        let dir = tempfile::tempdir().unwrap();
        let mut log = LogWriter::open(dir.path(), 1, Durability::Os).unwrap();
        log.append(&[outcome(1)]).unwrap();
        // Simulate a half-written batch: garbage past the last whole record, then the
        // writer's own recovery from the failed write.
        std::fs::OpenOptions::new()
            .append(true)
            .open(&log.path)
            .unwrap()
            .write_all(&[1, 2, 3])
            .unwrap();
        log.file.set_len(log.len).unwrap();
        log.append(&[outcome(2)]).unwrap();
        let (ledger, report) = recover(dir.path(), 0, RecoverMode::ReadOnly).unwrap();
        assert_eq!((ledger.last_seq, report.replayed, report.torn), (2, 2, None));
    }

    #[test]
    fn imports_add_only_what_is_new() {
        let mut ledger = Ledger::default();
        let mut counts = Counts::new();
        counts.insert((8, 9, 8), (10, 7));
        let export = Export {
            origin: 5,
            first: 1,
            last: 20,
            counts: counts.clone(),
        };
        let ImportPlan::Apply(record) = plan_import(&ledger, 1, &export).unwrap() else {
            panic!("expected counts")
        };
        ledger.apply(&record);
        assert_eq!(
            plan_import(&ledger, 1, &export).unwrap(),
            ImportPlan::AlreadyImported { last: 20 }
        );
        counts.insert((8, 9, 8), (15, 10));
        let newer = Export {
            origin: 5,
            first: 1,
            last: 30,
            counts,
        };
        let ImportPlan::Apply(Record::Import { counts: delta, .. }) =
            plan_import(&ledger, 1, &newer).unwrap()
        else {
            panic!("expected counts")
        };
        assert_eq!(delta.get(&(8, 9, 8)), Some(&(5, 3)));
        assert!(
            plan_import(&ledger, 5, &newer)
                .unwrap_err()
                .contains("this robot itself")
        );
    }
}
