//! # inhand-daemon: `inhandd`, the shared-memory planner daemon
//!
//! Why it is shaped this way:
//! - **One request thread, one learner thread.** The request thread answers every
//!   service from an immutable [`Snapshot`] of the planner (policies precomputed), so
//!   queries never wait for learning. The learner owns the only mutable planner: it
//!   folds events from a bounded channel (robot outcomes into the transition model,
//!   human demonstrations into the demonstrated policy), re-solves the affected
//!   objects and publishes a new generation by atomic swap (`arc-swap`).
//! - **The hot path does only its work.** Ports, scratch space, histograms and result
//!   buffers are made before the loop; a query copies the request out of shared
//!   memory, validates it, answers in place in shared memory, and records a counter
//!   and a latency. No allocation, no lock of ours, nothing logged above trace.
//! - **Nothing is dropped silently.** A full learner queue answers "busy, retry"; an
//!   event is acknowledged only once the learner logged and folded it, with the
//!   generation that includes it.
//! - **Testable.** [`run`] takes its shutdown trigger as an argument (mini-redis
//!   style), so tests and the binary stop it the same way.

mod alloc;
mod config;
mod learner;
mod server;
mod stats;

pub use alloc::{CountingAllocator, handling_allocations, transport_allocations};
pub use config::{ConfigError, DaemonConfig, ServingMode, default_state_dir};
pub use server::{
    DaemonError, RunSummary, Shutdown, Snapshot, answer_classify, answer_plan, answer_rank,
    header as response_header, run,
};
