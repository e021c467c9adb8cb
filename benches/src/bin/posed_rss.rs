//! Measures what posed plans cost a running daemon: its resident memory before and
//! after asking every task, and the round trip of a task's first query against a
//! query answered from the daemon's cache.
//!
//! `inhand-posed-rss PREFIX` asks the daemon at PREFIX (same machine: it reads
//! `/proc/<pid>/status`) for a posed plan of every object class from grasp 8 in its
//! default pose to every grasp in any pose and in each pose class: first each task
//! once (first queries, more tasks than a default cache keeps), then the first
//! object's tasks twice more (the second from the cache). BENCHMARKS.md "Poses through
//! the daemon" says how it was run.

use inhand_client::Client;
use inhand_policies::{GraspId, ObjectId, PlanRequest, PosedRequest};
use std::time::{Duration, Instant};

/// VmRSS and VmHWM of `pid`, KiB.
fn memory(pid: u32) -> (u64, u64) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap_or(0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

fn percentile(sorted: &[Duration], q: f64) -> Duration {
    sorted
        .get(((sorted.len() as f64 - 1.0) * q).round() as usize)
        .copied()
        .unwrap_or_default()
}

fn main() {
    let Some(prefix) = std::env::args().nth(1) else {
        eprintln!("usage: inhand-posed-rss PREFIX");
        std::process::exit(2);
    };
    let mut client = Client::connect(&prefix).unwrap_or_else(|e| {
        eprintln!("inhand-posed-rss: {e}");
        std::process::exit(3);
    });
    let pid = client.daemon().pid;
    let objects = client.daemon().object_count;
    let (rss0, _) = memory(pid);
    println!("daemon pid {pid}: VmRSS {rss0} KiB before any posed query");
    let from = GraspId::new(8).expect("8 is a grasp");
    let mut ask = |object: u32, to: u8, pose: Option<usize>| -> Option<(Duration, usize)> {
        let to = GraspId::new(to).ok()?;
        let request = PosedRequest::new(PlanRequest::new(ObjectId(object), from, to), None, pose);
        let t = Instant::now();
        let route = client.plan_posed(&request).ok()?.value;
        Some((t.elapsed(), route.pose_classes()))
    };
    let mut first = Vec::new();
    let mut states = Vec::new();
    for object in 0..objects {
        let classes = ask(object, 8, None).map_or(1, |(_, c)| c);
        states.push(classes * 33);
        for to in 1..=33u8 {
            for pose in std::iter::once(None).chain((0..classes).map(Some)) {
                if let Some((t, _)) = ask(object, to, pose) {
                    first.push(t);
                }
            }
        }
    }
    let (rss1, hwm1) = memory(pid);
    // The first object's tasks in any pose: solved again (replaced since), then hits.
    let mut again = Vec::new();
    let mut hits = Vec::new();
    for to in 1..=33u8 {
        if let Some((t, _)) = ask(0, to, None) {
            again.push(t);
        }
        if let Some((t, _)) = ask(0, to, None) {
            hits.push(t);
        }
    }
    let (rss2, hwm2) = memory(pid);
    first.sort();
    hits.sort();
    again.sort();
    println!("states per object: {states:?}");
    println!(
        "{} tasks asked once: round trip p50 {:?}, p99 {:?}, max {:?}",
        first.len(),
        percentile(&first, 0.5),
        percentile(&first, 0.99),
        first.last().copied().unwrap_or_default()
    );
    println!(
        "33 tasks asked again (solved again): p50 {:?}; then from the cache: p50 {:?}, p99 {:?}",
        percentile(&again, 0.5),
        percentile(&hits, 0.5),
        percentile(&hits, 0.99)
    );
    println!(
        "VmRSS {rss1} KiB after every task (VmHWM {hwm1} KiB); {rss2} KiB at the end (VmHWM {hwm2} KiB)"
    );
}
