//! # inhand-schemas: the wire contract between `inhandd` and its clients
//!
//! One module per endpoint ([`endpoint::plan`], [`endpoint::rank`], ...), each holding
//! everything about it: its payloads, the daemon's structural decoding and response
//! writing, the client's request filling and response reading, and the mapping from the
//! core's errors to [`Rejection`]s and back. [`for_each_endpoint!`] lists them once; the
//! daemon's ports and the client's are generated from it.
//!
//! Why it is shaped this way:
//! - **Plain data only.** Every payload is `#[repr(C)]` integers and floats with
//!   explicit `_reserved` words, and derives [`bytemuck::Pod`] and
//!   [`bytemuck::Zeroable`]: the compiler proves there is no padding and that any bytes
//!   are a value. Shared memory is written by other processes (a Python client among
//!   them), so there are no Rust `enum`s, `bool`s, `char`s or references on the wire.
//! - **Structure here, meaning in the planner.** `decode` checks only what the wire
//!   can get wrong: the version, reserved words, codes, counts within the arrays, ids
//!   that are grasp ids. Whether the object, the grasps or the constraints make sense is
//!   the planner's to say, through the same checks it runs offline
//!   ([`inhand_policies::PlanRequest::check`] and its siblings), so a daemon and
//!   `inhand --offline` refuse the same things. A client turns a rejection back into the
//!   planner's error ([`Refusal`]) by running that check on what it asked, so it prints
//!   the offline planner's sentence.
//! - **Stable names.** Each type carries a versioned `#[type_name("inhand.X.vN")]` that
//!   iceoryx2 compares with size and alignment when a service is opened, so a client
//!   in another language can open the same services; [`SCHEMA_VERSION`] travels in
//!   every request and a daemon refuses other versions with
//!   [`status::UNSUPPORTED_VERSION`].
//! - **Fixed capacities** ([`MAX_EXCLUDED`], [`MAX_CANDIDATES`], ...) as constants; a
//!   count beyond one is answered with [`status::CAPACITY_EXCEEDED`] naming the field,
//!   never truncated.
//! - **One place opens services**: [`services`] holds every service's name and
//!   settings, used by daemon and client alike.
//!
//! Dependencies: `iceoryx2` (the transport the payloads are for), `bytemuck` (the
//! compile-time proof that payloads are plain data), `inhand-policies` (the core types
//! and checks), `thiserror` (errors).

#![warn(missing_docs)]

mod codes;
pub mod contract;
pub mod decode;
pub mod endpoint;
mod header;
pub mod layout;
pub mod policies;
mod rejection;
pub mod sample;
pub mod services;
pub mod settings;
pub mod updates;

pub use codes::*;
pub use contract::{Call, Endpoint, Runs};
pub use decode::check_header;
pub use endpoint::classify::{ClassifyEndpoint, Cylinder, WireClassifyRequest, WireClassifyResponse};
pub use endpoint::classify_cloud::{
    ClassifyCloudEndpoint, CloudClassification, WireClassifyCloudRequest, WireClassifyCloudResponse,
};
pub use endpoint::demonstration::{
    DemonstrationCall, DemonstrationEndpoint, DemonstrationQuery, WireDemonstrationRequest,
    WireDemonstrationResponse,
};
pub use endpoint::demonstrations::{
    DEMONSTRATION_CELLS, Demonstrations, DemonstrationsEndpoint, WireDemonstrationsRequest,
    WireDemonstrationsResponse,
};
pub use endpoint::fleet::{FleetEndpoint, FleetPeer, WireFleetPeer, WireFleetResponse, write_robot_name};
pub use endpoint::import::{
    DecodedImport, ImportCell, ImportEndpoint, WireImportRequest, WireImportResponse, cell_of, check_import,
    import_request,
};
pub use endpoint::imports::{
    ImportedOrigin, Imports, ImportsEndpoint, WireImportedOrigin, WireImportsResponse,
};
pub use endpoint::model::{
    Catalog, CatalogClass, CatalogGrasp, CatalogObject, ContractError, ModelEndpoint, ModelExport,
    ModelSource, NAME_BYTES, WireModelResponse,
};
pub use endpoint::outcome::{OutcomeEndpoint, ReportedOutcome, WireOutcomeRequest, WireOutcomeResponse};
pub use endpoint::outcome_stream::{
    MAX_STREAM_BATCH, OutcomeStreamEndpoint, StreamBatch, WireOutcomeStreamRequest,
    WireOutcomeStreamResponse, WireStreamedOutcome,
};
pub use endpoint::plan::{
    Alternatives, PlanCall, PlanEndpoint, PlanQuery, Policy, WirePlan, WirePlanRequest, WirePlanResponse,
};
pub use endpoint::posed_alternatives::{
    PosedAlternatives, PosedAlternativesCall, PosedAlternativesEndpoint, WirePosedAlternativesRequest,
    WirePosedAlternativesResponse,
};
pub use endpoint::posed_plan::{
    PosedCall, PosedPlanEndpoint, PosedQuery, PosedRoute, WirePosedPlan, WirePosedPlanRequest,
    WirePosedPlanResponse,
};
pub use endpoint::rank::{
    RankEndpoint, RankQuery, Ranking, WireCandidate, WireRankRequest, WireRankResponse, WireRanked,
};
pub use endpoint::stats::{StatsEndpoint, WireInfoRequest, WirePercentiles, WireStatsResponse};
pub use endpoint::{EndpointInfo, kind};
pub use header::{RequestHeader, ResponseHeader, WireRequest, WireResponse, type_name};
pub use policies::{
    POLICIES_SUFFIX, PlanLookupError, PoliciesLayout, PoliciesStamp, PolicyTables, TablesImage,
    WirePoliciesHeader,
};
pub use rejection::{BadResponse, ImportFault, Refusal, Rejection};
pub use sample::zeroed;
pub use updates::{MODEL_UPDATES_BUFFER, MODEL_UPDATES_SUFFIX, WireModelUpdate};
