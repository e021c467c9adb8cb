//! The endpoints of the contract, one module each: its payloads, the daemon's
//! structural decoding and response writing, the client's request filling and
//! response reading, and the mapping between the core's errors and [`Rejection`]s.
//!
//! [`for_each_endpoint!`](crate::for_each_endpoint) is the one list of them: the
//! daemon's ports and the client's are generated from it, so a new endpoint is a new
//! module here and one line there.

pub mod classify;
pub mod classify_cloud;
pub mod demonstration;
pub mod demonstrations;
pub mod fleet;
pub mod import;
pub mod imports;
pub mod model;
pub mod outcome;
pub mod plan;
pub mod posed;
pub mod posed_alternatives;
pub mod rank;
pub mod stats;

use crate::header::{WireRequest, WireResponse};
use crate::rejection::{BadResponse, Refusal, Rejection};
use crate::services::ServiceSettings;
use inhand_policies::CatalogSize;

/// A request/response endpoint of the contract.
pub trait Endpoint {
    /// The request payload.
    type Request: WireRequest;
    /// The response payload.
    type Response: WireResponse;
    /// Appended to the prefix: `P/<SUFFIX>`.
    const SUFFIX: &'static str;
    /// The [`kind`](crate::kind) its requests are counted as (plans with alternatives
    /// count as [`kind::ALTERNATIVES`](crate::kind::ALTERNATIVES)).
    const KIND: u32;
    /// In-flight requests per client this endpoint allows, given the daemon's setting.
    fn active_requests(settings: ServiceSettings) -> usize {
        settings.max_active_requests_per_client
    }
    /// Client ports the service takes, given the daemon's setting.
    fn max_clients(settings: ServiceSettings) -> usize {
        settings.max_clients
    }
}

/// How a client asks an endpoint and reads its answer.
pub trait Call: Endpoint {
    /// What the caller gives.
    type Args<'a>: Copy;
    /// What the caller gets.
    type Output;
    /// Answered only once the learner has logged (and, in `fsync` mode, synced) the
    /// event: hundreds of microseconds, so a client sleeps at once instead of first
    /// spinning for an answer that cannot come that soon.
    const AFTER_THE_LOG: bool = false;
    /// Refuses, before anything is sent, what the request cannot carry (a list longer
    /// than its array), in the core's words.
    fn precheck(_args: &Self::Args<'_>, _size: CatalogSize) -> Result<(), Refusal> {
        Ok(())
    }
    /// Writes the request's fields (the client writes the header).
    ///
    /// # Real-time
    /// No allocation.
    fn fill(args: &Self::Args<'_>, request: &mut Self::Request);
    /// Reads an OK response, checking every field the daemon wrote.
    fn read(args: &Self::Args<'_>, response: &Self::Response) -> Result<Self::Output, BadResponse>;
    /// The daemon's refusal in the core's words: the planner's check, run again on
    /// what was asked against the daemon's catalog size, when it names the same field.
    fn refusal(args: &Self::Args<'_>, rejection: Rejection, size: CatalogSize) -> Refusal;
}

/// Calls `$m!` with every endpoint the request thread serves: the query endpoints,
/// answered at once, and the event endpoints, answered once the learner took the
/// event. ([`import::ImportEndpoint`], [`posed_alternatives::PosedAlternativesEndpoint`]
/// and [`classify_cloud::ClassifyCloudEndpoint`] are served by threads of their own
/// and called through client ports opened on first use.) Each entry is the field
/// name its port goes by, a type-style name, and the endpoint type.
///
/// ```
/// macro_rules! names {
///     (queries { $($q:ident $Q:ident $qt:ty),* $(,)? } events { $($e:ident $E:ident $et:ty),* $(,)? }) => {
///         [$(stringify!($q)),*, $(stringify!($e)),*]
///     };
/// }
/// let all = inhand_schemas::for_each_endpoint!(names);
/// assert_eq!(all, ["plan", "posed_plan", "rank", "classify", "demonstrations", "stats", "model", "imports", "outcome", "demonstration"]);
/// ```
#[macro_export]
macro_rules! for_each_endpoint {
    ($m:ident) => {
        $m! {
            queries {
                plan Plan $crate::endpoint::plan::PlanEndpoint,
                posed_plan PosedPlan $crate::endpoint::posed::PosedPlanEndpoint,
                rank Rank $crate::endpoint::rank::RankEndpoint,
                classify Classify $crate::endpoint::classify::ClassifyEndpoint,
                demonstrations Demonstrations $crate::endpoint::demonstrations::DemonstrationsEndpoint,
                stats Stats $crate::endpoint::stats::StatsEndpoint,
                model Model $crate::endpoint::model::ModelEndpoint,
                imports Imports $crate::endpoint::imports::ImportsEndpoint,
            }
            events {
                outcome Outcome $crate::endpoint::outcome::OutcomeEndpoint,
                demonstration Demonstration $crate::endpoint::demonstration::DemonstrationEndpoint,
            }
        }
    };
}

/// Checks the request header: the schema version and the reserved word.
///
/// # Real-time
/// No allocation.
pub fn check_header(h: &crate::RequestHeader) -> Result<(), Rejection> {
    use crate::codes::{SCHEMA_VERSION, field, status};
    if h.version != SCHEMA_VERSION {
        return Err(Rejection {
            status: status::UNSUPPORTED_VERSION,
            field: field::VERSION,
            index: 0,
        });
    }
    if h._reserved != 0 {
        return Err(Rejection::invalid(field::RESERVED, 0));
    }
    Ok(())
}

/// A u32 object index off the wire (structure only: whether the catalog has it is the
/// planner's to say).
pub(crate) fn object(value: u32) -> Result<inhand_policies::ObjectId, Rejection> {
    u8::try_from(value)
        .map(inhand_policies::ObjectId)
        .map_err(|_| Rejection::invalid(crate::codes::field::OBJECT, 0))
}

/// Reads the excluded transitions and avoided grasps of a plan or posed plan request
/// (their counts already checked against the arrays), each entry a grasp id or the
/// entry's field invalid.
///
/// # Real-time
/// No allocation.
pub(crate) fn read_grasp_lists(
    wire_excluded: &[[u32; 2]],
    wire_avoided: &[u32],
    excluded: &mut [(inhand_policies::GraspId, inhand_policies::GraspId)],
    avoided: &mut [inhand_policies::GraspId],
) -> Result<(), Rejection> {
    use crate::codes::field;
    for (i, ([a, b], slot)) in wire_excluded.iter().zip(excluded).enumerate() {
        *slot = (grasp(*a, field::EXCLUDED, i)?, grasp(*b, field::EXCLUDED, i)?);
    }
    for (i, (g, slot)) in wire_avoided.iter().zip(avoided).enumerate() {
        *slot = grasp(*g, field::AVOIDED, i)?;
    }
    Ok(())
}

/// A u32 grasp id off the wire: 1 to 33, or the field at `index` is invalid.
pub(crate) fn grasp(value: u32, field: u32, index: usize) -> Result<inhand_policies::GraspId, Rejection> {
    inhand_policies::GraspId::try_from(value).map_err(|_| Rejection::invalid(field, index))
}
