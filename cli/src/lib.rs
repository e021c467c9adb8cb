//! # inhand-cli: the `inhand` command
//!
//! The library part holds what the `inhand` binary and the benchmark harness
//! (`inhand-bench`, in `inhand-benches`) share: how a failure is reported and how
//! progress is shown.

#![warn(missing_docs)]

pub mod output;
