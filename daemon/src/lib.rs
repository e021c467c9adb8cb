//! # inhand-daemon: `inhandd`, the shared-memory planner daemon
//!
//! `main.rs` is glue (flags, the configuration file, signals); the daemon is here, one
//! job per module:
//! [`bootstrap`](run) (open the state, build the planner, recover, import, open the
//! ports, start the learner, serve, stop), `serve` (the request loop over ports
//! generated from the contract's endpoint list), `events` (event tickets, the queue to
//! the learner and the requests waiting for acks), [`handlers`] (the answers, free of
//! the transport), `learner` (the learner thread), `worker` (the thread that
//! answers the queries taking milliseconds, posed alternatives and cloud fits, off the
//! request thread), `syncer` (its sync thread), `policy_tables` (publishing each generation's
//! tables in shared memory),
//! [`Generation`] (what queries are answered from), [`Shutdown`] and [`DaemonError`].
//!
//! Why it is shaped this way:
//! - **One request thread, one learner thread.** The request thread answers every
//!   service from an immutable [`Generation`] of the planner (policies precomputed),
//!   so queries never wait for learning. The learner owns the only mutable planner: it
//!   folds events from a bounded channel (robot outcomes into the transition model,
//!   human demonstrations into the demonstrated policy), re-solves the affected
//!   objects and publishes a new generation by atomic swap (`arc-swap`). With
//!   `fsync`, a sync thread makes each batch durable while the learner folds it.
//! - **The hot path does only its work.** Ports, scratch space, histograms and result
//!   buffers are made before the loop; a query copies the request out of shared
//!   memory, validates it, answers in place in shared memory, and records a counter
//!   and a latency. No allocation, no lock of ours, nothing logged above trace.
//! - **Nothing is dropped silently.** A full learner queue answers "busy, retry"; an
//!   event is acknowledged only once the learner logged and folded it, with the
//!   generation that includes it.
//! - **Dependencies point down.** The daemon links the planning core, the wire
//!   contract and durable state; nothing links the daemon but its binary and the
//!   benchmarks. Imports inside it point one way too: the learner and the request loop
//!   share the event and generation types and know nothing of each other.
//! - **Testable.** [`run`] takes its shutdown trigger as an argument (mini-redis
//!   style), so tests and the binary stop it the same way.
//!
//! Dependencies: `iceoryx2` (the transport), `arc-swap` (publishing generations),
//! `crossbeam-channel` (the bounded event queue), `hdrhistogram` (latency
//! percentiles), `tracing` (logs), `signal-hook` (SIGINT/SIGTERM), `core_affinity`
//! (pinning the request thread), `serde`/`toml` (the configuration), `serde_json`
//! (reading exports to import), `clap` (flags), `rand` (none of its own: the state
//! crate makes origin ids), `thiserror` (errors).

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
mod log_limit;
mod maintenance;
mod pending;
mod policy_tables;
mod ports;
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
