//! The state directory cannot be turned against its owner, and damage gets the true
//! verdict: a torn tail is truncated, a complete bad record refused, covered damage
//! moved aside, and `--salvage` always has a way forward.

use crate::dir::{StateDir, StoreError};
use crate::log::{Durability, LogWriter};
use crate::recovery::{RecoverMode, recover};
use crate::snapshot::Snapshot;
use crate::tests::outcome;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

/// Writes events 1..=n to the log in one segment; returns the segment's path.
fn log_of(dir: &Path, first: u64, n: u64) -> PathBuf {
    let mut log = LogWriter::open(dir, first, Durability::Os).unwrap();
    for seq in first..first + n {
        log.append(&[outcome(seq)]).unwrap();
    }
    dir.join(format!("log-{first:020}.log"))
}

fn snapshot_at(dir: &Path, last_seq: u64) -> PathBuf {
    let (ledger, _) = recover(dir, 7, RecoverMode::ReadOnly).unwrap();
    assert_eq!(ledger.last_seq, last_seq);
    Snapshot {
        catalog_fingerprint: 7,
        ledger,
    }
    .write(dir)
    .unwrap()
}

fn flip(path: &Path, from_end: usize) {
    let mut bytes = std::fs::read(path).unwrap();
    let at = bytes.len() - from_end;
    bytes[at] ^= 0x40;
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn a_symlinked_lock_is_refused_and_its_target_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("victim");
    std::fs::write(&target, b"precious\n").unwrap();
    let state = dir.path().join("state");
    std::fs::create_dir(&state).unwrap();
    std::fs::set_permissions(&state, std::fs::Permissions::from_mode(0o700)).unwrap();
    std::os::unix::fs::symlink(&target, state.join("LOCK")).unwrap();
    let err = StateDir::open(&state).expect_err("a symlinked LOCK is refused");
    assert!(matches!(err, StoreError::NotAFile { .. }), "{err}");
    assert!(err.to_string().contains("LOCK is a symbolic link"), "{err}");
    assert_eq!(std::fs::read(&target).unwrap(), b"precious\n");
}

#[test]
fn symlinked_origin_snapshot_and_temporary_files_are_never_followed() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("victim");
    std::fs::write(&target, b"precious\n").unwrap();
    let state = dir.path().join("state");
    drop(StateDir::open(&state).unwrap());
    // A link where the snapshot's temporary goes is removed, not written through.
    std::os::unix::fs::symlink(&target, state.join("snapshot.tmp")).unwrap();
    Snapshot {
        catalog_fingerprint: 7,
        ledger: Default::default(),
    }
    .write(&state)
    .unwrap();
    assert_eq!(std::fs::read(&target).unwrap(), b"precious\n");
    // A link in place of ORIGIN is refused.
    std::fs::remove_file(state.join("ORIGIN")).unwrap();
    std::os::unix::fs::symlink(&target, state.join("ORIGIN")).unwrap();
    let err = StateDir::open(&state).expect_err("a symlinked ORIGIN is refused");
    assert!(err.to_string().contains("ORIGIN is a symbolic link"), "{err}");
}

#[test]
fn a_state_directory_others_can_write_is_refused_with_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("state");
    std::fs::create_dir(&state).unwrap();
    std::fs::set_permissions(&state, std::fs::Permissions::from_mode(0o777)).unwrap();
    let err = StateDir::open(&state).expect_err("a world-writable directory is refused");
    let text = err.to_string();
    assert!(text.contains("writable by group or others (mode 0777)"), "{text}");
    assert!(
        text.contains(&format!("chmod go-w {}", state.display())),
        "{text}"
    );
    std::fs::set_permissions(&state, std::fs::Permissions::from_mode(0o700)).unwrap();
    StateDir::open(&state).expect("fixed, it opens");
}

#[test]
fn a_state_directory_of_another_user_is_refused() {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        return; // only root can make a directory another user owns
    }
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("state");
    std::fs::create_dir(&state).unwrap();
    std::fs::set_permissions(&state, std::fs::Permissions::from_mode(0o700)).unwrap();
    std::os::unix::fs::chown(&state, Some(65534), Some(65534)).unwrap();
    let err = StateDir::open(&state).expect_err("another user's directory is refused");
    assert!(
        err.to_string()
            .contains("belongs to uid 65534, not to this user (uid 0)"),
        "{err}"
    );
    assert!(!state.join("LOCK").exists(), "nothing was written into it");
}

#[test]
fn a_torn_tail_is_truncated_but_a_complete_bad_last_record_is_damage() {
    let dir = tempfile::tempdir().unwrap();
    let segment = log_of(dir.path(), 1, 5);
    let whole = std::fs::read(&segment).unwrap();
    // Cut short: what a kill -9 mid-write leaves.
    std::fs::write(&segment, &whole[..whole.len() - 3]).unwrap();
    let (ledger, report) = recover(dir.path(), 7, RecoverMode::Repair).unwrap();
    assert_eq!(ledger.last_seq, 4);
    assert!(report.torn.is_some());
    // A bit flip in the (complete) last record: refused, and --salvage moves it aside.
    std::fs::write(&segment, &whole).unwrap();
    flip(&segment, 2);
    let err = recover(dir.path(), 7, RecoverMode::Repair).expect_err("damage is refused");
    let text = err.to_string();
    assert!(text.contains("checksum mismatch in a complete record"), "{text}");
    assert!(text.contains("--salvage"), "{text}");
    assert!(!text.contains("never acknowledged"), "{text}");
    let (ledger, report) = recover(dir.path(), 7, RecoverMode::Salvage).unwrap();
    assert_eq!(report.replayed, 4);
    assert_eq!(ledger.last_seq, 5, "the damaged record's number is never reused");
    assert_eq!(report.salvaged.len(), 1);
    assert!(report.salvaged[0].exists());
    // New events continue after it, in the kept segment, and recover cleanly.
    let mut log = LogWriter::open(dir.path(), 1, Durability::Os).unwrap();
    log.append(&[outcome(6)]).unwrap();
    drop(log);
    let (ledger, report) = recover(dir.path(), 7, RecoverMode::Repair).unwrap();
    assert_eq!((ledger.last_seq, report.torn), (6, None));
}

#[test]
fn damage_in_a_segment_the_snapshot_covers_is_moved_aside_and_loses_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let old = log_of(dir.path(), 1, 4);
    snapshot_at(dir.path(), 4);
    log_of(dir.path(), 5, 3);
    flip(&old, 5);
    let (ledger, report) = recover(dir.path(), 7, RecoverMode::Repair).unwrap();
    assert_eq!(ledger.last_seq, 7);
    assert_eq!(report.covered_damage.len(), 1);
    assert!(!old.exists() && report.covered_damage[0].exists());
}

#[test]
fn with_both_snapshots_damaged_salvage_restarts_from_the_prior_and_says_what_was_lost() {
    let dir = tempfile::tempdir().unwrap();
    log_of(dir.path(), 1, 4);
    let first = snapshot_at(dir.path(), 4);
    let mut log = LogWriter::open(dir.path(), 5, Durability::Os).unwrap();
    log.append(&[outcome(5), outcome(6)]).unwrap();
    drop(log);
    let second = snapshot_at(dir.path(), 6);
    std::fs::remove_file(dir.path().join(format!("log-{:020}.log", 1))).unwrap();
    flip(&first, 3);
    flip(&second, 3);
    let err = recover(dir.path(), 7, RecoverMode::Repair).expect_err("refused without --salvage");
    let text = err.to_string();
    assert!(text.contains("losing the 6 learned events"), "{text}");
    let (ledger, report) = recover(dir.path(), 7, RecoverMode::Salvage).unwrap();
    assert_eq!(ledger.last_seq, 6, "sequence numbers continue");
    assert!(ledger.own.is_empty(), "learning restarts from the prior");
    let (lost, aside) = report.restarted_from_prior.expect("reported");
    assert_eq!(lost, 6);
    assert_eq!(aside.len(), 3);
    // The next start is clean, and new events continue the sequence.
    let (ledger, report) = recover(dir.path(), 7, RecoverMode::Repair).unwrap();
    assert_eq!((ledger.last_seq, report.restarted_from_prior), (6, None));
    log_of(dir.path(), 7, 2);
    assert_eq!(recover(dir.path(), 7, RecoverMode::Repair).unwrap().0.last_seq, 8);
}

#[test]
fn with_both_snapshots_damaged_and_the_full_log_the_model_is_rebuilt() {
    let dir = tempfile::tempdir().unwrap();
    log_of(dir.path(), 1, 4);
    let first = snapshot_at(dir.path(), 4);
    flip(&first, 3);
    let (ledger, report) = recover(dir.path(), 7, RecoverMode::Repair).unwrap();
    assert_eq!(ledger.last_seq, 4);
    assert_eq!(report.replayed, 4);
    assert_eq!(report.skipped_snapshots.len(), 1);
}
