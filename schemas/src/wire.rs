//! The payload types.

use iceoryx2::prelude::ZeroCopySend;

/// Marks payloads for which every byte pattern of all zeroes is a valid value (plain
/// integers and floats only), so they can be zeroed in place in shared memory.
///
/// # Safety
/// Implement only for `#[repr(C)]` types made of integers, floats and arrays of them.
pub unsafe trait Plain: Copy {}

/// Zeroes a payload slot in place (no stack copy of a large type) and returns it.
///
/// ```
/// let mut slot = core::mem::MaybeUninit::<inhand_schemas::ModelResponse>::uninit();
/// let model = inhand_schemas::zeroed(&mut slot);
/// assert_eq!(model.object_count, 0);
/// ```
pub fn zeroed<T: Plain>(slot: &mut core::mem::MaybeUninit<T>) -> &mut T {
    // SAFETY: `Plain` types are valid when all their bytes are zero.
    unsafe {
        slot.as_mut_ptr().write_bytes(0, 1);
        slot.assume_init_mut()
    }
}

macro_rules! plain {
    ($($t:ty),*) => { $(
        // SAFETY: integers, floats and arrays of them, `#[repr(C)]`.
        unsafe impl Plain for $t {}
    )* };
}

/// Version of this contract, sent in every request.
pub const SCHEMA_VERSION: u32 = 1;
/// Longest plan, in transitions (the core's `MAX_HORIZON`).
pub const MAX_TRANSITIONS: usize = inhand_policies::MAX_HORIZON;
/// Longest plan, in grasps.
pub const MAX_PLAN_GRASPS: usize = MAX_TRANSITIONS + 1;
/// Excluded transitions per plan request.
pub const MAX_EXCLUDED: usize = inhand_policies::MAX_EXCLUDED;
/// Avoided grasps per plan request.
pub const MAX_AVOIDED: usize = inhand_policies::MAX_AVOIDED;
/// Alternatives per plan request.
pub const MAX_ALTERNATIVES: usize = inhand_policies::MAX_ALTERNATIVES;
/// Candidates per ranking request.
pub const MAX_CANDIDATES: usize = inhand_policies::MAX_CANDIDATES;
/// Object classes a classification or model export can carry.
pub const MAX_OBJECTS: usize = 16;
/// Grasp types of the taxonomy the daemon serves.
pub const GRASPS: usize = 33;
/// Cells of a model export: objects x grasps x grasps.
pub const MODEL_CELLS: usize = MAX_OBJECTS * GRASPS * GRASPS;

/// Response status codes.
pub mod status {
    /// Answered.
    pub const OK: u32 = 0;
    /// A field is out of range; `bad_field` (and `bad_index`) say which.
    pub const INVALID_FIELD: u32 = 1;
    /// A count is beyond the contract's capacity; `bad_field` says which.
    pub const CAPACITY_EXCEEDED: u32 = 2;
    /// The request's schema version is not this daemon's.
    pub const UNSUPPORTED_VERSION: u32 = 3;
    /// The learner's queue is full: the event was not taken; send it again.
    pub const BUSY_RETRY: u32 = 4;
    /// The daemon is stopping and takes no new work.
    pub const SHUTTING_DOWN: u32 = 5;
    /// The event could not be written to the daemon's log: it was not taken.
    pub const STORAGE_FAILED: u32 = 6;
    /// Number of status codes.
    pub const COUNT: usize = 7;
    /// A short name for a status code.
    pub fn name(code: u32) -> &'static str {
        match code {
            OK => "ok",
            INVALID_FIELD => "invalid-field",
            CAPACITY_EXCEEDED => "capacity-exceeded",
            UNSUPPORTED_VERSION => "unsupported-version",
            BUSY_RETRY => "busy-retry",
            SHUTTING_DOWN => "shutting-down",
            STORAGE_FAILED => "storage-failed",
            _ => "unknown-status",
        }
    }
}

/// Codes naming the bad field of a request (`ResponseHeader::bad_field`).
pub mod field {
    /// No field (status OK, or not about one field).
    pub const NONE: u32 = 0;
    /// `RequestHeader::version`.
    pub const VERSION: u32 = 1;
    /// The object class.
    pub const OBJECT: u32 = 2;
    /// The start grasp.
    pub const FROM: u32 = 3;
    /// The task grasp.
    pub const TO: u32 = 4;
    /// The horizon.
    pub const HORIZON: u32 = 5;
    /// The number of alternatives.
    pub const ALTERNATIVES: u32 = 6;
    /// `excluded_count`.
    pub const EXCLUDED_COUNT: u32 = 7;
    /// An excluded transition (`bad_index` says which).
    pub const EXCLUDED: u32 = 8;
    /// `avoided_count`.
    pub const AVOIDED_COUNT: u32 = 9;
    /// An avoided grasp (`bad_index` says which).
    pub const AVOIDED: u32 = 10;
    /// The ranking method.
    pub const METHOD: u32 = 11;
    /// The ranking method's parameter.
    pub const PARAMETER: u32 = 12;
    /// `candidate_count`.
    pub const CANDIDATE_COUNT: u32 = 13;
    /// A candidate's grasp (`bad_index`).
    pub const CANDIDATE_GRASP: u32 = 14;
    /// A candidate's quality or `has_quality` (`bad_index`).
    pub const CANDIDATE_QUALITY: u32 = 15;
    /// A candidate's `has_id` (`bad_index`).
    pub const CANDIDATE_ID: u32 = 16;
    /// The diameter.
    pub const DIAMETER: u32 = 17;
    /// The length.
    pub const LENGTH: u32 = 18;
    /// An outcome's `success`.
    pub const SUCCESS: u32 = 19;
    /// A reserved field that must be 0.
    pub const RESERVED: u32 = 20;
    /// A plan request's `policy`.
    pub const POLICY: u32 = 21;
    /// A demonstration's `grasp_count`.
    pub const GRASP_COUNT: u32 = 22;
    /// A demonstration's grasp (`bad_index` says which).
    pub const GRASPS: u32 = 23;
    /// A short name for a field code.
    pub fn name(code: u32) -> &'static str {
        const NAMES: [&str; 24] = [
            "none",
            "version",
            "object",
            "from",
            "to",
            "horizon",
            "alternatives",
            "excluded_count",
            "excluded",
            "avoided_count",
            "avoided",
            "method",
            "parameter",
            "candidate_count",
            "candidate.grasp",
            "candidate.quality",
            "candidate.has_id",
            "diameter_mm",
            "length_mm",
            "success",
            "reserved",
            "policy",
            "grasp_count",
            "grasps",
        ];
        NAMES.get(code as usize).copied().unwrap_or("unknown-field")
    }
}

/// Request kinds, as counted in the daemon's statistics.
pub mod kind {
    /// A plan (no alternatives).
    pub const PLAN: u32 = 0;
    /// A plan request with alternatives > 0.
    pub const ALTERNATIVES: u32 = 1;
    /// A ranking.
    pub const RANK: u32 = 2;
    /// A classification.
    pub const CLASSIFY: u32 = 3;
    /// An outcome event.
    pub const OUTCOME: u32 = 4;
    /// Statistics.
    pub const STATS: u32 = 5;
    /// A model export.
    pub const MODEL: u32 = 6;
    /// A demonstration event.
    pub const DEMONSTRATION: u32 = 7;
    /// An export of an object's demonstration counts.
    pub const DEMONSTRATIONS: u32 = 8;
    /// Number of kinds.
    pub const COUNT: usize = 9;
    /// A short name for a kind.
    pub fn name(code: u32) -> &'static str {
        const NAMES: [&str; COUNT] = [
            "plan",
            "alternatives",
            "rank",
            "classify",
            "outcome",
            "stats",
            "model",
            "demonstration",
            "demonstrations",
        ];
        NAMES.get(code as usize).copied().unwrap_or("unknown-kind")
    }
}

/// Expert table categories (`ModelResponse::prior`).
pub mod category {
    /// N: impossible.
    pub const IMPOSSIBLE: u32 = 0;
    /// h: complex.
    pub const COMPLEX: u32 = 1;
    /// a: simple.
    pub const SIMPLE: u32 = 2;
}

/// Ranking methods (`RankRequest::method`).
pub mod method {
    /// Quality threshold, then relevance (the seed's; `parameter` = threshold).
    pub const QUALITY_FIRST: u32 = 0;
    /// Relevance threshold, then quality (`parameter` = threshold).
    pub const RELEVANCE_FIRST: u32 = 1;
    /// Weighted sum (`parameter` = quality weight).
    pub const WEIGHTED: u32 = 2;
}

/// Which policy a plan follows (`PlanRequest::policy`).
pub mod policy {
    /// The optimal policy of the learned transition model (backward induction).
    pub const MODEL: u32 = 0;
    /// The greedy walk of the policy learned from human demonstrations (eq. 4.23).
    pub const DEMONSTRATED: u32 = 1;
}

/// Serving modes (`StatsResponse::serving_mode`).
pub mod serving_mode {
    /// Busy-polls a core.
    pub const SPIN: u32 = 0;
    /// Sleeps until a client's notification.
    pub const EVENT: u32 = 1;
    /// Spins for a window after the last request, then sleeps.
    pub const ADAPTIVE: u32 = 2;
}

/// Starts every request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("inhand.RequestHeader.v1")]
#[repr(C)]
pub struct RequestHeader {
    /// [`SCHEMA_VERSION`].
    pub version: u32,
    /// Must be 0.
    pub _reserved: u32,
    /// Chosen by the client; echoed in the response.
    pub sequence: u64,
}

impl RequestHeader {
    /// A header of this schema version.
    pub fn new(sequence: u64) -> RequestHeader {
        RequestHeader {
            version: SCHEMA_VERSION,
            _reserved: 0,
            sequence,
        }
    }
}

/// Starts every response.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("inhand.ResponseHeader.v1")]
#[repr(C)]
pub struct ResponseHeader {
    /// The request's sequence number.
    pub sequence: u64,
    /// The model generation the answer was computed on (for an outcome: the first
    /// generation that includes the event).
    pub generation: u64,
    /// A [`status`] code.
    pub status: u32,
    /// A [`field`] code when the status is about a field.
    pub bad_field: u32,
    /// For list fields, the position of the bad entry.
    pub bad_index: u32,
    /// 0.
    pub _reserved: u32,
}

/// One grasp sequence.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("inhand.WirePlan.v1")]
#[repr(C)]
pub struct WirePlan {
    /// Success probability (0 and `grasp_count` 0 when unreachable).
    pub probability: f64,
    /// Grasps in `grasps` (transitions + 1; 0 when unreachable).
    pub grasp_count: u32,
    /// 0.
    pub _reserved: u32,
    /// Grasp ids (1-33), `grasps[..grasp_count]`.
    pub grasps: [u32; MAX_PLAN_GRASPS],
    /// 0.
    pub _reserved2: u32,
    /// Each transition's success probability, `step_p[..grasp_count - 1]`.
    pub step_p: [f64; MAX_TRANSITIONS],
}

impl Default for WirePlan {
    fn default() -> Self {
        WirePlan {
            probability: 0.0,
            grasp_count: 0,
            _reserved: 0,
            grasps: [0; MAX_PLAN_GRASPS],
            _reserved2: 0,
            step_p: [0.0; MAX_TRANSITIONS],
        }
    }
}

/// Plan, replan with constraints, or alternatives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("inhand.PlanRequest.v1")]
#[repr(C)]
pub struct PlanRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Object class index (0-based, as `inhand objects` lists them).
    pub object: u32,
    /// Current grasp id (1-33).
    pub from: u32,
    /// Task grasp id (1-33).
    pub to: u32,
    /// Most transitions; 0 = the daemon's horizon.
    pub horizon: u32,
    /// 0 = the plan only; k in 1..=MAX_ALTERNATIVES = the k best sequences.
    pub alternatives: u32,
    /// Entries used in `excluded`.
    pub excluded_count: u32,
    /// Entries used in `avoided`.
    pub avoided_count: u32,
    /// A [`policy`] code (0, the model's, in requests of older clients, where this
    /// word was reserved).
    pub policy: u32,
    /// Directed transitions [from, to] not to use.
    pub excluded: [[u32; 2]; MAX_EXCLUDED],
    /// Grasps not to pass through.
    pub avoided: [u32; MAX_AVOIDED],
}

impl Default for PlanRequest {
    fn default() -> Self {
        PlanRequest {
            header: RequestHeader::new(0),
            object: 0,
            from: 0,
            to: 0,
            horizon: 0,
            alternatives: 0,
            excluded_count: 0,
            avoided_count: 0,
            policy: policy::MODEL,
            excluded: [[0; 2]; MAX_EXCLUDED],
            avoided: [0; MAX_AVOIDED],
        }
    }
}

/// The plan (`plans[0]`) and any alternatives.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("inhand.PlanResponse.v1")]
#[repr(C)]
pub struct PlanResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Entries used in `plans` (1 for a plan, up to k for alternatives, 0 on error
    /// or when no sequence exists and alternatives were asked).
    pub plan_count: u32,
    /// 0.
    pub _reserved: u32,
    /// Best first.
    pub plans: [WirePlan; MAX_ALTERNATIVES],
}

impl Default for PlanResponse {
    fn default() -> Self {
        PlanResponse {
            header: ResponseHeader::default(),
            plan_count: 0,
            _reserved: 0,
            plans: [WirePlan::default(); MAX_ALTERNATIVES],
        }
    }
}

/// One candidate initial grasp.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("inhand.WireCandidate.v1")]
#[repr(C)]
pub struct WireCandidate {
    /// Grasp id (1-33).
    pub grasp: u32,
    /// 1 when `quality` is given, 0 when not.
    pub has_quality: u32,
    /// Grasp quality in [0, 1].
    pub quality: f64,
    /// The caller's id, echoed.
    pub id: u64,
    /// 1 when `id` is given, 0 when not.
    pub has_id: u32,
    /// 0.
    pub _reserved: u32,
}

/// Rank candidate initial grasps for a task.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("inhand.RankRequest.v1")]
#[repr(C)]
pub struct RankRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Object class index.
    pub object: u32,
    /// Task grasp id.
    pub task: u32,
    /// A [`method`] code.
    pub method: u32,
    /// Entries used in `candidates`.
    pub candidate_count: u32,
    /// The method's threshold or weight, in [0, 1].
    pub parameter: f64,
    /// The candidates.
    pub candidates: [WireCandidate; MAX_CANDIDATES],
}

impl Default for RankRequest {
    fn default() -> Self {
        RankRequest {
            header: RequestHeader::new(0),
            object: 0,
            task: 0,
            method: method::QUALITY_FIRST,
            candidate_count: 0,
            parameter: inhand_policies::DEFAULT_QUALITY_THRESHOLD,
            candidates: [WireCandidate::default(); MAX_CANDIDATES],
        }
    }
}

/// One ranked candidate.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("inhand.WireRanked.v1")]
#[repr(C)]
pub struct WireRanked {
    /// The candidate as sent.
    pub candidate: WireCandidate,
    /// Its position in the request.
    pub request_index: u32,
    /// 1 when it passed the method's threshold.
    pub selected: u32,
    /// Success probability of reaching the task grasp.
    pub relevance: f64,
    /// The merged score (weighted) or the relevance.
    pub score: f64,
    /// The sequence to the task grasp.
    pub plan: WirePlan,
}

impl Default for WireRanked {
    fn default() -> Self {
        WireRanked {
            candidate: WireCandidate::default(),
            request_index: 0,
            selected: 0,
            relevance: 0.0,
            score: 0.0,
            plan: WirePlan::default(),
        }
    }
}

/// The ranking, best first.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("inhand.RankResponse.v1")]
#[repr(C)]
pub struct RankResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Entries used in `ranked`.
    pub count: u32,
    /// 0.
    pub _reserved: u32,
    /// Best first.
    pub ranked: [WireRanked; MAX_CANDIDATES],
}

impl Default for RankResponse {
    fn default() -> Self {
        RankResponse {
            header: ResponseHeader::default(),
            count: 0,
            _reserved: 0,
            ranked: [WireRanked::default(); MAX_CANDIDATES],
        }
    }
}

/// Classify a cylinder.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("inhand.ClassifyRequest.v1")]
#[repr(C)]
pub struct ClassifyRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Diameter, mm, in (0, 10000].
    pub diameter_mm: f64,
    /// Length, mm, in (0, 10000].
    pub length_mm: f64,
}

/// The class and the posterior.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("inhand.ClassifyResponse.v1")]
#[repr(C)]
pub struct ClassifyResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// The most probable class index.
    pub class: u32,
    /// Entries used in `posterior`.
    pub class_count: u32,
    /// Posterior per class index.
    pub posterior: [f64; MAX_OBJECTS],
}

/// An executed transition attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("inhand.OutcomeRequest.v1")]
#[repr(C)]
pub struct OutcomeRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Object class index.
    pub object: u32,
    /// Grasp before the attempt.
    pub from: u32,
    /// Grasp aimed at.
    pub to: u32,
    /// 1 = reached `to`, 0 = failed; anything else is invalid.
    pub success: u32,
}

/// The event was taken: `header.generation` is the first generation that includes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("inhand.OutcomeResponse.v1")]
#[repr(C)]
pub struct OutcomeResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Events waiting in the learner's queue when this one was answered.
    pub queue_depth: u32,
    /// 0.
    pub _reserved: u32,
}

/// A human demonstration: the grasps a person went through with an object, first to
/// last; the last is the task grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[type_name("inhand.DemonstrationRequest.v1")]
#[repr(C)]
pub struct DemonstrationRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Object class index.
    pub object: u32,
    /// Entries used in `grasps`, 2..=MAX_PLAN_GRASPS.
    pub grasp_count: u32,
    /// Grasp ids (1-33), `grasps[..grasp_count]`; none repeats the one before it and
    /// the last does not appear earlier.
    pub grasps: [u32; MAX_PLAN_GRASPS],
    /// 0.
    pub _reserved: u32,
}

impl Default for DemonstrationRequest {
    fn default() -> Self {
        DemonstrationRequest {
            header: RequestHeader::new(0),
            object: 0,
            grasp_count: 0,
            grasps: [0; MAX_PLAN_GRASPS],
            _reserved: 0,
        }
    }
}

/// The demonstration was taken: `header.generation` is the first generation whose
/// demonstrated policy includes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("inhand.DemonstrationResponse.v1")]
#[repr(C)]
pub struct DemonstrationResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Events waiting in the learner's queue when this one was answered.
    pub queue_depth: u32,
    /// Transitions counted (grasp_count - 1), 0 if refused.
    pub transitions: u32,
}

/// Ask for one object's demonstration counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("inhand.DemonstrationsRequest.v1")]
#[repr(C)]
pub struct DemonstrationsRequest {
    /// Version and sequence.
    pub header: RequestHeader,
    /// Object class index.
    pub object: u32,
    /// 0.
    pub _reserved: u32,
}

/// Cells of one object's demonstration counts: tasks x states x actions.
pub const DEMONSTRATION_CELLS: usize = GRASPS * GRASPS * GRASPS;

/// One object's demonstrated choices and the weight of the policy they update.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("inhand.DemonstrationsResponse.v1")]
#[repr(C)]
pub struct DemonstrationsResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// The object class index asked for.
    pub object: u32,
    /// [`GRASPS`].
    pub grasp_count: u32,
    /// h of eq. 4.23: the Algorithm 1 policy's weight in imaginary demonstrations.
    pub policy_prior_weight: f64,
    /// Demonstrated transitions counted for this object.
    pub transitions: u64,
    /// counts[(task * GRASPS + state) * GRASPS + action], 0-based grasp indices: how
    /// often a human in `state`, on the way to `task`, went to `action` (saturating at
    /// u32::MAX).
    pub counts: [u32; DEMONSTRATION_CELLS],
}

impl Default for DemonstrationsResponse {
    fn default() -> Self {
        DemonstrationsResponse {
            header: ResponseHeader::default(),
            object: 0,
            grasp_count: 0,
            policy_prior_weight: 0.0,
            transitions: 0,
            counts: [0; DEMONSTRATION_CELLS],
        }
    }
}

/// Ask for statistics, or for the model (same shape).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("inhand.InfoRequest.v1")]
#[repr(C)]
pub struct InfoRequest {
    /// Version and sequence.
    pub header: RequestHeader,
}

/// Latency percentiles of server-side processing, nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("inhand.Percentiles.v1")]
#[repr(C)]
pub struct Percentiles {
    /// Median.
    pub p50_ns: u64,
    /// 90th.
    pub p90_ns: u64,
    /// 99th.
    pub p99_ns: u64,
    /// 99.9th.
    pub p999_ns: u64,
    /// Largest.
    pub max_ns: u64,
}

/// The daemon's statistics.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("inhand.StatsResponse.v2")]
#[repr(C)]
pub struct StatsResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Since start, ns.
    pub uptime_ns: u64,
    /// The daemon's process id.
    pub pid: u32,
    /// A [`serving_mode`] code.
    pub serving_mode: u32,
    /// requests[kind][status]: answered requests.
    pub requests: [[u64; status::COUNT]; kind::COUNT],
    /// Server-side processing time per kind.
    pub latency: [Percentiles; kind::COUNT],
    /// Outcome and demonstration events folded since the daemon started.
    pub events_folded: u64,
    /// The sequence number of the last record in the durable log (events and imports
    /// learned over the state directory's whole life).
    pub last_sequence: u64,
    /// Events waiting in the learner's queue.
    pub queue_depth: u32,
    /// The queue's capacity.
    pub queue_capacity: u32,
    /// Fingerprint of the learned model (equal models, equal fingerprints).
    pub model_fingerprint: u64,
    /// Fingerprint of the taxonomy and object classes the daemon serves.
    pub catalog_fingerprint: u64,
    /// The default horizon.
    pub horizon: u32,
    /// Object classes.
    pub object_count: u32,
    /// The prior's weight in imaginary attempts.
    pub prior_weight: f64,
    /// Heap allocations counted while handling requests: validation, planning,
    /// writing answers (expected 0).
    pub hot_path_allocations: u64,
    /// Heap allocations counted inside the transport's receive, loan and send
    /// (iceoryx2 0.10 makes two small reference-counted objects per request).
    pub transport_allocations: u64,
}

impl Default for StatsResponse {
    fn default() -> Self {
        StatsResponse {
            header: ResponseHeader::default(),
            uptime_ns: 0,
            pid: 0,
            serving_mode: 0,
            requests: [[0; status::COUNT]; kind::COUNT],
            latency: [Percentiles::default(); kind::COUNT],
            events_folded: 0,
            last_sequence: 0,
            queue_depth: 0,
            queue_capacity: 0,
            model_fingerprint: 0,
            catalog_fingerprint: 0,
            horizon: 0,
            object_count: 0,
            prior_weight: 0.0,
            hot_path_allocations: 0,
            transport_allocations: 0,
        }
    }
}

/// The learned model: p and the observed counts of every transition.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("inhand.ModelResponse.v1")]
#[repr(C)]
pub struct ModelResponse {
    /// Sequence, generation, status.
    pub header: ResponseHeader,
    /// Object classes used (the rest of the arrays is 0).
    pub object_count: u32,
    /// [`GRASPS`].
    pub grasp_count: u32,
    /// The default horizon.
    pub horizon: u32,
    /// 0.
    pub _reserved: u32,
    /// The prior's weight in imaginary attempts.
    pub prior_weight: f64,
    /// Fingerprint of the taxonomy and object classes.
    pub catalog_fingerprint: u64,
    /// Fingerprint of the learned model.
    pub model_fingerprint: u64,
    /// The prior's p of a simple ("a") transition.
    pub simple_p: f64,
    /// The prior's p of a complex ("h") transition.
    pub complex_p: f64,
    /// The object-independent expert table: [`category`] codes, from * GRASPS + to.
    pub prior: [u32; GRASPS * GRASPS],
    /// p[(object * GRASPS + from) * GRASPS + to], 0-based grasp indices.
    pub p: [f64; MODEL_CELLS],
    /// Observed attempts, same indexing (saturating at u32::MAX): this robot's own
    /// and imported ones.
    pub attempts: [u32; MODEL_CELLS],
    /// Observed successes, same indexing (saturating at u32::MAX).
    pub successes: [u32; MODEL_CELLS],
    /// This robot's own attempts only (what an export carries), same indexing.
    pub own_attempts: [u32; MODEL_CELLS],
    /// This robot's own successes only.
    pub own_successes: [u32; MODEL_CELLS],
    /// This robot's origin id, high 64 bits.
    pub origin_hi: u64,
    /// This robot's origin id, low 64 bits.
    pub origin_lo: u64,
    /// The last sequence number of its log.
    pub last_sequence: u64,
}

plain!(
    RequestHeader,
    ResponseHeader,
    WirePlan,
    PlanRequest,
    PlanResponse,
    WireCandidate,
    RankRequest,
    WireRanked,
    RankResponse,
    ClassifyRequest,
    ClassifyResponse,
    OutcomeRequest,
    OutcomeResponse,
    DemonstrationRequest,
    DemonstrationResponse,
    DemonstrationsRequest,
    DemonstrationsResponse,
    InfoRequest,
    Percentiles,
    StatsResponse,
    ModelResponse
);

/// A request payload: plain data that starts with a [`RequestHeader`].
pub trait Request: Plain + core::fmt::Debug + ZeroCopySend + 'static {
    /// The header.
    fn header(&self) -> &RequestHeader;
    /// The header, to write.
    fn header_mut(&mut self) -> &mut RequestHeader;
}

/// A response payload: plain data that starts with a [`ResponseHeader`].
pub trait Response: Plain + core::fmt::Debug + ZeroCopySend + 'static {
    /// The header.
    fn header(&self) -> &ResponseHeader;
    /// The header, to write.
    fn header_mut(&mut self) -> &mut ResponseHeader;
}

macro_rules! headed {
    ($trait:ident, $header:ty: $($t:ty),*) => { $(
        impl $trait for $t {
            fn header(&self) -> &$header { &self.header }
            fn header_mut(&mut self) -> &mut $header { &mut self.header }
        }
    )* };
}

headed!(Request, RequestHeader: PlanRequest, RankRequest, ClassifyRequest, OutcomeRequest, DemonstrationRequest, DemonstrationsRequest, InfoRequest);
headed!(Response, ResponseHeader: PlanResponse, RankResponse, ClassifyResponse, OutcomeResponse, DemonstrationResponse, DemonstrationsResponse, StatsResponse, ModelResponse);
