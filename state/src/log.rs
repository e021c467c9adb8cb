//! The event log: segments of framed records, appended with one write and (in
//! `fsync` mode) one `fdatasync` per batch, rotated after each snapshot.

use crate::dir::{StoreError, io, numbered, sync_dir};
use crate::record::Record;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The first bytes of every log segment written now (format 2: each record's header
/// has its own checksum, [`crate::record`]).
pub(crate) const LOG_MAGIC: &[u8; 8] = b"INHLOG\0\x02";
/// The first bytes of a format 1 segment (headers without a checksum): read, and
/// upgraded to format 2 by recovery before anything is appended.
pub(crate) const LOG_MAGIC_V1: &[u8; 8] = b"INHLOG\0\x01";

/// The log format of a segment's first bytes: 2, 1, or `None` for neither.
pub(crate) fn segment_format(bytes: &[u8]) -> Option<u8> {
    match bytes.get(..LOG_MAGIC.len()) {
        Some(m) if m == LOG_MAGIC => Some(2),
        Some(m) if m == LOG_MAGIC_V1 => Some(1),
        _ => None,
    }
}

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

/// The log writer: appends framed records to the current segment.
pub struct LogWriter {
    dir: PathBuf,
    pub(crate) path: PathBuf,
    /// Shared with a thread that syncs it ([`LogWriter::sync_target`]).
    pub(crate) file: std::sync::Arc<File>,
    durability: Durability,
    buffer: Vec<u8>,
    /// Bytes of whole records in the segment: a failed append is cut back to it, so
    /// a half-written batch never sits before later good records.
    pub(crate) len: u64,
    /// Where the batch written but not yet committed ends.
    written: Option<u64>,
}

/// A batch [`LogWriter::write`] put in the segment, waiting for
/// [`LogWriter::commit`].
#[derive(Debug)]
#[must_use = "a written batch is part of the log only once committed"]
pub struct Written {
    end: u64,
}

impl LogWriter {
    /// Opens the segment that starts at `first_seq` for appending (creating it with its
    /// header, durably, if new).
    pub fn open(dir: &Path, first_seq: u64, durability: Durability) -> Result<LogWriter, StoreError> {
        let path = dir.join(format!("log-{first_seq:020}.log"));
        let exists = path.exists();
        use std::os::unix::fs::OpenOptionsExt;
        let mut file = crate::dir::nofollow()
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
        if len > 0 {
            let mut head = [0u8; 8];
            let read = std::io::Read::read(
                &mut crate::dir::nofollow().read(true).open(&path).map_err(io(&path))?,
                &mut head,
            )
            .map_err(io(&path))?;
            if segment_format(&head[..read]) != Some(2) {
                // Recovery upgrades format 1 before a writer opens; never mix formats.
                return Err(StoreError::Corrupt {
                    path,
                    offset: 0,
                    message: "not a format 2 log segment; run recovery (start inhandd) first".into(),
                });
            }
        }
        Ok(LogWriter {
            dir: dir.to_path_buf(),
            path,
            durability,
            file: std::sync::Arc::new(file),
            buffer: Vec::with_capacity(4096),
            len,
            written: None,
        })
    }

    /// Appends records with one write and, in `fsync` mode, one `fdatasync`: the group
    /// commit of a learner batch. The same as [`LogWriter::write`], then the sync, then
    /// [`LogWriter::commit`].
    pub fn append(&mut self, records: &[Record]) -> Result<(), StoreError> {
        let written = self.write(records)?;
        let synced = match self.sync_target() {
            Some(file) => file.sync_data(),
            None => Ok(()),
        };
        self.commit(written, synced)
    }

    /// Writes records to the segment with one write, without syncing: the first half of
    /// an append whose sync runs elsewhere (the daemon folds the batch meanwhile). The
    /// batch is not part of the log until [`LogWriter::commit`] settles it, and nothing
    /// may be written before then (one batch at a time). A failed write is cut back.
    pub fn write(&mut self, records: &[Record]) -> Result<Written, StoreError> {
        debug_assert!(
            self.written.is_none(),
            "a batch was written while another waited for its commit"
        );
        self.buffer.clear();
        for r in records {
            r.encode(&mut self.buffer)
                .map_err(|e| StoreError::Encode(e.to_string()))?;
        }
        if let Err(error) = (&*self.file).write_all(&self.buffer) {
            self.cut_back();
            return Err(io(&self.path)(error));
        }
        let end = self.len + self.buffer.len() as u64;
        self.written = Some(end);
        Ok(Written { end })
    }

    /// The segment's file, to `fdatasync` a written batch with (from any thread), in
    /// `fsync` mode; `None` with `os`, where a written batch is committed as it is.
    pub fn sync_target(&self) -> Option<std::sync::Arc<File>> {
        self.syncs().then(|| self.file.clone())
    }

    /// Settles a written batch with how its sync went (`Ok(())` when nothing syncs): it
    /// becomes part of the log, or, if the sync failed, is cut back so a batch that was
    /// never acknowledged does not sit before later good records.
    pub fn commit(&mut self, written: Written, synced: std::io::Result<()>) -> Result<(), StoreError> {
        debug_assert_eq!(self.written, Some(written.end), "a commit of another batch");
        self.written = None;
        match synced {
            Ok(()) => {
                self.len = written.end;
                Ok(())
            }
            Err(error) => {
                self.cut_back();
                Err(io(&self.path)(error))
            }
        }
    }

    /// Cuts the segment back to its whole records. Best effort: if even this fails,
    /// recovery sees a torn tail or damage.
    fn cut_back(&mut self) {
        let _ = self.file.set_len(self.len);
    }

    /// Whether each append ends with an `fdatasync` (`durability = "fsync"`).
    pub fn syncs(&self) -> bool {
        self.durability == Durability::Fsync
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

/// Rewrites the format 1 segment `path`, whose whole records are `bytes` (its magic
/// first), in format 2, record for record: a temporary file beside it, synced, renamed
/// over it, the directory synced. Nothing is lost at any point: until the rename the
/// old segment is the one read.
pub(crate) fn upgrade_segment(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    use crate::record::FRAME_HEADER_V1;
    let mut out = LOG_MAGIC.to_vec();
    let mut at = LOG_MAGIC_V1.len().min(bytes.len());
    while at + FRAME_HEADER_V1 <= bytes.len() {
        let len = u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]) as usize;
        let Some(payload) = bytes.get(at + FRAME_HEADER_V1..at + FRAME_HEADER_V1 + len) else {
            break;
        };
        crate::record::frame_into(payload, &mut out);
        at += FRAME_HEADER_V1 + len;
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let tmp = path.with_extension("log.upgrading");
    let _ = std::fs::remove_file(&tmp);
    let mut f = crate::dir::create_new(&tmp)?;
    f.write_all(&out).and_then(|_| f.sync_all()).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))?;
    sync_dir(dir)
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
