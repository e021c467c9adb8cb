//! `inhand bench`: planning latency over every transport, with its baselines measured
//! in the same run, and the helper processes it starts (`inhand-bench server`,
//! `inhand-bench client`).

use hdrhistogram::Histogram;
use inhand_cli::output::Failure;
use inhand_client::{ClientOptions, PlanQuery, Planner as Client, WaitMode};
use inhand_policies::grasp_id;
use inhand_policies::{
    Candidate, GraspId, MergeMethod, ObjectId, Outcome, Plan, PlanRequest as CoreRequest, Planner,
    RankedCandidate,
};
use inhand_schemas::services::{self, Endpoint, Ipc, ServiceSettings};
use inhand_schemas::*;
use serde_json::{Value, json};
use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The query kinds measured.
pub const QUERIES: [&str; 6] = ["plan", "replan", "alternatives", "rank16", "rank64", "classify"];

/// A fixed, seeded mix of (object, from, to): all objects, unreachable pairs (an
/// incompatible start grasp) and one-step pairs among them.
pub fn mix(n: usize) -> Vec<(ObjectId, GraspId, GraspId)> {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut out: Vec<(ObjectId, GraspId, GraspId)> = vec![
        (ObjectId(8), grasp_id!(9), grasp_id!(8)),  // the coke can: one step
        (ObjectId(2), grasp_id!(8), grasp_id!(15)), // the pipette: four steps
        (ObjectId(2), grasp_id!(1), grasp_id!(15)), // grasp 1 does not fit a pen: unreachable
    ];
    while out.len() < n {
        out.push((
            ObjectId((next() % 9) as u8),
            GraspId::new(1 + (next() % 33) as u8).unwrap(),
            GraspId::new(1 + (next() % 33) as u8).unwrap(),
        ));
    }
    out
}

fn candidates(n: usize) -> Vec<Candidate> {
    (0..n)
        .map(|i| Candidate {
            grasp: GraspId::new(1 + (i * 7 % 33) as u8).unwrap(),
            quality: Some((i % 10) as f64 / 10.0),
            id: Some(i as u64),
        })
        .collect()
}

fn new_histogram() -> Histogram<u64> {
    Histogram::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds")
}

/// One measured row.
pub struct Row {
    query: String,
    transport: String,
    clients: u64,
    events_per_s: u64,
    hist: Histogram<u64>,
}

impl Row {
    fn json(&self) -> Value {
        let us = |ns: f64| (ns / 10.0).round() / 100.0;
        json!({
            "query": self.query, "transport": self.transport, "clients": self.clients,
            "events_per_s": self.events_per_s, "n": self.hist.len(),
            "mean_us": us(self.hist.mean()),
            "p50_us": us(self.hist.value_at_quantile(0.5) as f64),
            "p90_us": us(self.hist.value_at_quantile(0.9) as f64),
            "p99_us": us(self.hist.value_at_quantile(0.99) as f64),
            "p999_us": us(self.hist.value_at_quantile(0.999) as f64),
            "max_us": us(self.hist.max() as f64),
        })
    }
}

/// Times `f` `iterations` times after `warmup` calls. The closure runs the query;
/// timing and recording do not allocate.
fn measure(warmup: u64, iterations: u64, mut f: impl FnMut(u64)) -> Histogram<u64> {
    let mut hist = new_histogram();
    for i in 0..warmup {
        f(i);
    }
    for i in 0..iterations {
        let t = Instant::now();
        f(i);
        hist.saturating_record(t.elapsed().as_nanos() as u64);
    }
    hist
}

/// Runs one query kind on the daemon (or echo server) at `prefix`.
fn measure_shm(prefix: &str, query: &str, warmup: u64, iterations: u64) -> Result<Histogram<u64>, Failure> {
    let options = ClientOptions {
        timeout: Duration::from_secs(5),
        wait: WaitMode::Auto,
        ..ClientOptions::default()
    };
    let mut client = Client::connect_with(prefix, options).map_err(|e| Failure {
        code: 3,
        message: e.to_string(),
    })?;
    let queries = mix(256);
    let c16 = candidates(16);
    let c64 = candidates(64);
    let excluded = [(grasp_id!(6), grasp_id!(22))];
    let mut failure = None;
    let hist = measure(warmup, iterations, |i| {
        let (object, from, to) = queries[(i % 256) as usize];
        let result = match query {
            "plan" => client.plan(&PlanQuery::new(object, from, to)).map(|_| ()),
            "replan" => client
                .plan(&PlanQuery {
                    excluded: &excluded,
                    ..PlanQuery::new(object, from, to)
                })
                .map(|_| ()),
            "alternatives" => client
                .alternatives(&PlanQuery::new(object, from, to), 3)
                .map(|_| ()),
            "rank16" => client.rank(object, to, &c16, MergeMethod::default()).map(|_| ()),
            "rank64" => client.rank(object, to, &c64, MergeMethod::default()).map(|_| ()),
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

/// The same queries in this process, on the core.
fn measure_inproc(query: &str, warmup: u64, iterations: u64) -> Histogram<u64> {
    let planner = Planner::shipped();
    let mut scratch = planner.scratch();
    let queries = mix(256);
    let (c16, c64) = (candidates(16), candidates(64));
    let mut ranked = vec![RankedCandidate::EMPTY; 64];
    let mut out = [Plan::UNREACHABLE; 3];
    let excluded = [(grasp_id!(6), grasp_id!(22))];
    measure(warmup, iterations, |i| {
        let (object, from, to) = queries[(i % 256) as usize];
        match query {
            "plan" => drop(std::hint::black_box(
                planner.plan(&CoreRequest::new(object, from, to), &mut scratch),
            )),
            "replan" => drop(std::hint::black_box(planner.plan(
                &CoreRequest {
                    excluded: &excluded,
                    ..CoreRequest::new(object, from, to)
                },
                &mut scratch,
            ))),
            "alternatives" => drop(std::hint::black_box(planner.alternatives(
                &CoreRequest::new(object, from, to),
                3,
                &mut scratch,
                &mut out,
            ))),
            "rank16" => drop(std::hint::black_box(planner.rank(
                &inhand_policies::RankRequest {
                    object,
                    task: to,
                    candidates: &c16,
                    method: MergeMethod::default(),
                },
                &mut ranked,
            ))),
            "rank64" => drop(std::hint::black_box(planner.rank(
                &inhand_policies::RankRequest {
                    object,
                    task: to,
                    candidates: &c64,
                    method: MergeMethod::default(),
                },
                &mut ranked,
            ))),
            _ => drop(std::hint::black_box(
                planner
                    .objects()
                    .classify(10.0 + (i % 100) as f64, 50.0 + (i % 150) as f64),
            )),
        }
    })
}

// --- the Unix-socket server: what one would otherwise write ---

fn bytes_of<T: Plain>(value: &T) -> &[u8] {
    // SAFETY: `Plain` types are `#[repr(C)]` integers and floats.
    unsafe { std::slice::from_raw_parts((value as *const T).cast::<u8>(), std::mem::size_of::<T>()) }
}

fn bytes_of_mut<T: Plain>(value: &mut T) -> &mut [u8] {
    // SAFETY: as above; every byte pattern is a valid value of a `Plain` type.
    unsafe { std::slice::from_raw_parts_mut((value as *mut T).cast::<u8>(), std::mem::size_of::<T>()) }
}

fn boxed_zeroed<T: Plain>() -> Box<T> {
    let mut slot = Box::new(std::mem::MaybeUninit::<T>::uninit());
    zeroed(&mut slot);
    // SAFETY: `zeroed` initialised it.
    unsafe { Box::from_raw(Box::into_raw(slot).cast::<T>()) }
}

const UDS_PLAN: u8 = 0;
const UDS_RANK: u8 = 1;
const UDS_CLASSIFY: u8 = 2;

/// Serves plan, rank and classify over a Unix stream socket with blocking reads, a
/// thread per connection, answering with the daemon's own handlers.
pub fn serve_uds(path: &str) -> Result<(), Failure> {
    let _ = std::fs::remove_file(path);
    let listener = UnixListener::bind(path).map_err(|e| Failure::other(format!("binding {path}: {e}")))?;
    let snapshot = Arc::new(inhand_daemon::Snapshot::new(
        1,
        Planner::shipped(),
        &Default::default(),
    ));
    for stream in listener.incoming() {
        let Ok(mut stream) = stream else { continue };
        let snapshot = snapshot.clone();
        std::thread::spawn(move || {
            let mut scratch = snapshot.planner.scratch();
            let mut alternatives = [Plan::UNREACHABLE; MAX_ALTERNATIVES];
            let mut ranked = [RankedCandidate::EMPTY; MAX_CANDIDATES];
            let (mut plan_rq, mut plan_rs) = (boxed_zeroed::<PlanRequest>(), boxed_zeroed::<PlanResponse>());
            let (mut rank_rq, mut rank_rs) = (boxed_zeroed::<RankRequest>(), boxed_zeroed::<RankResponse>());
            let (mut cls_rq, mut cls_rs) = (
                boxed_zeroed::<ClassifyRequest>(),
                boxed_zeroed::<ClassifyResponse>(),
            );
            let mut kind = [0u8; 1];
            while stream.read_exact(&mut kind).is_ok() {
                let ok = match kind[0] {
                    UDS_PLAN => {
                        stream.read_exact(bytes_of_mut(&mut *plan_rq)).is_ok() && {
                            *plan_rs = PlanResponse::default();
                            plan_rs.header = inhand_daemon::response_header(plan_rq.header.sequence, 1);
                            inhand_daemon::answer_plan(
                                &plan_rq,
                                &snapshot,
                                &mut scratch,
                                &mut alternatives,
                                &mut plan_rs,
                            );
                            stream.write_all(bytes_of(&*plan_rs)).is_ok()
                        }
                    }
                    UDS_RANK => {
                        stream.read_exact(bytes_of_mut(&mut *rank_rq)).is_ok() && {
                            *rank_rs = RankResponse::default();
                            rank_rs.header = inhand_daemon::response_header(rank_rq.header.sequence, 1);
                            inhand_daemon::answer_rank(&rank_rq, &snapshot, &mut ranked, &mut rank_rs);
                            stream.write_all(bytes_of(&*rank_rs)).is_ok()
                        }
                    }
                    UDS_CLASSIFY => {
                        stream.read_exact(bytes_of_mut(&mut *cls_rq)).is_ok() && {
                            *cls_rs = ClassifyResponse::default();
                            cls_rs.header = inhand_daemon::response_header(cls_rq.header.sequence, 1);
                            inhand_daemon::answer_classify(&cls_rq, &snapshot, &mut cls_rs);
                            stream.write_all(bytes_of(&*cls_rs)).is_ok()
                        }
                    }
                    _ => false,
                };
                if !ok {
                    break;
                }
            }
        });
    }
    Ok(())
}

fn measure_uds(path: &str, query: &str, warmup: u64, iterations: u64) -> Result<Histogram<u64>, Failure> {
    let mut stream =
        UnixStream::connect(path).map_err(|e| Failure::other(format!("connecting {path}: {e}")))?;
    let queries = mix(256);
    let (mut plan_rq, mut plan_rs) = (boxed_zeroed::<PlanRequest>(), boxed_zeroed::<PlanResponse>());
    let (mut rank_rq, mut rank_rs) = (boxed_zeroed::<RankRequest>(), boxed_zeroed::<RankResponse>());
    let (mut cls_rq, mut cls_rs) = (
        boxed_zeroed::<ClassifyRequest>(),
        boxed_zeroed::<ClassifyResponse>(),
    );
    // The same candidates the shared-memory client sends, made before the loop.
    let wire = |n: usize| -> Vec<WireCandidate> {
        candidates(n)
            .iter()
            .map(|c| WireCandidate {
                grasp: u32::from(c.grasp.get()),
                has_quality: u32::from(c.quality.is_some()),
                quality: c.quality.unwrap_or(0.0),
                id: c.id.unwrap_or(0),
                has_id: u32::from(c.id.is_some()),
                _reserved: 0,
            })
            .collect()
    };
    let (w16, w64) = (wire(16), wire(64));
    let mut failed = false;
    let hist = measure(warmup, iterations, |i| {
        let (object, from, to) = queries[(i % 256) as usize];
        let header = RequestHeader::new(i);
        let status = match query {
            "plan" | "replan" | "alternatives" => {
                *plan_rq = PlanRequest {
                    header,
                    object: u32::from(object.0),
                    from: u32::from(from.get()),
                    to: u32::from(to.get()),
                    ..PlanRequest::default()
                };
                if query == "replan" {
                    plan_rq.excluded_count = 1;
                    plan_rq.excluded[0] = [6, 22];
                }
                if query == "alternatives" {
                    plan_rq.alternatives = 3;
                }
                let ok = stream
                    .write_all(&[UDS_PLAN])
                    .and_then(|_| stream.write_all(bytes_of(&*plan_rq)))
                    .and_then(|_| stream.read_exact(bytes_of_mut(&mut *plan_rs)));
                ok.map(|_| plan_rs.header.status)
            }
            "rank16" | "rank64" => {
                let n = if query == "rank16" { 16 } else { 64 };
                *rank_rq = RankRequest {
                    header,
                    object: u32::from(object.0),
                    task: u32::from(to.get()),
                    candidate_count: n as u32,
                    ..RankRequest::default()
                };
                let source = if n == 16 { &w16 } else { &w64 };
                rank_rq.candidates[..n].copy_from_slice(source);
                let ok = stream
                    .write_all(&[UDS_RANK])
                    .and_then(|_| stream.write_all(bytes_of(&*rank_rq)))
                    .and_then(|_| stream.read_exact(bytes_of_mut(&mut *rank_rs)));
                ok.map(|_| rank_rs.header.status)
            }
            _ => {
                *cls_rq = ClassifyRequest {
                    header,
                    diameter_mm: 10.0 + (i % 100) as f64,
                    length_mm: 50.0 + (i % 150) as f64,
                };
                let ok = stream
                    .write_all(&[UDS_CLASSIFY])
                    .and_then(|_| stream.write_all(bytes_of(&*cls_rq)))
                    .and_then(|_| stream.read_exact(bytes_of_mut(&mut *cls_rs)));
                ok.map(|_| cls_rs.header.status)
            }
        };
        failed |= !matches!(status, Ok(status::OK));
    });
    if failed {
        return Err(Failure::other(format!("{query} over the Unix socket failed")));
    }
    Ok(hist)
}

// --- the echo server: the transport floor ---

type Port<E> =
    iceoryx2::port::server::Server<Ipc, <E as Endpoint>::Request, u128, <E as Endpoint>::Response, ()>;

fn echo<E: Endpoint>(port: &Port<E>, mut fill: impl FnMut(&E::Request, &mut E::Response)) -> bool {
    let mut any = false;
    while let Ok(Some(active)) = port.receive() {
        let request = *active.payload();
        if let Ok(mut response) = active.loan_uninit() {
            let out = zeroed(response.payload_mut());
            out.header_mut().sequence = request.header().sequence;
            out.header_mut().generation = 1;
            fill(&request, out);
            // SAFETY: zeroed, then plain values written.
            let _ = unsafe { response.assume_init() }.send();
        }
        any = true;
    }
    any
}

/// Serves every endpoint at `prefix` with answers of the right shape and no planning,
/// busy-polling (it reports serving mode spin, so clients do not wake it).
pub fn serve_echo(prefix: &str) -> Result<(), Failure> {
    use iceoryx2::prelude::*;
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(|e| Failure::other(format!("node: {e:?}")))?;
    let settings = ServiceSettings::default();
    macro_rules! port {
        ($e:ty) => {
            services::open_or_create::<$e>(&node, prefix, settings)
                .map_err(|e| Failure::other(e.to_string()))?
                .server_builder()
                .create()
                .map_err(|e| Failure::other(format!("{e:?}")))?
        };
    }
    let (plan, rank, classify, stats) = (
        port!(PlanEndpoint),
        port!(RankEndpoint),
        port!(ClassifyEndpoint),
        port!(StatsEndpoint),
    );
    // Clients open every endpoint at connect, so all must exist.
    let (outcome, model) = (port!(OutcomeEndpoint), port!(ModelEndpoint));
    let (demonstration, demonstrations) = (port!(DemonstrationEndpoint), port!(DemonstrationsEndpoint));
    let _wake = services::wake_service(&node, prefix, services::Wake::Server, settings);
    let _wake_client = services::wake_service(&node, prefix, services::Wake::Client, settings);
    let catalog = Planner::shipped().catalog_fingerprint();
    loop {
        let mut any = echo::<PlanEndpoint>(&plan, |r, out| {
            out.plan_count = if r.alternatives > 0 {
                r.alternatives.min(1)
            } else {
                1
            }
        });
        any |= echo::<RankEndpoint>(&rank, |r, out| {
            out.count = r.candidate_count.min(MAX_CANDIDATES as u32);
            for (i, slot) in out.ranked.iter_mut().take(out.count as usize).enumerate() {
                slot.request_index = i as u32;
            }
        });
        any |= echo::<ClassifyEndpoint>(&classify, |_, out| out.class_count = 9);
        any |= echo::<OutcomeEndpoint>(&outcome, |_, _| {});
        any |= echo::<ModelEndpoint>(&model, |_, out| out.grasp_count = GRASPS as u32);
        any |= echo::<DemonstrationEndpoint>(&demonstration, |r, out| {
            out.transitions = r.grasp_count.saturating_sub(1)
        });
        any |= echo::<DemonstrationsEndpoint>(&demonstrations, |r, out| {
            out.object = r.object;
            out.grasp_count = GRASPS as u32;
            out.policy_prior_weight = inhand_policies::DEFAULT_POLICY_PRIOR_WEIGHT;
        });
        any |= echo::<StatsEndpoint>(&stats, |_, out| {
            out.serving_mode = serving_mode::SPIN;
            out.catalog_fingerprint = catalog;
        });
        if !any {
            std::hint::spin_loop();
        }
    }
}

// --- the floor of any cross-core round trip ---

fn measure_pingpong(warmup: u64, iterations: u64) -> Histogram<u64> {
    // Pinning happens on threads of its own, so the caller's affinity is untouched.
    std::thread::spawn(move || pingpong(warmup, iterations))
        .join()
        .expect("the ping thread")
}

fn pingpong(warmup: u64, iterations: u64) -> Histogram<u64> {
    let cores = core_affinity::get_core_ids().unwrap_or_default();
    let flag = Arc::new(AtomicU64::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    let (f, s) = (flag.clone(), stop.clone());
    let other = cores.get(1).copied();
    let ponger = std::thread::spawn(move || {
        if let Some(core) = other {
            core_affinity::set_for_current(core);
        }
        let mut seen = 0;
        while !s.load(Ordering::Relaxed) {
            let v = f.load(Ordering::Acquire);
            if v != seen && v % 2 == 1 {
                seen = v + 1;
                f.store(seen, Ordering::Release);
            }
            std::hint::spin_loop();
        }
    });
    if let Some(core) = cores.first() {
        core_affinity::set_for_current(*core);
    }
    let mut v = 0u64;
    let hist = measure(warmup, iterations, |_| {
        v += 1;
        flag.store(v, Ordering::Release);
        while flag.load(Ordering::Acquire) != v + 1 {
            std::hint::spin_loop();
        }
        v += 1;
    });
    stop.store(true, Ordering::Relaxed);
    let _ = ponger.join();
    hist
}

// --- orchestration ---

/// Settings of a benchmark run.
pub struct BenchOptions {
    /// Start temporary daemons and servers instead of measuring the one at `prefix`.
    pub spawn: bool,
    /// A short run (seconds), as CI's smoke test.
    pub quick: bool,
    /// Client processes in the load variant.
    pub clients: u64,
    /// Rate of the background outcome stream in the event variant.
    pub events_per_s: u64,
    /// The daemon to measure without `spawn`.
    pub prefix: String,
}

struct Helper {
    child: Child,
}

impl Drop for Helper {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn sibling(name: &str) -> std::path::PathBuf {
    let exe = std::env::current_exe().unwrap_or_default();
    exe.with_file_name(name)
}

fn spawn_helper(program: &std::path::Path, args: &[&str]) -> Result<Helper, Failure> {
    let child = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| Failure::other(format!("starting {}: {e}", program.display())))?;
    Ok(Helper { child })
}

fn wait_for_daemon(prefix: &str) -> Result<(), Failure> {
    let deadline = Instant::now() + Duration::from_secs(30);
    while Client::connect(prefix).is_err() {
        if Instant::now() > deadline {
            return Err(Failure::other(format!(
                "the server at prefix {prefix} did not start"
            )));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(())
}

/// `inhand-bench client PREFIX QUERY ITERATIONS`: one load-variant client process;
/// prints its histogram as [[value_ns, count], ...].
pub fn bench_client(prefix: &str, query: &str, iterations: u64) -> Result<(), Failure> {
    let hist = measure_shm(prefix, query, iterations / 10, iterations)?;
    let pairs: Vec<[u64; 2]> = hist
        .iter_recorded()
        .map(|v| [v.value_iterated_to(), v.count_at_value()])
        .collect();
    inhand_cli::output::write(&format!("{}\n", json!(pairs)))
}

fn load_variant(prefix: &str, query: &str, clients: u64, iterations: u64) -> Result<Histogram<u64>, Failure> {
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
fn event_stream(prefix: String, rate: u64, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<u64> {
    std::thread::spawn(move || {
        let Ok(mut client) = Client::connect(&prefix) else {
            return 0;
        };
        let period = Duration::from_secs_f64(1.0 / rate.max(1) as f64);
        let mut sent = 0u64;
        let mut next = Instant::now();
        while !stop.load(Ordering::Relaxed) {
            let o = Outcome {
                object: ObjectId((sent % 9) as u8),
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
fn freshness(prefix: &str, samples: u64) -> Result<Histogram<u64>, Failure> {
    let mut reporter = Client::connect(prefix).map_err(|e| Failure {
        code: 3,
        message: e.to_string(),
    })?;
    let mut planner = Client::connect(prefix).map_err(|e| Failure {
        code: 3,
        message: e.to_string(),
    })?;
    let mut hist = new_histogram();
    let query = PlanQuery::new(ObjectId(8), grasp_id!(9), grasp_id!(8));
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
fn daemon_figures(prefix: &str, extra: &mut Value) -> Result<(), Failure> {
    let mut client = Client::connect(prefix).map_err(|e| Failure {
        code: 3,
        message: e.to_string(),
    })?;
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
    // A progress bar on a terminal; nothing when stderr is a pipe or in --json mode.
    let steps = if options.spawn {
        3 * (QUERIES.len() + 4) + 2 * QUERIES.len()
    } else {
        QUERIES.len() + 4
    } + QUERIES.len()
        + 3;
    let bar = inhand_cli::output::progress_bar(steps as u64, json_out);
    let say = |what: &str| {
        bar.inc(1);
        bar.set_message(what.to_string());
    };
    let dir = tempfile::tempdir().map_err(|e| Failure::other(e.to_string()))?;
    let mut extra = json!({});
    let modes: Vec<String> = if options.spawn {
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
            let client = Client::connect(&options.prefix).map_err(|e| Failure {
                code: 3,
                message: e.to_string(),
            })?;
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
    } else {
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
        Err(note) => notes.push(note),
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
        "machine": machine(),
        "runs": rows.iter().map(Row::json).collect::<Vec<_>>(),
        "freshness_us": extra["freshness_us"],
        "resolve_us": extra["resolve_us"],
        "rss_kib": extra["rss_kib"],
        "hot_path_allocations": extra["hot_path_allocations"],
        "notes": notes,
    });
    if json_out {
        inhand_cli::output::write(&format!("{doc}\n"))
    } else {
        inhand_cli::output::write(&table(&doc))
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
        "machine: {} cpus, {}\n{:<13} {:<14} {:>7} {:>6} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7} {:>7}\n",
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
            "{:<13} {:<14} {:>7} {:>6} {:>8} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>7} {:>7}\n",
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
    out.push_str(&format!(
        "freshness: {freshness}; re-solve one object {} us, all {} us; daemon RSS {} KiB; hot-path allocations {}\n",
        doc["resolve_us"]["object"], doc["resolve_us"]["all"], doc["rss_kib"], doc["hot_path_allocations"]
    ));
    for note in doc["notes"].as_array().cloned().unwrap_or_default() {
        out.push_str(&format!("note: {}\n", note.as_str().unwrap_or("")));
    }
    out
}

/// The seed's planner in plain Python, timed per plan by Python itself.
fn python_seed(iterations: u64) -> Result<Histogram<u64>, String> {
    let script = [
        "benches/python/seed_planner.py",
        "../benches/python/seed_planner.py",
    ]
    .into_iter()
    .map(std::path::PathBuf::from)
    .find(|p| p.exists())
    .or_else(|| {
        let exe = std::env::current_exe().ok()?;
        let root = exe.ancestors().nth(3)?;
        Some(root.join("benches/python/seed_planner.py")).filter(|p| p.exists())
    })
    .ok_or("python-seed skipped: benches/python/seed_planner.py not found (run from the repository)")?;
    let out = Command::new("python3")
        .arg(&script)
        .arg(iterations.to_string())
        .output()
        .map_err(|_| "python-seed skipped: no python3 on this machine".to_string())?;
    if !out.status.success() {
        return Err(format!(
            "python-seed failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let samples: Vec<u64> =
        serde_json::from_slice(&out.stdout).map_err(|e| format!("python-seed output: {e}"))?;
    let mut hist = new_histogram();
    for ns in samples {
        hist.saturating_record(ns);
    }
    Ok(hist)
}
