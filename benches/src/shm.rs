//! Latency over shared memory: one client's queries, several client processes merged,
//! a background stream of outcome events, the freshness of learning, and the
//! daemon's own figures.

use crate::measure::{candidates, measure, mix, new_histogram};
use hdrhistogram::Histogram;
use inhand_cli::output::{Failure, write};
use inhand_client::{Client, ClientOptions, WaitMode};
use inhand_policies::{ObjectId, Outcome, PlanRequest, RankRequest, grasp_id};
use serde_json::{Value, json};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Runs one query kind against the daemon (or echo server) at `prefix`.
pub fn measure_shm(
    prefix: &str,
    query: &str,
    warmup: u64,
    iterations: u64,
) -> Result<Histogram<u64>, Failure> {
    let options = ClientOptions {
        timeout: Duration::from_secs(5),
        wait: WaitMode::Auto,
        ..ClientOptions::default()
    };
    let mut client =
        Client::connect_with(prefix, options).map_err(|e| Failure::unreachable(e.to_string()))?;
    let queries = mix(256);
    let c16 = candidates(16);
    let c64 = candidates(64);
    let excluded = [(grasp_id!(6), grasp_id!(22))];
    let mut failure = None;
    let hist = measure(warmup, iterations, |i| {
        let (object, from, to) = queries[(i % 256) as usize];
        let result = match query {
            "plan" => client.plan(&PlanRequest::new(object, from, to)).map(|_| ()),
            "replan" => client
                .plan(&PlanRequest {
                    excluded: &excluded,
                    ..PlanRequest::new(object, from, to)
                })
                .map(|_| ()),
            "alternatives" => client
                .alternatives(&PlanRequest::new(object, from, to), 3)
                .map(|_| ()),
            "rank16" => client.rank(&RankRequest::new(object, to, &c16)).map(|_| ()),
            "rank64" => client.rank(&RankRequest::new(object, to, &c64)).map(|_| ()),
            _ => client
                .classify(10.0 + (i % 100) as f64, 50.0 + (i % 150) as f64)
                .map(|_| ()),
        };
        if let Err(e) = result {
            failure.get_or_insert(e);
        }
    });
    match failure {
        Some(e) => Err(Failure::other(format!("{query} over shared memory: {e}"))),
        None => Ok(hist),
    }
}

/// The `classify-cloud` row: a 20,000-point cloud (a can-sized cylinder seen from one
/// side, 1 mm noise, 20% outliers) written into shared memory and fitted by the
/// daemon's worker thread, per round trip.
pub fn measure_cloud(prefix: &str, warmup: u64, iterations: u64) -> Result<Histogram<u64>, Failure> {
    let mut client = Client::connect(prefix).map_err(|e| Failure::unreachable(e.to_string()))?;
    let cloud =
        inhand_cloud::synthetic::cylinder(66.0, 115.0, &inhand_cloud::synthetic::Scene::default()).points;
    let mut failure = None;
    let hist = measure(warmup, iterations, |_| {
        if let Err(e) = client.classify_cloud(&cloud) {
            failure.get_or_insert(e);
        }
    });
    match failure {
        Some(e) => Err(Failure::other(format!("classify-cloud over shared memory: {e}"))),
        None => Ok(hist),
    }
}

/// `inhand-bench client PREFIX QUERY ITERATIONS`: one load-variant client process;
/// prints its histogram as [[value_ns, count], ...].
pub fn bench_client(prefix: &str, query: &str, iterations: u64) -> Result<(), Failure> {
    let hist = measure_shm(prefix, query, iterations / 10, iterations)?;
    let pairs: Vec<[u64; 2]> = hist
        .iter_recorded()
        .map(|v| [v.value_iterated_to(), v.count_at_value()])
        .collect();
    write(&format!("{}\n", json!(pairs)))
}

pub fn load_variant(
    prefix: &str,
    query: &str,
    clients: u64,
    iterations: u64,
) -> Result<Histogram<u64>, Failure> {
    let exe = std::env::current_exe().map_err(|e| Failure::other(e.to_string()))?;
    let children: Vec<Child> = (0..clients)
        .map(|_| {
            Command::new(&exe)
                .args(["client", prefix, query, &iterations.to_string()])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .map_err(|e| Failure::other(format!("starting a bench client: {e}")))
        })
        .collect::<Result<_, _>>()?;
    let mut all = new_histogram();
    for child in children {
        let out = child
            .wait_with_output()
            .map_err(|e| Failure::other(e.to_string()))?;
        if !out.status.success() {
            return Err(Failure::other(format!(
                "a bench client failed: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        let pairs: Vec<[u64; 2]> =
            serde_json::from_slice(&out.stdout).map_err(|e| Failure::other(e.to_string()))?;
        for [value, count] in pairs {
            all.saturating_record_n(value, count);
        }
    }
    Ok(all)
}

/// A background stream of outcome events at `rate` per second until `stop`.
pub fn event_stream(prefix: String, rate: u64, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let Ok(mut client) = Client::connect(&prefix) else {
            return 0;
        };
        let period = Duration::from_secs_f64(1.0 / rate.max(1) as f64);
        let mut sent = 0u64;
        let mut next = Instant::now();
        while !stop.load(Ordering::Relaxed) {
            let o = Outcome {
                object: ObjectId((sent % 9) as u32),
                from: grasp_id!(9),
                to: grasp_id!(8),
                success: !sent.is_multiple_of(3),
            };
            if client.report(o).is_ok() {
                sent += 1;
            }
            next += period;
            if let Some(wait) = next.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        sent
    })
}

/// Time from an outcome's acknowledgement to the first plan answered on the new
/// generation.
pub fn freshness(prefix: &str, samples: u64) -> Result<Histogram<u64>, Failure> {
    let connect = || Client::connect(prefix).map_err(|e| Failure::unreachable(e.to_string()));
    let (mut reporter, mut planner) = (connect()?, connect()?);
    let mut hist = new_histogram();
    let query = PlanRequest::new(ObjectId(8), grasp_id!(9), grasp_id!(8));
    for k in 0..samples {
        let o = Outcome {
            object: ObjectId(8),
            from: grasp_id!(9),
            to: grasp_id!(8),
            success: k % 2 == 0,
        };
        let ack = reporter.report(o).map_err(|e| Failure::other(e.to_string()))?;
        let acked = Instant::now();
        loop {
            let answer = planner.plan(&query).map_err(|e| Failure::other(e.to_string()))?;
            if answer.generation >= ack.generation {
                break;
            }
        }
        hist.saturating_record(acked.elapsed().as_nanos() as u64);
    }
    Ok(hist)
}

/// The daemon's resident memory and its count of allocations while handling requests.
pub fn daemon_figures(prefix: &str, extra: &mut Value) -> Result<(), Failure> {
    let mut client = Client::connect(prefix).map_err(|e| Failure::unreachable(e.to_string()))?;
    let stats = client.stats().map_err(|e| Failure::other(e.to_string()))?.value;
    extra["rss_kib"] = json!(rss_kib(stats.pid));
    extra["hot_path_allocations"] = json!(stats.hot_path_allocations);
    Ok(())
}

fn rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}
