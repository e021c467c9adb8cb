//! A whole run: every transport in the order the table lists them, the load variants,
//! freshness and the daemon's figures, then the table or the JSON document.

use crate::inproc::measure_inproc;
use crate::load::{plan_under_hog, plan_under_load};
use crate::measure::{QUERIES, Row};
use crate::pingpong::measure_pingpong;
use crate::processes::{sibling, spawn_helper, wait_for_daemon};
use crate::python::{RowNotMeasured, python_client, python_ros2, python_seed};
use crate::shm::{daemon_figures, event_stream, freshness, load_variant, measure_cloud, measure_shm};
use crate::uds::measure_uds;
use crate::view::view_rows;
use inhand_cli::output::{Failure, progress_bar, write};
use inhand_client::Client;
use inhand_policies::{ObjectId, Planner};
use inhand_schemas::serving_mode;
use serde_json::{Value, json};
use std::os::unix::net::UnixStream;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Starts a bridge beside the daemon at `prefix` and times ROS 2 plan calls through it.
fn ros2_row(
    prefix: &str,
    dir: &std::path::Path,
    warmup: u64,
    iterations: u64,
) -> Result<hdrhistogram::Histogram<u64>, RowNotMeasured> {
    const ROW: &str = "zenoh-ros2";
    let bridge = sibling("inhand-bridge");
    if !bridge.exists() {
        return Err(RowNotMeasured::skipped(
            ROW,
            format!("{} is not built", bridge.display()),
        ));
    }
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map_err(|e| RowNotMeasured::failed(ROW, format!("no free port: {e}")))?
        .port();
    let config = dir.join("bridge.toml");
    std::fs::write(
        &config,
        format!(
            "service_prefix = \"{prefix}\"\nrobot = \"bench\"\n[zenoh]\nlisten = [\"tcp/127.0.0.1:{port}\"]\n\
             multicast_scouting = false\n[fleet]\nenabled = false\n"
        ),
    )
    .map_err(|e| RowNotMeasured::failed(ROW, e))?;
    let _bridge = spawn_helper(&bridge, &["--config", config.to_str().unwrap_or("")])
        .map_err(|e| RowNotMeasured::failed(ROW, e.message))?;
    python_ros2(&format!("tcp/127.0.0.1:{port}"), warmup, iterations)
}

/// The shm-python rows: query and wait (`view`: through the policy-table view).
const PYTHON_ROWS: [(&str, &str); 5] = [
    ("plan", "spin"),
    ("rank16", "spin"),
    ("plan", "event"),
    ("rank16", "event"),
    ("plan", "view"),
];

/// Settings of a benchmark run.
pub struct BenchOptions {
    /// Start temporary daemons and servers instead of measuring the one at `prefix`.
    pub spawn: bool,
    /// A short run (seconds), as CI's smoke test.
    pub quick: bool,
    /// Only the in-process rows.
    pub in_process: bool,
    /// Client processes in the load variant.
    pub clients: u64,
    /// Rate of the background outcome stream in the event variant.
    pub events_per_s: u64,
    /// The daemon to measure without `spawn`.
    pub prefix: String,
}

fn machine() -> Value {
    let cpus = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(0);
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_default();
    json!({"cpus": cpus, "model": model})
}

/// Runs the benchmark and prints the table or the JSON document.
pub fn run(options: &BenchOptions, json_out: bool) -> Result<(), Failure> {
    let (warmup, iterations) = if options.quick {
        (200, 2_000)
    } else {
        (5_000, 100_000)
    };
    let load_iterations = if options.quick { 500 } else { 20_000 };
    let mut rows: Vec<Row> = Vec::new();
    let mut notes: Vec<String> = Vec::new();
    if options.quick && !options.in_process {
        // Measured (BENCHMARKS.md, "Operations"): quick and full runs of one hour
        // disagree on these modes' medians by 2-3x, either way.
        notes.push(
            "--quick: 2,000 round trips per row are too few for the event and adaptive modes' figures \
             (they depend on when the daemon last slept, and quick runs read them 2-3x off a full run, \
             either way); quote a full run (without --quick)"
                .into(),
        );
    }
    // A progress bar on a terminal; nothing when stderr is a pipe or in --json mode.
    // Per daemon mode: the queries, the cloud fit and four load variants.
    let steps = if options.spawn {
        3 * (QUERIES.len() + 5) + 2 * QUERIES.len() + 2
    } else {
        QUERIES.len() + 5
    } + QUERIES.len()
        + PYTHON_ROWS.len()
        + 5;
    let bar = progress_bar(steps as u64, json_out);
    let say = |what: &str| {
        bar.inc(1);
        bar.set_message(what.to_string());
    };
    let dir = tempfile::tempdir().map_err(|e| Failure::other(e.to_string()))?;
    let mut extra = json!({});
    let modes: Vec<String> = if options.in_process {
        Vec::new()
    } else if options.spawn {
        vec!["spin".into(), "event".into(), "adaptive".into()]
    } else {
        vec![String::new()]
    };
    for mode in &modes {
        let (prefix, transport, _daemon) = if options.spawn {
            let prefix = format!("inhand-bench-{}-{mode}", std::process::id());
            let state = dir.path().join(mode);
            let config = dir.path().join(format!("{mode}.toml"));
            std::fs::write(
                &config,
                "[storage]\ndurability = \"os\"\n[log]\nsummary_interval_s = 0\n",
            )
            .map_err(|e| Failure::other(e.to_string()))?;
            let daemon = spawn_helper(
                &sibling("inhandd"),
                &[
                    "--service-prefix",
                    &prefix,
                    "--state-dir",
                    state.to_str().unwrap_or(""),
                    "--mode",
                    mode,
                    "--config",
                    config.to_str().unwrap_or(""),
                ],
            )?;
            wait_for_daemon(&prefix)?;
            (prefix, format!("shm-{mode}"), Some(daemon))
        } else {
            let client = Client::connect(&options.prefix).map_err(|e| Failure::unreachable(e.to_string()))?;
            let mode = match client.daemon().serving_mode {
                serving_mode::SPIN => "spin",
                serving_mode::EVENT => "event",
                _ => "adaptive",
            };
            (options.prefix.clone(), format!("shm-{mode}"), None)
        };
        for query in QUERIES {
            say(&format!("{query} over {transport}"));
            let hist = measure_shm(&prefix, query, warmup, iterations)?;
            rows.push(Row {
                query: query.into(),
                transport: transport.clone(),
                clients: 1,
                events_per_s: 0,
                hist,
            });
        }
        // Plans while the daemon exports, fits clouds and imports (the request thread
        // only answers; the rest is its worker's and maintenance thread's).
        if mode == "spin" && options.spawn {
            say("plan over shm-spin while exports, cloud fits and imports run");
            let (hist, done) = plan_under_load(&prefix, warmup, iterations)?;
            notes.push(format!(
                "plan-under-load: while it was measured the daemon answered {} model exports, {} cloud fits (20,000 points) and {} imports",
                done.exports.load(Ordering::Relaxed),
                done.fits.load(Ordering::Relaxed),
                done.imports.load(Ordering::Relaxed)
            ));
            rows.push(Row {
                query: "plan-under-load".into(),
                transport: transport.clone(),
                clients: 1,
                events_per_s: 0,
                hist,
            });
        }
        // A cloud fit takes milliseconds: a hundredth of the iterations.
        say(&format!("classify-cloud (20,000 points) over {transport}"));
        let hist = measure_cloud(&prefix, (warmup / 100).max(5), (iterations / 100).max(20))?;
        rows.push(Row {
            query: "classify-cloud".into(),
            transport: transport.clone(),
            clients: 1,
            events_per_s: 0,
            hist,
        });
        // From Python, through the package, against the daemon on its default mode
        // (the one measured when not spawning).
        if mode == "adaptive" || !options.spawn {
            let python_iterations = (iterations / 5).max(1_000);
            for (query, wait) in PYTHON_ROWS {
                say(&format!("{query} from Python, {wait} wait"));
                match python_client(&prefix, query, wait, warmup / 5, python_iterations) {
                    Ok(hist) => rows.push(Row {
                        query: query.into(),
                        transport: format!("shm-python-{wait}"),
                        clients: 1,
                        events_per_s: 0,
                        hist,
                    }),
                    Err(note) => {
                        notes.push(note.to_string());
                        break;
                    }
                }
            }
        }
        // Through a bridge beside the adaptive daemon, as a ROS 2 client over rmw_zenoh
        // calls it (loopback, multicast scouting off).
        if mode == "adaptive" && options.spawn {
            say("plan over ROS 2 through the bridge");
            match ros2_row(&prefix, dir.path(), warmup / 10, (iterations / 20).max(500)) {
                Ok(hist) => rows.push(Row {
                    query: "plan".into(),
                    transport: "zenoh-ros2".into(),
                    clients: 1,
                    events_per_s: 0,
                    hist,
                }),
                Err(note) => notes.push(note.to_string()),
            }
        }
        // Load variants of the plan query: N client processes, and a background
        // stream of outcome events.
        // Outcome events change a model: against a daemon we did not start, only the
        // variant without them runs.
        let rate = if options.spawn { options.events_per_s } else { 0 };
        let variants: &[(u64, u64)] = if options.spawn {
            &[(options.clients, 0), (1, rate), (options.clients, rate)]
        } else {
            &[(options.clients, 0)]
        };
        for &(clients, rate) in variants {
            say(&format!(
                "plan over {transport}, {clients} clients, {rate} events/s"
            ));
            let stop = Arc::new(AtomicBool::new(false));
            let stream = (rate > 0).then(|| event_stream(prefix.clone(), rate, stop.clone()));
            let hist = if clients == 1 {
                measure_shm(&prefix, "plan", warmup, iterations)?
            } else {
                load_variant(&prefix, "plan", clients, load_iterations)?
            };
            stop.store(true, Ordering::Relaxed);
            if let Some(s) = stream {
                let _ = s.join();
            }
            rows.push(Row {
                query: "plan".into(),
                transport: transport.clone(),
                clients,
                events_per_s: rate,
                hist,
            });
        }
        // Plans through the policy tables in shared memory, from a process of their own.
        if mode == "adaptive" || !options.spawn {
            say("plan through the policy-table view");
            let first_use = match (options.spawn, options.quick) {
                (false, _) => 0,
                (true, true) => 50,
                (true, false) => 1_000,
            };
            let view = view_rows(&prefix, iterations, first_use)?;
            rows.push(Row {
                query: "plan".into(),
                transport: "shm-view".into(),
                clients: 1,
                events_per_s: 0,
                hist: view.plan,
            });
            if !view.first_use.is_empty() {
                rows.push(Row {
                    query: "first-use".into(),
                    transport: "shm-view".into(),
                    clients: 1,
                    events_per_s: 0,
                    hist: view.first_use,
                });
            }
            extra["view_memory_kib"] = view.memory;
        }
        if !options.spawn {
            notes.push("freshness and the event-stream variants need --spawn: they would add outcome events to this daemon's model".into());
            daemon_figures(&prefix, &mut extra)?;
        }
        if mode == "adaptive" {
            say("freshness");
            let f = freshness(&prefix, if options.quick { 50 } else { 1_000 })?;
            extra["freshness_us"] = json!({"p50": f.value_at_quantile(0.5) as f64 / 1000.0, "p99": f.value_at_quantile(0.99) as f64 / 1000.0});
            daemon_figures(&prefix, &mut extra)?;
        }
    }
    if options.spawn {
        // Both CPUs taken by a hog: a daemon without and with serving.priority.
        say("plan over shm-spin with a CPU hog on every core");
        let (hog_rows, hog_notes) = plan_under_hog(dir.path(), warmup / 5, (iterations / 5).max(400))?;
        for (transport, hist) in hog_rows {
            let (query, transport) = match transport.strip_prefix("load:") {
                Some(t) => ("plan-under-load", t),
                None => ("plan-hog", transport),
            };
            rows.push(Row {
                query: query.into(),
                transport: transport.into(),
                clients: 1,
                events_per_s: 0,
                hist,
            });
        }
        notes.extend(hog_notes);
        let prefix = format!("inhand-bench-{}-echo", std::process::id());
        let _echo = spawn_helper(
            &std::env::current_exe().unwrap_or_default(),
            &["server", "--echo", &prefix],
        )?;
        wait_for_daemon(&prefix)?;
        for query in QUERIES {
            say(&format!("{query} over shm-echo"));
            let hist = measure_shm(&prefix, query, warmup, iterations)?;
            rows.push(Row {
                query: query.into(),
                transport: "shm-echo".into(),
                clients: 1,
                events_per_s: 0,
                hist,
            });
        }
        let socket = dir.path().join("uds.sock");
        let socket = socket.to_str().unwrap_or("");
        let _uds = spawn_helper(
            &std::env::current_exe().unwrap_or_default(),
            &["server", "--uds", socket],
        )?;
        let deadline = Instant::now() + Duration::from_secs(10);
        while UnixStream::connect(socket).is_err() {
            if Instant::now() > deadline {
                return Err(Failure::other("the Unix-socket server did not start"));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        for query in QUERIES {
            say(&format!("{query} over uds"));
            let hist = measure_uds(socket, query, warmup, iterations)?;
            rows.push(Row {
                query: query.into(),
                transport: "uds".into(),
                clients: 1,
                events_per_s: 0,
                hist,
            });
        }
    } else if !options.in_process {
        notes.push("shm-echo and uds need --spawn; not measured".into());
    }
    for query in QUERIES {
        say(&format!("{query} in process"));
        rows.push(Row {
            query: query.into(),
            transport: "inproc".into(),
            clients: 1,
            events_per_s: 0,
            hist: measure_inproc(query, warmup, iterations),
        });
    }
    if options.in_process {
        bar.finish_and_clear();
        let doc = json!({"schema": "inhand.v1", "machine": machine(), "runs": rows.iter().map(Row::json).collect::<Vec<_>>(), "notes": notes});
        return if json_out {
            write(&format!("{doc}\n"))
        } else {
            write(&table(&doc))
        };
    }
    say("core ping-pong");
    rows.push(Row {
        query: "pingpong".into(),
        transport: "core-pingpong".into(),
        clients: 1,
        events_per_s: 0,
        hist: measure_pingpong(warmup, iterations),
    });
    match python_seed(if options.quick { 200 } else { 5_000 }) {
        Ok(hist) => rows.push(Row {
            query: "plan".into(),
            transport: "python-seed".into(),
            clients: 1,
            events_per_s: 0,
            hist,
        }),
        Err(note) => notes.push(note.to_string()),
    }
    say("re-solve timings");
    let planner = Planner::shipped();
    let mut policies = planner.policies().clone();
    let t = Instant::now();
    let reps = if options.quick { 5 } else { 50 };
    for _ in 0..reps {
        policies.resolve_object(planner.model(), ObjectId(8));
    }
    let object_us = t.elapsed().as_secs_f64() * 1e6 / reps as f64;
    let t = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(inhand_policies::PolicySet::solve(
            planner.model(),
            planner.horizon(),
        ));
    }
    let all_us = t.elapsed().as_secs_f64() * 1e6 / reps as f64;
    extra["resolve_us"] = json!({"object": (object_us * 10.0).round() / 10.0, "all": all_us.round()});
    bar.finish_and_clear();
    let doc = json!({
        "schema": "inhand.v1",
        "machine": machine(),
        "runs": rows.iter().map(Row::json).collect::<Vec<_>>(),
        "freshness_us": extra["freshness_us"],
        "resolve_us": extra["resolve_us"],
        "rss_kib": extra["rss_kib"],
        "view_memory_kib": extra["view_memory_kib"],
        "hot_path_allocations": extra["hot_path_allocations"],
        "notes": notes,
    });
    if json_out {
        write(&format!("{doc}\n"))
    } else {
        write(&table(&doc))
    }
}

fn table(doc: &Value) -> String {
    let runs = doc["runs"].as_array().cloned().unwrap_or_default();
    let p50 = |query: &str, transport: &str| {
        runs.iter()
            .find(|r| {
                r["query"] == query
                    && r["transport"] == transport
                    && r["clients"] == 1
                    && r["events_per_s"] == 0
            })
            .and_then(|r| r["p50_us"].as_f64())
    };
    let mut out = format!(
        "machine: {} cpus, {}\n{:<14} {:<16} {:>7} {:>6} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7} {:>7}\n",
        doc["machine"]["cpus"],
        doc["machine"]["model"].as_str().unwrap_or(""),
        "query",
        "transport",
        "clients",
        "ev/s",
        "n",
        "mean us",
        "p50 us",
        "p90 us",
        "p99 us",
        "p99.9 us",
        "max us",
        "x echo",
        "x uds"
    );
    for r in &runs {
        let q = r["query"].as_str().unwrap_or("");
        let ratio = |base: Option<f64>| match (r["p50_us"].as_f64(), base) {
            (Some(v), Some(b)) if b > 0.0 => format!("{:.2}", v / b),
            _ => "-".into(),
        };
        out.push_str(&format!(
            "{:<14} {:<16} {:>7} {:>6} {:>8} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>7} {:>7}\n",
            q,
            r["transport"].as_str().unwrap_or(""),
            r["clients"].as_u64().unwrap_or(0),
            r["events_per_s"].as_u64().unwrap_or(0),
            r["n"].as_u64().unwrap_or(0),
            r["mean_us"].as_f64().unwrap_or(0.0),
            r["p50_us"].as_f64().unwrap_or(0.0),
            r["p90_us"].as_f64().unwrap_or(0.0),
            r["p99_us"].as_f64().unwrap_or(0.0),
            r["p999_us"].as_f64().unwrap_or(0.0),
            r["max_us"].as_f64().unwrap_or(0.0),
            ratio(p50(q, "shm-echo")),
            ratio(p50(q, "uds")),
        ));
    }
    let freshness = match (
        doc["freshness_us"]["p50"].as_f64(),
        doc["freshness_us"]["p99"].as_f64(),
    ) {
        (Some(p50), Some(p99)) => format!("p50 {p50} us, p99 {p99} us"),
        _ => "not measured".to_string(),
    };
    if !doc["resolve_us"].is_null() {
        out.push_str(&format!(
            "freshness: {freshness}; re-solve one object {} us, all {} us; daemon RSS {} KiB; hot-path allocations {}\n",
            doc["resolve_us"]["object"], doc["resolve_us"]["all"], doc["rss_kib"], doc["hot_path_allocations"]
        ));
    }
    let view = &doc["view_memory_kib"];
    if !view.is_null() {
        out.push_str(&format!(
            "policy-table view: sample {} KiB; view process RSS {} KiB before subscribing, {} KiB after the plans, {} KiB after reading every array (mapped {} -> {} KiB)\n",
            view["sample_kib"],
            view["rss"]["before"],
            view["rss"]["after_plans"],
            view["rss"]["after_reading_all"],
            view["mapped"]["before"],
            view["mapped"]["after_reading_all"],
        ));
    }
    for note in doc["notes"].as_array().cloned().unwrap_or_default() {
        out.push_str(&format!("note: {}\n", note.as_str().unwrap_or("")));
    }
    out
}
