//! Round trips through the log and snapshots, the readers of older formats, refusals
//! of bad records, the writer's recovery from a failed append, and import deltas.

use crate::counts::{Choice, Counts, Tally, Transition};
use crate::ledger::Ledger;
use crate::log::{Durability, LogWriter};
use crate::origin::Origin;
use crate::portable::{Export, ImportError, ImportPlan, plan_import};
use crate::record::Record;
use crate::recovery::{RecoverMode, recover};
use crate::snapshot::{SNAPSHOT_MAGIC, Snapshot};
use inhand_policies::{Demonstration, GraspId, ObjectId, Outcome, grasp_id};
use std::io::Write;

/// An outcome record of the can's 9 -> 8, succeeding on even sequence numbers.
pub(crate) fn outcome(seq: u64) -> Record {
    Record::Outcome {
        seq,
        outcome: Outcome {
            object: ObjectId(1),
            from: grasp_id!(9),
            to: grasp_id!(8),
            success: seq.is_multiple_of(2),
        },
    }
}

fn transition(object: u32, from: GraspId, to: GraspId) -> Transition {
    Transition {
        object: ObjectId(object),
        from,
        to,
    }
}

#[test]
fn records_round_trip_and_recover_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let mut log = LogWriter::open(dir.path(), 1, Durability::Os).unwrap();
    let mut counts = Counts::default();
    counts.add(
        transition(2, grasp_id!(8), grasp_id!(6)),
        Tally {
            attempts: 5,
            successes: 3,
        },
    );
    let import = Record::Import {
        seq: 3,
        origin: Origin(77),
        first: 1,
        last: 9,
        counts,
        detail: Default::default(),
    };
    log.append(&[outcome(1), outcome(2), import.clone()]).unwrap();
    let (ledger, report) = recover(dir.path(), 0, RecoverMode::ReadOnly).unwrap();
    assert_eq!((ledger.last_seq, report.replayed), (3, 3));
    assert_eq!(
        ledger.own.get(transition(1, grasp_id!(9), grasp_id!(8))),
        Tally {
            attempts: 2,
            successes: 1
        }
    );
    assert_eq!(
        ledger.imports[&Origin(77)]
            .counts
            .get(transition(2, grasp_id!(8), grasp_id!(6))),
        Tally {
            attempts: 5,
            successes: 3
        }
    );
}

fn demonstration(seq: u64, grasps: &[u8]) -> Record {
    let grasps: Vec<GraspId> = grasps.iter().map(|&g| GraspId::new(g).unwrap()).collect();
    Record::Demonstration {
        seq,
        demonstration: Demonstration::new(ObjectId(2), &grasps).unwrap(),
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
    let choice = |state, task, action| Choice {
        object: ObjectId(2),
        state,
        task,
        action,
    };
    assert_eq!(
        ledger
            .demonstrations
            .get(choice(grasp_id!(8), grasp_id!(15), grasp_id!(6))),
        2
    );
    assert_eq!(
        ledger
            .demonstrations
            .get(choice(grasp_id!(22), grasp_id!(15), grasp_id!(2))),
        1
    );
    assert_eq!(ledger.demonstrations.total(), 6);
    let snapshot = Snapshot {
        catalog_fingerprint: 9,
        ledger: ledger.clone(),
    };
    assert_eq!(Snapshot::decode(&snapshot.encode().unwrap()).unwrap(), snapshot);
}

#[test]
fn snapshots_of_format_1_are_still_read() {
    let mut ledger = Ledger {
        last_seq: 4,
        ..Ledger::default()
    };
    std::sync::Arc::make_mut(&mut ledger.own).add(
        transition(1, grasp_id!(9), grasp_id!(8)),
        Tally {
            attempts: 4,
            successes: 3,
        },
    );
    let snapshot = Snapshot {
        catalog_fingerprint: 5,
        ledger,
    };
    // Format 1: version, fingerprint, last seq, own counts, imports; nothing after.
    let mut body = Vec::new();
    body.extend_from_slice(&1u32.to_le_bytes());
    body.extend_from_slice(&5u64.to_le_bytes());
    body.extend_from_slice(&4u64.to_le_bytes());
    body.extend_from_slice(&1u32.to_le_bytes());
    body.extend_from_slice(&[1, 9, 8, 0]);
    body.extend_from_slice(&4u64.to_le_bytes());
    body.extend_from_slice(&3u64.to_le_bytes());
    body.extend_from_slice(&0u32.to_le_bytes());
    let mut bytes = SNAPSHOT_MAGIC.to_vec();
    bytes.extend_from_slice(&(body.len() as u32).to_le_bytes());
    bytes.extend_from_slice(&crc32c::crc32c(&body).to_le_bytes());
    bytes.extend_from_slice(&body);
    assert_eq!(Snapshot::decode(&bytes).unwrap(), snapshot);
}

#[test]
fn bad_records_are_refused() {
    // Demonstrations of a bad shape cannot even be made; written by hand in format 2
    // (postcard: object, then the grasps as a length and bytes), they are refused.
    for grasps in [&[8u8, 8, 15][..], &[8, 15, 6, 15], &[8, 0, 15], &[8, 34], &[8]] {
        let mut payload = 1u64.to_le_bytes().to_vec();
        payload.extend_from_slice(&3u16.to_le_bytes());
        payload.extend_from_slice(&2u16.to_le_bytes());
        payload.extend_from_slice(&[2, grasps.len() as u8]);
        payload.extend_from_slice(grasps);
        assert!(Record::decode(&payload).is_err(), "{grasps:?}");
    }
    let mut bytes = Vec::new();
    demonstration(1, &[8, 6, 15]).encode(&mut bytes).unwrap();
    assert_eq!(
        Record::decode(&bytes[crate::record::FRAME_HEADER..]).unwrap(),
        demonstration(1, &[8, 6, 15])
    );
    // An outcome that stays, a grasp beyond 33, trailing bytes, an unknown format.
    for body in [
        &[8u8, 9, 9, 1][..],
        &[8, 9, 34, 1],
        &[8, 9, 8, 1, 0],
        &[8, 9, 8, 2],
    ] {
        let mut payload = 1u64.to_le_bytes().to_vec();
        payload.extend_from_slice(&1u16.to_le_bytes());
        payload.extend_from_slice(&2u16.to_le_bytes());
        payload.extend_from_slice(body);
        assert!(Record::decode(&payload).is_err(), "{body:?}");
    }
    let mut bytes = Vec::new();
    outcome(1).encode(&mut bytes).unwrap();
    bytes[crate::record::FRAME_HEADER + 10] = 9; // format 9
    assert_eq!(
        Record::decode(&bytes[crate::record::FRAME_HEADER..]),
        Err("unknown record format version")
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
fn a_batch_whose_sync_failed_is_cut_back_and_the_next_takes_its_place() {
    let dir = tempfile::tempdir().unwrap();
    let mut log = LogWriter::open(dir.path(), 1, Durability::Fsync).unwrap();
    log.append(&[outcome(1)]).unwrap();
    let committed = std::fs::metadata(&log.path).unwrap().len();
    // Written, then synced on another thread, which fails: the batch is not in the log.
    let written = log.write(&[outcome(2), outcome(3)]).unwrap();
    assert!(std::fs::metadata(&log.path).unwrap().len() > committed);
    let target = log.sync_target().expect("fsync mode syncs");
    std::thread::spawn(move || target.sync_data())
        .join()
        .unwrap()
        .unwrap();
    let error = log
        .commit(written, Err(std::io::Error::other("injected sync failure")))
        .unwrap_err();
    assert!(error.to_string().contains("injected sync failure"), "{error}");
    assert_eq!(std::fs::metadata(&log.path).unwrap().len(), committed);
    // The retried events get the same sequence numbers; a good commit keeps them.
    let written = log.write(&[outcome(2)]).unwrap();
    log.commit(written, Ok(())).unwrap();
    let (ledger, report) = recover(dir.path(), 0, RecoverMode::ReadOnly).unwrap();
    assert_eq!((ledger.last_seq, report.replayed, report.torn), (2, 2, None));
}

#[test]
fn only_fsync_mode_has_a_sync_target() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("os")).unwrap();
    let os = LogWriter::open(&dir.path().join("os"), 1, Durability::Os).unwrap();
    assert!(os.sync_target().is_none());
    let fsync = LogWriter::open(dir.path(), 1, Durability::Fsync).unwrap();
    assert!(fsync.sync_target().is_some());
}

#[test]
fn imports_add_only_what_is_new() {
    let mut ledger = Ledger::default();
    let can = transition(8, grasp_id!(9), grasp_id!(8));
    let mut counts = Counts::default();
    counts.add(
        can,
        Tally {
            attempts: 10,
            successes: 7,
        },
    );
    let export = Export {
        origin: Origin(5),
        first: 1,
        last: 20,
        counts: counts.clone(),
        detail: Default::default(),
    };
    let ImportPlan::Apply(record) = plan_import(&ledger, Origin(1), &export).unwrap() else {
        panic!("expected counts")
    };
    ledger.apply(&record);
    assert_eq!(
        plan_import(&ledger, Origin(1), &export).unwrap(),
        ImportPlan::AlreadyImported { last: 20 }
    );
    counts.add(
        can,
        Tally {
            attempts: 5,
            successes: 3,
        },
    );
    let newer = Export {
        origin: Origin(5),
        first: 1,
        last: 30,
        counts,
        detail: Default::default(),
    };
    let ImportPlan::Apply(Record::Import { counts: delta, .. }) =
        plan_import(&ledger, Origin(1), &newer).unwrap()
    else {
        panic!("expected counts")
    };
    assert_eq!(
        delta.get(can),
        Tally {
            attempts: 5,
            successes: 3
        }
    );
    assert_eq!(plan_import(&ledger, Origin(5), &newer), Err(ImportError::Own));
    // A newer export with the same counts (its log grew by other records) and one
    // from a robot with no counts add nothing and are not logged.
    let same = Export {
        last: 25,
        ..export.clone()
    };
    assert_eq!(
        plan_import(&ledger, Origin(1), &same).unwrap(),
        ImportPlan::NothingNew { last: 20 }
    );
    let empty = Export {
        origin: Origin(6),
        first: 1,
        last: 3,
        counts: Counts::default(),
        detail: Default::default(),
    };
    assert_eq!(
        plan_import(&ledger, Origin(1), &empty).unwrap(),
        ImportPlan::NothingNew { last: 0 }
    );
}

mod merges {
    use super::*;
    use proptest::prelude::*;

    /// A robot's cumulative exports: each adds some trials to the one before.
    fn history(origin: u128, steps: &[(u8, u64, u64)]) -> Vec<Export> {
        let mut counts = Counts::default();
        let mut out = Vec::new();
        for (i, &(cell, attempts, successes)) in steps.iter().enumerate() {
            let from = GraspId::from_index(usize::from(cell % 8)).unwrap();
            let to = GraspId::from_index(usize::from(cell % 8) + 8).unwrap();
            counts.add(
                transition(u32::from(cell % 3), from, to),
                Tally {
                    attempts,
                    successes: successes.min(attempts),
                },
            );
            out.push(Export {
                origin: Origin(origin),
                first: 1,
                last: 10 * (i as u64 + 1),
                counts: counts.clone(),
                detail: Default::default(),
            });
        }
        out
    }

    fn merge(deliveries: &[Export]) -> Ledger {
        let mut ledger = Ledger::default();
        for export in deliveries {
            if let ImportPlan::Apply(record) = plan_import(&ledger, Origin(1), export).unwrap() {
                ledger.apply(&record);
            }
        }
        ledger
    }

    proptest! {
        /// Deliveries in any order, repeated, end with each robot's newest export,
        /// so every robot that received the same exports holds the same counts.
        #[test]
        fn any_order_and_any_repeats_give_the_newest_exports(
            a in prop::collection::vec((0u8..24, 1u64..5, 0u64..5), 1..6),
            b in prop::collection::vec((0u8..24, 1u64..5, 0u64..5), 1..6),
            order in prop::collection::vec(0usize..1000, 1..30),
        ) {
            let (ha, hb) = (history(7, &a), history(9, &b));
            let all: Vec<Export> = ha.iter().chain(&hb).cloned().collect();
            // Every export at least once, then repeats and reorderings.
            let mut deliveries = all.clone();
            deliveries.extend(order.iter().map(|&i| all[i % all.len()].clone()));
            let mut shuffled = deliveries.clone();
            shuffled.reverse();
            let n = shuffled.len();
            shuffled.rotate_left(order[0] % n);
            let (x, y) = (merge(&deliveries), merge(&shuffled));
            for (origin, newest) in [(7, ha.last().unwrap()), (9, hb.last().unwrap())] {
                for ledger in [&x, &y] {
                    let imported = &ledger.imports[&Origin(origin)];
                    prop_assert_eq!(&imported.counts, &newest.counts);
                    prop_assert_eq!(imported.last, newest.last);
                }
            }
            prop_assert_eq!(x.observed(), y.observed());
        }
    }
}

#[test]
fn sequence_outcomes_round_trip_through_the_log_and_a_format_4_snapshot() {
    use crate::counts::SequenceCounts;
    use inhand_policies::ActionLibrary;
    let fingers = ActionLibrary::shipped()
        .parse_sequence("finger-gait-ring,finger-gait-little")
        .unwrap();
    let pen = transition(3, grasp_id!(8), grasp_id!(6));
    let trial = |seq: u64, success: bool| Record::SequenceOutcome {
        seq,
        outcome: Outcome {
            object: pen.object,
            from: pen.from,
            to: pen.to,
            success,
        },
        actions: fingers,
    };
    let dir = tempfile::tempdir().unwrap();
    let mut log = LogWriter::open(dir.path(), 1, Durability::Os).unwrap();
    let plain = Record::Outcome {
        seq: 3,
        outcome: Outcome {
            object: pen.object,
            from: pen.from,
            to: pen.to,
            success: false,
        },
    };
    log.append(&[trial(1, true), trial(2, false), plain]).unwrap();
    let (ledger, report) = recover(dir.path(), 0, RecoverMode::ReadOnly).unwrap();
    assert_eq!(report.replayed, 3);
    // The transition's totals hold all three; the sequence's, its two.
    assert_eq!(
        ledger.own.get(pen),
        Tally {
            attempts: 3,
            successes: 1
        }
    );
    let mut expected = SequenceCounts::default();
    expected.add(
        pen,
        fingers,
        Tally {
            attempts: 1,
            successes: 1,
        },
    );
    expected.add(
        pen,
        fingers,
        Tally {
            attempts: 1,
            successes: 0,
        },
    );
    assert_eq!(ledger.own_sequences, expected);
    // Split for a planner: the other sequence's two, then the first candidate's one.
    let split = ledger.observed_by_sequence();
    assert_eq!(split.len(), 2);
    assert_eq!(
        (split[0].0.attempts, split[0].0.successes, split[0].1),
        (2, 1, Some(fingers))
    );
    assert_eq!(
        (split[1].0.attempts, split[1].0.successes, split[1].1),
        (1, 0, None)
    );

    let snapshot = Snapshot {
        catalog_fingerprint: 5,
        ledger: ledger.clone(),
    };
    let bytes = snapshot.encode().unwrap();
    assert_eq!(Snapshot::decode(&bytes).unwrap(), snapshot);
    // Format 3 is format 6 without the trailing sequence, rotation and object lists
    // (an empty list is one 0 byte in postcard): read with none.
    let mut old = ledger.clone();
    old.own_sequences = SequenceCounts::default();
    assert_eq!(Snapshot::decode(&older_snapshot(&old, 3, 3)).unwrap().ledger, old);
}

/// `ledger`'s snapshot written as format `version`: today's format without its last
/// `dropped` lists (each empty, one 0 byte in postcard), framed again.
fn older_snapshot(ledger: &Ledger, version: u32, dropped: usize) -> Vec<u8> {
    let current = Snapshot {
        catalog_fingerprint: 5,
        ledger: ledger.clone(),
    }
    .encode()
    .unwrap();
    let mut body = current[16..current.len() - dropped].to_vec();
    body[..4].copy_from_slice(&version.to_le_bytes());
    let mut out = SNAPSHOT_MAGIC.to_vec();
    out.extend_from_slice(&(body.len() as u32).to_le_bytes());
    out.extend_from_slice(&crc32c::crc32c(&body).to_le_bytes());
    out.extend_from_slice(&body);
    out
}

#[test]
fn a_sequence_outcome_with_a_bad_action_list_is_refused() {
    // Kind 4, format 2, with an empty action list.
    let mut payload = 7u64.to_le_bytes().to_vec();
    payload.extend_from_slice(&4u16.to_le_bytes());
    payload.extend_from_slice(&2u16.to_le_bytes());
    payload.extend_from_slice(&[3, 8, 6, 1, 0]);
    assert_eq!(
        Record::decode(&payload).unwrap_err(),
        "outcome record's action sequence out of range"
    );
    // Five actions are more than a sequence holds.
    payload.truncate(payload.len() - 1);
    payload.extend_from_slice(&[5, 1, 2, 3, 4, 5]);
    assert_eq!(
        Record::decode(&payload).unwrap_err(),
        "outcome record's action sequence out of range"
    );
}

#[test]
fn rotation_outcomes_are_logged_replayed_and_snapshotted_by_pose_name() {
    use crate::rotations::{NamedRotation, RotationCounts};
    let dir = tempfile::tempdir().unwrap();
    let turn = |from: &str, to: &str| NamedRotation {
        object: ObjectId(2),
        grasp: grasp_id!(14),
        from: from.into(),
        to: to.into(),
    };
    let rotation = |seq, from, to, success| Record::RotationOutcome {
        seq,
        rotation: turn(from, to),
        success,
    };
    let records = [
        rotation(1, "along+", "across+", false),
        outcome(2),
        rotation(3, "along+", "across+", true),
        rotation(4, "across+", "normal-", false),
    ];
    for r in &records {
        let mut bytes = Vec::new();
        r.encode(&mut bytes).unwrap();
        assert_eq!(&Record::decode(&bytes[crate::record::FRAME_HEADER..]).unwrap(), r);
    }
    let mut log = LogWriter::open(dir.path(), 1, Durability::Os).unwrap();
    log.append(&records).unwrap();
    drop(log);
    let (ledger, _) = recover(dir.path(), 0, RecoverMode::ReadOnly).unwrap();
    let mut expected = RotationCounts::default();
    expected.add(
        turn("along+", "across+"),
        Tally {
            attempts: 2,
            successes: 1,
        },
    );
    expected.add(turn("across+", "normal-"), Tally::of(false));
    assert_eq!(ledger.own_rotations, expected);
    assert_eq!(ledger.own.len(), 1, "the grasp outcome counts apart");

    // Resolved against the shipped pose classes by name; a name the poses file does
    // not have is set aside, not moved to another pose.
    let planner = inhand_policies::Planner::shipped();
    let poses = inhand_policies::PoseCatalog::shipped(planner.objects());
    let mut odd = expected.clone();
    odd.add(turn("along+", "sideways"), Tally::of(true));
    let (known, unknown) = odd.resolve(&poses);
    assert_eq!(known.len(), 2);
    let set = poses.of(ObjectId(2));
    assert_eq!(
        (known[0].1.from, known[0].1.to, known[0].2),
        (
            set.parse("across+").unwrap(),
            set.parse("normal-").unwrap(),
            Tally::of(false)
        )
    );
    assert_eq!(unknown, [turn("along+", "sideways")]);

    // Format 5 and 6 snapshots carry them; format 4 (without the trailing rotation
    // and object lists, one 0 byte each when empty) is read with none, format 5
    // (without the object list) with them.
    let snapshot = Snapshot {
        catalog_fingerprint: 5,
        ledger: ledger.clone(),
    };
    assert_eq!(Snapshot::decode(&snapshot.encode().unwrap()).unwrap(), snapshot);
    let mut old = ledger.clone();
    old.own_rotations = RotationCounts::default();
    assert_eq!(Snapshot::decode(&older_snapshot(&old, 4, 2)).unwrap().ledger, old);
    assert_eq!(
        Snapshot::decode(&older_snapshot(&ledger, 5, 1)).unwrap().ledger,
        ledger
    );
}

#[test]
fn a_rotation_record_with_the_same_or_an_empty_pose_is_refused() {
    // Kind 5, format 2: object 2, grasp 14, "a" -> "a".
    let payload = |from: &[u8], to: &[u8]| {
        let mut p = 9u64.to_le_bytes().to_vec();
        p.extend_from_slice(&5u16.to_le_bytes());
        p.extend_from_slice(&2u16.to_le_bytes());
        p.extend_from_slice(&[2, 14, from.len() as u8]);
        p.extend_from_slice(from);
        p.push(to.len() as u8);
        p.extend_from_slice(to);
        p.push(1);
        p
    };
    assert!(matches!(
        Record::decode(&payload(b"a", b"b")).unwrap(),
        Record::RotationOutcome { success: true, .. }
    ));
    for (from, to) in [(&b"a"[..], &b"a"[..]), (b"", b"b"), (b"a", b"")] {
        assert_eq!(
            Record::decode(&payload(from, to)).unwrap_err(),
            "rotation record out of range"
        );
    }
}

#[test]
fn imports_carry_sequence_and_rotation_trials_add_only_their_growth_and_survive_log_and_snapshot() {
    use crate::origin::ImportDetail;
    use crate::rotations::NamedRotation;
    let fingers = inhand_policies::ActionLibrary::shipped()
        .parse_sequence("finger-gait-ring,finger-gait-little")
        .unwrap();
    let t = transition(2, grasp_id!(8), grasp_id!(6));
    let turn = NamedRotation {
        object: ObjectId(2),
        grasp: grasp_id!(14),
        from: "along+".into(),
        to: "across+".into(),
    };
    let export = |last, total: u64, of_fingers: u64, turns: u64| {
        let mut counts = Counts::default();
        counts.add(
            t,
            Tally {
                attempts: total,
                successes: of_fingers,
            },
        );
        let mut detail = ImportDetail::default();
        detail.sequences.add(
            t,
            fingers,
            Tally {
                attempts: of_fingers,
                successes: of_fingers,
            },
        );
        detail.rotations.add(
            turn.clone(),
            Tally {
                attempts: turns,
                successes: 1,
            },
        );
        Export {
            origin: Origin(5),
            first: 1,
            last,
            counts,
            detail,
        }
    };
    let dir = tempfile::tempdir().unwrap();
    let mut ledger = Ledger::default();
    let mut log = LogWriter::open(dir.path(), 1, Durability::Os).unwrap();
    let ImportPlan::Apply(first) = plan_import(&ledger, Origin(1), &export(10, 8, 3, 4)).unwrap() else {
        panic!("expected counts")
    };
    log.append(std::slice::from_ref(&first)).unwrap();
    ledger.apply(&first);
    // A newer export adds its growth; one without the detail (the runtime import
    // service) adds its totals' growth and takes nothing from the detail.
    let ImportPlan::Apply(Record::Import { detail, .. }) =
        plan_import(&ledger, Origin(1), &export(20, 12, 5, 4)).unwrap()
    else {
        panic!("expected counts")
    };
    assert_eq!(
        detail.sequences.get(t, fingers),
        Tally {
            attempts: 2,
            successes: 2
        }
    );
    assert!(detail.rotations.is_empty());
    let totals_only = Export {
        detail: ImportDetail::default(),
        ..export(30, 15, 5, 4)
    };
    let ImportPlan::Apply(second) = plan_import(&ledger, Origin(1), &totals_only).unwrap() else {
        panic!("expected counts")
    };
    log.append(std::slice::from_ref(&second)).unwrap();
    ledger.apply(&second);
    let imported = &ledger.imports[&Origin(5)];
    assert_eq!(imported.counts.get(t).attempts, 15);
    assert_eq!(imported.detail.sequences.get(t, fingers).attempts, 3);
    assert_eq!(
        ledger.rotations().get(&turn),
        Tally {
            attempts: 4,
            successes: 1
        }
    );
    // The planner's split: 3 of the fingers, the other 12 (2 successes) of the first.
    let split = ledger.observed_by_sequence();
    let of = |actions: Option<inhand_policies::ActionSequence>| {
        split
            .iter()
            .find(|(_, a)| *a == actions)
            .map(|(o, _)| (o.attempts, o.successes))
    };
    assert_eq!((of(Some(fingers)), of(None)), (Some((3, 3)), Some((12, 2))));
    // Replayed from the log (kind 6, then kind 2), and through a snapshot.
    drop(log);
    let (replayed, _) = recover(dir.path(), 0, RecoverMode::ReadOnly).unwrap();
    assert_eq!(replayed, ledger);
    let snapshot = Snapshot {
        catalog_fingerprint: 5,
        ledger: ledger.clone(),
    };
    assert_eq!(Snapshot::decode(&snapshot.encode().unwrap()).unwrap(), snapshot);
}
