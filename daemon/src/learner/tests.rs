//! The learner thread against injected sync failures, with a real log in a temporary
//! directory: one harness, [`Running`], for every test.

use super::*;
use crate::publisher::{Publisher, PublisherTime, Publishing};
use inhand_policies::HandProfile;
use inhand_policies::{GraspId, ObjectId, PosedModels};
use inhand_state::{Durability, RecoverMode};
use std::sync::atomic::AtomicUsize;

static SYNCS: AtomicUsize = AtomicUsize::new(0);

/// Syncs, except the second time.
fn second_sync_fails(file: &std::fs::File) -> std::io::Result<()> {
    match SYNCS.fetch_add(1, Ordering::SeqCst) {
        1 => Err(std::io::Error::other("injected sync failure")),
        _ => file.sync_data(),
    }
}

static STREAM_SYNCS: AtomicUsize = AtomicUsize::new(0);

/// Syncs, except the second time (a counter of its own: tests run in parallel).
fn second_stream_sync_fails(file: &std::fs::File) -> std::io::Result<()> {
    match STREAM_SYNCS.fetch_add(1, Ordering::SeqCst) {
        1 => Err(std::io::Error::other("injected sync failure")),
        _ => file.sync_data(),
    }
}

/// Three transitions the first object class can attempt.
fn outcomes(planner: &Planner) -> [Outcome; 3] {
    let grasps = planner
        .objects()
        .class_of(ObjectId(0))
        .unwrap()
        .compatible_grasps();
    let outcome = |from: GraspId, to: GraspId, success| Outcome {
        object: ObjectId(0),
        from,
        to,
        success,
    };
    [
        outcome(grasps[0], grasps[1], false),
        outcome(grasps[1], grasps[2], false),
        outcome(grasps[2], grasps[0], true),
    ]
}

/// A learner thread on the shipped planner, a fresh state directory and `sync_data`.
struct Running {
    dir: tempfile::TempDir,
    planner: Planner,
    shared: Arc<ArcSwap<Generation>>,
    time: Arc<LearnerTime>,
    published: Arc<PublisherTime>,
    events: Sender<Event>,
    acks: Receiver<Ack>,
    thread: std::thread::JoinHandle<()>,
}

impl Running {
    fn start(sync_data: SyncData, max_unpublished: std::time::Duration) -> Running {
        let dir = tempfile::tempdir().unwrap();
        let planner = Planner::shipped();
        let ledger = Ledger::default();
        let shared = Arc::new(ArcSwap::from_pointee(Generation::new(
            1,
            planner.clone(),
            PosedModels::build(
                &planner,
                inhand_policies::PoseCatalog::shipped(planner.objects()),
                HandProfile::default_hand(planner.taxonomy()),
            ),
            &ledger,
            &BTreeMap::new(),
        )));
        let time = Arc::new(LearnerTime::default());
        let published = Arc::new(PublisherTime::default());
        let publisher = Publisher {
            shared: shared.clone(),
            folded: Arc::default(),
            time: published.clone(),
            max_unpublished,
            tables: None,
            updates: None,
        };
        let learner = Learner {
            shared: shared.clone(),
            time: time.clone(),
            max_batch: 16,
            max_unpublished,
            log: LogWriter::open(dir.path(), 1, Durability::Fsync).unwrap(),
            ledger,
            state_dir: dir.path().to_path_buf(),
            catalog_fingerprint: planner.catalog_fingerprint(),
            snapshot_every: 1_000,
            unsnapshotted: 0,
            last_seq: Arc::default(),
            origin: Origin(1),
            imported_at: BTreeMap::new(),
            sync_data,
        };
        let (events, event_rx) = crossbeam_channel::bounded(4);
        let (_, import_rx) = crossbeam_channel::bounded(1);
        let (ack_tx, acks) = crossbeam_channel::unbounded();
        let (work, work_rx) = crossbeam_channel::unbounded();
        let publishing = Arc::new(Publishing::new(publisher, work_rx, ack_tx.clone()));
        let desk = publishing.clone();
        let publisher = std::thread::spawn(move || desk.run(|| {}));
        let thread = std::thread::spawn(move || {
            learner.run(event_rx, import_rx, ack_tx, work, &publishing, || {});
            publisher.join().unwrap();
        });
        Running {
            dir,
            planner,
            shared,
            time,
            published,
            events,
            acks,
            thread,
        }
    }

    /// Sends one outcome as its own request and waits for its (status, generation).
    fn send(&self, ticket: u64, outcome: Outcome, publish_later: bool) -> (u32, u64) {
        self.events
            .send(Event {
                ticket,
                kind: EventKind::Outcome(outcome.into()),
                last: true,
                publish_later,
            })
            .unwrap();
        let ack = self
            .acks
            .recv_timeout(std::time::Duration::from_secs(10))
            .unwrap();
        assert_eq!(ack.ticket, ticket);
        (ack.status, ack.generation)
    }

    /// Ends the learner (its last snapshot written).
    fn stop(
        self,
    ) -> (
        tempfile::TempDir,
        Planner,
        Arc<ArcSwap<Generation>>,
        Arc<PublisherTime>,
    ) {
        drop(self.events);
        self.thread.join().unwrap();
        (self.dir, self.planner, self.shared, self.published)
    }
}

/// Every plan of the first object class: the same in both planners.
fn assert_same_plans(published: &Planner, expected: &Planner) {
    let n = expected.taxonomy().len();
    for from in 0..n {
        for to in 0..n {
            let plan = |p: &Planner| format!("{:?}", p.policies().plan(p.model(), ObjectId(0), from, to));
            assert_eq!(plan(published), plan(expected), "{from} -> {to}");
        }
    }
}

#[test]
fn a_batch_whose_sync_fails_is_refused_and_leaves_log_and_model_as_they_were() {
    let running = Running::start(second_sync_fails, std::time::Duration::ZERO);
    let [first, failed, third] = outcomes(&running.planner);
    let shared = running.shared.clone();
    assert_eq!(running.send(1, first, false), (status::OK, 2));
    let after_first = shared.load().planner.model().fingerprint();
    assert_eq!(running.send(2, failed, false), (status::STORAGE_FAILED, 2));
    assert_eq!(shared.load().number, 2);
    assert_eq!(shared.load().planner.model().fingerprint(), after_first);
    // The next event takes the refused one's sequence number.
    assert_eq!(running.send(3, third, false), (status::OK, 3));
    let (dir, planner, shared, _) = running.stop();

    // Published and logged (and snapshotted at the stop): the first and third
    // outcomes only, model and policies.
    let mut expected = planner.clone();
    expected.fold_outcomes(&[first, third]).unwrap();
    let published = shared.load();
    assert_eq!(
        published.planner.model().fingerprint(),
        expected.model().fingerprint()
    );
    assert_same_plans(&published.planner, &expected);
    let (recovered, replay) =
        inhand_state::recover(dir.path(), planner.catalog_fingerprint(), RecoverMode::ReadOnly).unwrap();
    assert_eq!((recovered.last_seq, replay.torn), (2, None));
    let mut replayed = planner.clone();
    replayed.add_observed(&recovered.observed()).unwrap();
    assert_eq!(replayed.model().fingerprint(), expected.model().fingerprint());
}

#[test]
fn a_stream_batch_is_acknowledged_before_its_publish_and_published_when_the_stream_pauses() {
    let running = Running::start(second_stream_sync_fails, std::time::Duration::from_secs(5));
    let [first, failed, third] = outcomes(&running.planner);
    let (shared, time, waits) = (
        running.shared.clone(),
        running.time.clone(),
        running.published.clone(),
    );
    let published_within = |number: u64| {
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
        while shared.load().number < number {
            assert!(
                std::time::Instant::now() < deadline,
                "generation {number} never published"
            );
            std::thread::sleep(std::time::Duration::from_micros(50));
        }
    };
    let mut expected = running.planner.clone();
    // A stream's batch: acknowledged logged and counted, naming generation 2; it is
    // published once nothing follows it for a moment.
    assert_eq!(running.send(1, first, true), (status::OK, 2));
    assert_eq!(time.deferred.load(Ordering::Relaxed), 1);
    published_within(2);
    expected.fold_outcomes(&[first]).unwrap();
    assert_eq!(
        shared.load().planner.model().fingerprint(),
        expected.model().fingerprint()
    );
    // One whose sync fails is refused and not counted.
    assert_eq!(running.send(2, failed, true), (status::STORAGE_FAILED, 2));
    // Any other event is published before it is answered.
    assert_eq!(running.send(3, third, false), (status::OK, 3));
    assert_eq!(shared.load().number, 3);
    expected.fold_outcomes(&[third]).unwrap();
    running.stop();
    let published = shared.load();
    assert_eq!(
        published.planner.model().fingerprint(),
        expected.model().fingerprint()
    );
    assert_same_plans(&published.planner, &expected);
    let (count, _, max) = waits.unpublished_us();
    assert_eq!(count, 1);
    assert!(max < 5_000_000, "waited {max} us");
}
