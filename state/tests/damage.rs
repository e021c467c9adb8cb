//! Every byte of an acknowledged record is checked (log format 2): one byte flipped
//! anywhere in the last records is refused at the record it damaged, never dropped as
//! a torn tail; a write cut short at any offset of the last record recovers silently
//! to the record before it.

use inhand_policies::{Demonstration, GraspId, ObjectId, Outcome, grasp_id};
use inhand_state::*;
use std::path::Path;

const RECORDS: u64 = 60;
/// The records whose every byte is flipped.
const LAST: usize = 6;

fn record(seq: u64) -> Record {
    let grasp = |g| GraspId::new(g).unwrap();
    match seq % 3 {
        // Demonstrations are longer records than outcomes: frames of two sizes.
        0 => Record::Demonstration {
            seq,
            demonstration: Demonstration::new(ObjectId(2), &[grasp_id!(8), grasp_id!(6), grasp_id!(15)])
                .unwrap(),
        },
        _ => Record::Outcome {
            seq,
            outcome: Outcome {
                object: ObjectId((seq % 9) as u32),
                from: grasp(1 + (seq % 30) as u8),
                to: grasp(2 + (seq % 30) as u8),
                success: seq.is_multiple_of(2),
            },
        },
    }
}

/// A state directory with RECORDS records in one segment; the segment's bytes and
/// where each record starts.
fn logged() -> (tempfile::TempDir, Vec<u8>, Vec<usize>) {
    let dir = tempfile::tempdir().unwrap();
    let mut log = LogWriter::open(dir.path(), 1, Durability::Os).unwrap();
    let mut starts = Vec::new();
    let path = dir.path().join("log-00000000000000000001.log");
    for seq in 1..=RECORDS {
        starts.push(std::fs::metadata(&path).unwrap().len() as usize);
        log.append(&[record(seq)]).unwrap();
    }
    drop(log);
    let bytes = std::fs::read(&path).unwrap();
    (dir, bytes, starts)
}

fn recover_bytes(bytes: &[u8]) -> Result<(Ledger, Recovery), StoreError> {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("log-00000000000000000001.log"), bytes).unwrap();
    recover(dir.path(), 7, RecoverMode::Repair)
}

fn seq_of(dir: &Path) -> u64 {
    recover(dir, 7, RecoverMode::ReadOnly).unwrap().0.last_seq
}

#[test]
fn a_flipped_byte_anywhere_in_the_last_records_is_refused_at_that_record() {
    let (dir, bytes, starts) = logged();
    assert_eq!(seq_of(dir.path()), RECORDS);
    let first = starts[starts.len() - LAST];
    let mut tried = 0;
    for at in first..bytes.len() {
        for flip in [0x01u8, 0x80, 0xff] {
            let mut damaged = bytes.clone();
            damaged[at] ^= flip;
            let record_start = *starts.iter().rev().find(|&&s| s <= at).unwrap();
            match recover_bytes(&damaged) {
                Err(StoreError::DamagedLog { offset, lost, .. }) => {
                    assert_eq!(offset, record_start as u64, "byte {at} ^ {flip:#x}");
                    // What would be lost: the records after the damaged one.
                    let after = starts.iter().filter(|&&s| s > record_start).count() as u64;
                    assert_eq!(lost.records, after, "byte {at} ^ {flip:#x}: {lost}");
                }
                Err(other) => panic!("byte {at} ^ {flip:#x}: {other}"),
                Ok((ledger, report)) => panic!(
                    "byte {at} ^ {flip:#x} recovered to sequence {} ({report:?}): an acknowledged record was dropped",
                    ledger.last_seq
                ),
            }
            tried += 1;
        }
    }
    assert!(tried > 3 * 100, "{tried}");
}

#[test]
fn a_write_cut_short_anywhere_in_the_last_record_recovers_to_the_record_before() {
    let (_dir, bytes, starts) = logged();
    let last = *starts.last().unwrap();
    for cut in last..bytes.len() {
        let (ledger, report) = recover_bytes(&bytes[..cut]).unwrap_or_else(|e| panic!("cut at {cut}: {e}"));
        assert_eq!(ledger.last_seq, RECORDS - 1, "cut at {cut}");
        assert_eq!(report.torn.is_some(), cut > last, "cut at {cut}: {report:?}");
    }
    // Whole: every record.
    assert_eq!(recover_bytes(&bytes).unwrap().0.last_seq, RECORDS);
}

#[test]
fn salvage_keeps_the_records_before_the_damage_and_counts_what_it_dropped() {
    let (_dir, bytes, starts) = logged();
    let mut damaged = bytes.clone();
    // The length field of the tenth record from the end.
    let at = starts[starts.len() - 10];
    damaged[at] ^= 0x04;
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("log-00000000000000000001.log"), &damaged).unwrap();
    let refused = recover(dir.path(), 7, RecoverMode::Repair)
        .unwrap_err()
        .to_string();
    assert!(
        refused.contains(&format!("at byte {at}"))
            && refused.contains("the damaged record and the 9 after it (sequence numbers 52 to 60)")
            && refused.contains("--salvage"),
        "{refused}"
    );
    let (ledger, report) = recover(dir.path(), 7, RecoverMode::Salvage).unwrap();
    assert_eq!(report.dropped, 10, "{report:?}");
    // The next event is numbered past every dropped one.
    assert_eq!(ledger.last_seq, RECORDS);
    let kept_outcomes = (1..=50).filter(|s| s % 3 != 0).count() as u64;
    assert_eq!(
        ledger.own.iter().map(|(_, t)| t.attempts).sum::<u64>(),
        kept_outcomes
    );
}
