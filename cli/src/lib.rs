//! # inhand-cli: the `inhand` command
//!
//! `main.rs` is glue: it parses the flags ([`args`], clap, with values validated and
//! names resolved while parsing), picks where answers come from ([`backend`]: the
//! daemon, or this process with `--offline`), runs one of the [`commands`] and prints
//! its typed result with [`output`]: the result's JSON document (`Serialize`) with
//! `--json`, its table (`Display`) otherwise. No output is built by re-reading JSON.
//!
//! Why it is shaped this way:
//! - **One command per file**, each returning a typed result, so a command's JSON
//!   field names and its table live together, and both backends print through the
//!   same code.
//! - **Errors say the same thing offline and through the daemon.** Offline, the
//!   planner's error is printed; through the daemon, the client rebuilds that same
//!   error from the daemon's refusal. Either way the line on stderr names the field and
//!   the value, and with `--json` a document `{"error", "field", "exit_code"}` goes to
//!   stdout too.
//! - **Light where it can be.** The benchmark harness is a separate binary
//!   (`inhand-bench`) that `inhand bench` runs; plotting (`--plot`, plotters) is the
//!   default-on feature `plots`.
//!
//! Dependencies: `clap` (flags), `serde`/`serde_json`/`indexmap` (JSON documents in
//! field order), `indicatif` (progress bars), `plotters` (plots, optional), `rand`
//! (seeded experiments), and the workspace's client, state, schemas and policies.

#![warn(missing_docs)]

pub mod args;
pub mod backend;
pub mod candidates;
pub mod commands;
pub mod model_view;
pub mod output;
pub mod values;
