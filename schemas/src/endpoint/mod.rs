//! The endpoints of the contract, one module each (its payloads, the daemon's
//! structural decoding and response writing, the client's request filling and response
//! reading, the mapping between the core's errors and [`Rejection`](crate::Rejection)s),
//! and [`for_each_endpoint!`](crate::for_each_endpoint), the one list of them.
//!
//! The list says, once, which endpoints exist and which thread serves each. Everything
//! that walks endpoints is made from it: these modules' declarations, the request
//! [`kind`]s and their names, the description [`all`] (which writes PROTOCOL.md's
//! service table, `schemas/layout.json` and through it the Python package's endpoint
//! table), the daemon's ports, pending requests and handler modules on every thread,
//! and the client's ports and wake-ups. A new endpoint is a module here, one line in
//! the list, a handler file in the daemon, and its client methods.
//!
//! Nothing in an endpoint module refers back here: the traits are in
//! [`contract`](crate::contract), the shared checks in [`decode`](crate::decode).

use crate::contract::{Endpoint, Runs};
use crate::settings::ServiceSettings;

/// Calls `$m!` with every endpoint, grouped by the thread that serves it
/// ([`Runs`]): the request thread's queries (`request`), its events answered once the
/// learner took them (`events`), the worker's (`worker`), the maintenance thread's
/// (`maintenance`) and the bridge's (`bridge`). Each entry is the endpoint's field
/// name (its module here, its handler module in the daemon, its port in a client), a
/// type-style name, and the endpoint type.
///
/// ```
/// macro_rules! names {
///     ($($group:ident { $($f:ident $F:ident $t:ty),* $(,)? })*) => {
///         [$($(stringify!($f)),*),*]
///     };
/// }
/// let all = inhand_schemas::for_each_endpoint!(names);
/// assert_eq!(all[0], "plan");
/// assert_eq!(all.len(), 15);
/// ```
#[macro_export]
macro_rules! for_each_endpoint {
    ($m:ident) => {
        $m! {
            request {
                plan Plan $crate::endpoint::plan::PlanEndpoint,
                posed_plan PosedPlan $crate::endpoint::posed_plan::PosedPlanEndpoint,
                rank Rank $crate::endpoint::rank::RankEndpoint,
                classify Classify $crate::endpoint::classify::ClassifyEndpoint,
                stats Stats $crate::endpoint::stats::StatsEndpoint,
                imports Imports $crate::endpoint::imports::ImportsEndpoint,
            }
            events {
                outcome Outcome $crate::endpoint::outcome::OutcomeEndpoint,
                demonstration Demonstration $crate::endpoint::demonstration::DemonstrationEndpoint,
                outcome_stream OutcomeStream $crate::endpoint::outcome_stream::OutcomeStreamEndpoint,
            }
            worker {
                posed_alternatives PosedAlternatives $crate::endpoint::posed_alternatives::PosedAlternativesEndpoint,
            }
            maintenance {
                classify_cloud ClassifyCloud $crate::endpoint::classify_cloud::ClassifyCloudEndpoint,
                demonstrations Demonstrations $crate::endpoint::demonstrations::DemonstrationsEndpoint,
                model Model $crate::endpoint::model::ModelEndpoint,
                import Import $crate::endpoint::import::ImportEndpoint,
            }
            bridge {
                fleet Fleet $crate::endpoint::fleet::FleetEndpoint,
            }
        }
    };
}

/// One module per endpoint, named by its field.
macro_rules! declare_modules {
    ($($group:ident { $($f:ident $F:ident $t:ty),* $(,)? })*) => {
        $($(pub mod $f;)*)*
    };
}
crate::for_each_endpoint!(declare_modules);

/// An endpoint as PROTOCOL.md and other languages' clients see it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EndpointInfo {
    /// Its field name in the list (`posed_plan`).
    pub field: &'static str,
    /// Its service name after the prefix (`posed-plan`).
    pub suffix: &'static str,
    /// The thread that serves it.
    pub runs: Runs,
    /// The request's iceoryx2 type name.
    pub request: &'static str,
    /// The response's iceoryx2 type name.
    pub response: &'static str,
    /// Its request kind and that kind's name.
    pub kind: (u32, &'static str),
    /// Further kinds it is counted as.
    pub other_kinds: &'static [(u32, &'static str)],
    /// Requests in flight per client under the default settings.
    pub active_requests: usize,
    /// Whether that follows `serving.max_active_requests`.
    pub active_follows_setting: bool,
    /// Client ports under the default settings.
    pub max_clients: usize,
    /// Whether that follows `serving.max_clients`.
    pub clients_follow_setting: bool,
}

impl EndpointInfo {
    fn of<E: Endpoint>(field: &'static str, runs: Runs) -> EndpointInfo {
        let settings = ServiceSettings::default();
        // Another setting than the default moves an endpoint that follows it.
        let other = ServiceSettings {
            max_clients: settings.max_clients + 1,
            max_active_requests_per_client: settings.max_active_requests_per_client + 1,
        };
        EndpointInfo {
            field,
            suffix: E::SUFFIX,
            runs,
            request: crate::header::type_name::<E::Request>(),
            response: crate::header::type_name::<E::Response>(),
            kind: (E::KIND, E::NAME),
            other_kinds: E::OTHER_KINDS,
            active_requests: E::active_requests(settings),
            active_follows_setting: E::active_requests(other) != E::active_requests(settings),
            max_clients: E::max_clients(settings),
            clients_follow_setting: E::max_clients(other) != E::max_clients(settings),
        }
    }
}

macro_rules! describe {
    (request { $($r:ident $R:ident $rt:ty),* $(,)? }
     events { $($e:ident $E:ident $et:ty),* $(,)? }
     worker { $($w:ident $W:ident $wt:ty),* $(,)? }
     maintenance { $($m:ident $M:ident $mt:ty),* $(,)? }
     bridge { $($b:ident $B:ident $bt:ty),* $(,)? }) => {
        /// Every endpoint, in the list's order.
        ///
        /// ```
        /// use inhand_schemas::{Runs, endpoint};
        /// let plan = endpoint::all()[0];
        /// assert_eq!((plan.suffix, plan.runs, plan.request), ("plan", Runs::RequestThread, "inhand.PlanRequest.v1"));
        /// ```
        pub fn all() -> [EndpointInfo; ENDPOINT_COUNT] {
            [
                $(EndpointInfo::of::<$rt>(stringify!($r), Runs::RequestThread),)*
                $(EndpointInfo::of::<$et>(stringify!($e), Runs::Learner),)*
                $(EndpointInfo::of::<$wt>(stringify!($w), Runs::Worker),)*
                $(EndpointInfo::of::<$mt>(stringify!($m), Runs::Maintenance),)*
                $(EndpointInfo::of::<$bt>(stringify!($b), Runs::Bridge),)*
            ]
        }

        /// The layout of every payload of the contract, each once: the headers, each
        /// endpoint's in the list's order, the policy tables' header and the model
        /// update.
        pub fn layouts() -> Vec<crate::layout::TypeLayout> {
            let mut all = crate::header::layouts();
            let lists = [
                $(<$rt as Endpoint>::layouts(),)*
                $(<$et as Endpoint>::layouts(),)*
                $(<$wt as Endpoint>::layouts(),)*
                $(<$mt as Endpoint>::layouts(),)*
                $(<$bt as Endpoint>::layouts(),)*
                crate::policies::layouts(),
                crate::updates::layouts(),
            ];
            for layout in lists.into_iter().flatten() {
                if !all.iter().any(|l| l.type_name == layout.type_name) {
                    all.push(layout);
                }
            }
            all
        }

        /// How many endpoints the list has.
        pub const ENDPOINT_COUNT: usize = [$(stringify!($r),)* $(stringify!($e),)* $(stringify!($w),)* $(stringify!($m),)* $(stringify!($b),)*].len();

        /// Every kind a request is counted as, with its name, in the list's order.
        const KINDS: &[&[(u32, &str)]] = &[
            $(&[(<$rt as Endpoint>::KIND, <$rt as Endpoint>::NAME)], <$rt as Endpoint>::OTHER_KINDS,)*
            $(&[(<$et as Endpoint>::KIND, <$et as Endpoint>::NAME)], <$et as Endpoint>::OTHER_KINDS,)*
            $(&[(<$wt as Endpoint>::KIND, <$wt as Endpoint>::NAME)], <$wt as Endpoint>::OTHER_KINDS,)*
            $(&[(<$mt as Endpoint>::KIND, <$mt as Endpoint>::NAME)], <$mt as Endpoint>::OTHER_KINDS,)*
            $(&[(<$bt as Endpoint>::KIND, <$bt as Endpoint>::NAME)], <$bt as Endpoint>::OTHER_KINDS,)*
        ];
    };
}
crate::for_each_endpoint!(describe);

/// Request kinds, as the daemon's statistics count them: each endpoint's own
/// ([`Endpoint::KIND`], [`Endpoint::OTHER_KINDS`]), gathered from the endpoint list.
pub mod kind {
    use super::KINDS;
    use crate::contract::Endpoint;

    /// A plan (no alternatives).
    pub const PLAN: u32 = <super::plan::PlanEndpoint as Endpoint>::KIND;
    /// A plan request with alternatives > 0.
    pub const ALTERNATIVES: u32 = super::plan::ALTERNATIVES_KIND;
    /// A ranking.
    pub const RANK: u32 = <super::rank::RankEndpoint as Endpoint>::KIND;
    /// A classification.
    pub const CLASSIFY: u32 = <super::classify::ClassifyEndpoint as Endpoint>::KIND;
    /// An outcome event.
    pub const OUTCOME: u32 = <super::outcome::OutcomeEndpoint as Endpoint>::KIND;
    /// Statistics.
    pub const STATS: u32 = <super::stats::StatsEndpoint as Endpoint>::KIND;
    /// A model export.
    pub const MODEL: u32 = <super::model::ModelEndpoint as Endpoint>::KIND;
    /// A demonstration event.
    pub const DEMONSTRATION: u32 = <super::demonstration::DemonstrationEndpoint as Endpoint>::KIND;
    /// An export of an object's demonstration counts.
    pub const DEMONSTRATIONS: u32 = <super::demonstrations::DemonstrationsEndpoint as Endpoint>::KIND;
    /// Another robot's counts merged at run time.
    pub const IMPORT: u32 = <super::import::ImportEndpoint as Endpoint>::KIND;
    /// The list of origins imported.
    pub const IMPORTS: u32 = <super::imports::ImportsEndpoint as Endpoint>::KIND;
    /// A plan over the augmented model (grasp and pose).
    pub const POSED_PLAN: u32 = <super::posed_plan::PosedPlanEndpoint as Endpoint>::KIND;
    /// The fleet as a bridge sees it (served and counted by the bridge; the daemon's
    /// count stays 0).
    pub const FLEET: u32 = <super::fleet::FleetEndpoint as Endpoint>::KIND;
    /// The k best posed sequences.
    pub const POSED_ALTERNATIVES: u32 =
        <super::posed_alternatives::PosedAlternativesEndpoint as Endpoint>::KIND;
    /// A cloud's cylinder fit and class.
    pub const CLASSIFY_CLOUD: u32 = <super::classify_cloud::ClassifyCloudEndpoint as Endpoint>::KIND;

    /// Kinds in use: one past the largest code of the list.
    pub const COUNT: usize = {
        let mut count = 0;
        let mut i = 0;
        while i < KINDS.len() {
            let mut j = 0;
            while j < KINDS[i].len() {
                let code = KINDS[i][j].0 as usize;
                if code + 1 > count {
                    count = code + 1;
                }
                j += 1;
            }
            i += 1;
        }
        count
    };
    const _: () = assert!(
        COUNT <= crate::MAX_KINDS,
        "an endpoint's kind does not fit the statistics' arrays (MAX_KINDS)"
    );

    /// The name of kind `code`, `unknown-kind` for a code no endpoint counts.
    ///
    /// ```
    /// use inhand_schemas::kind;
    /// assert_eq!((kind::name(kind::PLAN), kind::name(kind::ALTERNATIVES)), ("plan", "alternatives"));
    /// assert_eq!(kind::name(99), "unknown-kind");
    /// ```
    pub fn name(code: u32) -> &'static str {
        KINDS
            .iter()
            .flat_map(|kinds| kinds.iter())
            .find(|(k, _)| *k == code)
            .map_or("unknown-kind", |(_, name)| name)
    }

    /// Every kind with its name, by code.
    pub fn all() -> impl Iterator<Item = (u32, &'static str)> {
        (0..COUNT as u32).map(|code| (code, name(code)))
    }
}
