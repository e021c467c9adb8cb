//! State directories written by the old writers (record format 1, snapshot formats 1
//! and 2; see `fixtures/README.md`) are read after the move to postcard, with the
//! counts they were made with, and a model rebuilt from them is the one the old daemon
//! had. What they hold is written out here by hand, from the commands that made them.

use inhand_policies::{
    ExpertTable, GraspId, ObjectCatalog, ObjectId, Planner, PlannerConfig, Taxonomy, grasp_id,
};
use inhand_state::*;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn t(object: u8, from: GraspId, to: GraspId) -> Transition {
    Transition {
        object: ObjectId(u32::from(object)),
        from,
        to,
    }
}

fn tally(attempts: u64, successes: u64) -> Tally {
    Tally { attempts, successes }
}

const BOTTLE: u8 = 8;
const PEN: u8 = 2;
const ORANGE: u8 = 6;

/// The (kind, format) of every record framed in a log segment, read off the frames.
fn kinds_and_formats(segment: &Path) -> Vec<(u16, u16)> {
    let bytes = std::fs::read(segment).unwrap();
    // Log format 1 frames have an 8-byte header, format 2 a 12-byte one.
    let header = match &bytes[..8] {
        b"INHLOG\0\x01" => 8,
        b"INHLOG\0\x02" => 12,
        other => panic!("not a log segment: {other:?}"),
    };
    let mut out = Vec::new();
    let mut at = 8; // the segment's magic
    while at < bytes.len() {
        let len = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        let payload = &bytes[at + header..at + header + len];
        out.push((
            u16::from_le_bytes([payload[8], payload[9]]),
            u16::from_le_bytes([payload[10], payload[11]]),
        ));
        at += header + len;
    }
    out
}

/// A copy of fixture `name` in a temporary directory, to recover with changes.
fn copy_of(name: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(fixture(name)).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.path().join(path.file_name().unwrap())).unwrap();
    }
    dir
}

#[test]
fn format_1_segments_are_upgraded_to_format_2_without_loss_and_then_every_header_is_checked() {
    for (name, expected) in [("v1-snapshot", v1_ledger()), ("v2-snapshot", v2_ledger())] {
        let dir = copy_of(name);
        let first = dir.path().join("log-00000000000000000001.log");
        let before = kinds_and_formats(&first);
        let (ledger, report) = recover(dir.path(), catalog(), RecoverMode::Repair).unwrap();
        assert_eq!(ledger, expected, "{name}");
        assert!(report.upgraded.contains(&first), "{name}: {report:?}");
        let bytes = std::fs::read(&first).unwrap();
        assert_eq!(&bytes[..8], b"INHLOG\0\x02", "{name}");
        // Record for record: the same kinds, record formats and payloads.
        assert_eq!(kinds_and_formats(&first), before, "{name}");
        // Read again: nothing more to upgrade, the same counts; and the log alone too.
        let (again, report) = recover(dir.path(), catalog(), RecoverMode::Repair).unwrap();
        assert_eq!((again, report.upgraded.len()), (expected.clone(), 0), "{name}");
        let log_only = tempfile::tempdir().unwrap();
        std::fs::copy(&first, log_only.path().join("log-00000000000000000001.log")).unwrap();
        let (replayed, _) = recover(log_only.path(), catalog(), RecoverMode::ReadOnly).unwrap();
        assert_eq!(replayed.last_seq, before.len() as u64, "{name}");
        // The upgraded log's last record's length field flipped: damage, not a torn tail.
        let mut damaged = bytes.clone();
        let last = last_record_offset(&damaged);
        damaged[last] ^= 0x01;
        std::fs::write(log_only.path().join("log-00000000000000000001.log"), &damaged).unwrap();
        let refused = recover(log_only.path(), catalog(), RecoverMode::Repair).unwrap_err();
        assert!(
            matches!(refused, StoreError::DamagedLog { offset, .. } if offset == last as u64),
            "{name}: {refused}"
        );
    }
    // Read-only recovery changes nothing.
    let dir = copy_of("v1-snapshot");
    let (_, report) = recover(dir.path(), catalog(), RecoverMode::ReadOnly).unwrap();
    assert!(report.upgraded.is_empty());
    let bytes = std::fs::read(dir.path().join("log-00000000000000000001.log")).unwrap();
    assert_eq!(&bytes[..8], b"INHLOG\0\x01");
}

/// Where the last record of a format 2 segment starts.
fn last_record_offset(bytes: &[u8]) -> usize {
    let (mut at, mut last) = (8, 8);
    while at < bytes.len() {
        last = at;
        at += 12 + u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    }
    last
}

fn catalog() -> u64 {
    Planner::shipped().catalog_fingerprint()
}

/// The model a planner rebuilds from a ledger, as the daemon does at start, on the
/// expert table the fixtures' daemon shipped with (the table has since been rebuilt;
/// the counts are independent of it, the model's fingerprint is not).
fn planner_of(ledger: &Ledger) -> Planner {
    let taxonomy = Taxonomy::shipped();
    let objects = ObjectCatalog::shipped(&taxonomy);
    let table = ExpertTable::parse(include_str!("fixtures/expert_prior-v1.txt")).unwrap();
    let mut planner = Planner::new(taxonomy, objects, table, PlannerConfig::default()).unwrap();
    planner.add_observed(&ledger.observed()).unwrap();
    planner
        .add_demonstrated(&ledger.demonstrations.demonstrated())
        .unwrap();
    planner
}

fn model_fingerprint(ledger: &Ledger) -> u64 {
    planner_of(ledger).model().fingerprint()
}

fn v1_ledger() -> Ledger {
    let mut own = Counts::default();
    own.add(t(BOTTLE, grasp_id!(9), grasp_id!(8)), tally(4, 3));
    own.add(t(PEN, grasp_id!(8), grasp_id!(6)), tally(2, 2));
    Ledger {
        last_seq: 6,
        own: own.into(),
        ..Ledger::default()
    }
}

fn v2_ledger() -> Ledger {
    let mut own = Counts::default();
    own.add(t(BOTTLE, grasp_id!(9), grasp_id!(8)), tally(2, 1));
    own.add(t(PEN, grasp_id!(6), grasp_id!(22)), tally(1, 1));
    let mut imported = Counts::default();
    imported.add(t(BOTTLE, grasp_id!(9), grasp_id!(8)), tally(2, 2));
    imported.add(t(PEN, grasp_id!(22), grasp_id!(2)), tally(1, 0));
    let mut demonstrations = Choices::default();
    let choice = |object: u8, state, task, action| Choice {
        object: ObjectId(u32::from(object)),
        state,
        task,
        action,
    };
    for (s, a) in [(8, 6), (6, 22), (22, 5), (5, 15)] {
        let (s, a) = (GraspId::new(s).unwrap(), GraspId::new(a).unwrap());
        demonstrations.add(choice(PEN, s, grasp_id!(15), a), 2);
    }
    demonstrations.add(choice(ORANGE, grasp_id!(3), grasp_id!(26), grasp_id!(11)), 1);
    demonstrations.add(choice(ORANGE, grasp_id!(11), grasp_id!(26), grasp_id!(26)), 1);
    let origin: Origin = "dbfdbeb08cdcf4db1c0cfe583ccd1283".parse().unwrap();
    Ledger {
        last_seq: 7,
        own: own.into(),
        imports: [(
            origin,
            Imported {
                last: 3,
                counts: imported,
                detail: Default::default(),
            },
        )]
        .into(),
        demonstrations,
        own_sequences: Default::default(),
        own_rotations: Default::default(),
        objects: Vec::new(),
    }
}

#[test]
fn a_format_1_snapshot_is_read_with_its_counts() {
    let dir = fixture("v1-snapshot");
    let bytes = std::fs::read(dir.join("snapshot-00000000000000000006.bin")).unwrap();
    assert_eq!(
        u32::from_le_bytes(bytes[16..20].try_into().unwrap()),
        1,
        "format 1"
    );
    let snapshot = Snapshot::decode(&bytes).unwrap();
    assert_eq!(snapshot.catalog_fingerprint, catalog());
    assert_eq!(snapshot.ledger, v1_ledger());
    // As a state directory: the snapshot, nothing left to replay.
    let (ledger, report) = recover(&dir, catalog(), RecoverMode::ReadOnly).unwrap();
    assert_eq!((ledger, report.replayed), (v1_ledger(), 0));
    // Its log of format 1 records alone gives the same counts.
    let records_only = tempfile::tempdir().unwrap();
    std::fs::copy(
        dir.join("log-00000000000000000001.log"),
        records_only.path().join("log-00000000000000000001.log"),
    )
    .unwrap();
    let (ledger, report) = recover(records_only.path(), catalog(), RecoverMode::ReadOnly).unwrap();
    assert_eq!((ledger, report.replayed), (v1_ledger(), 6));
}

#[test]
fn a_format_1_log_of_every_kind_and_a_format_2_snapshot_are_read_with_their_counts() {
    let dir = fixture("v2-snapshot");
    // The log holds an import (kind 2), outcomes (1) and demonstrations (3), all in
    // record format 1.
    assert_eq!(
        kinds_and_formats(&dir.join("log-00000000000000000001.log")),
        [(2, 1), (1, 1), (1, 1), (1, 1), (3, 1), (3, 1), (3, 1)]
    );
    let bytes = std::fs::read(dir.join("snapshot-00000000000000000007.bin")).unwrap();
    assert_eq!(
        u32::from_le_bytes(bytes[16..20].try_into().unwrap()),
        2,
        "format 2"
    );
    let snapshot = Snapshot::decode(&bytes).unwrap();
    assert_eq!(snapshot.ledger, v2_ledger());
    // The state directory as the daemon recovers it.
    let (ledger, _) = recover(&dir, catalog(), RecoverMode::ReadOnly).unwrap();
    assert_eq!(ledger, v2_ledger());
    // The log alone, replayed from empty, gives the same counts.
    let log_only = tempfile::tempdir().unwrap();
    std::fs::copy(
        dir.join("log-00000000000000000001.log"),
        log_only.path().join("log-00000000000000000001.log"),
    )
    .unwrap();
    let (replayed, report) = recover(log_only.path(), catalog(), RecoverMode::ReadOnly).unwrap();
    assert_eq!((replayed, report.replayed), (v2_ledger(), 7));
    // The state of per-class days opens with every count kept: class k's counts are
    // its first object's (object k, named as the class), and reach the class's other
    // objects through the pool.
    let planner = planner_of(&ledger);
    for o in ledger.observed() {
        let object = planner.objects().known(o.object).unwrap();
        assert_eq!(object.class.index(), o.object.index(), "{}", object.name);
        assert_eq!(
            planner.model().observed(o.object, o.from, o.to),
            (o.attempts, o.successes)
        );
    }
    let spoon = planner.objects().resolve("spoon").unwrap();
    let (from, to) = (grasp_id!(6), grasp_id!(22));
    assert_eq!(planner.model().observed(spoon, from, to), (0, 0));
    assert_ne!(
        planner.model().probability(spoon, from, to),
        planner.model().initial_probability(spoon, from, to),
        "the pen's trial moves its class-mate"
    );
    let origin = std::fs::read_to_string(dir.join("ORIGIN")).unwrap();
    assert_eq!(origin.trim(), "bf5901c951f85bf012b22cd558edd5a1");
}

#[test]
fn old_state_rewritten_in_the_new_formats_reads_back_the_same() {
    for (name, expected) in [("v1-snapshot", v1_ledger()), ("v2-snapshot", v2_ledger())] {
        let (ledger, _) = recover(&fixture(name), catalog(), RecoverMode::ReadOnly).unwrap();
        let dir = tempfile::tempdir().unwrap();
        // A snapshot of format 3 and a log of format 2 records replaying the same counts.
        let path = Snapshot {
            catalog_fingerprint: catalog(),
            ledger: ledger.clone(),
        }
        .write(dir.path())
        .unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(
            u32::from_le_bytes(bytes[16..20].try_into().unwrap()),
            SNAPSHOT_FORMAT
        );
        let (read, _) = recover(dir.path(), catalog(), RecoverMode::ReadOnly).unwrap();
        assert_eq!(read, expected, "{name}");
        assert_eq!(model_fingerprint(&read), model_fingerprint(&expected));
    }
}

#[test]
fn the_same_events_logged_in_format_2_give_the_same_counts() {
    let dir = tempfile::tempdir().unwrap();
    let mut log = LogWriter::open(dir.path(), 1, Durability::Os).unwrap();
    let mut imported = Counts::default();
    imported.add(t(BOTTLE, grasp_id!(9), grasp_id!(8)), tally(2, 2));
    imported.add(t(PEN, grasp_id!(22), grasp_id!(2)), tally(1, 0));
    let outcome = |seq, object, from, to, success| Record::Outcome {
        seq,
        outcome: inhand_policies::Outcome {
            object: ObjectId(u32::from(object)),
            from,
            to,
            success,
        },
    };
    let demonstration = |seq, object, grasps: &[u8]| {
        let grasps: Vec<GraspId> = grasps.iter().map(|&g| GraspId::new(g).unwrap()).collect();
        Record::Demonstration {
            seq,
            demonstration: inhand_policies::Demonstration::new(ObjectId(u32::from(object)), &grasps).unwrap(),
        }
    };
    log.append(&[
        Record::Import {
            seq: 1,
            origin: "dbfdbeb08cdcf4db1c0cfe583ccd1283".parse().unwrap(),
            first: 1,
            last: 3,
            counts: imported,
            detail: Default::default(),
        },
        outcome(2, BOTTLE, grasp_id!(9), grasp_id!(8), true),
        outcome(3, BOTTLE, grasp_id!(9), grasp_id!(8), false),
        outcome(4, PEN, grasp_id!(6), grasp_id!(22), true),
        demonstration(5, PEN, &[8, 6, 22, 5, 15]),
        demonstration(6, PEN, &[8, 6, 22, 5, 15]),
        demonstration(7, ORANGE, &[3, 11, 26]),
    ])
    .unwrap();
    let segment = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "log"))
        .unwrap();
    assert!(
        kinds_and_formats(&segment)
            .iter()
            .all(|&(_, format)| format == RECORD_FORMAT)
    );
    let (ledger, report) = recover(dir.path(), catalog(), RecoverMode::ReadOnly).unwrap();
    assert_eq!((ledger, report.replayed), (v2_ledger(), 7));
}
