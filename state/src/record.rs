//! Log records and their encoding.
//!
//! A record on disk (log format 2, [`crate::log`]) is `len: u32 | crc32c(payload): u32 |
//! crc32c(len, crc32c(payload)): u32 | payload`, little-endian: the header's own
//! checksum covers the length that finds the record, so a damaged length is told apart
//! from a write cut short (a torn write leaves a prefix of the right bytes: a whole
//! header always checks). Log format 1 framed records without the header checksum
//! (`len | crc32c(payload) | payload`); such segments are read and upgraded. The
//! payload starts with `seq: u64, kind: u16, format: u16` in every format, so a reader
//! learns what follows before reading it. Format 2 (written now) follows with the
//! record's body in postcard; format 1 bodies (written before) were laid out by hand
//! and are still read ([`crate::legacy`]).

use crate::counts::{Counts, SequenceCounts};
use crate::objects::ObjectChange;
use crate::origin::{ImportDetail, Origin};
use crate::rotations::NamedRotation;
use crate::rotations::RotationCounts;
use inhand_policies::{ActionSequence, Demonstration, GraspId, ObjectId, Outcome};
use serde::{Deserialize, Serialize};

/// The record format written.
pub const RECORD_FORMAT: u16 = 2;
pub(crate) const KIND_OUTCOME: u16 = 1;
pub(crate) const KIND_IMPORT: u16 = 2;
pub(crate) const KIND_DEMONSTRATION: u16 = 3;
pub(crate) const KIND_SEQUENCE_OUTCOME: u16 = 4;
pub(crate) const KIND_ROTATION_OUTCOME: u16 = 5;
pub(crate) const KIND_DETAILED_IMPORT: u16 = 6;
pub(crate) const KIND_OBJECT: u16 = 7;
/// Bytes of `seq`, `kind` and `format` before a record's body.
pub(crate) const PREFIX: usize = 12;
/// The largest payload a reader accepts.
pub(crate) const MAX_RECORD: usize = 1 << 20;
/// The shortest payload of any format: an outcome, or a two-grasp demonstration.
pub(crate) const MIN_PAYLOAD: usize = 16;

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
        origin: Origin,
        /// The first sequence number the export covers.
        first: u64,
        /// Its last sequence number.
        last: u64,
        /// The counts this import added (the difference to what was imported before).
        counts: Counts,
        /// The per-sequence and rotation counts it added (kind 6 when not empty; kind
        /// 2, as before, when empty).
        detail: ImportDetail,
    },
    /// A trial of this robot that executed an action sequence other than its
    /// transition's first candidate (kind 4; a trial of the first is an `Outcome`).
    SequenceOutcome {
        /// Sequence number.
        seq: u64,
        /// The trial.
        outcome: Outcome,
        /// The actions executed (not empty).
        actions: ActionSequence,
    },
    /// A trial of this robot that kept the grasp and turned the object to another
    /// pose class (kind 5).
    RotationOutcome {
        /// Sequence number.
        seq: u64,
        /// The rotation, its pose classes by name.
        rotation: NamedRotation,
        /// Whether it reached the pose class aimed at.
        success: bool,
    },
    /// A human demonstration.
    Demonstration {
        /// Sequence number.
        seq: u64,
        /// The object and the grasps.
        demonstration: Demonstration,
    },
    /// An object registered, renamed or retired (kind 7).
    Object {
        /// Sequence number.
        seq: u64,
        /// The change.
        change: ObjectChange,
    },
}

#[derive(Serialize, Deserialize)]
struct OutcomeBody {
    object: ObjectId,
    from: GraspId,
    to: GraspId,
    success: bool,
}

#[derive(Serialize, Deserialize)]
struct SequenceOutcomeBody {
    object: ObjectId,
    from: GraspId,
    to: GraspId,
    success: bool,
    actions: Vec<u8>,
}

#[derive(Serialize)]
struct RotationOutcomeBodyRef<'a> {
    object: ObjectId,
    grasp: GraspId,
    from: &'a str,
    to: &'a str,
    success: bool,
}

#[derive(Deserialize)]
struct RotationOutcomeBody {
    object: ObjectId,
    grasp: GraspId,
    from: String,
    to: String,
    success: bool,
}

#[derive(Serialize)]
struct ImportBodyRef<'a> {
    origin: Origin,
    first: u64,
    last: u64,
    counts: &'a Counts,
}

#[derive(Deserialize)]
struct ImportBody {
    origin: Origin,
    first: u64,
    last: u64,
    counts: Counts,
}

#[derive(Serialize)]
struct DetailedImportBodyRef<'a> {
    origin: Origin,
    first: u64,
    last: u64,
    counts: &'a Counts,
    sequences: &'a SequenceCounts,
    rotations: &'a RotationCounts,
}

#[derive(Deserialize)]
struct DetailedImportBody {
    origin: Origin,
    first: u64,
    last: u64,
    counts: Counts,
    sequences: SequenceCounts,
    rotations: RotationCounts,
}

#[derive(Serialize)]
struct DemonstrationBodyRef<'a> {
    object: ObjectId,
    grasps: &'a [GraspId],
}

#[derive(Deserialize)]
struct DemonstrationBody {
    object: ObjectId,
    grasps: Vec<GraspId>,
}

impl Record {
    /// Its sequence number.
    pub fn seq(&self) -> u64 {
        match self {
            Record::Outcome { seq, .. }
            | Record::SequenceOutcome { seq, .. }
            | Record::RotationOutcome { seq, .. }
            | Record::Import { seq, .. }
            | Record::Demonstration { seq, .. }
            | Record::Object { seq, .. } => *seq,
        }
    }

    fn kind(&self) -> u16 {
        match self {
            Record::Outcome { .. } => KIND_OUTCOME,
            Record::SequenceOutcome { .. } => KIND_SEQUENCE_OUTCOME,
            Record::RotationOutcome { .. } => KIND_ROTATION_OUTCOME,
            Record::Import { detail, .. } if !detail.is_empty() => KIND_DETAILED_IMPORT,
            Record::Import { .. } => KIND_IMPORT,
            Record::Demonstration { .. } => KIND_DEMONSTRATION,
            Record::Object { .. } => KIND_OBJECT,
        }
    }

    /// Appends the framed bytes of this record (record format [`RECORD_FORMAT`], framed
    /// as log format 2 frames it) to `out`.
    ///
    /// ```
    /// use inhand_policies::{ObjectId, Outcome, grasp_id};
    /// use inhand_state::Record;
    /// let outcome = Outcome { object: ObjectId(8), from: grasp_id!(9), to: grasp_id!(8), success: true };
    /// let mut bytes = Vec::new();
    /// Record::Outcome { seq: 1, outcome }.encode(&mut bytes).unwrap();
    /// // The frame (length, payload checksum, header checksum), then seq, kind, format
    /// // and four bytes.
    /// assert_eq!(bytes.len(), 12 + 16);
    /// ```
    pub fn encode(&self, out: &mut Vec<u8>) -> Result<(), postcard::Error> {
        let mut payload = Vec::with_capacity(MIN_PAYLOAD);
        payload.extend_from_slice(&self.seq().to_le_bytes());
        payload.extend_from_slice(&self.kind().to_le_bytes());
        payload.extend_from_slice(&RECORD_FORMAT.to_le_bytes());
        let payload = match self {
            Record::Outcome { outcome, .. } => postcard::to_extend(
                &OutcomeBody {
                    object: outcome.object,
                    from: outcome.from,
                    to: outcome.to,
                    success: outcome.success,
                },
                payload,
            ),
            Record::SequenceOutcome { outcome, actions, .. } => postcard::to_extend(
                &SequenceOutcomeBody {
                    object: outcome.object,
                    from: outcome.from,
                    to: outcome.to,
                    success: outcome.success,
                    actions: actions.codes().to_vec(),
                },
                payload,
            ),
            Record::RotationOutcome {
                rotation, success, ..
            } => postcard::to_extend(
                &RotationOutcomeBodyRef {
                    object: rotation.object,
                    grasp: rotation.grasp,
                    from: &rotation.from,
                    to: &rotation.to,
                    success: *success,
                },
                payload,
            ),
            Record::Import {
                origin,
                first,
                last,
                counts,
                detail,
                ..
            } if !detail.is_empty() => postcard::to_extend(
                &DetailedImportBodyRef {
                    origin: *origin,
                    first: *first,
                    last: *last,
                    counts,
                    sequences: &detail.sequences,
                    rotations: &detail.rotations,
                },
                payload,
            ),
            Record::Import {
                origin,
                first,
                last,
                counts,
                ..
            } => postcard::to_extend(
                &ImportBodyRef {
                    origin: *origin,
                    first: *first,
                    last: *last,
                    counts,
                },
                payload,
            ),
            Record::Demonstration { demonstration, .. } => postcard::to_extend(
                &DemonstrationBodyRef {
                    object: demonstration.object(),
                    grasps: demonstration.sequence(),
                },
                payload,
            ),
            Record::Object { change, .. } => postcard::to_extend(change, payload),
        }?;
        frame_into(&payload, out);
        Ok(())
    }
}

/// Bytes of a record's frame header in log format 2: length, payload checksum, header
/// checksum.
pub(crate) const FRAME_HEADER: usize = 12;
/// Bytes of a record's frame header in log format 1: length, payload checksum.
pub(crate) const FRAME_HEADER_V1: usize = 8;

/// Appends `payload` framed as log format 2 writes it.
pub(crate) fn frame_into(payload: &[u8], out: &mut Vec<u8>) {
    let start = out.len();
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    out.extend_from_slice(&crc32c::crc32c(payload).to_le_bytes());
    let header_crc = crc32c::crc32c(&out[start..start + 8]);
    out.extend_from_slice(&header_crc.to_le_bytes());
    out.extend_from_slice(payload);
}

/// The whole of `bytes` as one `T`.
fn exactly<'a, T: Deserialize<'a>>(bytes: &'a [u8], what: &'static str) -> Result<T, &'static str> {
    match postcard::take_from_bytes::<T>(bytes) {
        Ok((value, [])) => Ok(value),
        Ok(_) => Err("trailing bytes in a record"),
        Err(_) => Err(what),
    }
}

pub(crate) fn decode_body(seq: u64, kind: u16, body: &[u8]) -> Result<Record, &'static str> {
    match kind {
        KIND_OUTCOME => {
            let b: OutcomeBody = exactly(body, "outcome record out of range")?;
            if b.from == b.to {
                return Err("outcome record out of range");
            }
            Ok(Record::Outcome {
                seq,
                outcome: Outcome {
                    object: b.object,
                    from: b.from,
                    to: b.to,
                    success: b.success,
                },
            })
        }
        KIND_SEQUENCE_OUTCOME => {
            let b: SequenceOutcomeBody = exactly(body, "outcome record out of range")?;
            let actions = ActionSequence::new(&b.actions)
                .filter(|s| !s.is_empty())
                .ok_or("outcome record's action sequence out of range")?;
            if b.from == b.to {
                return Err("outcome record out of range");
            }
            Ok(Record::SequenceOutcome {
                seq,
                outcome: Outcome {
                    object: b.object,
                    from: b.from,
                    to: b.to,
                    success: b.success,
                },
                actions,
            })
        }
        KIND_ROTATION_OUTCOME => {
            let b: RotationOutcomeBody = exactly(body, "rotation record out of range")?;
            let rotation = NamedRotation {
                object: b.object,
                grasp: b.grasp,
                from: b.from,
                to: b.to,
            };
            if !rotation.is_valid() {
                return Err("rotation record out of range");
            }
            Ok(Record::RotationOutcome {
                seq,
                rotation,
                success: b.success,
            })
        }
        KIND_IMPORT => {
            let b: ImportBody = exactly(body, "import record out of range")?;
            Ok(Record::Import {
                seq,
                origin: b.origin,
                first: b.first,
                last: b.last,
                counts: b.counts,
                detail: ImportDetail::default(),
            })
        }
        KIND_DETAILED_IMPORT => {
            let b: DetailedImportBody = exactly(body, "import record out of range")?;
            Ok(Record::Import {
                seq,
                origin: b.origin,
                first: b.first,
                last: b.last,
                counts: b.counts,
                detail: ImportDetail {
                    sequences: b.sequences,
                    rotations: b.rotations,
                },
            })
        }
        KIND_DEMONSTRATION => {
            let b: DemonstrationBody = exactly(body, "demonstration record out of range")?;
            let demonstration =
                Demonstration::new(b.object, &b.grasps).map_err(|_| "demonstration record out of range")?;
            Ok(Record::Demonstration { seq, demonstration })
        }
        KIND_OBJECT => {
            let change: ObjectChange = exactly(body, "object record out of range")?;
            Ok(Record::Object { seq, change })
        }
        _ => Err("unknown record kind"),
    }
}
