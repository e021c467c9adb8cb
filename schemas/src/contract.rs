//! What every endpoint of the contract is ([`Endpoint`]: its service name, payloads,
//! request kinds) and how a client calls one ([`Call`]), apart from the endpoints
//! themselves, so each endpoint module depends on this one and nothing depends back.

use crate::header::{WireRequest, WireResponse};
use crate::layout::TypeLayout;
use crate::rejection::{BadResponse, Refusal, Rejection};
use crate::settings::{ServiceSettings, Wake};
use inhand_policies::CatalogSize;

/// Which thread serves an endpoint: the group of the endpoint list
/// ([`for_each_endpoint!`](crate::for_each_endpoint)) it is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Runs {
    /// The daemon's request thread answers at once, in microseconds, allocating
    /// nothing (what it cannot answer so, it hands to the worker and answers when the
    /// worker is done).
    RequestThread,
    /// The request thread judges the event and hands it to the learner; the answer
    /// comes once the learner has logged and folded it.
    Learner,
    /// The daemon's worker thread: searches that take milliseconds (posed plans not
    /// prepared yet, posed alternatives).
    Worker,
    /// The daemon's maintenance thread: long or rare jobs (cloud fits, model and
    /// demonstration exports, imports), so no search or plan waits behind them.
    Maintenance,
    /// `inhand-bridge`, beside the daemon.
    Bridge,
}

impl Runs {
    /// The event service a client notifies after sending to this thread (`None`: the
    /// bridge, which polls). Request-thread and learner endpoints share the request
    /// thread's, which a client of a spinning daemon does not notify.
    pub fn wake(self) -> Option<Wake> {
        match self {
            Runs::RequestThread | Runs::Learner => Some(Wake::Server),
            Runs::Worker => Some(Wake::Worker),
            Runs::Maintenance => Some(Wake::Maintenance),
            Runs::Bridge => None,
        }
    }

    /// Its name in `schemas/layout.json` (other languages' clients read it there).
    pub fn slug(self) -> &'static str {
        match self {
            Runs::RequestThread => "request-thread",
            Runs::Learner => "learner",
            Runs::Worker => "worker",
            Runs::Maintenance => "maintenance",
            Runs::Bridge => "bridge",
        }
    }

    /// How PROTOCOL.md names it.
    pub fn describe(self) -> &'static str {
        match self {
            Runs::RequestThread => "request thread",
            Runs::Learner => "request thread, then the learner",
            Runs::Worker => "worker thread",
            Runs::Maintenance => "maintenance thread",
            Runs::Bridge => "`inhand-bridge`",
        }
    }
}

/// A request/response endpoint of the contract.
pub trait Endpoint {
    /// The request payload.
    type Request: WireRequest;
    /// The response payload.
    type Response: WireResponse;
    /// Appended to the prefix: `P/<SUFFIX>`.
    const SUFFIX: &'static str;
    /// The kind its requests are counted as in the daemon's statistics (a wire code,
    /// below [`MAX_KINDS`](crate::MAX_KINDS)).
    const KIND: u32;
    /// That kind's name, as `inhand stats` prints it.
    const NAME: &'static str;
    /// Further kinds its requests may be counted as (plans with alternatives count as
    /// `alternatives`).
    const OTHER_KINDS: &'static [(u32, &'static str)] = &[];
    /// In-flight requests per client this endpoint allows, given the daemon's setting.
    fn active_requests(settings: ServiceSettings) -> usize {
        settings.max_active_requests_per_client
    }
    /// Client ports the service takes, given the daemon's setting.
    fn max_clients(settings: ServiceSettings) -> usize {
        settings.max_clients
    }
    /// The layouts of the payloads this endpoint's module defines (its request and
    /// response, and the types they nest), listed beside the types
    /// ([`wire_layout!`](crate::wire_layout)): what PROTOCOL.md and `layout.json` are
    /// written from.
    fn layouts() -> Vec<TypeLayout>;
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
