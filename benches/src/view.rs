//! The `shm-view` rows: plans through the policy-table view from a process of their
//! own (`inhand-bench view`), the time from a generation's making to its first use
//! through the view, and the view's memory.

use crate::measure::{measure, mix, new_histogram};
use hdrhistogram::Histogram;
use inhand_cli::output::{Failure, write};
use inhand_client::{Client, Policies};
use inhand_policies::{ObjectId, Outcome, grasp_id};
use serde_json::{Value, json};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// What the helper process measured.
pub struct ViewFigures {
    /// Plans through the view, ns.
    pub plan: Histogram<u64>,
    /// From a generation's making (the learner's swap) to the first plan the view
    /// answered from it, ns; empty without `first_use` samples.
    pub first_use: Histogram<u64>,
    /// The helper's resident and mapped memory, KiB: before subscribing, after the
    /// plan measurement, after reading every array of the held sample.
    pub memory: Value,
}

/// Runs `inhand-bench view PREFIX ITERATIONS FIRST_USE` and reads its figures.
pub fn view_rows(prefix: &str, iterations: u64, first_use: u64) -> Result<ViewFigures, Failure> {
    let exe = std::env::current_exe().map_err(|e| Failure::other(e.to_string()))?;
    let out = Command::new(exe)
        .args(["view", prefix, &iterations.to_string(), &first_use.to_string()])
        .stdin(Stdio::null())
        .output()
        .map_err(|e| Failure::other(format!("starting the view helper: {e}")))?;
    if !out.status.success() {
        return Err(Failure::other(format!(
            "the view helper failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let doc: Value = serde_json::from_slice(&out.stdout).map_err(|e| Failure::other(e.to_string()))?;
    let histogram = |key: &str| {
        let mut hist = new_histogram();
        for pair in doc[key].as_array().into_iter().flatten() {
            if let (Some(v), Some(n)) = (pair[0].as_u64(), pair[1].as_u64()) {
                hist.saturating_record_n(v, n);
            }
        }
        hist
    };
    Ok(ViewFigures {
        plan: histogram("plan"),
        first_use: histogram("first_use"),
        memory: doc["memory_kib"].clone(),
    })
}

/// `inhand-bench view PREFIX ITERATIONS FIRST_USE`: the helper. Prints
/// `{"plan": [[ns, count], ...], "first_use": [...], "memory_kib": {...}}`.
pub fn bench_view(prefix: &str, iterations: u64, first_use: u64) -> Result<(), Failure> {
    let before = memory();
    let mut view = Policies::subscribe(prefix).map_err(|e| Failure::unreachable(e.to_string()))?;
    let queries = mix(256);
    let mut failure = None;
    let plan = measure(iterations / 10, iterations, |i| {
        let (object, from, to) = queries[(i % 256) as usize];
        if let Err(e) = view.plan(object, from, to) {
            failure.get_or_insert(e);
        }
    });
    if let Some(e) = failure {
        return Err(Failure::other(format!("plan through the view: {e}")));
    }
    let after_plans = memory();
    let (probabilities, values, next) = view.tables().arrays();
    let sum = probabilities.iter().sum::<f64>()
        + values.iter().sum::<f64>()
        + next.iter().map(|&g| f64::from(g)).sum::<f64>();
    std::hint::black_box(sum);
    let after_all = memory();
    let first_use = if first_use > 0 {
        first_uses(prefix, &mut view, first_use)?
    } else {
        new_histogram()
    };
    let pairs = |h: &Histogram<u64>| {
        h.iter_recorded()
            .map(|v| [v.value_iterated_to(), v.count_at_value()])
            .collect::<Vec<_>>()
    };
    let doc = json!({
        "plan": pairs(&plan),
        "first_use": pairs(&first_use),
        "memory_kib": {
            "sample_kib": view.header().words * 8 / 1024,
            "rss": {"before": before.0, "after_plans": after_plans.0, "after_reading_all": after_all.0},
            "mapped": {"before": before.1, "after_plans": after_plans.1, "after_reading_all": after_all.1},
        },
    });
    write(&format!("{doc}\n"))
}

/// A reporter thread sends outcomes one after another (each waits for its
/// acknowledgement), 1 ms apart; this thread plans through the view without pause
/// and records, for each generation it sees first, now minus the generation's
/// making. At most `samples` generations and 30 s.
fn first_uses(prefix: &str, view: &mut Policies, samples: u64) -> Result<Histogram<u64>, Failure> {
    let stop = Arc::new(AtomicBool::new(false));
    let reporter = {
        let (prefix, stop) = (prefix.to_string(), stop.clone());
        std::thread::spawn(move || {
            let Ok(mut client) = Client::connect(&prefix) else {
                return;
            };
            let mut k = 0u64;
            while !stop.load(Ordering::Relaxed) {
                let outcome = Outcome {
                    object: ObjectId((k % 9) as u32),
                    from: grasp_id!(9),
                    to: grasp_id!(8),
                    success: !k.is_multiple_of(3),
                };
                let _ = client.report(outcome);
                k += 1;
                std::thread::sleep(Duration::from_millis(1));
            }
        })
    };
    let mut hist = new_histogram();
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut seen = view.generation();
    let (can, from, to) = (ObjectId(8), grasp_id!(9), grasp_id!(8));
    let mut failure = None;
    while hist.len() < samples && Instant::now() < deadline {
        match view.plan(can, from, to) {
            Ok(answer) if answer.generation > seen => {
                let now = inhand_unix_ns();
                seen = answer.generation;
                hist.saturating_record(now.saturating_sub(view.header().published_unix_ns));
            }
            Ok(_) => {}
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
    }
    stop.store(true, Ordering::Relaxed);
    let _ = reporter.join();
    match failure {
        Some(e) => Err(Failure::other(format!("first use through the view: {e}"))),
        None => Ok(hist),
    }
}

fn inhand_unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// This process's resident and mapped memory, KiB.
fn memory() -> (u64, u64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    };
    (field("VmRSS:"), field("VmSize:"))
}
