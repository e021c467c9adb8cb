//! # inhand-client: the client of `inhandd`, and the `inhand` command
//!
//! Why it is shaped this way:
//! - [`Planner`] is what a hand controller links: typed, blocking calls (plan, replan,
//!   alternatives, demonstrated walks, rank, classify, report, demonstrate, stats)
//!   with a timeout each, answers matched
//!   to requests by sequence number, and ports rebuilt after the daemon restarts.
//!   Answers are fixed-size `Copy` values, so a controller's loop does not allocate.
//! - The `inhand` command is glue over the same library (daemon mode) or over
//!   `inhand-policies` (`--offline`); its JSON documents are built in [`report`], one
//!   function per command, so the contract's field names live in one place.

mod connection;

pub use connection::{
    Alternatives, Answer, CallError, Classified, ClientOptions, ConnectError, DEFAULT_TIMEOUT,
    Demonstrations, ModelExport, PlanQuery, Planner, Ranked, Ranking, WaitMode,
};
