//! Finds out whether a latency spike is the daemon's or the machine's.
//!
//! `inhand-stall-probe PREFIX SECONDS` runs 8 plan clients at 1 kHz and an outcome
//! reporter at 100/s against the daemon at PREFIX, plus a thread that only sleeps
//! 1 ms in a loop; `inhand-stall-probe timer SECONDS` runs that sleeping thread alone
//! (start it as a second, unrelated process). Every call over 6 ms and every
//! oversleep over 6 ms is printed with a wall-clock timestamp, sorted, then each
//! client's worst. A spike the unrelated timer process sees at the same instant is
//! the machine's (the scheduler, the hypervisor), not the daemon's.

use inhand_client::Client;
use inhand_policies::{GraspId, ObjectId, Outcome, PlanRequest};
use std::time::{Duration, Instant, SystemTime};

const SLOW: Duration = Duration::from_millis(6);

fn now() -> f64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Sleeps 1 ms at a time until `end`; returns the oversleeps over [`SLOW`] and a
/// summary line.
fn timer(label: &'static str, end: Instant) -> Vec<String> {
    let (mut lines, mut n, mut worst) = (Vec::new(), 0u64, Duration::ZERO);
    while Instant::now() < end {
        let t = Instant::now();
        std::thread::sleep(Duration::from_millis(1));
        let e = t.elapsed();
        n += 1;
        worst = worst.max(e);
        if e > SLOW {
            lines.push(format!("{:.3} {label} oversleep {e:?}", now()));
        }
    }
    lines.push(format!("{label}: {n} sleeps, worst {worst:?}"));
    lines
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(target), Some(Ok(seconds))) = (args.get(1), args.get(2).map(|s| s.parse::<u64>())) else {
        eprintln!("usage: inhand-stall-probe (PREFIX | timer) SECONDS");
        std::process::exit(2);
    };
    let end = Instant::now() + Duration::from_secs(seconds);
    if target == "timer" {
        for line in timer("lone timer", end) {
            println!("{line}");
        }
        return;
    }
    let mut threads = vec![std::thread::spawn(move || timer("timer", end))];
    for k in 0..8u8 {
        let prefix = target.clone();
        threads.push(std::thread::spawn(move || {
            let Ok(mut client) = Client::connect(&prefix) else {
                return vec![format!("client {k}: cannot connect to '{prefix}'")];
            };
            let request = PlanRequest::new(
                ObjectId(u32::from(k % 9)),
                GraspId::new(9).unwrap(),
                GraspId::new(2).unwrap(),
            );
            let (mut lines, mut n, mut worst, mut errors) = (Vec::new(), 0u64, Duration::ZERO, 0u64);
            let mut next = Instant::now();
            while Instant::now() < end {
                let t = Instant::now();
                errors += u64::from(client.plan(&request).is_err());
                let e = t.elapsed();
                n += 1;
                worst = worst.max(e);
                if e > SLOW {
                    lines.push(format!("{:.3} client {k} plan {e:?}", now()));
                }
                next += Duration::from_millis(1);
                if let Some(wait) = next.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
            }
            lines.push(format!("client {k}: {n} plans, {errors} errors, worst {worst:?}"));
            lines
        }));
    }
    let prefix = target.clone();
    threads.push(std::thread::spawn(move || {
        let Ok(mut client) = Client::connect(&prefix) else {
            return vec!["reporter: cannot connect".to_string()];
        };
        let (mut lines, mut n) = (Vec::new(), 0u64);
        while Instant::now() < end {
            let t = Instant::now();
            let outcome = Outcome {
                object: ObjectId(8),
                from: GraspId::new(9).unwrap(),
                to: GraspId::new(8).unwrap(),
                success: n % 3 != 0,
            };
            let _ = client.report(outcome);
            let e = t.elapsed();
            if e > SLOW {
                lines.push(format!("{:.3} report {e:?}", now()));
            }
            n += 1;
            std::thread::sleep(Duration::from_millis(10));
        }
        lines.push(format!("reporter: {n} outcomes"));
        lines
    }));
    let mut lines: Vec<String> = threads
        .into_iter()
        .flat_map(|t| t.join().unwrap_or_default())
        .collect();
    lines.sort();
    for line in lines {
        println!("{line}");
    }
}
