//! # inhand-client: the client of `inhandd`, for hand controllers
//!
//! One dependency gives a controller everything it needs: [`Client`] and, in the
//! [`prelude`], the grasp and object ids, outcomes, candidates, plans and errors.
//!
//! ```no_run
//! use inhand_client::prelude::*;
//! let mut client = Client::connect("inhand")?;
//! // Names resolve against the daemon's own catalog: no hard-coded ObjectId(8).
//! let can = client.object("can")?;
//! let (start, pour) = (client.grasp("9")?, client.grasp("prismatic-2-finger")?);
//! let plan = client.plan(&PlanRequest::new(can, start, pour))?.value;
//! for grasp in plan.grasps() {
//!     println!("next grasp {grasp}");
//! }
//! client.report(Outcome { object: can, from: start, to: pour, success: true })?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Why it is shaped this way:
//! - **The controller library only.** It links iceoryx2, the wire contract, the
//!   planning core's types and `thiserror`: no CLI, plotting, histograms or daemon, so
//!   a controller builds in a fraction of the time the whole workspace takes.
//! - **Typed, blocking calls** (plan, replan, alternatives, demonstrated walks, rank,
//!   classify, report, demonstrate, stats, model) with a timeout each, answers
//!   matched to requests by sequence number, and ports rebuilt after the daemon
//!   restarts. Answers are fixed-size `Copy` values, so a controller's loop does not
//!   allocate. [`Client::call`] reaches any endpoint of the contract the same way.
//! - **Ids that cannot be wrong.** [`GraspId`](prelude::GraspId)s are made only for
//!   ids 1-33, so an out-of-range id cannot reach the daemon; names are resolved by the
//!   planner's own rules against the daemon's catalog.
//! - **Plans without a round trip.** [`Policies`] reads the daemon's policy tables
//!   where the daemon published them, in shared memory: the plan a controller asks
//!   for each time its grasp changes is a walk of a few lookups, no request.
//! - **Outcomes at simulation speed.** [`OutcomeStream`] sends outcomes in batches
//!   with several in flight and learns which are logged and folded from a watermark
//!   ([`OutcomeStream::acked_through`]): a simulation farm or an executor replaying
//!   its trials is not held to one sync per outcome. The window is bounded and a full
//!   one is said ([`StreamError::WindowFull`]), never dropped.
//! - **Refusals in the planner's words.** When the daemon refuses a request, the
//!   client runs the planner's check on what it asked and returns that error
//!   ([`CallError::Refused`]): the same sentence, naming the field and the value, that
//!   `inhand --offline` prints.
//!
//! Why it is this small: a controller pulls in only iceoryx2, the wire contract
//! (`inhand-schemas`), the planner without its default features (`inhand-policies`)
//! and `thiserror` for the error types. A controller crate depending on
//! `inhand-client` alone builds from a clean target directory in 49 s against 99 s
//! before this layout (77 crates against 174; debug, 2-core machine, medians of 3,
//! both in one run; the README's "The client library" has the table).

#![warn(missing_docs)]

mod answer;
mod client;
mod error;
mod options;
mod policies;
mod ports;
mod stream;
mod updates;

pub use answer::Answer;
pub use client::Client;
pub use error::{CallError, ConnectError};
pub use inhand_schemas::WireModelUpdate;
pub use options::{ClientOptions, DEFAULT_SLOT_WAIT, DEFAULT_TIMEOUT, PortOpening, WaitMode};
pub use policies::{Policies, REFRESH_EVERY};
pub use ports::{Port, Ports, Reach};
pub use stream::{OutcomeStream, StreamError, StreamOptions};
pub use updates::ModelUpdates;

/// What a controller needs, in one `use`.
pub mod prelude {
    pub use crate::{
        Answer, CallError, Client, ClientOptions, ConnectError, OutcomeStream, Policies, StreamError,
        StreamOptions, WaitMode,
    };
    pub use inhand_policies::{
        ActionLibrary, ActionSequence, Candidate, CatalogSize, Classification, ClassifyError, CloudError,
        CylinderFit, DemonstrationError, FitMethod, FoldError, GraspId, GraspIdError, MAX_CLOUD_POINTS,
        MergeMethod, ObjectId, Outcome, Plan, PlanError, PlanRequest, PosedError, PosedRequest, PosedState,
        RankError, RankRequest, RankedCandidate, Step, UnknownGrasp, UnknownObject, grasp_id,
    };
    pub use inhand_schemas::{
        Alternatives, BadResponse, Catalog, CloudClassification, Demonstrations, FleetPeer, ImportFault,
        ImportedOrigin, Imports, ModelExport, PosedAlternatives, PosedRoute, Ranking, Refusal, Rejection,
        ReportedOutcome, WireImportRequest, WireImportResponse, WireStatsResponse, import_request,
    };
}
