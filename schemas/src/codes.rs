//! The contract's numbers: its version, capacities, and the codes of statuses, fields,
//! categories, ranking methods, policies and serving modes (request kinds are each
//! endpoint's own, gathered in [`kind`](crate::kind)).

/// Version of this contract, sent in every request (2: objects, not classes, are what
/// an `object` field names).
pub const SCHEMA_VERSION: u32 = 2;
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
/// Objects a model export, an import or the policy tables can carry (a changed-objects
/// mask is one `u64`).
pub const MAX_OBJECTS: usize = 32;
/// Object classes a classification or model export can carry.
pub const MAX_CLASSES: usize = 16;
/// Grasp types of the taxonomy the daemon serves.
pub const GRASPS: usize = inhand_policies::GraspId::MAX as usize;
/// Cells of a model export: objects x grasps x grasps.
pub const MODEL_CELLS: usize = MAX_OBJECTS * GRASPS * GRASPS;
/// Other robots an imports answer lists.
pub const MAX_ORIGINS: usize = 64;
/// Request kinds the statistics' arrays hold (the endpoint list's kinds are checked to
/// fit at compile time; room to grow, so a new endpoint keeps the layout).
pub const MAX_KINDS: usize = 32;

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
    /// An import's origin id.
    pub const ORIGIN: u32 = 24;
    /// An import's sequence range.
    pub const SEQUENCE: u32 = 25;
    /// An import's catalog (fingerprint, object and grasp counts).
    pub const CATALOG: u32 = 26;
    /// An import's counts (`bad_index` is the cell).
    pub const COUNTS: u32 = 27;
    /// An outcome's action sequence.
    pub const ACTIONS: u32 = 28;
    /// The start's pose class of a posed plan.
    pub const FROM_POSE: u32 = 29;
    /// The task's pose class of a posed plan.
    pub const TO_POSE: u32 = 30;
    /// The number of avoided posed states.
    pub const AVOIDED_STATE_COUNT: u32 = 31;
    /// The avoided posed states.
    pub const AVOIDED_STATES: u32 = 32;
    /// A cloud's number of points.
    pub const POINT_COUNT: u32 = 33;
    /// A cloud's points.
    pub const POINTS: u32 = 34;
    /// A stream batch's `count`.
    pub const OUTCOME_COUNT: u32 = 35;
    /// Number of field codes.
    pub const COUNT: usize = 36;
    /// A short name for a field code.
    pub fn name(code: u32) -> &'static str {
        const NAMES: [&str; COUNT] = [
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
            "origin",
            "sequence",
            "catalog",
            "counts",
            "actions",
            "from_pose",
            "to_pose",
            "avoided_state_count",
            "avoided_states",
            "point_count",
            "points",
            "count",
        ];
        NAMES.get(code as usize).copied().unwrap_or("unknown-field")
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
    /// Spins for a window after the last query, then sleeps (events do not extend
    /// the window: their answers wait for the learner, which wakes the daemon).
    pub const ADAPTIVE: u32 = 2;
}
