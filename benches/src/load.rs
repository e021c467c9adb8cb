//! Plans while the daemon does what is not real-time, and plans while a CPU hog takes
//! every core:
//! - [`plan_under_load`]: plan round trips while other clients of the same daemon
//!   export its model, fit 20,000-point clouds and import counts back to back;
//! - [`plan_under_hog`]: plan round trips over `shm-spin` with a spinning thread on
//!   every CPU, against a daemon without and with `serving.priority` (and, with it, a
//!   client thread of that priority too, as a real-time controller's loop runs).

use crate::measure::new_histogram;
use crate::processes::{Helper, sibling, spawn_helper, wait_for_daemon};
use crate::shm::measure_shm;
use hdrhistogram::Histogram;
use inhand_cli::output::Failure;
use inhand_client::Client;
use inhand_policies::{ObjectId, Planner};
use inhand_schemas::import_request;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

/// What the load threads had the daemon do while the plans were timed.
#[derive(Debug, Default)]
pub struct Done {
    /// Model exports answered.
    pub exports: AtomicU64,
    /// Cloud fits answered.
    pub fits: AtomicU64,
    /// Imports merged.
    pub imports: AtomicU64,
}

/// Starts one load thread calling `work` until `stop`.
fn load_thread(
    prefix: &str,
    stop: &Arc<AtomicBool>,
    mut work: impl FnMut(&mut Client) -> bool + Send + 'static,
) -> Result<std::thread::JoinHandle<()>, Failure> {
    // A client is one iceoryx2 node, made on the thread that uses it.
    let prefix = prefix.to_string();
    let stop = stop.clone();
    let (ready_tx, ready) = std::sync::mpsc::channel();
    let thread = std::thread::spawn(move || {
        let mut client = match Client::connect(&prefix) {
            Ok(c) => c,
            Err(e) => return drop(ready_tx.send(Err(e.to_string()))),
        };
        let _ = ready_tx.send(Ok(()));
        while !stop.load(Ordering::Relaxed) {
            if !work(&mut client) {
                std::thread::sleep(Duration::from_millis(1));
            }
        }
    });
    match ready.recv() {
        Ok(Ok(())) => Ok(thread),
        Ok(Err(e)) => Err(Failure::unreachable(e)),
        Err(_) => Err(Failure::other("a load thread ended before it connected")),
    }
}

/// Plan round trips at `prefix` while three other clients export the model, fit a
/// 20,000-point cloud and import another robot's counts (a new export each time, so
/// the learner logs and folds every one), back to back.
pub fn plan_under_load(
    prefix: &str,
    warmup: u64,
    iterations: u64,
) -> Result<(Histogram<u64>, Arc<Done>), Failure> {
    let stop = Arc::new(AtomicBool::new(false));
    let done = Arc::new(Done::default());
    let cloud =
        inhand_cloud::synthetic::cylinder(66.0, 115.0, &inhand_cloud::synthetic::Scene::default()).points;
    let mut base = Client::connect(prefix).map_err(|e| Failure::unreachable(e.to_string()))?;
    let model = base.model().map_err(|e| Failure::other(e.to_string()))?.value;
    let mut import = import_request(&model);
    import.origin_hi = 0xbe9c_1a4d;
    // One transition the first class can make: its count grows with every import.
    let grasps = Planner::shipped()
        .objects()
        .class_of(ObjectId(0))
        .map(|c| c.compatible_grasps().to_vec())
        .unwrap_or_default();
    let cell = inhand_policies::CatalogSize {
        grasps: inhand_schemas::GRASPS,
        objects: model.size().objects,
    }
    .transition_cell(ObjectId(0), grasps[0], grasps[1])
    .ok_or_else(|| Failure::other("the first class has no transition to import counts of"))?;
    let threads = [
        load_thread(prefix, &stop, {
            let done = done.clone();
            move |c| {
                let ok = c.model().is_ok();
                done.exports.fetch_add(u64::from(ok), Ordering::Relaxed);
                ok
            }
        })?,
        load_thread(prefix, &stop, {
            let done = done.clone();
            move |c| {
                let ok = c.classify_cloud(&cloud).is_ok();
                done.fits.fetch_add(u64::from(ok), Ordering::Relaxed);
                ok
            }
        })?,
        load_thread(prefix, &stop, {
            let done = done.clone();
            move |c| {
                import.last += 1;
                import.attempts[cell] += 1;
                let ok = c.import(&import).is_ok_and(|a| a.value.added == 1);
                done.imports.fetch_add(u64::from(ok), Ordering::Relaxed);
                ok
            }
        })?,
    ];
    let measured = measure_shm(prefix, "plan", warmup, iterations);
    stop.store(true, Ordering::Relaxed);
    for t in threads {
        let _ = t.join();
    }
    Ok((measured?, done))
}

/// `inhand-bench hog THREADS`: spins THREADS threads until SIGTERM.
pub fn hog(threads: usize) -> Result<(), Failure> {
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, stop.clone()).map_err(|e| Failure::other(e.to_string()))?;
    }
    let spinners: Vec<_> = (0..threads)
        .map(|_| {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let mut x = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
            })
        })
        .collect();
    for s in spinners {
        let _ = s.join();
    }
    Ok(())
}

/// Runs the calling thread SCHED_FIFO at `priority`; false when not allowed.
fn fifo(priority: i32) -> bool {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: sets the calling thread's policy from a valid `sched_param`.
    unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) == 0 }
}

/// A `spin` daemon with `config` in `dir`, at a prefix of its own.
fn spin_daemon(dir: &std::path::Path, name: &str, config: &str) -> Result<(String, Helper), Failure> {
    let prefix = format!("inhand-bench-{}-{name}", std::process::id());
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(
        &path,
        format!("[storage]\ndurability = \"os\"\n[log]\nsummary_interval_s = 0\n{config}"),
    )
    .map_err(|e| Failure::other(e.to_string()))?;
    let state = dir.join(name);
    let daemon = spawn_helper(
        &sibling("inhandd"),
        &[
            "--service-prefix",
            &prefix,
            "--state-dir",
            state.to_str().unwrap_or(""),
            "--mode",
            "spin",
            "--config",
            path.to_str().unwrap_or(""),
        ],
    )?;
    wait_for_daemon(&prefix)?;
    Ok((prefix, daemon))
}

/// The hog rows (transport label, histogram) and notes of what could not run.
pub type HogRows = (Vec<(&'static str, Histogram<u64>)>, Vec<String>);

/// The hog rows: (transport label, histogram) for a daemon without priority, with
/// `serving.priority = PRIORITY`, and with a client of that priority too; the note
/// of what could not run.
pub fn plan_under_hog(dir: &std::path::Path, warmup: u64, iterations: u64) -> Result<HogRows, Failure> {
    const PRIORITY: i32 = 50;
    let cpus = std::thread::available_parallelism().map_or(2, |n| n.get());
    let hogging = spawn_helper(
        &std::env::current_exe().unwrap_or_default(),
        &["hog", &cpus.to_string()],
    )?;
    // Let the hog's threads take the CPUs first.
    std::thread::sleep(Duration::from_millis(200));
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    {
        let (prefix, _daemon) = spin_daemon(dir, "hog-plain", "")?;
        rows.push(("shm-spin", measure_shm(&prefix, "plan", warmup, iterations)?));
    }
    match spin_daemon(dir, "hog-fifo", &format!("[serving]\npriority = {PRIORITY}\n")) {
        Err(e) => notes.push(format!(
            "plan-hog with serving.priority skipped: the daemon did not start ({}); it needs CAP_SYS_NICE or an RLIMIT_RTPRIO of {PRIORITY}",
            e.message
        )),
        Ok((prefix, _daemon)) => {
            rows.push(("shm-spin-fifo", measure_shm(&prefix, "plan", warmup, iterations)?));
            let both = std::thread::scope(|s| {
                s.spawn(|| {
                    if !fifo(PRIORITY) {
                        return Ok(None);
                    }
                    measure_shm(&prefix, "plan", warmup, iterations).map(Some)
                })
                .join()
                .unwrap_or_else(|_| Ok(Some(new_histogram())))
            })?;
            match both {
                Some(h) => rows.push(("shm-spin-fifo-client", h)),
                None => notes.push("plan-hog with a SCHED_FIFO client skipped: not allowed".into()),
            }
            // The hog gone: the load of plan-under-load, with both at that priority.
            drop(hogging);
            let loaded = std::thread::scope(|s| {
                s.spawn(|| {
                    if !fifo(PRIORITY) {
                        return Ok(None);
                    }
                    plan_under_load(&prefix, warmup, iterations).map(Some)
                })
                .join()
                .unwrap_or(Ok(None))
            })?;
            if let Some((h, done)) = loaded {
                notes.push(format!(
                    "plan-under-load with serving.priority {PRIORITY} and a client of that priority: the daemon answered {} model exports, {} cloud fits and {} imports meanwhile",
                    done.exports.load(Ordering::Relaxed),
                    done.fits.load(Ordering::Relaxed),
                    done.imports.load(Ordering::Relaxed)
                ));
                rows.push(("load:shm-spin-fifo-client", h));
            }
        }
    }
    Ok((rows, notes))
}
