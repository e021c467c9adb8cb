//! Measures the daemon's posed alternatives: the round trip of the k best posed
//! sequences (k = 3 and 16) per object class, and what a controller's grasp plans
//! cost while another client keeps the alternatives thread searching.
//!
//! `inhand-posed-alternatives PREFIX [ROUNDS]` asks the daemon at PREFIX (same machine:
//! it reads `/proc/<pid>/status`), from grasp 8 in each class's default pose to grasp
//! 14 in any pose, ROUNDS times per (object, k) (default 30); then measures grasp plan
//! round trips (pen, 8 -> 15) on their own, and again while a second client asks 16
//! posed alternatives of the 792-state class without pause. BENCHMARKS.md "Posed
//! alternatives through the daemon" says how it was run.

use inhand_client::Client;
use inhand_policies::{GraspId, ObjectId, PlanRequest, PosedRequest};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

fn vm_rss(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .unwrap_or_default()
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

fn percentiles(mut times: Vec<Duration>) -> String {
    times.sort_unstable();
    let at = |q: f64| times[((times.len() as f64 - 1.0) * q).round() as usize];
    format!(
        "p50 {:>9.1?} p99 {:>9.1?} max {:>9.1?}",
        at(0.5),
        at(0.99),
        times[times.len() - 1]
    )
}

fn connect(prefix: &str) -> Client {
    Client::connect(prefix).unwrap_or_else(|e| {
        eprintln!("inhand-posed-alternatives: {e}");
        std::process::exit(3);
    })
}

fn plans(client: &mut Client, n: usize) -> Vec<Duration> {
    let request = PlanRequest::new(ObjectId(2), GraspId::new(8).unwrap(), GraspId::new(15).unwrap());
    (0..n)
        .map(|_| {
            let t = Instant::now();
            client.plan(&request).expect("a plan");
            t.elapsed()
        })
        .collect()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(prefix) = args.next() else {
        eprintln!("usage: inhand-posed-alternatives PREFIX [ROUNDS]");
        std::process::exit(2);
    };
    let rounds: usize = args.next().and_then(|r| r.parse().ok()).unwrap_or(30).max(1);
    let mut client = connect(&prefix);
    let pid = client.daemon().pid;
    let objects = client.daemon().object_count;
    println!("daemon pid {pid}: VmRSS {} KiB", vm_rss(pid));
    let (from, to) = (GraspId::new(8).unwrap(), GraspId::new(14).unwrap());
    let mut largest = (ObjectId(0), 0);
    for object in 0..objects {
        let request = PosedRequest::new(PlanRequest::new(ObjectId(object), from, to), None, None);
        let classes = client
            .plan_posed(&request)
            .expect("a posed plan")
            .value
            .pose_classes();
        for k in [3, 16] {
            let mut times = Vec::with_capacity(rounds);
            let mut found = 0;
            for _ in 0..rounds {
                let t = Instant::now();
                let answer = client
                    .posed_alternatives(&request, k)
                    .expect("alternatives")
                    .value;
                times.push(t.elapsed());
                found = answer.routes().len();
            }
            if classes * 33 > largest.1 {
                largest = (ObjectId(object), classes * 33);
            }
            println!(
                "object {object} ({:>3} states) k={k:>2}: {found:>2} found, {}",
                classes * 33,
                percentiles(times)
            );
        }
    }
    println!("daemon VmRSS {} KiB after", vm_rss(pid));

    let alone = plans(&mut client, 2000);
    println!("grasp plans alone:                      {}", percentiles(alone));
    let stop = Arc::new(AtomicBool::new(false));
    let searched = Arc::new(AtomicU64::new(0));
    let busy = {
        let (stop, searched, prefix) = (stop.clone(), searched.clone(), prefix.clone());
        std::thread::spawn(move || {
            let mut other = connect(&prefix);
            let request = PosedRequest::new(PlanRequest::new(largest.0, from, to), None, None);
            while !stop.load(Ordering::Relaxed) {
                other.posed_alternatives(&request, 16).expect("alternatives");
                searched.fetch_add(1, Ordering::Relaxed);
            }
        })
    };
    std::thread::sleep(Duration::from_millis(200));
    let before = searched.load(Ordering::Relaxed);
    let started = Instant::now();
    let during = plans(&mut client, 2000);
    let searches = searched.load(Ordering::Relaxed) - before;
    let took = started.elapsed();
    stop.store(true, Ordering::Relaxed);
    let _ = busy.join();
    println!(
        "grasp plans while 16 alternatives of {} states are searched ({searches} searches in {took:.2?}): {}",
        largest.1,
        percentiles(during)
    );
}
