//! Outcome streams against a real daemon: everything sent is acknowledged and folded
//! once, a batch with a bad outcome is refused whole naming that outcome, and a full
//! window is said, not dropped.

use inhand_client::{Client, StreamError, StreamOptions};
use inhand_policies::{GraspId, ObjectId, Outcome, grasp_id};
use inhand_tests::harness::{Daemon, total_attempts};

/// Valid outcomes spread over objects: grasps each class holds.
fn outcome(k: u64) -> Outcome {
    let taxonomy = inhand_policies::Taxonomy::shipped();
    let objects = inhand_policies::ObjectCatalog::shipped(&taxonomy);
    let object = ObjectId((k % 9) as u32);
    let held: Vec<GraspId> = objects.class_of(object).unwrap().compatible_grasps();
    Outcome {
        object,
        from: held[(k as usize * 5) % held.len()],
        to: held[(k as usize * 5 + 1) % held.len()],
        success: !k.is_multiple_of(3),
    }
}

#[test]
fn a_stream_is_acknowledged_through_its_last_outcome_and_folded_once() {
    let daemon = Daemon::start("stream", "adaptive", "");
    let outcomes: Vec<Outcome> = (0..3_000).map(outcome).collect();
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let before = total_attempts(&mut client);
    let mut stream = client
        .outcome_stream(StreamOptions { batch: 50, window: 4 })
        .unwrap();
    for (k, o) in outcomes.iter().enumerate() {
        assert_eq!(stream.send(*o).unwrap(), k as u64 + 1);
        assert!(stream.acked_through() <= k as u64 + 1);
    }
    // 3,000 is not a multiple of 50 * 4: the last batch goes out on flush.
    assert_eq!(stream.flush().unwrap(), 3_000);
    assert_eq!(stream.unacknowledged(), 0);
    drop(stream);
    assert_eq!(total_attempts(&mut client) - before, 3_000);
    let stats = client.stats().unwrap().value;
    assert_eq!(stats.last_sequence, 3_000, "one log record per outcome");
    assert_eq!(stats.hot_path_allocations, 0);
    let kind = <inhand_schemas::OutcomeStreamEndpoint as inhand_schemas::Endpoint>::KIND as usize;
    assert_eq!(
        stats.requests[kind][0], 60,
        "60 batches counted as outcome-stream requests"
    );
}

#[test]
fn a_bad_outcome_refuses_its_whole_batch_naming_it_and_later_batches_are_taken() {
    let daemon = Daemon::start("stream-bad", "adaptive", "");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let mut stream = client
        .outcome_stream(StreamOptions { batch: 10, window: 1 })
        .unwrap();
    for k in 0..10 {
        stream.send(outcome(k)).unwrap();
    }
    stream.flush().unwrap();
    // Outcome 14 of the stream: the pen (class 2) cannot be held in grasp 33.
    let mut error = None;
    for k in 10..20 {
        let o = if k == 13 {
            Outcome {
                object: ObjectId(2),
                from: grasp_id!(33),
                to: grasp_id!(1),
                success: true,
            }
        } else {
            outcome(k)
        };
        if let Err(e) = stream.send(o) {
            error = Some(e);
        }
    }
    let error = match error {
        Some(e) => e,
        None => stream.flush().unwrap_err(),
    };
    let text = error.to_string();
    match error {
        StreamError::Refused { seq, first, last, .. } => {
            assert_eq!((seq, first, last), (14, 11, 20), "{text}")
        }
        other => panic!("{other}"),
    }
    assert!(
        text.contains(
            "outcome 14 of the stream was refused: to grasp 1 is not a grasp object 2 can be held in"
        ),
        "{text}"
    );
    // The refused batch is gone; the stream goes on.
    for k in 20..30 {
        stream.send(outcome(k)).unwrap();
    }
    assert_eq!(stream.flush().unwrap(), 30);
    drop(stream);
    assert_eq!(
        total_attempts(&mut client),
        20,
        "the first and third batches, not the refused one"
    );
}

#[test]
fn a_full_window_is_said_and_out_of_range_options_are_refused() {
    let daemon = Daemon::start("stream-window", "event", "");
    let mut client = Client::connect(&daemon.prefix).unwrap();
    let refused = client
        .outcome_stream(StreamOptions { batch: 65, window: 4 })
        .unwrap_err();
    assert!(
        refused.to_string().contains("batch = 65 is outside 1..=64"),
        "{refused}"
    );
    let refused = client
        .outcome_stream(StreamOptions { batch: 8, window: 0 })
        .unwrap_err();
    assert!(refused.to_string().contains("window = 0"), "{refused}");
    let mut stream = client
        .outcome_stream(StreamOptions { batch: 1, window: 1 })
        .unwrap();
    // try_send never waits: with one batch of one in flight, the next finds no room
    // until its answer comes (bounded: the answer comes within the timeout).
    let mut full = None;
    let mut sent = 0;
    for k in 0..10_000 {
        match stream.try_send(outcome(k)) {
            Ok(_) => sent += 1,
            Err(e @ StreamError::WindowFull { .. }) => {
                full = Some(e);
                break;
            }
            Err(e) => panic!("{e}"),
        }
    }
    let full = full.expect("a window of one batch of one fills");
    assert!(full.to_string().contains("window is full"), "{full}");
    // Nothing was dropped: what try_send took goes out with the flush; the outcome it
    // refused was not taken.
    assert_eq!(stream.flush().unwrap(), sent);
    assert_eq!(stream.send(outcome(0)).unwrap(), sent + 1);
}

#[test]
fn report_batch_streams_a_file_of_trials_and_answers_every_line_in_order() {
    use inhand_tests::harness::inhand;
    let daemon = Daemon::start("stream-cli", "adaptive", "");
    let input: String = (0..2_000)
        .map(|k| {
            format!(
                "{{\"object\": \"pen\", \"from\": 8, \"to\": 6, \"success\": {}}}\n",
                k % 2 == 0
            )
        })
        .collect();
    let (code, out, err) = inhand(Some(&daemon.prefix), &["report", "--batch"], Some(&input));
    assert_eq!(code, 0, "{err}");
    let answers: Vec<serde_json::Value> = out.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(answers.len(), 2_000);
    assert!(answers.iter().all(|a| a["accepted"] == true));
    for (k, a) in answers.iter().enumerate() {
        assert_eq!(a["success"], k % 2 == 0, "line {k} answered out of order: {a}");
    }
    let generations: Vec<u64> = answers
        .iter()
        .map(|a| a["generation"].as_u64().unwrap())
        .collect();
    assert!(
        generations.windows(2).all(|w| w[0] <= w[1]),
        "generations never go back"
    );
    let mut client = Client::connect(&daemon.prefix).unwrap();
    assert_eq!(client.stats().unwrap().value.last_sequence, 2_000);
    let kind = <inhand_schemas::OutcomeStreamEndpoint as inhand_schemas::Endpoint>::KIND as usize;
    let batches = client.stats().unwrap().value.requests[kind][0];
    assert!(
        batches < 2_000 / 8,
        "the lines went out in batches, not one by one: {batches} requests"
    );
}

#[test]
fn a_simulation_farm_streams_its_hands_outcomes_and_the_model_moves_toward_the_truth() {
    use inhand_tests::harness::inhand;
    let daemon = Daemon::start("sim", "adaptive", "");
    let (code, out, err) = inhand(
        Some(&daemon.prefix),
        &[
            "--json",
            "sim",
            "--hands",
            "256",
            "--outcomes",
            "6000",
            "--points",
            "3",
            "--seed",
            "5",
        ],
        None,
    );
    assert_eq!(code, 0, "{err}");
    let report: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(report["outcomes"], 6000, "{report}");
    assert_eq!(report["hands"], 256);
    let points = report["points"].as_array().unwrap();
    assert_eq!(points.len(), 4, "the start and 3 checkpoints: {report}");
    let distance = |k: usize| points[k]["distance"].as_f64().unwrap();
    assert!(
        distance(3) < distance(0),
        "learning moves the model toward the truth: {report}"
    );
    assert!(report["events_per_s"].as_f64().unwrap() > 0.0);
    let mut client = Client::connect(&daemon.prefix).unwrap();
    assert_eq!(
        client.stats().unwrap().value.last_sequence,
        6000,
        "every outcome logged once"
    );
    // The robot's own prefix is refused before anything connects.
    let (code, _, err) = inhand(None, &["sim", "--outcomes", "10"], None);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("prefix 'inhand' is the robot's own"), "{err}");
}
