//! Acknowledged outcome events per second and acknowledgement latency, with group
//! commit, for both durability modes. Not a test: it reports, it does not assert.
//!
//! `cargo bench -p inhand-benches --bench durability [-- --clients 8 --seconds 3]`
//! (`--mode adaptive|event`, `--durability fsync|os`, `--tables on|off`: only those;
//! `--streams 64`: each client an outcome stream with 64 outcomes in flight, batches
//! of 16, instead of waiting for each acknowledgement; `--max-unpublished-ms N`: the
//! learner's `max_unpublished_ms`, 0 to publish every stream batch before its
//! acknowledgement)
//!
//! Each durability mode runs against the daemon in two serving modes: `adaptive`
//! (its default) and `event` (the one that never spins, which this bench used before),
//! each with the policy tables published (`serving.policy_tables`, the default) and
//! without, one after the other, so that what publishing every generation's tables
//! costs the learner shows as a ratio within one run.
//!
//! The daemon runs in this process (`inhand_daemon::run` with its shutdown trigger);
//! clients are threads talking to it over shared memory, each waiting for every
//! acknowledgement before sending its next event, as an executor would.

use hdrhistogram::Histogram;
use inhand_client::{Client, ClientOptions};
use inhand_daemon::{DaemonConfig, Shutdown};
use inhand_policies::{GraspId, ObjectId, Outcome};
use std::time::{Duration, Instant};

fn arg(name: &str, default: u64) -> u64 {
    text_arg(name).and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn run(mode: &str, durability: &str, tables: &str, clients: u64, seconds: u64, streams: u64) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let prefix = format!("inhand-bench-{}-{mode}-{durability}-{tables}", std::process::id());
    // Streams fill the learner's queue faster than 256-event batches fold it.
    let mut learner = if streams > 0 {
        "queue_capacity = 65536\nmax_batch = 8192\n".to_string()
    } else {
        String::new()
    };
    // `--max-unpublished-ms N`: how long a stream's acknowledged batches may wait for
    // their publish (0: never; the daemon's default otherwise).
    if let Some(ms) = text_arg("--max-unpublished-ms") {
        learner.push_str(&format!("max_unpublished_ms = {ms}\n"));
    }
    // A stream keeps `streams / 16` batches in flight: the daemon must allow them.
    let active = (streams as usize).div_ceil(16).max(4);
    let config = DaemonConfig::from_toml(&format!(
        "service_prefix = \"{prefix}\"\nstate_dir = \"{}\"\n[serving]\nmode = \"{mode}\"\npolicy_tables = {}\nmax_active_requests = {active}\n[storage]\ndurability = \"{durability}\"\n[learner]\n{learner}",
        dir.path().join("state").display(),
        tables == "on",
    ))
    .expect("a valid configuration");
    let shutdown = Shutdown::new();
    let daemon = {
        let shutdown = shutdown.clone();
        std::thread::spawn(move || inhand_daemon::run(&config, &shutdown).expect("the daemon runs"))
    };
    let deadline = Instant::now() + Duration::from_secs(30);
    while Client::connect(&prefix).is_err() {
        assert!(Instant::now() < deadline, "the daemon did not start");
        std::thread::sleep(Duration::from_millis(10));
    }
    // Transitions every class can attempt (both grasps held by it), cycled through.
    let planner = inhand_policies::Planner::shipped();
    let transitions: std::sync::Arc<Vec<(ObjectId, GraspId, GraspId)>> = std::sync::Arc::new(
        (0..planner.objects().object_count())
            .flat_map(|m| {
                let class = planner.objects().class_of(ObjectId(m as u32)).expect("a class");
                let grasps: Vec<GraspId> = class.compatible_grasps();
                let pairs: Vec<(ObjectId, GraspId, GraspId)> = grasps
                    .iter()
                    .flat_map(|&a| {
                        grasps
                            .iter()
                            .filter(move |&&b| b != a)
                            .map(move |&b| (ObjectId(m as u32), a, b))
                    })
                    .collect();
                pairs
            })
            .collect(),
    );
    let started = Instant::now();
    let stop = started + Duration::from_secs(seconds);
    let workers: Vec<_> = (0..clients)
        .map(|c| {
            let prefix = prefix.clone();
            let transitions = transitions.clone();
            std::thread::spawn(move || {
                let options = ClientOptions {
                    timeout: Duration::from_secs(10),
                    ..ClientOptions::default()
                };
                let mut client = Client::connect_with(&prefix, options).expect("a client");
                let mut latency = Histogram::<u64>::new_with_bounds(1, 60_000_000, 3).expect("bounds");
                if streams > 0 {
                    return stream_outcomes(&mut client, &transitions, c, clients, stop, streams, latency);
                }
                let mut k = c;
                while Instant::now() < stop {
                    let (object, from, to) = transitions[(k as usize * 7919) % transitions.len()];
                    let outcome = Outcome {
                        object,
                        from,
                        to,
                        success: k % 3 != 0,
                    };
                    let t = Instant::now();
                    client.report(outcome).expect("acknowledged");
                    latency.saturating_record(t.elapsed().as_micros() as u64);
                    k += clients;
                }
                let events = latency.len();
                (latency, events)
            })
        })
        .collect();
    let mut all = Histogram::<u64>::new_with_bounds(1, 60_000_000, 3).expect("bounds");
    let mut events = 0;
    for w in workers {
        let (latency, acked) = w.join().expect("a worker");
        all.add(latency).expect("same bounds");
        events += acked;
    }
    let elapsed = started.elapsed().as_secs_f64();
    shutdown.trigger();
    let summary = daemon.join().expect("the daemon thread");
    let how = if streams > 0 {
        format!("streams={clients}x{streams}")
    } else {
        format!("clients={clients}")
    };
    println!(
        "mode={mode:<8} durability={durability:<5} tables={tables:<3} {how} events={:>7} events/s={:>9.0} ack{} p50={:>6} us p90={:>6} us p99={:>6} us p99.9={:>6} us max={:>7} us, learner {:>6.1} us per batch of {:.1}, publish {:>6.1} us per publish of {:.1} ({} of {} by the learner), {} acknowledged before their publish (waited p99 {} us, max {} us)",
        events,
        events as f64 / elapsed,
        if streams > 0 {
            " (each batch's last outcome)"
        } else {
            ""
        },
        all.value_at_quantile(0.5),
        all.value_at_quantile(0.9),
        all.value_at_quantile(0.99),
        all.value_at_quantile(0.999),
        all.max(),
        summary.learner_busy_ns as f64 / 1e3 / summary.learner_batches.max(1) as f64,
        summary.events_folded as f64 / summary.learner_batches.max(1) as f64,
        summary.publisher_busy_ns as f64 / 1e3 / summary.publishes.max(1) as f64,
        summary.events_folded as f64 / summary.publishes.max(1) as f64,
        summary.inline_publishes,
        summary.publishes,
        summary.learner_deferred,
        summary.unpublished_p99_us,
        summary.unpublished_max_us,
    );
}

/// One client's outcome stream until `stop`, `in_flight` outcomes in flight in batches
/// of 16: the latency of each batch's last outcome from its send to the watermark
/// passing it, and the outcomes acknowledged.
fn stream_outcomes(
    client: &mut Client,
    transitions: &[(ObjectId, GraspId, GraspId)],
    c: u64,
    clients: u64,
    stop: Instant,
    in_flight: u64,
    mut latency: Histogram<u64>,
) -> (Histogram<u64>, u64) {
    let batch = 16usize;
    let options = inhand_client::StreamOptions {
        batch,
        window: (in_flight as usize).div_ceil(batch).max(1),
    };
    let mut stream = client.outcome_stream(options).expect("a stream");
    let mut waiting: std::collections::VecDeque<(u64, Instant)> = std::collections::VecDeque::new();
    let mut k = c;
    let count = |through: u64,
                 waiting: &mut std::collections::VecDeque<(u64, Instant)>,
                 latency: &mut Histogram<u64>| {
        while waiting.front().is_some_and(|&(seq, _)| seq <= through) {
            let (_, sent) = waiting.pop_front().expect("a batch");
            latency.saturating_record(sent.elapsed().as_micros() as u64);
        }
    };
    while Instant::now() < stop {
        let (object, from, to) = transitions[(k as usize * 7919) % transitions.len()];
        let seq = stream
            .send(Outcome {
                object,
                from,
                to,
                success: !k.is_multiple_of(3),
            })
            .expect("taken");
        if seq.is_multiple_of(batch as u64) {
            waiting.push_back((seq, Instant::now()));
        }
        k += clients;
        count(stream.acked_through(), &mut waiting, &mut latency);
    }
    let through = stream.flush().expect("acknowledged");
    count(through, &mut waiting, &mut latency);
    (latency, through)
}

/// The value after `name` on the command line, if given.
fn text_arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .cloned()
}

fn main() {
    let clients = arg("--clients", 8);
    let seconds = arg("--seconds", 3);
    // `--mode adaptive|event` and `--durability fsync|os` run one of the four (to profile it).
    let modes = text_arg("--mode");
    let durabilities = text_arg("--durability");
    let tables = text_arg("--tables");
    let streams = arg("--streams", 0);
    println!("acknowledged outcome events with group commit, {clients} clients, {seconds} s per mode");
    for mode in ["adaptive", "event"] {
        for durability in ["fsync", "os"] {
            for published in ["on", "off"] {
                if modes.as_deref().is_none_or(|m| m == mode)
                    && durabilities.as_deref().is_none_or(|d| d == durability)
                    && tables.as_deref().is_none_or(|t| t == published)
                {
                    run(mode, durability, published, clients, seconds, streams);
                }
            }
        }
    }
}
