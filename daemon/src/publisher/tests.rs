//! The publisher thread on its own, fed work as the learner hands it on.

use super::*;
use inhand_policies::{HandProfile, PoseCatalog};
use inhand_state::Ledger;
use std::collections::BTreeMap;

/// A publisher over the shipped planner at generation 1, and what it publishes to.
fn publisher(max_unpublished: Duration) -> (Publisher, Arc<ArcSwap<Generation>>, Planner) {
    let planner = Planner::shipped();
    let posed = PosedModels::build(
        &planner,
        PoseCatalog::shipped(planner.objects()),
        HandProfile::default_hand(planner.taxonomy()),
    );
    let shared = Arc::new(ArcSwap::from_pointee(Generation::new(
        1,
        planner.clone(),
        posed,
        &Ledger::default(),
        &BTreeMap::new(),
    )));
    let publisher = Publisher {
        shared: shared.clone(),
        folded: Arc::default(),
        time: Arc::default(),
        max_unpublished,
        tables: None,
        updates: None,
    };
    (publisher, shared, planner)
}

/// One committed batch of `outcomes` (candidate 0 each) ending at sequence `last_seq`,
/// answered after its publish with `ticket`, or before it (`ticket` None).
fn batch(outcomes: &[Outcome], last_seq: u64, ticket: Option<u64>) -> Work {
    Work::Committed(Committed {
        outcomes: outcomes.iter().map(|&o| (o, 0)).collect(),
        tickets: ticket.into_iter().collect(),
        change: Changed {
            objects: 1,
            events: outcomes.len() as u64,
            imports: 0,
        },
        ledger: LedgerView {
            last_seq,
            ..LedgerView::default()
        },
        answered_at: ticket.is_none().then(Instant::now),
        ..Committed::default()
    })
}

/// Transitions the first object class can attempt.
fn outcomes(planner: &Planner) -> Vec<Outcome> {
    let grasps = planner
        .objects()
        .class_of(ObjectId(0))
        .unwrap()
        .compatible_grasps();
    (0..6)
        .map(|k| Outcome {
            object: ObjectId(0),
            from: grasps[k % grasps.len()],
            to: grasps[(k + 1) % grasps.len()],
            success: k % 3 == 0,
        })
        .collect()
}

/// Every plan of the first object class as text.
fn plans(planner: &Planner) -> Vec<String> {
    let n = planner.taxonomy().len();
    (0..n * n)
        .map(|k| {
            format!(
                "{:?}",
                planner
                    .policies()
                    .plan(planner.model(), ObjectId(0), k / n, k % n)
            )
        })
        .collect()
}

#[test]
fn work_queued_while_it_was_busy_goes_into_one_publish_and_every_waiting_request_is_answered_after_it() {
    let (publisher, shared, planner) = publisher(Duration::from_secs(5));
    let trials = outcomes(&planner);
    let (work, work_rx) = crossbeam_channel::unbounded();
    // Queued before the thread starts, as if they came during one re-solve: a stream's
    // batch answered already, a report, an import, another report.
    work.send(batch(&trials[..2], 2, None)).unwrap();
    work.send(batch(&trials[2..4], 4, Some(7))).unwrap();
    let imported = Observed {
        object: ObjectId(0),
        from: trials[4].from,
        to: trials[4].to,
        attempts: 5,
        successes: 1,
    };
    let (reply, verdict) = crossbeam_channel::bounded(1);
    work.send(Work::Imported(Imported {
        observed: vec![imported],
        ledger: LedgerView {
            last_seq: 5,
            ..LedgerView::default()
        },
        reply,
        transitions: 1,
        last: 40,
    }))
    .unwrap();
    work.send(batch(&trials[4..], 7, Some(8))).unwrap();
    drop(work);
    let (acks, answers) = crossbeam_channel::unbounded();
    let (time, folded) = (publisher.time.clone(), publisher.folded.clone());
    let wakes = std::cell::Cell::new(0);
    Publishing::new(publisher, work_rx, acks).run(|| wakes.set(wakes.get() + 1));

    assert_eq!(
        time.publishes.load(Ordering::Relaxed),
        1,
        "one publish for all four"
    );
    assert_eq!(shared.load().number, Generation::number_for(7));
    let answered: Vec<(u64, u64, u32)> = answers
        .try_iter()
        .map(|a| (a.ticket, a.generation, a.status))
        .collect();
    assert_eq!(answered, [(7, 8, status::OK), (8, 8, status::OK)]);
    assert_eq!(
        verdict.try_recv().unwrap(),
        ImportVerdict::Added {
            generation: 8,
            transitions: 1,
            last: 40
        }
    );
    assert_eq!(wakes.get(), 1);
    // The stream's batch waited for this publish.
    assert_eq!(time.unpublished_us().0, 1);
    // What it published is the model folded in the log's order, solved exactly.
    let mut expected = planner.clone();
    expected.fold_outcomes(&trials[..4]).unwrap();
    expected.add_observed(&[imported]).unwrap();
    expected.fold_outcomes(&trials[4..]).unwrap();
    let published = shared.load();
    assert_eq!(
        published.planner.model().fingerprint(),
        expected.model().fingerprint()
    );
    assert_eq!(plans(&published.planner), plans(&expected));
    assert_eq!(folded.load(Ordering::Relaxed), 6);
}

#[test]
fn the_learner_publishes_what_waits_for_its_answer_itself_and_leaves_a_streams_batch_to_the_thread() {
    let (publisher, shared, planner) = publisher(Duration::from_secs(5));
    let trials = outcomes(&planner);
    let time = publisher.time.clone();
    let (work, work_rx) = crossbeam_channel::unbounded();
    let (acks, answers) = crossbeam_channel::unbounded();
    let publishing = Publishing::new(publisher, work_rx, acks);
    let mut wakes = 0;
    // A stream's batch, answered already: nothing here waits for it, so it stays
    // pending for the publisher thread.
    work.send(batch(&trials[..1], 1, None)).unwrap();
    assert!(!publishing.publish_if_idle(&mut || wakes += 1));
    assert_eq!(shared.load().number, 1);
    // A report: published on the calling thread, with the stream's batch before it.
    work.send(batch(&trials[1..3], 3, Some(9))).unwrap();
    assert!(publishing.publish_if_idle(&mut || wakes += 1));
    assert_eq!(shared.load().number, Generation::number_for(3));
    let answer = answers.try_recv().unwrap();
    assert_eq!((answer.ticket, answer.generation), (9, 4));
    assert_eq!(wakes, 1);
    assert_eq!(time.inline.load(Ordering::Relaxed), 1);
    let mut expected = planner.clone();
    expected.fold_outcomes(&trials[..3]).unwrap();
    assert_eq!(plans(&shared.load().planner), plans(&expected));
    // What a refused batch goes back to: everything committed, taken from the queue.
    work.send(batch(&trials[3..4], 4, None)).unwrap();
    expected.fold_outcomes(&trials[3..4]).unwrap();
    assert_eq!(
        publishing.committed_planner().model().fingerprint(),
        expected.model().fingerprint()
    );
}
