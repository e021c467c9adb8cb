//! The typed, blocking client of `inhandd` for hand controllers.

use iceoryx2::node::Node;
use iceoryx2::port::client::Client;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use inhand_policies::{Candidate, GraspId, MAX_ALTERNATIVES, MergeMethod, ObjectId, Outcome, Plan};
use inhand_schemas::encode::{BadResponse, read_plan};
use inhand_schemas::services::{self, Endpoint, Ipc, ServiceOpenError, Wake};
use inhand_schemas::{
    ClassifyEndpoint, DemonstrationEndpoint, DemonstrationsEndpoint, GRASPS, MAX_CANDIDATES, MAX_PLAN_GRASPS,
    ModelEndpoint, OutcomeEndpoint, PlanEndpoint, RankEndpoint, Request, RequestHeader, Response,
    StatsEndpoint, StatsResponse, WireCandidate, field, method, serving_mode, status, zeroed,
};
use std::time::{Duration, Instant};

/// Default time a call waits for its answer.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(2);

/// How a client waits for answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaitMode {
    /// Ask the daemon at connect: spin against a spinning daemon, else notify it and
    /// sleep on our own listener after a short spin.
    Auto,
    /// Busy-poll for the answer, never notify (lowest latency against `spin`).
    Spin,
    /// Notify the daemon after sending and sleep until it notifies back.
    Sleep,
}

/// Settings of a connection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClientOptions {
    /// How long one call may wait for its answer.
    pub timeout: Duration,
    /// How to wait.
    pub wait: WaitMode,
    /// In `Sleep`/`Auto` modes, spin this long before sleeping on the listener.
    pub spin_before_sleep: Duration,
}

impl Default for ClientOptions {
    fn default() -> Self {
        ClientOptions {
            timeout: DEFAULT_TIMEOUT,
            wait: WaitMode::Auto,
            spin_before_sleep: Duration::from_micros(50),
        }
    }
}

/// Why a connection could not be made.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConnectError {
    /// No daemon serves the prefix.
    NoDaemon {
        /// The prefix tried.
        prefix: String,
    },
    /// Services exist but do not match this client's contract.
    Incompatible {
        /// The prefix tried.
        prefix: String,
        /// What did not match.
        what: &'static str,
    },
    /// The transport failed.
    Transport(&'static str),
}

impl std::fmt::Display for ConnectError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ConnectError::NoDaemon { prefix } => write!(
                f,
                "no inhandd is serving prefix '{prefix}': start one with `inhandd --service-prefix {prefix}` \
                 (or use --offline)"
            ),
            ConnectError::Incompatible { prefix, what } => {
                write!(
                    f,
                    "the daemon at prefix '{prefix}' does not speak this client's contract: {what}"
                )
            }
            ConnectError::Transport(what) => write!(f, "shared-memory transport failed: {what}"),
        }
    }
}

impl std::error::Error for ConnectError {}

/// Why a call failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CallError {
    /// No answer within the timeout.
    Timeout,
    /// The daemon is not there (stopped, crashed or restarting); later calls reconnect.
    Unavailable,
    /// The daemon refused the request: a [`status`] code and the [`field`] at fault.
    Rejected {
        /// The status code.
        status: u32,
        /// The field code.
        field: u32,
        /// Position in a list field.
        index: u32,
    },
    /// The learner's queue stayed full for the whole timeout.
    Busy,
    /// The daemon is stopping.
    ShuttingDown,
    /// The daemon could not write the event to its log, so it did not take it.
    Storage,
    /// The daemon's answer broke the contract.
    Protocol(&'static str),
    /// The transport failed.
    Transport(&'static str),
}

impl std::fmt::Display for CallError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CallError::Timeout => f.write_str("the daemon did not answer in time"),
            CallError::Unavailable => f.write_str("the daemon is not running or is restarting"),
            CallError::Rejected { status, field, index } => write!(
                f,
                "the daemon refused the request: {} in field {}{}",
                status::name(*status),
                field::name(*field),
                if *index > 0 {
                    format!(" (entry {index})")
                } else {
                    String::new()
                }
            ),
            CallError::Busy => f.write_str("the daemon's learner stayed busy; retry later"),
            CallError::ShuttingDown => f.write_str("the daemon is shutting down"),
            CallError::Storage => {
                f.write_str("the daemon could not store the event (disk full?); it was not taken")
            }
            CallError::Protocol(what) => write!(f, "malformed answer from the daemon: {what}"),
            CallError::Transport(what) => write!(f, "shared-memory transport failed: {what}"),
        }
    }
}

impl std::error::Error for CallError {}

impl From<BadResponse> for CallError {
    fn from(e: BadResponse) -> Self {
        CallError::Protocol(e.0)
    }
}

/// A plan query for [`Planner::plan`] and [`Planner::alternatives`]: the core's own
/// request type (object, grasps, exclusions, avoided grasps, horizon).
pub type PlanQuery<'a> = inhand_policies::PlanRequest<'a>;

/// Answers carry the model generation they were computed on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Answer<T> {
    /// The model generation.
    pub generation: u64,
    /// The answer.
    pub value: T,
}

/// Up to [`MAX_ALTERNATIVES`] plans, best first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alternatives {
    /// Entries used.
    pub count: usize,
    /// `plans[..count]`.
    pub plans: [Plan; MAX_ALTERNATIVES],
}

impl Alternatives {
    /// The plans found.
    pub fn plans(&self) -> &[Plan] {
        &self.plans[..self.count]
    }
}

/// One ranked candidate as the daemon returned it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ranked {
    /// The candidate as sent.
    pub candidate: Candidate,
    /// Its position in the request.
    pub index: usize,
    /// Success probability of reaching the task grasp.
    pub relevance: f64,
    /// Passed the method's threshold.
    pub selected: bool,
    /// The merged score.
    pub score: f64,
    /// The sequence to the task grasp.
    pub plan: Plan,
}

/// A ranking, best first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ranking {
    /// Entries used.
    pub count: usize,
    /// `ranked[..count]`.
    pub ranked: [Option<Ranked>; MAX_CANDIDATES],
}

impl Ranking {
    /// The ranked candidates.
    pub fn iter(&self) -> impl Iterator<Item = &Ranked> {
        self.ranked[..self.count].iter().flatten()
    }
}

/// A classification.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Classified {
    /// The most probable class.
    pub class: ObjectId,
    /// Classes in `posterior`.
    pub count: usize,
    /// Posterior per class index.
    pub posterior: [f64; inhand_schemas::MAX_OBJECTS],
}

/// The learned model as exported by the daemon.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelExport {
    /// Object classes.
    pub objects: usize,
    /// The default horizon.
    pub horizon: usize,
    /// ha.
    pub prior_weight: f64,
    /// p of simple and complex prior transitions.
    pub simple_p: f64,
    /// p of complex prior transitions.
    pub complex_p: f64,
    /// The expert table as 0 (N), 1 (h), 2 (a), from * 33 + to.
    pub prior: Vec<u32>,
    /// p[(object * 33 + from) * 33 + to].
    pub p: Vec<f64>,
    /// Observed attempts, same indexing.
    pub attempts: Vec<u32>,
    /// Observed successes, same indexing.
    pub successes: Vec<u32>,
    /// Fingerprint of the learned model.
    pub model_fingerprint: u64,
    /// Fingerprint of taxonomy and objects.
    pub catalog_fingerprint: u64,
    /// This robot's own attempts (what an export carries), same indexing.
    pub own_attempts: Vec<u32>,
    /// This robot's own successes.
    pub own_successes: Vec<u32>,
    /// The daemon's origin id.
    pub origin: u128,
    /// The last sequence number of its log.
    pub last_sequence: u64,
}

/// One object's demonstrations as the daemon holds them.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstrations {
    /// h of eq. 4.23.
    pub policy_prior_weight: f64,
    /// The demonstrated choices.
    pub counts: inhand_policies::DemonstrationCounts,
}

/// The client port of endpoint `E`.
type Port<E> = Client<Ipc, <E as Endpoint>::Request, u128, <E as Endpoint>::Response, ()>;

struct Ports {
    plan: Port<PlanEndpoint>,
    rank: Port<RankEndpoint>,
    classify: Port<ClassifyEndpoint>,
    outcome: Port<OutcomeEndpoint>,
    demonstration: Port<DemonstrationEndpoint>,
    demonstrations: Port<DemonstrationsEndpoint>,
    stats: Port<StatsEndpoint>,
    model: Port<ModelEndpoint>,
    wake_daemon: Notifier<Ipc>,
    wake_me: Listener<Ipc>,
}

/// Requests each client keeps in flight per service (one: calls are blocking).
const ACTIVE: usize = 1;

fn open_error(prefix: &str, e: ServiceOpenError) -> ConnectError {
    match e {
        ServiceOpenError::DoesNotExist => ConnectError::NoDaemon {
            prefix: prefix.to_string(),
        },
        ServiceOpenError::Incompatible => ConnectError::Incompatible {
            prefix: prefix.to_string(),
            what: "payload types or service settings differ (another inhand version?)",
        },
        ServiceOpenError::InvalidName => ConnectError::Incompatible {
            prefix: prefix.to_string(),
            what: "the prefix is not a valid service name (letters, digits and -_./)",
        },
        ServiceOpenError::Unavailable => {
            ConnectError::Transport("a service exists but cannot be opened (full?)")
        }
    }
}

impl Ports {
    fn open(node: &Node<Ipc>, prefix: &str) -> Result<Ports, ConnectError> {
        macro_rules! client {
            ($endpoint:ty) => {
                services::open::<$endpoint>(node, prefix, ACTIVE)
                    .map_err(|e| open_error(prefix, e))?
                    .client_builder()
                    .create()
                    .map_err(|_| ConnectError::Transport("no free client slot (max_clients reached?)"))?
            };
        }
        Ok(Ports {
            plan: client!(PlanEndpoint),
            rank: client!(RankEndpoint),
            classify: client!(ClassifyEndpoint),
            outcome: client!(OutcomeEndpoint),
            demonstration: client!(DemonstrationEndpoint),
            demonstrations: client!(DemonstrationsEndpoint),
            stats: client!(StatsEndpoint),
            model: client!(ModelEndpoint),
            wake_daemon: services::open_wake(node, prefix, Wake::Server)
                .map_err(|e| open_error(prefix, e))?
                .notifier_builder()
                .create()
                .map_err(|_| ConnectError::Transport("cannot create a notifier"))?,
            wake_me: services::open_wake(node, prefix, Wake::Client)
                .map_err(|e| open_error(prefix, e))?
                .listener_builder()
                .create()
                .map_err(|_| ConnectError::Transport("cannot create a listener"))?,
        })
    }
}

/// A connection to `inhandd`: typed, blocking calls with timeouts, sequence-number
/// matching, and reconnection after the daemon restarts.
///
/// ```no_run
/// use inhand_client::{Planner, PlanQuery};
/// use inhand_policies::{ObjectId, grasp_id};
/// let mut planner = Planner::connect("inhand").unwrap();
/// let answer = planner.plan(&PlanQuery::new(ObjectId(8), grasp_id!(9), grasp_id!(8))).unwrap();
/// println!("generation {}: p = {}", answer.generation, answer.value.probability());
/// ```
pub struct Planner {
    prefix: String,
    node: Node<Ipc>,
    ports: Option<Ports>,
    options: ClientOptions,
    spin_only: bool,
    sequence: u64,
    daemon: StatsResponse,
}

impl std::fmt::Debug for Planner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Planner")
            .field("prefix", &self.prefix)
            .field("options", &self.options)
            .finish()
    }
}

impl Planner {
    /// Connects to the daemon serving `prefix` with default options.
    pub fn connect(prefix: &str) -> Result<Planner, ConnectError> {
        Planner::connect_with(prefix, ClientOptions::default())
    }

    /// Connects with explicit options. One stats call checks the daemon answers (and,
    /// in [`WaitMode::Auto`], learns its serving mode).
    pub fn connect_with(prefix: &str, options: ClientOptions) -> Result<Planner, ConnectError> {
        let node = NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Ipc>()
            .map_err(|_| ConnectError::Transport("cannot create an iceoryx2 node"))?;
        let ports = Ports::open(&node, prefix)?;
        let mut planner = Planner {
            prefix: prefix.to_string(),
            node,
            ports: Some(ports),
            options,
            spin_only: options.wait == WaitMode::Spin,
            sequence: 0,
            daemon: StatsResponse::default(),
        };
        match planner.stats() {
            Ok(stats) => {
                planner.daemon = stats.value;
                if options.wait == WaitMode::Auto {
                    planner.spin_only = stats.value.serving_mode == serving_mode::SPIN;
                }
            }
            Err(CallError::Timeout | CallError::Unavailable) => {
                return Err(ConnectError::NoDaemon {
                    prefix: prefix.to_string(),
                });
            }
            Err(_) => return Err(ConnectError::Transport("the daemon's stats could not be read")),
        }
        Ok(planner)
    }

    /// The daemon's statistics as read at connect: its pid, serving mode, horizon and
    /// catalog fingerprint.
    pub fn daemon(&self) -> &StatsResponse {
        &self.daemon
    }

    /// The prefix this client talks to.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// Changes the per-call timeout.
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.options.timeout = timeout;
    }

    fn ports(&mut self) -> Result<&Ports, CallError> {
        if self.ports.is_none() {
            // The daemon went away: open the services again (a restarted daemon
            // re-creates them), reclaiming what a dead one left behind.
            let _ = self.node.try_cleanup_dead_nodes();
            self.ports = Some(Ports::open(&self.node, &self.prefix).map_err(|_| CallError::Unavailable)?);
        }
        self.ports.as_ref().ok_or(CallError::Unavailable)
    }

    /// One request/response exchange on endpoint `E`.
    fn call<E, T>(
        &mut self,
        pick: fn(&Ports) -> &Port<E>,
        fill: impl FnOnce(&mut E::Request),
        read: impl FnOnce(&E::Response) -> Result<T, CallError>,
    ) -> Result<Answer<T>, CallError>
    where
        E: Endpoint,
    {
        self.sequence += 1;
        let sequence = self.sequence;
        let spin_only = self.spin_only;
        let options = self.options;
        let result = (|| {
            let ports = self.ports()?;
            let client = pick(ports);
            let mut request = client
                .loan_uninit()
                .map_err(|_| CallError::Transport("cannot loan a request"))?;
            let payload = zeroed(request.payload_mut());
            fill(payload);
            *payload.header_mut() = RequestHeader::new(sequence);
            *request.user_header_mut() = if spin_only { 0 } else { ports.wake_me.id().value() };
            // SAFETY: `zeroed` initialised every byte; `fill` wrote plain values.
            let request = unsafe { request.assume_init() };
            let pending = request
                .send()
                .map_err(|_| CallError::Transport("cannot send the request"))?;
            if pending.number_of_server_connections() == 0 {
                return Err(CallError::Unavailable);
            }
            if !spin_only {
                let _ = ports.wake_daemon.notify();
            }
            let started = Instant::now();
            let mut disconnected = false;
            loop {
                while let Some(response) = pending
                    .receive()
                    .map_err(|_| CallError::Transport("cannot receive"))?
                {
                    let payload = response.payload();
                    let header = payload.header();
                    if header.sequence != sequence {
                        continue; // a late answer to an earlier, timed-out call
                    }
                    return match header.status {
                        status::OK => Ok(Answer {
                            generation: header.generation,
                            value: read(payload)?,
                        }),
                        status::BUSY_RETRY => Err(CallError::Busy),
                        status::SHUTTING_DOWN => Err(CallError::ShuttingDown),
                        status::STORAGE_FAILED => Err(CallError::Storage),
                        s => Err(CallError::Rejected {
                            status: s,
                            field: header.bad_field,
                            index: header.bad_index,
                        }),
                    };
                }
                let waited = started.elapsed();
                if waited >= options.timeout {
                    return Err(CallError::Timeout);
                }
                if disconnected {
                    return Err(CallError::Unavailable);
                }
                // The server drops its side right after answering: look for the
                // answer once more before calling the daemon gone.
                disconnected = !pending.is_connected();
                if disconnected {
                    continue;
                }
                if spin_only || waited < options.spin_before_sleep {
                    std::hint::spin_loop();
                } else {
                    let left = options.timeout - waited;
                    let _ = ports
                        .wake_me
                        .timed_wait(|_| {}, left.min(Duration::from_millis(10)));
                }
            }
        })();
        if matches!(result, Err(CallError::Timeout | CallError::Unavailable)) {
            // Rebuild the ports on the next call: the daemon may have restarted.
            self.ports = None;
        }
        result
    }

    /// The most likely grasp sequence (replanning when the query has constraints).
    pub fn plan(&mut self, query: &PlanQuery<'_>) -> Result<Answer<Plan>, CallError> {
        let answer = self.plan_request(query, 0, inhand_schemas::policy::MODEL)?;
        Ok(Answer {
            generation: answer.generation,
            value: answer.value.plans[0],
        })
    }

    /// The greedy walk of the policy learned from human demonstrations (eq. 4.23),
    /// with the model's probabilities along it; constraints skip excluded transitions
    /// and avoided grasps.
    pub fn plan_demonstrated(&mut self, query: &PlanQuery<'_>) -> Result<Answer<Plan>, CallError> {
        let answer = self.plan_request(query, 0, inhand_schemas::policy::DEMONSTRATED)?;
        Ok(Answer {
            generation: answer.generation,
            value: answer.value.plans[0],
        })
    }

    /// The `k` best distinct sequences (1..=16), best first.
    pub fn alternatives(
        &mut self,
        query: &PlanQuery<'_>,
        k: usize,
    ) -> Result<Answer<Alternatives>, CallError> {
        if k == 0 || k > MAX_ALTERNATIVES {
            return Err(CallError::Rejected {
                status: status::CAPACITY_EXCEEDED,
                field: field::ALTERNATIVES,
                index: 0,
            });
        }
        self.plan_request(query, k, inhand_schemas::policy::MODEL)
    }

    fn plan_request(
        &mut self,
        query: &PlanQuery<'_>,
        k: usize,
        policy: u32,
    ) -> Result<Answer<Alternatives>, CallError> {
        let capacity = |n: usize, max: usize, field: u32| {
            if n > max {
                Err(CallError::Rejected {
                    status: status::CAPACITY_EXCEEDED,
                    field,
                    index: 0,
                })
            } else {
                Ok(())
            }
        };
        capacity(
            query.excluded.len(),
            inhand_schemas::MAX_EXCLUDED,
            field::EXCLUDED_COUNT,
        )?;
        capacity(
            query.avoided.len(),
            inhand_schemas::MAX_AVOIDED,
            field::AVOIDED_COUNT,
        )?;
        let q = *query;
        let want_alternatives = k > 0;
        self.call::<PlanEndpoint, _>(
            |p| &p.plan,
            |r| {
                r.object = u32::from(q.object.0);
                r.from = u32::from(q.from.get());
                r.to = u32::from(q.to.get());
                r.horizon = q.horizon.map_or(0, |h| h.min(u32::MAX as usize) as u32);
                r.alternatives = k as u32;
                r.policy = policy;
                r.excluded_count = q.excluded.len() as u32;
                for (slot, (a, b)) in r.excluded.iter_mut().zip(q.excluded) {
                    *slot = [u32::from(a.get()), u32::from(b.get())];
                }
                r.avoided_count = q.avoided.len() as u32;
                for (slot, g) in r.avoided.iter_mut().zip(q.avoided) {
                    *slot = u32::from(g.get());
                }
            },
            |r| {
                let count = r.plan_count as usize;
                if count > MAX_ALTERNATIVES || (!want_alternatives && count != 1) || count > k.max(1) {
                    return Err(CallError::Protocol("unexpected number of plans"));
                }
                let mut out = Alternatives {
                    count,
                    plans: [Plan::UNREACHABLE; MAX_ALTERNATIVES],
                };
                for (slot, wire) in out.plans.iter_mut().zip(&r.plans[..count]) {
                    *slot = read_plan(wire, GRASPS)?;
                }
                Ok(out)
            },
        )
    }

    /// Ranks candidate initial grasps (at most 64) for reaching `task`.
    pub fn rank(
        &mut self,
        object: ObjectId,
        task: GraspId,
        candidates: &[Candidate],
        merge: MergeMethod,
    ) -> Result<Answer<Ranking>, CallError> {
        if candidates.len() > MAX_CANDIDATES {
            return Err(CallError::Rejected {
                status: status::CAPACITY_EXCEEDED,
                field: field::CANDIDATE_COUNT,
                index: 0,
            });
        }
        let (code, parameter) = match merge {
            MergeMethod::QualityFirst { threshold } => (method::QUALITY_FIRST, threshold),
            MergeMethod::RelevanceFirst { threshold } => (method::RELEVANCE_FIRST, threshold),
            MergeMethod::Weighted { quality_weight } => (method::WEIGHTED, quality_weight),
        };
        let count = candidates.len();
        self.call::<RankEndpoint, _>(
            |p| &p.rank,
            |r| {
                r.object = u32::from(object.0);
                r.task = u32::from(task.get());
                r.method = code;
                r.parameter = parameter;
                r.candidate_count = count as u32;
                for (slot, c) in r.candidates.iter_mut().zip(candidates) {
                    *slot = WireCandidate {
                        grasp: u32::from(c.grasp.get()),
                        has_quality: u32::from(c.quality.is_some()),
                        quality: c.quality.unwrap_or(0.0),
                        id: c.id.unwrap_or(0),
                        has_id: u32::from(c.id.is_some()),
                        _reserved: 0,
                    };
                }
            },
            |r| {
                let n = r.count as usize;
                if n != count {
                    return Err(CallError::Protocol(
                        "ranking has another number of entries than candidates",
                    ));
                }
                let mut out = Ranking {
                    count: n,
                    ranked: [None; MAX_CANDIDATES],
                };
                for (slot, w) in out.ranked.iter_mut().zip(&r.ranked[..n]) {
                    let index = w.request_index as usize;
                    if index >= count
                        || w.selected > 1
                        || !(0.0..=1.0).contains(&w.relevance)
                        || !w.score.is_finite()
                    {
                        return Err(CallError::Protocol("ranked entry out of range"));
                    }
                    *slot = Some(Ranked {
                        candidate: candidates[index],
                        index,
                        relevance: w.relevance,
                        selected: w.selected == 1,
                        score: w.score,
                        plan: read_plan(&w.plan, GRASPS)?,
                    });
                }
                Ok(out)
            },
        )
    }

    /// Classifies a cylinder (diameter and length in mm).
    pub fn classify(&mut self, diameter_mm: f64, length_mm: f64) -> Result<Answer<Classified>, CallError> {
        self.call::<ClassifyEndpoint, _>(
            |p| &p.classify,
            |r| {
                r.diameter_mm = diameter_mm;
                r.length_mm = length_mm;
            },
            |r| {
                let count = r.class_count as usize;
                if count == 0 || count > inhand_schemas::MAX_OBJECTS || r.class as usize >= count {
                    return Err(CallError::Protocol("classification out of range"));
                }
                if !r.posterior[..count].iter().all(|p| (0.0..=1.0).contains(p)) {
                    return Err(CallError::Protocol("posterior outside [0, 1]"));
                }
                Ok(Classified {
                    class: ObjectId(r.class as u8),
                    count,
                    posterior: r.posterior,
                })
            },
        )
    }

    /// Reports an executed transition. Answered once the learner folded it: the
    /// answer's generation is the first that includes it. A busy learner is retried
    /// until the timeout.
    pub fn report(&mut self, outcome: Outcome) -> Result<Answer<()>, CallError> {
        self.retry_busy(|planner| {
            planner.call::<OutcomeEndpoint, _>(
                |p| &p.outcome,
                |r| {
                    r.object = u32::from(outcome.object.0);
                    r.from = u32::from(outcome.from.get());
                    r.to = u32::from(outcome.to.get());
                    r.success = u32::from(outcome.success);
                },
                |_| Ok(()),
            )
        })
    }

    /// Reports a human demonstration: the grasps a person went through with `object`,
    /// first to last (the last is the task grasp; 2 to 33 grasps, none repeating the
    /// one before it). Answered once the learner counted it, with the transitions
    /// counted; the answer's generation is the first whose demonstrated policy
    /// includes it. A busy learner is retried until the timeout.
    ///
    /// ```no_run
    /// use inhand_client::{Planner, PlanQuery};
    /// use inhand_policies::{ObjectId, grasp_id};
    /// let mut planner = Planner::connect("inhand").unwrap();
    /// let pen = ObjectId(2);
    /// let shown = [grasp_id!(8), grasp_id!(6), grasp_id!(22), grasp_id!(5), grasp_id!(15)];
    /// planner.demonstrate(pen, &shown).unwrap();
    /// let walk = planner.plan_demonstrated(&PlanQuery::new(pen, grasp_id!(8), grasp_id!(15))).unwrap();
    /// println!("{:?}", walk.value.states());
    /// ```
    pub fn demonstrate(
        &mut self,
        object: ObjectId,
        sequence: &[GraspId],
    ) -> Result<Answer<usize>, CallError> {
        if sequence.len() > MAX_PLAN_GRASPS {
            return Err(CallError::Rejected {
                status: status::CAPACITY_EXCEEDED,
                field: field::GRASP_COUNT,
                index: 0,
            });
        }
        let expected = sequence.len().saturating_sub(1);
        self.retry_busy(|planner| {
            planner.call::<DemonstrationEndpoint, _>(
                |p| &p.demonstration,
                |r| {
                    r.object = u32::from(object.0);
                    r.grasp_count = sequence.len() as u32;
                    for (slot, g) in r.grasps.iter_mut().zip(sequence) {
                        *slot = u32::from(g.get());
                    }
                },
                |r| {
                    if r.transitions as usize != expected {
                        return Err(CallError::Protocol(
                            "the daemon counted another number of transitions",
                        ));
                    }
                    Ok(expected)
                },
            )
        })
    }

    /// One object's demonstrated choices, and the prior weight of the policy they
    /// update.
    pub fn demonstrations(&mut self, object: ObjectId) -> Result<Answer<Demonstrations>, CallError> {
        self.call::<DemonstrationsEndpoint, _>(
            |p| &p.demonstrations,
            |r| r.object = u32::from(object.0),
            |r| {
                let weight = r.policy_prior_weight;
                if r.object != u32::from(object.0)
                    || r.grasp_count as usize != GRASPS
                    || !(weight > 0.0 && weight <= 1e9)
                {
                    return Err(CallError::Protocol("demonstration counts out of range"));
                }
                let mut counts = inhand_policies::DemonstrationCounts::new(GRASPS);
                for (k, &c) in r.counts.iter().enumerate().filter(|(_, c)| **c > 0) {
                    let (task, state, action) = (k / (GRASPS * GRASPS), (k / GRASPS) % GRASPS, k % GRASPS);
                    if state == task || state == action {
                        return Err(CallError::Protocol("a demonstration count stays in a grasp"));
                    }
                    counts.add(state, task, action, u64::from(c));
                }
                Ok(Demonstrations {
                    policy_prior_weight: weight,
                    counts,
                })
            },
        )
    }

    /// Calls `call` again while the learner is busy, backing off, until the timeout.
    fn retry_busy<T>(
        &mut self,
        mut call: impl FnMut(&mut Planner) -> Result<Answer<T>, CallError>,
    ) -> Result<Answer<T>, CallError> {
        let started = Instant::now();
        let mut backoff = Duration::from_micros(100);
        loop {
            match call(self) {
                Err(CallError::Busy) if started.elapsed() + backoff < self.options.timeout => {
                    std::thread::sleep(backoff);
                    backoff = (backoff * 2).min(Duration::from_millis(20));
                }
                other => return other,
            }
        }
    }

    /// The daemon's statistics.
    pub fn stats(&mut self) -> Result<Answer<StatsResponse>, CallError> {
        self.call::<StatsEndpoint, _>(|p| &p.stats, |_| {}, |r| Ok(*r))
    }

    /// The daemon's learned model.
    pub fn model(&mut self) -> Result<Answer<ModelExport>, CallError> {
        self.call::<ModelEndpoint, _>(
            |p| &p.model,
            |_| {},
            |r| {
                let objects = r.object_count as usize;
                if objects > inhand_schemas::MAX_OBJECTS || r.grasp_count as usize != GRASPS {
                    return Err(CallError::Protocol("model size out of range"));
                }
                let cells = objects * GRASPS * GRASPS;
                if !r.p[..cells].iter().all(|p| (0.0..=1.0).contains(p)) || r.prior.iter().any(|c| *c > 2) {
                    return Err(CallError::Protocol("model values out of range"));
                }
                Ok(ModelExport {
                    objects,
                    horizon: r.horizon as usize,
                    prior_weight: r.prior_weight,
                    simple_p: r.simple_p,
                    complex_p: r.complex_p,
                    prior: r.prior.to_vec(),
                    p: r.p[..cells].to_vec(),
                    attempts: r.attempts[..cells].to_vec(),
                    successes: r.successes[..cells].to_vec(),
                    model_fingerprint: r.model_fingerprint,
                    catalog_fingerprint: r.catalog_fingerprint,
                    own_attempts: r.own_attempts[..cells].to_vec(),
                    own_successes: r.own_successes[..cells].to_vec(),
                    origin: (u128::from(r.origin_hi) << 64) | u128::from(r.origin_lo),
                    last_sequence: r.last_sequence,
                })
            },
        )
    }
}
