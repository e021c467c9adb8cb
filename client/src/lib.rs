//! # inhand-client: the `inhand` command and its library
//!
//! The command is glue: arguments are parsed by clap into typed values (grasp ids
//! and object classes are resolved while parsing, so a bad value fails with the
//! flag's name), then handed to [`inhand_policies::Planner`], then rendered as a
//! table or as one JSON document. In this version every query runs in-process
//! (`--offline`); talking to `inhandd` over shared memory arrives with the daemon.
//!
//! The JSON shapes built in [`report`] are a contract other tools rely on.

pub mod report;
