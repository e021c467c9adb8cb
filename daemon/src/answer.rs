//! What a handler is, for each kind of thread that serves endpoints, and what each is
//! given: the contract between the daemon's threads (`request`, `lanes`) and the
//! handler files (`handlers/<endpoint>.rs`), below both so neither knows the other.
//!
//! - [`Answer`]: a request-thread query. It answers at once, in microseconds and
//!   without allocating, or hands the request to the worker as its [`Answer::Later`]
//!   (a posed task not prepared yet); the request thread sends the answer once the
//!   worker is done ([`Later::deliver`]).
//! - [`Judge`]: a request-thread event, judged at once and answered once the learner
//!   has logged and folded it.
//! - [`Work`]: a worker or maintenance endpoint, answered on that thread, or later
//!   when what it waits for comes ([`Work::Waiting`]: an import's learner verdict).

use crate::events::{EventKind, ImportJob};
use crate::generation::Generation;
use crate::queue::EventQueue;
use crate::stats::{LaneCounters, Stats};
use arc_swap::ArcSwap;
use crossbeam_channel::Sender;
use inhand_policies::{
    CatalogSize, MAX_ALTERNATIVES, MAX_CANDIDATES, MAX_HORIZON, Plan, PosedTask, PreparedTasks,
    RankedCandidate, Scratch,
};
use inhand_schemas::{Endpoint, GRASPS, Rejection};
use inhand_state::Origin;
use std::convert::Infallible;
use std::sync::Arc;
use std::sync::atomic::AtomicU64;
use std::time::Instant;

/// The request thread's working memory, made once at set-up so no answer allocates.
#[derive(Debug, Clone)]
pub struct Workspace {
    pub(crate) scratch: Scratch,
    pub(crate) alternatives: [Plan; MAX_ALTERNATIVES],
    pub(crate) ranked: [RankedCandidate; MAX_CANDIDATES],
    /// Posed tasks the worker prepared, lent to it to prepare the next.
    pub(crate) prepared: PreparedTasks,
}

impl Workspace {
    /// Working memory for the contract's grasps, horizons, alternatives and candidates,
    /// and room for 4 posed tasks of up to 792 states.
    pub fn new() -> Workspace {
        Workspace::with_posed_tasks(4, 33 * 24)
    }

    /// [`Workspace::new`] keeping up to `posed_tasks` posed tasks of models of up to
    /// `max_states` states (`serving.posed_tasks`).
    pub fn with_posed_tasks(posed_tasks: usize, max_states: usize) -> Workspace {
        Workspace {
            scratch: Scratch::new(GRASPS, MAX_HORIZON),
            alternatives: [Plan::UNREACHABLE; MAX_ALTERNATIVES],
            ranked: [RankedCandidate::EMPTY; MAX_CANDIDATES],
            prepared: PreparedTasks::new(posed_tasks, max_states),
        }
    }
}

impl Default for Workspace {
    fn default() -> Self {
        Workspace::new()
    }
}

/// What the stats answer reports besides the generation and the counters: fixed at
/// start, or read when it answers (nothing is gathered on passes that do not ask).
#[derive(Debug, Clone)]
pub(crate) struct DaemonInfo {
    pub(crate) started: Instant,
    pub(crate) mode: u32,
    pub(crate) queue_capacity: u32,
    pub(crate) catalog_fingerprint: u64,
    /// Events folded so far (the learner counts them).
    pub(crate) folded: Arc<AtomicU64>,
    /// The last sequence number logged (the learner's).
    pub(crate) last_seq: Arc<AtomicU64>,
}

/// What the request thread hands a query's handler.
pub(crate) struct Asked<'a> {
    /// The generation the answer is computed on.
    pub(crate) generation: &'a Arc<Generation>,
    /// The thread's working memory.
    pub(crate) work: &'a mut Workspace,
    /// The daemon's figures.
    pub(crate) info: &'a DaemonInfo,
    /// The learner's queue (its depth).
    pub(crate) queue: &'a EventQueue,
    /// The request thread's counters.
    pub(crate) stats: &'a Stats,
    /// The other threads' counters.
    pub(crate) lanes: &'a [Arc<LaneCounters>],
}

/// What a handler did with a request.
#[derive(Debug)]
pub(crate) enum Reply<L> {
    /// The response is written; count it as this kind.
    Answered(u32),
    /// Not answerable here in bounded time: hand this on; answered once it is done.
    Later(L),
}

/// Request-thread queries: answered at once from a generation, or handed on.
pub(crate) trait Answer: Endpoint + Sized {
    /// What the worker is handed when the request thread cannot answer in bounded
    /// time ([`Infallible`] for an endpoint that always answers at once).
    type Later: Later<Self>;

    /// Fills `out` (its header already set), or returns what to hand the worker.
    ///
    /// # Real-time
    /// No allocation, bounded in microseconds.
    fn answer(request: &Self::Request, cx: &mut Asked<'_>, out: &mut Self::Response) -> Reply<Self::Later>;
}

/// A query the request thread handed to the worker.
pub(crate) trait Later<E: Endpoint>: Send + Sized + 'static {
    /// What the worker hands back (no `Arc` of a generation: the request thread must
    /// never be the one to free one).
    type Done: Send + 'static;
    /// The worker's part (it may take milliseconds).
    fn finish(self, space: &mut LaterSpace) -> Self::Done;
    /// The request thread's part: writes the whole response (its header included)
    /// and keeps what the worker prepared.
    ///
    /// # Real-time
    /// No allocation, no free.
    fn deliver(done: Self::Done, work: &mut Workspace, out: &mut E::Response);
}

impl<E: Endpoint> Later<E> for Infallible {
    type Done = Infallible;
    fn finish(self, _: &mut LaterSpace) -> Infallible {
        match self {}
    }
    fn deliver(done: Infallible, _: &mut Workspace, _: &mut E::Response) {
        match done {}
    }
}

/// The worker's memory for what the request thread hands it: a table for the posed
/// tasks it solves without one of the request thread's (replans, or every table lent).
#[derive(Debug, Clone)]
pub(crate) struct LaterSpace {
    pub(crate) replan: PosedTask,
}

impl LaterSpace {
    /// Room for one task of up to `max_states` states.
    pub(crate) fn new(max_states: usize) -> LaterSpace {
        LaterSpace {
            replan: PosedTask::with_capacity(max_states + 1, MAX_HORIZON),
        }
    }
}

/// Most events one request carries (a stream batch).
pub(crate) const MAX_EVENTS_PER_REQUEST: usize = inhand_schemas::endpoint::outcome_stream::MAX_STREAM_BATCH;

/// Request-thread events: judged at once, answered when the learner took them.
pub(crate) trait Judge: Endpoint {
    /// The event, if the planner accepts it.
    ///
    /// # Real-time
    /// No allocation.
    fn judge(request: &Self::Request, generation: &Generation) -> Result<EventKind, Rejection>;
    /// Whether the events may be acknowledged before the generation the answer names
    /// is published (logged and counted, their re-solve behind a stream's backlog).
    /// False: the answer's generation serves plans that include them when it arrives.
    const PUBLISH_LATER: bool = false;
    /// Every event the request carries, into `out` (cleared first; its capacity is
    /// [`MAX_EVENTS_PER_REQUEST`]): all of them, or the refusal of the first bad one
    /// and none. One event for most endpoints; a stream batch carries up to 64.
    ///
    /// # Real-time
    /// No allocation: `out` is made at set-up with room for every event a request
    /// can carry.
    fn judge_all(
        request: &Self::Request,
        generation: &Generation,
        out: &mut Vec<EventKind>,
    ) -> Result<(), Rejection> {
        out.clear();
        out.push(Self::judge(request, generation)?);
        Ok(())
    }
    /// Writes what the answer reports besides its header.
    fn write_response(queue_depth: u32, taken: Option<&Self::Request>, out: &mut Self::Response);
}

/// What a worker or maintenance thread starts with: what its handlers build their
/// memory from.
#[derive(Clone)]
pub(crate) struct LaneSetup {
    /// The published generations.
    pub(crate) shared: Arc<ArcSwap<Generation>>,
    /// Where imports go (the learner).
    pub(crate) imports: Sender<ImportJob>,
    /// This robot's origin: refused as a source of imports.
    pub(crate) own_origin: Origin,
    /// The catalog imported counts must index.
    pub(crate) catalog_fingerprint: u64,
    /// Its size.
    pub(crate) size: CatalogSize,
}

/// Worker and maintenance endpoints: answered on that thread from a generation, or
/// once what they wait for comes.
pub(crate) trait Work: Endpoint + Sized {
    /// The handler's memory, made when its thread starts.
    type Space;
    /// What a request waits for once handed on ([`Infallible`] when never).
    type Waiting: Waiting<Self>;
    /// The handler allocates nothing: its work is counted with the request thread's
    /// (`hot_path_allocations`).
    const NO_ALLOCATION: bool = false;

    /// Makes the handler's memory (allocates: its thread's set-up).
    fn space(setup: &LaneSetup) -> Self::Space;

    /// Fills `out` (its header already set) and returns the kind to count it as, or
    /// what it waits for.
    fn work(
        request: &Self::Request,
        generation: &Generation,
        space: &mut Self::Space,
        out: &mut Self::Response,
    ) -> Reply<Self::Waiting>;
}

/// A request waiting on its thread for something else (the learner's verdict).
pub(crate) trait Waiting<E: Endpoint>: Sized {
    /// Whether the answer can be written now.
    fn ready(&mut self) -> bool;
    /// Writes it: the generation it names, and the rest of the response.
    fn write(self, out: &mut E::Response) -> u64;
}

impl<E: Endpoint> Waiting<E> for Infallible {
    fn ready(&mut self) -> bool {
        match *self {}
    }
    fn write(self, _: &mut E::Response) -> u64 {
        match self {}
    }
}
