//! Readers of the formats written before records and snapshots moved to postcard:
//! record format 1 and snapshot formats 1 and 2, laid out by hand. Kept so a robot's
//! state from any release stays readable; nothing writes them any more.
//!
//! Format 1 record bodies: an outcome is object, from, to and success, one byte each;
//! an import is the origin (u128), first and last (u64) and the counts; a
//! demonstration is the object, the number of grasps and the grasps, one byte each.
//! Counts are `n: u32` then n times `object, from, to, 0` (bytes), attempts and
//! successes (u64). Snapshot bodies 1 and 2: version (u32), catalog fingerprint (u64),
//! last sequence (u64), own counts, `n: u32` imports of origin (u128), last (u64) and
//! counts; format 2 adds `n: u32` demonstration counts of `object, state, task,
//! action` (bytes) and the count (u64).

use crate::counts::{Choice, Choices, Counts, Tally, Transition};
use crate::ledger::{Imported, Ledger};
use crate::origin::Origin;
use crate::record::{KIND_DEMONSTRATION, KIND_IMPORT, KIND_OUTCOME, PREFIX, RECORD_FORMAT, Record};
use inhand_policies::{Demonstration, GraspId, MAX_PLAN_LEN, ObjectId, Outcome};
use std::collections::BTreeMap;

/// Reads little-endian fields off the front of a byte slice.
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn bytes<const N: usize>(&mut self) -> Result<[u8; N], &'static str> {
        if self.0.len() < N {
            return Err("record too short");
        }
        let (head, tail) = self.0.split_at(N);
        self.0 = tail;
        head.try_into().map_err(|_| "record too short")
    }
    fn u32(&mut self) -> Result<u32, &'static str> {
        self.bytes::<4>().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Result<u64, &'static str> {
        self.bytes::<8>().map(u64::from_le_bytes)
    }
    fn grasp(&mut self, why: &'static str) -> Result<GraspId, &'static str> {
        GraspId::new(self.bytes::<1>()?[0]).map_err(|_| why)
    }
}

/// A format 1 record body.
pub(crate) fn record_body(seq: u64, kind: u16, body: &[u8]) -> Result<Record, &'static str> {
    let mut r = Reader(body);
    let record = match kind {
        KIND_OUTCOME => {
            let [o, f, t, s] = r.bytes::<4>()?;
            let grasp = |g: u8| GraspId::new(g).map_err(|_| "outcome record out of range");
            let (from, to) = (grasp(f)?, grasp(t)?);
            if s > 1 || from == to {
                return Err("outcome record out of range");
            }
            Record::Outcome {
                seq,
                outcome: Outcome {
                    object: ObjectId(u32::from(o)),
                    from,
                    to,
                    success: s == 1,
                },
            }
        }
        KIND_IMPORT => Record::Import {
            seq,
            origin: Origin(u128::from_le_bytes(r.bytes::<16>()?)),
            first: r.u64()?,
            last: r.u64()?,
            counts: counts(&mut r)?,
            detail: Default::default(),
        },
        KIND_DEMONSTRATION => {
            let [object, len] = r.bytes::<2>()?;
            let len = usize::from(len);
            if !(2..=MAX_PLAN_LEN).contains(&len) || r.0.len() != len {
                return Err("demonstration record of a bad length");
            }
            let mut grasps = Vec::with_capacity(len);
            for _ in 0..len {
                grasps.push(r.grasp("demonstration record out of range")?);
            }
            let demonstration = Demonstration::new(ObjectId(u32::from(object)), &grasps)
                .map_err(|_| "demonstration record out of range")?;
            Record::Demonstration { seq, demonstration }
        }
        _ => return Err("unknown record kind"),
    };
    if !r.0.is_empty() {
        return Err("trailing bytes in a record");
    }
    Ok(record)
}

fn counts(r: &mut Reader<'_>) -> Result<Counts, &'static str> {
    let n = r.u32()? as usize;
    if n > 33 * 33 * 64 {
        return Err("too many counts");
    }
    let mut counts = Counts::default();
    for _ in 0..n {
        let [o, f, t, _] = r.bytes::<4>()?;
        let (attempts, successes) = (r.u64()?, r.u64()?);
        let grasp = |g: u8| GraspId::new(g).map_err(|_| "counts out of range");
        let (from, to) = (grasp(f)?, grasp(t)?);
        if successes > attempts || from == to {
            return Err("counts out of range");
        }
        let transition = Transition {
            object: ObjectId(u32::from(o)),
            from,
            to,
        };
        counts.add(transition, Tally { attempts, successes });
    }
    Ok(counts)
}

/// A snapshot body of format 1 or 2 (after its version word): the catalog's
/// fingerprint and the ledger.
pub(crate) fn snapshot_body(version: u32, body: &[u8]) -> Result<(u64, Ledger), &'static str> {
    let mut r = Reader(body);
    let catalog_fingerprint = r.u64()?;
    let last_seq = r.u64()?;
    let own = counts(&mut r)?;
    let mut imports = BTreeMap::new();
    for _ in 0..r.u32()? {
        let origin = Origin(u128::from_le_bytes(r.bytes::<16>()?));
        let last = r.u64()?;
        imports.insert(
            origin,
            Imported {
                last,
                counts: counts(&mut r)?,
                detail: Default::default(),
            },
        );
    }
    let mut demonstrations = Choices::default();
    if version >= 2 {
        let n = r.u32()? as usize;
        if n > 33 * 33 * 33 * 64 {
            return Err("too many demonstration counts");
        }
        for _ in 0..n {
            let [o, s, t, a] = r.bytes::<4>()?;
            let count = r.u64()?;
            let grasp = |g: u8| GraspId::new(g).map_err(|_| "demonstration counts out of range");
            let (state, task, action) = (grasp(s)?, grasp(t)?, grasp(a)?);
            if state == task || state == action {
                return Err("demonstration counts out of range");
            }
            let choice = Choice {
                object: ObjectId(u32::from(o)),
                state,
                task,
                action,
            };
            demonstrations.add(choice, count);
        }
    }
    if !r.0.is_empty() {
        return Err("trailing bytes in the snapshot body");
    }
    Ok((
        catalog_fingerprint,
        Ledger {
            last_seq,
            own: own.into(),
            imports,
            demonstrations,
            own_sequences: Default::default(),
            own_rotations: Default::default(),
            objects: Vec::new(),
        },
    ))
}

// The format dispatch lives here, beside the old formats' readers, so the record
// module (the current format) needs nothing of this one.
impl Record {
    /// Decodes a payload of any format read so far.
    pub(crate) fn decode(payload: &[u8]) -> Result<Record, &'static str> {
        if payload.len() < PREFIX {
            return Err("record too short");
        }
        let seq = u64::from_le_bytes(payload[..8].try_into().map_err(|_| "record too short")?);
        let kind = u16::from_le_bytes([payload[8], payload[9]]);
        let format = u16::from_le_bytes([payload[10], payload[11]]);
        let body = &payload[PREFIX..];
        match format {
            1 => record_body(seq, kind, body),
            RECORD_FORMAT => crate::record::decode_body(seq, kind, body),
            _ => Err("unknown record format version"),
        }
    }
}
