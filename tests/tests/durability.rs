//! Nothing acknowledged is lost: kill -9 at random moments, torn and damaged files,
//! two daemons on one state directory.

use inhand_client::{CallError, Client, ClientOptions};
use inhand_policies::{GraspId, ObjectId, Outcome, Planner};
use inhand_tests::harness::{Daemon, total_attempts};
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn outcome(k: u64) -> Outcome {
    // Spread over objects and transitions; all valid: grasps each class can be held in.
    let object = ObjectId((k % 9) as u32);
    static HELD: std::sync::OnceLock<Vec<Vec<GraspId>>> = std::sync::OnceLock::new();
    let held = &HELD.get_or_init(|| {
        let taxonomy = inhand_policies::Taxonomy::shipped();
        let objects = inhand_policies::ObjectCatalog::shipped(&taxonomy);
        objects.classes().iter().map(|c| c.compatible_grasps()).collect()
    })[object.index()];
    let from = held[(k * 5) as usize % held.len()];
    let to = held[(k * 5 + 1 + k % 7) as usize % held.len()];
    let to = if to == from {
        held[(k * 5 + 1) as usize % held.len()]
    } else {
        to
    };
    Outcome {
        object,
        from,
        to,
        success: k.is_multiple_of(3),
    }
}

fn cell(o: &Outcome) -> usize {
    (o.object.index() * 33 + o.from.index()) * 33 + o.to.index()
}

fn segments(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "log"))
        .collect();
    v.sort();
    v
}

fn snapshots(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bin"))
        .collect();
    v.sort();
    v
}

#[test]
fn kill_9_at_random_moments_loses_no_acknowledged_event() {
    let mut daemon = Daemon::start("kill9", "event", "[storage]\nsnapshot_every = 37\n");
    let mut rng = rand::rngs::StdRng::seed_from_u64(42);
    let mut acked: Vec<Outcome> = Vec::new();
    let mut unsure = 0u64; // sent but killed before the answer: may or may not be in
    let mut k = 0u64;
    for cycle in 0..12 {
        let prefix = daemon.prefix.clone();
        let kill_after = Duration::from_millis(rng.random_range(20..200));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let streamer = std::thread::spawn(move || {
            let options = ClientOptions {
                timeout: Duration::from_millis(500),
                ..ClientOptions::default()
            };
            let mut client =
                Client::connect_with(&prefix, options).unwrap_or_else(|e| panic!("cycle {cycle}: {e:?}"));
            let mut acked = Vec::new();
            let mut k = k;
            ready_tx.send(()).unwrap();
            loop {
                let o = outcome(k);
                match client.report(o) {
                    Ok(_) => acked.push(o),
                    Err(CallError::Timeout | CallError::Unavailable) => return (acked, k + 1, 1u64),
                    Err(e) => panic!("report: {e}"),
                }
                k += 1;
            }
        });
        ready_rx.recv().unwrap();
        std::thread::sleep(kill_after);
        daemon.kill9();
        let (got, next_k, in_flight) = streamer.join().unwrap();
        acked.extend(got);
        unsure += in_flight;
        k = next_k;
        daemon.restart("event");
        let mut client = Client::connect(&daemon.prefix).unwrap();
        let model = client.model().unwrap().value;
        // Every acknowledged event is in, none twice: per transition, the model holds
        // at least the acknowledged attempts and at most those plus the unsure ones.
        let mut expected = vec![0u64; 9 * 33 * 33];
        for o in &acked {
            expected[cell(o)] += 1;
        }
        let total: u64 = model.attempts.iter().map(|a| u64::from(*a)).sum();
        for (i, want) in expected.iter().enumerate() {
            let got = u64::from(model.attempts[i]);
            assert!(
                got >= *want,
                "cycle {cycle}: cell {i} has {got} attempts, {want} acknowledged"
            );
        }
        assert!(
            total >= acked.len() as u64 && total <= acked.len() as u64 + unsure,
            "cycle {cycle}: {total} vs {}",
            acked.len()
        );
        let stats = client.stats().unwrap().value;
        assert_eq!(
            stats.last_sequence, total,
            "one log record per event in the model"
        );
    }
    assert!(acked.len() > 100, "only {} events were acknowledged", acked.len());
    // The model equals a replay of the log: a clean restart gives the same fingerprint.
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let live = client.stats().unwrap().value.model_fingerprint;
    drop(client);
    assert!(daemon.terminate().success());
    daemon.restart("event");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    assert_eq!(client.stats().unwrap().value.model_fingerprint, live);
    assert!(
        daemon.log().contains("wrote a snapshot"),
        "snapshots were taken along the way"
    );
}

#[test]
fn replaying_the_log_from_empty_equals_the_live_model() {
    let mut daemon = Daemon::start("replay", "event", "[storage]\nsnapshot_every = 1000000\n");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let mut core = Planner::shipped();
    for k in 0..150 {
        client.report(outcome(k)).unwrap();
        core.fold_outcome(outcome(k)).unwrap();
    }
    let live = client.stats().unwrap().value.model_fingerprint;
    assert_eq!(
        live,
        core.model().fingerprint(),
        "the daemon folds as the core does"
    );
    drop(client);
    daemon.kill9();
    for s in snapshots(&daemon.state_dir()) {
        std::fs::remove_file(s).unwrap();
    }
    daemon.restart("event");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    assert_eq!(client.stats().unwrap().value.model_fingerprint, live);
    assert!(daemon.log().contains("replayed=150"), "{}", daemon.log());
}

/// Waits until the learner has written `n` snapshots (it writes them after acking).
fn wait_for_snapshots(dir: &Path, n: usize) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while snapshots(dir).len() < n {
        assert!(Instant::now() < deadline, "snapshots were not written");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn daemon_with_events(test: &str, events: u64, config: &str) -> Daemon {
    let mut daemon = Daemon::start(test, "event", config);
    let mut client = Client::connect(&daemon.prefix).unwrap();
    for k in 0..events {
        client.report(outcome(k)).unwrap();
    }
    drop(client);
    daemon.kill9();
    daemon
}

#[test]
fn a_torn_tail_is_truncated_with_a_warning() {
    let mut daemon = daemon_with_events("torn", 10, "");
    let log = segments(&daemon.state_dir()).pop().unwrap();
    let size = std::fs::metadata(&log).unwrap().len();
    // A write cut short: the first 13 bytes of the next record's frame (its whole
    // 12-byte header, then 1 byte of its payload).
    let mut frame = Vec::new();
    inhand_state::Record::Outcome {
        seq: 11,
        outcome: outcome(10),
    }
    .encode(&mut frame)
    .unwrap();
    let torn = &frame[..13];
    let mut f = std::fs::OpenOptions::new().append(true).open(&log).unwrap();
    std::io::Write::write_all(&mut f, torn).unwrap();
    drop(f);
    daemon.restart("event");
    assert!(
        daemon.log().contains("truncated a torn last record"),
        "{}",
        daemon.log()
    );
    assert!(daemon.log().contains("bytes=13"), "{}", daemon.log());
    assert_eq!(
        std::fs::metadata(&log).unwrap().len(),
        size,
        "cut back to the last whole record"
    );
    let mut client = Client::connect(&daemon.prefix).unwrap();
    assert_eq!(total_attempts(&mut client), 10);
}

#[test]
fn a_flipped_bit_in_a_middle_record_refuses_to_start_unless_salvaged() {
    let mut daemon = daemon_with_events("bitflip", 10, "");
    let log = segments(&daemon.state_dir()).pop().unwrap();
    let mut bytes = std::fs::read(&log).unwrap();
    // Magic 8 bytes, then 28-byte records (12-byte frame header, 16-byte payload): flip
    // a payload bit of the third record.
    let offset = 8 + 2 * 28;
    bytes[offset + 12 + 10] ^= 0x10;
    std::fs::write(&log, &bytes).unwrap();
    let (status, stderr) = daemon.run_once(&[]);
    assert_eq!(status.code(), Some(4), "{stderr}");
    assert!(
        stderr.contains(&log.display().to_string())
            && stderr.contains(&format!("byte {offset}"))
            && stderr.contains("the damaged record and the 7 after it (sequence numbers 4 to 10)"),
        "{stderr}"
    );
    assert!(
        stderr.contains("--salvage"),
        "the message says how to start anyway: {stderr}"
    );
    // With --salvage it starts, keeping the two records before the damage.
    daemon.restart_with("event", &["--salvage"]);
    assert!(
        daemon.log().contains("moved a damaged log segment aside")
            && daemon.log().contains("dropped_records=8"),
        "{}",
        daemon.log()
    );
    let mut client = Client::connect(&daemon.prefix).unwrap();
    assert_eq!(total_attempts(&mut client), 2);
    assert!(
        std::fs::read_dir(daemon.state_dir()).unwrap().any(|e| e
            .unwrap()
            .path()
            .to_string_lossy()
            .ends_with(".damaged")),
        "the damaged file is kept aside"
    );
}

#[test]
fn a_truncated_snapshot_falls_back_to_the_previous_one() {
    let mut daemon = Daemon::start("snapshot", "event", "[storage]\nsnapshot_every = 5\n");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    for k in 0..12 {
        client.report(outcome(k)).unwrap();
    }
    let live = client.stats().unwrap().value.model_fingerprint;
    drop(client);
    // Wait until both snapshots (after 5 and 10 events) are on disk.
    wait_for_snapshots(&daemon.state_dir(), 2);
    daemon.kill9();
    let newest = snapshots(&daemon.state_dir()).pop().unwrap();
    let len = std::fs::metadata(&newest).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&newest)
        .unwrap()
        .set_len(len / 2)
        .unwrap();
    // A crash between writing and renaming a snapshot leaves a temporary file: ignored.
    std::fs::write(daemon.state_dir().join("snapshot.tmp"), b"half written").unwrap();
    daemon.restart("event");
    assert!(
        daemon.log().contains("skipped a damaged snapshot"),
        "{}",
        daemon.log()
    );
    let mut client = Client::connect(&daemon.prefix).unwrap();
    assert_eq!(client.stats().unwrap().value.model_fingerprint, live);
    assert_eq!(total_attempts(&mut client), 12);
}

#[test]
fn without_a_usable_snapshot_or_full_log_it_refuses_naming_the_file() {
    let mut daemon = Daemon::start("no-snapshot", "event", "[storage]\nsnapshot_every = 5\n");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    for k in 0..17 {
        client.report(outcome(k)).unwrap();
    }
    drop(client);
    let deadline = Instant::now() + Duration::from_secs(10);
    while snapshots(&daemon.state_dir()).len() < 2
        || segments(&daemon.state_dir())
            .first()
            .is_some_and(|s| s.to_string_lossy().ends_with("01.log"))
    {
        assert!(Instant::now() < deadline, "the log was not pruned");
        std::thread::sleep(Duration::from_millis(20));
    }
    daemon.kill9();
    for s in snapshots(&daemon.state_dir()) {
        std::fs::write(&s, b"garbage").unwrap();
    }
    let (status, stderr) = daemon.run_once(&[]);
    assert_eq!(status.code(), Some(4), "{stderr}");
    assert!(
        stderr.contains("snapshot-") && stderr.contains("no usable snapshot"),
        "{stderr}"
    );
}

#[test]
fn a_second_daemon_on_the_same_state_directory_refuses() {
    let daemon = Daemon::start("lock", "event", "");
    let (status, stderr) = daemon.run_once(&[]);
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!("in use by process {}", daemon.pid())),
        "{stderr}"
    );
    // The first keeps serving.
    let mut client = Client::connect(&daemon.prefix).unwrap();
    client.stats().unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(daemon.state_dir())
            .unwrap()
            .permissions()
            .mode()
            & 0o777;
        assert_eq!(mode, 0o700, "owner-only state directory");
    }
}

#[test]
fn a_rename_lost_with_an_unsynced_directory_recovers_from_the_previous_snapshot() {
    // If power fails after a snapshot's rename but before the directory is synced, the
    // new name may be gone, and with it the segment started after it. Simulate both.
    let mut daemon = Daemon::start("dir-fsync", "event", "[storage]\nsnapshot_every = 4\n");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    for k in 0..8 {
        client.report(outcome(k)).unwrap();
    }
    let live = client.stats().unwrap().value.model_fingerprint;
    drop(client);
    wait_for_snapshots(&daemon.state_dir(), 2);
    daemon.kill9();
    std::fs::remove_file(snapshots(&daemon.state_dir()).pop().unwrap()).unwrap();
    if let Some(newest) = segments(&daemon.state_dir()).pop()
        && std::fs::metadata(&newest).unwrap().len() <= 8
    {
        std::fs::remove_file(newest).unwrap(); // the empty segment made after it
    }
    daemon.restart("event");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    assert_eq!(client.stats().unwrap().value.model_fingerprint, live);
    assert_eq!(total_attempts(&mut client), 8);
}

#[test]
fn kill_9_during_streams_loses_no_acknowledged_outcome_and_acknowledges_none_not_logged() {
    let mut daemon = Daemon::start("kill9-stream", "adaptive", "[storage]\nsnapshot_every = 500\n");
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    // Every outcome up to a stream's watermark is acknowledged; after it, unsure.
    let (mut acked, mut unsure) = (vec![0u64; 9 * 33 * 33], 0u64);
    let mut acked_total = 0u64;
    let mut k = 0u64;
    for cycle in 0..6 {
        let prefix = daemon.prefix.clone();
        let kill_after = Duration::from_millis(rng.random_range(30..300));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let first_k = k;
        let streamer = std::thread::spawn(move || {
            let options = ClientOptions {
                timeout: Duration::from_millis(500),
                ..ClientOptions::default()
            };
            let mut client =
                Client::connect_with(&prefix, options).unwrap_or_else(|e| panic!("cycle {cycle}: {e:?}"));
            let mut stream = client
                .outcome_stream(inhand_client::StreamOptions { batch: 16, window: 4 })
                .unwrap();
            ready_tx.send(()).unwrap();
            let mut sent = 0u64;
            loop {
                match stream.send(outcome(first_k + sent)) {
                    Ok(_) => sent += 1,
                    Err(inhand_client::StreamError::Call(CallError::Timeout | CallError::Unavailable)) => {
                        return (stream.acked_through(), sent);
                    }
                    Err(e) => panic!("stream: {e}"),
                }
                // Bounded: a daemon that never dies ends the test.
                assert!(sent < 5_000_000, "the daemon was not killed");
            }
        });
        ready_rx.recv().unwrap();
        std::thread::sleep(kill_after);
        daemon.kill9();
        let (through, sent) = streamer.join().unwrap();
        assert!(
            through <= sent,
            "cycle {cycle}: acknowledged {through} of {sent} sent"
        );
        for j in 0..through {
            acked[cell(&outcome(first_k + j))] += 1;
        }
        acked_total += through;
        unsure += sent - through;
        k += sent;
        daemon.restart("adaptive");
        let mut client = Client::connect(&daemon.prefix).unwrap();
        let model = client.model().unwrap().value;
        for (i, want) in acked.iter().enumerate() {
            let got = u64::from(model.attempts[i]);
            assert!(
                got >= *want,
                "cycle {cycle}: cell {i} has {got} attempts, {want} acknowledged"
            );
        }
        let total: u64 = model.attempts.iter().map(|a| u64::from(*a)).sum();
        assert!(
            total >= acked_total && total <= acked_total + unsure,
            "cycle {cycle}: {total} in the model, {acked_total} acknowledged, {unsure} unsure"
        );
        assert_eq!(
            client.stats().unwrap().value.last_sequence,
            total,
            "one log record per outcome"
        );
    }
    assert!(
        acked_total > 1000,
        "only {acked_total} outcomes were acknowledged"
    );
}
