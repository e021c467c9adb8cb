//! Snapshots of the learned counts: `INHSNAP\x01 | len: u32 | crc32c(body): u32 | body`,
//! the body starting with its format (u32, little-endian). Format 3 (written now)
//! follows with the counts in postcard; formats 1 and 2 are read by [`crate::legacy`].

use crate::counts::{Choices, Counts, SequenceCounts};
use crate::dir::{StoreError, write_durably};
use crate::ledger::{Imported, Ledger};
use crate::objects::ObjectChange;
use crate::origin::{ImportDetail, Origin};
use crate::rotations::RotationCounts;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub(crate) const SNAPSHOT_MAGIC: &[u8; 8] = b"INHSNAP\x01";
/// The snapshot format written (1 to 6 are read). Format 4 added the counts of
/// action sequences other than a transition's first candidate; format 5 the
/// rotation trials, own and imported (with imported sequence counts); format 6 adds
/// the registered objects' changes.
pub const SNAPSHOT_FORMAT: u32 = 6;

/// A snapshot's content.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// The catalog it was written for.
    pub catalog_fingerprint: u64,
    /// The learned counts.
    pub ledger: Ledger,
}

#[derive(Serialize, Deserialize)]
struct Body {
    catalog_fingerprint: u64,
    last_seq: u64,
    own: Counts,
    imports: Vec<DetailedImportedEntry>,
    demonstrations: Choices,
    own_sequences: SequenceCounts,
    own_rotations: RotationCounts,
    objects: Vec<ObjectChange>,
}

/// Format 5: format 6 without the objects' changes.
#[derive(Deserialize)]
struct Body5 {
    catalog_fingerprint: u64,
    last_seq: u64,
    own: Counts,
    imports: Vec<DetailedImportedEntry>,
    demonstrations: Choices,
    own_sequences: SequenceCounts,
    own_rotations: RotationCounts,
}

impl From<Body5> for Body {
    fn from(b: Body5) -> Body {
        Body {
            catalog_fingerprint: b.catalog_fingerprint,
            last_seq: b.last_seq,
            own: b.own,
            imports: b.imports,
            demonstrations: b.demonstrations,
            own_sequences: b.own_sequences,
            own_rotations: b.own_rotations,
            objects: Vec::new(),
        }
    }
}

/// An origin's imports in format 5: with the sequence and rotation counts.
#[derive(Serialize, Deserialize)]
struct DetailedImportedEntry {
    origin: Origin,
    last: u64,
    counts: Counts,
    sequences: SequenceCounts,
    rotations: RotationCounts,
}

impl From<ImportedEntry> for DetailedImportedEntry {
    fn from(e: ImportedEntry) -> DetailedImportedEntry {
        DetailedImportedEntry {
            origin: e.origin,
            last: e.last,
            counts: e.counts,
            sequences: SequenceCounts::default(),
            rotations: RotationCounts::default(),
        }
    }
}

/// Format 4: format 5 without the rotation trials.
#[derive(Deserialize)]
struct Body4 {
    catalog_fingerprint: u64,
    last_seq: u64,
    own: Counts,
    imports: Vec<ImportedEntry>,
    demonstrations: Choices,
    own_sequences: SequenceCounts,
}

/// Format 3: format 4 without the sequence counts.
#[derive(Deserialize)]
struct Body3 {
    catalog_fingerprint: u64,
    last_seq: u64,
    own: Counts,
    imports: Vec<ImportedEntry>,
    demonstrations: Choices,
}

impl From<Body4> for Body {
    fn from(b: Body4) -> Body {
        Body::from(Body5 {
            catalog_fingerprint: b.catalog_fingerprint,
            last_seq: b.last_seq,
            own: b.own,
            imports: b.imports.into_iter().map(DetailedImportedEntry::from).collect(),
            demonstrations: b.demonstrations,
            own_sequences: b.own_sequences,
            own_rotations: RotationCounts::default(),
        })
    }
}

impl From<Body3> for Body {
    fn from(b: Body3) -> Body {
        Body::from(Body4 {
            catalog_fingerprint: b.catalog_fingerprint,
            last_seq: b.last_seq,
            own: b.own,
            imports: b.imports,
            demonstrations: b.demonstrations,
            own_sequences: SequenceCounts::default(),
        })
    }
}

#[derive(Serialize, Deserialize)]
struct ImportedEntry {
    origin: Origin,
    last: u64,
    counts: Counts,
}

impl Snapshot {
    /// The framed bytes (format [`SNAPSHOT_FORMAT`]).
    pub fn encode(&self) -> Result<Vec<u8>, postcard::Error> {
        let ledger = &self.ledger;
        let body = Body {
            catalog_fingerprint: self.catalog_fingerprint,
            last_seq: ledger.last_seq,
            own: (*ledger.own).clone(),
            imports: ledger
                .imports
                .iter()
                .map(|(origin, i)| DetailedImportedEntry {
                    origin: *origin,
                    last: i.last,
                    counts: i.counts.clone(),
                    sequences: i.detail.sequences.clone(),
                    rotations: i.detail.rotations.clone(),
                })
                .collect(),
            demonstrations: ledger.demonstrations.clone(),
            own_sequences: ledger.own_sequences.clone(),
            own_rotations: ledger.own_rotations.clone(),
            objects: ledger.objects.clone(),
        };
        let body = postcard::to_extend(&body, SNAPSHOT_FORMAT.to_le_bytes().to_vec())?;
        let mut out = Vec::with_capacity(body.len() + 16);
        out.extend_from_slice(SNAPSHOT_MAGIC);
        out.extend_from_slice(&(body.len() as u32).to_le_bytes());
        out.extend_from_slice(&crc32c::crc32c(&body).to_le_bytes());
        out.extend_from_slice(&body);
        Ok(out)
    }

    /// Reads a snapshot of any format; on damage, the byte offset and why.
    pub fn decode(bytes: &[u8]) -> Result<Snapshot, (u64, &'static str)> {
        if bytes.len() < 16 || &bytes[..8] != SNAPSHOT_MAGIC {
            return Err((0, "not an inhand snapshot (bad magic or too short)"));
        }
        let word = |at: usize| u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
        let (len, crc) = (word(8) as usize, word(12));
        let body = bytes.get(16..16 + len).ok_or((16, "truncated"))?;
        if bytes.len() != 16 + len {
            return Err((16 + len as u64, "trailing bytes"));
        }
        if crc32c::crc32c(body) != crc {
            return Err((16, "checksum mismatch"));
        }
        if body.len() < 4 {
            return Err((16, "truncated"));
        }
        let version = u32::from_le_bytes([body[0], body[1], body[2], body[3]]);
        let at = |e| (16, e);
        match version {
            1 | 2 => crate::legacy::snapshot_body(version, &body[4..])
                .map(|(catalog_fingerprint, ledger)| Snapshot {
                    catalog_fingerprint,
                    ledger,
                })
                .map_err(at),
            3..=SNAPSHOT_FORMAT => match match version {
                3 => postcard::take_from_bytes::<Body3>(&body[4..]).map(|(b, rest)| (Body::from(b), rest)),
                4 => postcard::take_from_bytes::<Body4>(&body[4..]).map(|(b, rest)| (Body::from(b), rest)),
                5 => postcard::take_from_bytes::<Body5>(&body[4..]).map(|(b, rest)| (Body::from(b), rest)),
                _ => postcard::take_from_bytes::<Body>(&body[4..]),
            } {
                Ok((b, [])) => Ok(Snapshot {
                    catalog_fingerprint: b.catalog_fingerprint,
                    ledger: Ledger {
                        last_seq: b.last_seq,
                        own: std::sync::Arc::new(b.own),
                        imports: b
                            .imports
                            .into_iter()
                            .map(|i| {
                                let imported = Imported {
                                    last: i.last,
                                    counts: i.counts,
                                    detail: ImportDetail {
                                        sequences: i.sequences,
                                        rotations: i.rotations,
                                    },
                                };
                                (i.origin, imported)
                            })
                            .collect::<BTreeMap<_, _>>(),
                        demonstrations: b.demonstrations,
                        own_sequences: b.own_sequences,
                        own_rotations: b.own_rotations,
                        objects: b.objects,
                    },
                }),
                Ok(_) => Err(at("trailing bytes in the snapshot body")),
                Err(_) => Err(at("snapshot counts out of range")),
            },
            _ => Err(at("unknown snapshot format version")),
        }
    }

    /// Writes the snapshot durably as `snapshot-<last seq>.bin` in `dir`: a temporary
    /// file, fsync, rename, fsync of the directory.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, StoreError> {
        let path = dir.join(format!("snapshot-{:020}.bin", self.ledger.last_seq));
        let bytes = self.encode().map_err(|e| StoreError::Encode(e.to_string()))?;
        write_durably(dir, "snapshot.tmp", &path, &bytes)?;
        Ok(path)
    }
}
