//! # inhand-state: durable learning
//!
//! A robot's state directory: the append-only log of every event the daemon
//! acknowledged, snapshots of the learned counts, recovery after a crash, and the
//! portable export another robot imports. The daemon writes it; the `inhand` command
//! reads it offline (`--state-dir`).
//!
//! Why it is shaped this way:
//! - **No transport.** Nothing here knows iceoryx2 or a request thread: durable state is
//!   files and counts, testable on its own and readable by tools that never start a
//!   daemon.
//! - **Counts, not floats.** What is kept is integer counts ([`Counts`], [`Choices`])
//!   keyed by named ids; the model is rebuilt from them, so a replay is bit-identical
//!   to the live model.
//! - **Hand-written framing, a maintained encoding.** Each record and snapshot is
//!   framed by hand (length, CRC32C, and a format number read before anything else) so
//!   a torn tail or a flipped bit is found and located to the byte. A log record's
//!   header has a checksum of its own (log format 2, [`Record`]): a flipped length is
//!   damage, refused at its offset, never mistaken for a write cut short and dropped. What is inside the
//!   frame is serde with postcard: a documented, stable encoding (postcard's wire format
//!   is frozen since 1.0) from a maintained crate. The product design named bincode,
//!   but bincode is unmaintained (its last release, 3.0.0, is only a `compile_error!`),
//!   which a format that must stay readable for years cannot build on. Every older
//!   format stays readable ([`legacy`]); tests read fixture files written by the old
//!   writers.
//! - **Checked on the way in.** Decoded ids are [`inhand_policies::GraspId`]s, which
//!   cannot be out of range, and counts refuse stays and successes without attempts,
//!   so a damaged or hostile file is refused with the byte where it went wrong, not
//!   folded.
//!
//! Dependencies: `postcard` (the encoding inside frames), `crc32c` (frame checksums),
//! `serde` (the record, snapshot and export types), `indexmap` (class-ordered maps in
//! the JSON export), `rand` (a new robot's origin id), `thiserror` (errors).

#![warn(missing_docs)]

mod counts;
mod dir;
mod ledger;
pub mod legacy;
mod log;
mod objects;
mod origin;
mod portable;
mod record;
mod recovery;
mod rotations;
mod snapshot;

pub use counts::{Choice, Choices, Counts, SequenceCounts, Tally, Transition};
pub use dir::{Lost, StateDir, StoreError};
pub use ledger::{Imported, Ledger, split_by_sequence};
pub use log::{Durability, LogWriter, Written};
pub use objects::{Millimetres, ObjectChange, ReplayObjectError, replay_objects};
pub use origin::{ImportDetail, Origin};
pub use portable::{
    ChoiceEntry, ClassName, Export, GraspName, ImportError, ImportPlan, ModelDocument, ObjectEntry,
    ObservedEntry, ObservedRotationEntry, ObservedSequenceEntry, SequenceRange, catalog_entries, plan_import,
};
pub use record::{RECORD_FORMAT, Record};
pub use recovery::{RecoverMode, Recovery, recover};
pub use rotations::{MAX_POSE_NAME, NamedRotation, RotationCounts};
pub use snapshot::{SNAPSHOT_FORMAT, Snapshot};

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_hardening;
