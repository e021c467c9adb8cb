//! # inhand-daemon: `inhandd`, the shared-memory planner daemon
//!
//! `main.rs` is glue (flags, the configuration's layers, signals); the daemon is here,
//! one job per module:
//! [`bootstrap`](run) (open the state, build the planner, recover, import, start the
//! threads, serve, stop), `request` (the request thread: its ports and loop over the
//! request-thread and event endpoints of the contract's list, and the requests it
//! holds), `lanes` (the worker and the maintenance thread, each serving its group of
//! the list), [`handlers`] (one file per endpoint, free of the transport), `answer`
//! (what a handler of each thread is given and returns), `pending`, `queue` and
//! `handoff` (what waits, and the channels to the learner and the worker), `learner`
//! (the learner thread, in stages: log, sync, count), `syncer` (its sync thread),
//! `publisher` (re-solving, publishing and answering what waits for a publish),
//! `learning` (starting those two threads), `policy_tables` and
//! `updates` (publishing each generation), `maintenance` (reclaiming dead clients),
//! `realtime` (`serving.priority`, `serving.lock_memory`), [`Generation`] (what
//! queries are answered from), [`Shutdown`] and [`DaemonError`].
//!
//! Why it is shaped this way:
//! - **A request thread that only answers.** It answers the request-thread endpoints
//!   from an immutable [`Generation`] (policies precomputed) in bounded microseconds,
//!   judges events and hands them to the learner, and hands to the worker what a
//!   handler cannot answer so (a posed task not prepared: the worker solves it into a
//!   table the request thread lends it, which comes back solved and stays). The worker
//!   serves the searches that take milliseconds; the maintenance thread the long or
//!   rare jobs (cloud fits, model and demonstration exports, imports), so no search
//!   waits behind an export and no plan behind either.
//! - **Queries never wait for learning, and logging never waits for solving.** The
//!   learner takes events from a bounded channel, logs them (with `fsync`, a sync
//!   thread makes each batch durable) and counts them; the planner that is solved is
//!   `publisher`'s, under one lock: a batch that waits for its answer is re-solved by
//!   the learner while it syncs, an outcome stream's by the publisher thread, once for
//!   everything that came meanwhile, and each new generation is published by atomic
//!   swap (`arc-swap`).
//! - **The hot path does only its work.** Ports, scratch space, histograms, the
//!   pending table and the channels are made before the loop; nothing on the request
//!   thread allocates (counted), locks, logs or blocks.
//! - **Nothing is dropped silently.** A full queue answers "busy, retry"; an event is
//!   acknowledged only once it is logged and folded, with the generation that
//!   includes it (published before the answer, except an outcome stream's).
//! - **Dependencies point down, and so do the files.** The daemon links the planning
//!   core, the wire contract and durable state; its threads and its handlers share
//!   only `answer`'s traits, `events`' messages and the generation, so no file uses one
//!   that uses it back (`tests/tests/structure.rs`).
//! - **Testable.** [`run`] takes its shutdown trigger as an argument (mini-redis
//!   style), so tests and the binary stop it the same way.
//!
//! Dependencies: `iceoryx2` (the transport), `arc-swap` (publishing generations),
//! `crossbeam-channel` (the bounded event, import and hand-off channels),
//! `hdrhistogram` (latency percentiles), `tracing` and `tracing-subscriber` (logs),
//! `sd-notify` (readiness and the watchdog under systemd), `signal-hook`
//! (SIGINT/SIGTERM), `core_affinity` (pinning the request thread), `libc` (real-time
//! scheduling and locked memory), `serde`/`toml` (the configuration), `serde_json`
//! (reading exports to import), `clap` (flags), `thiserror` (errors).

#![warn(missing_docs)]

mod alloc;
mod answer;
mod bootstrap;
mod config;
mod error;
mod events;
mod generation;
pub mod handlers;
mod handoff;
mod lanes;
mod learner;
mod learning;
mod log_limit;
mod maintenance;
mod pending;
mod policy_tables;
mod ports;
mod publisher;
mod queue;
mod realtime;
mod request;
mod shutdown;
mod stats;
mod syncer;
mod systemd;
mod updates;

pub use alloc::{CountingAllocator, handling_allocations, transport_allocations};
pub use bootstrap::{RunSummary, run};
pub use config::{
    ConfigError, ConfigLayer, DaemonConfig, ENV_PREFIX, LearnerLayer, LogLayer, PlannerLayer, ServingLayer,
    ServingMode, StorageLayer, UnknownMode, default_state_dir,
};
pub use error::DaemonError;
pub use generation::Generation;
pub use shutdown::Shutdown;
