//! Workspace-level tests live in `tests/tests/`; `src/bin/load_client.rs` is a client
//! process they start, and [`harness`] starts and stops real `inhandd` processes.

#![warn(missing_docs)]

pub mod harness;
