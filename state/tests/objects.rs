//! Registered objects in the log: their records round-trip, recover in order, are in
//! format 6 snapshots, and replay onto a fresh planner with the ids they took, so the
//! counts logged after them find their objects.

use inhand_policies::{ObjectId, Outcome, Planner, grasp_id};
use inhand_state::{
    Durability, LogWriter, Millimetres, ObjectChange, Record, RecoverMode, ReplayObjectError,
    SNAPSHOT_FORMAT, Snapshot, recover, replay_objects,
};

fn registered(id: u32, name: &str, class: u8, d: f64, l: f64) -> ObjectChange {
    ObjectChange::Registered {
        id,
        name: name.into(),
        class,
        diameter_mm: Millimetres(d),
        length_mm: Millimetres(l),
    }
}

#[test]
fn object_records_recover_in_order_and_replay_with_their_ids() {
    let dir = tempfile::tempdir().unwrap();
    let mut log = LogWriter::open(dir.path(), 1, Durability::Os).unwrap();
    let mug = Outcome {
        object: ObjectId(19),
        from: grasp_id!(9),
        to: grasp_id!(8),
        success: false,
    };
    let changes = [
        registered(19, "red mug", 4, 80.0, 95.0),
        registered(20, "stylus", 2, 9.0, 140.0),
        ObjectChange::Renamed {
            id: 20,
            name: "grey stylus".into(),
        },
        ObjectChange::Retired {
            id: 18,
            name: "spray".into(),
            free_name: true,
        },
    ];
    let mut records: Vec<Record> = changes
        .iter()
        .enumerate()
        .map(|(i, change)| Record::Object {
            seq: i as u64 + 1,
            change: change.clone(),
        })
        .collect();
    records.push(Record::Outcome { seq: 5, outcome: mug });
    log.append(&records).unwrap();
    let (ledger, _) = recover(dir.path(), 0, RecoverMode::ReadOnly).unwrap();
    assert_eq!((ledger.last_seq, ledger.objects.as_slice()), (5, &changes[..]));
    let snapshot = Snapshot {
        catalog_fingerprint: 3,
        ledger: ledger.clone(),
    };
    let bytes = snapshot.encode().unwrap();
    assert_eq!(
        u32::from_le_bytes(bytes[16..20].try_into().unwrap()),
        SNAPSHOT_FORMAT
    );
    assert_eq!(SNAPSHOT_FORMAT, 6);
    assert_eq!(Snapshot::decode(&bytes).unwrap(), snapshot);
    // Replayed onto a fresh planner: the ids, names and states they had, then the
    // counts.
    let mut planner = Planner::shipped();
    replay_objects(&ledger.objects, &mut planner, 64).unwrap();
    planner.add_observed(&ledger.observed()).unwrap();
    let objects = planner.objects();
    assert_eq!(objects.resolve("red mug"), Ok(ObjectId(19)));
    assert_eq!(objects.resolve("grey stylus"), Ok(ObjectId(20)));
    assert!(objects.resolve("stylus").is_err() && objects.resolve("spray").is_err());
    assert!(objects.known(ObjectId(18)).unwrap().retired);
    assert_eq!(
        planner.model().observed(ObjectId(19), grasp_id!(9), grasp_id!(8)),
        (1, 0)
    );
    // A log whose registration took another id than the catalog's next is refused.
    let mut fresh = Planner::shipped();
    let e = replay_objects(&[registered(20, "jar", 8, 60.0, 120.0)], &mut fresh, 64).unwrap_err();
    assert_eq!(
        e,
        ReplayObjectError::Id {
            index: 0,
            logged: 20,
            next: 19
        }
    );
    assert_eq!(
        e.to_string(),
        "logged object change 0: registered as object 20, the catalog's next is 19"
    );
    let e = replay_objects(&[registered(19, "can", 8, 60.0, 120.0)], &mut fresh, 64).unwrap_err();
    assert_eq!(
        e.to_string(),
        "logged object change 0: the name 'can' is object 17's already"
    );
    assert_eq!(fresh.objects().object_count(), 19, "nothing applied");
}
