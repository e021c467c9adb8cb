//! Why the daemon could not start or run, named after what failed.

use std::path::PathBuf;

/// Why the daemon could not start or run.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// The state directory could not be opened, read or written.
    #[error(transparent)]
    Storage(#[from] inhand_state::StoreError),
    /// The prior file could not be read or parsed.
    #[error("prior file {path}: {message}")]
    Prior {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The pose file could not be read or parsed.
    #[error("pose file {path}: {message}")]
    Poses {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The hand profile is unknown, unreadable or invalid.
    #[error("hand {hand}: {message}")]
    Hand {
        /// As configured (`planner.hand` or `--hand`).
        hand: String,
        /// What failed.
        message: String,
    },
    /// The planner could not be built from the configuration.
    #[error("planner: {0}")]
    Planner(#[from] inhand_policies::PlannerBuildError),
    /// The planner's taxonomy or objects do not fit the wire contract.
    #[error("the planner does not fit the wire contract: {0}")]
    Contract(#[from] inhand_schemas::ContractError),
    /// The learned counts in the state directory do not fit this planner.
    #[error("restoring the learned {what} from the state directory: entry {index}: {message}")]
    Restore {
        /// Trial counts or demonstration counts.
        what: &'static str,
        /// Position of the entry refused.
        index: usize,
        /// Why.
        message: String,
    },
    /// An export could not be imported.
    #[error("--import {path}: {message}")]
    Import {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// The request thread could not be pinned to the configured CPU.
    #[error("serving.cpu = {cpu}: cannot pin the request thread to that CPU (this machine has {cores})")]
    Cpu {
        /// The CPU configured.
        cpu: usize,
        /// How many this machine has.
        cores: usize,
    },
    /// The request thread may not run at the configured real-time priority.
    #[error(
        "serving.priority = {priority}: the request thread may not use SCHED_FIFO ({error}): this process {} and its RLIMIT_RTPRIO is {rtprio}; give it the right (CAP_SYS_NICE, or an RLIMIT_RTPRIO of at least {priority}: under systemd LimitRTPRIO={priority} with RestrictRealtime=no) or leave serving.priority unset",
        if *.sys_nice { "has CAP_SYS_NICE" } else { "has no CAP_SYS_NICE" }
    )]
    Priority {
        /// The priority configured.
        priority: u8,
        /// What the system said.
        error: String,
        /// Whether the process holds CAP_SYS_NICE.
        sys_nice: bool,
        /// Its RLIMIT_RTPRIO (`unlimited` or a number).
        rtprio: String,
    },
    /// The daemon's memory could not be locked.
    #[error(
        "serving.lock_memory = true: {why}; give it the right (CAP_IPC_LOCK, or an unlimited RLIMIT_MEMLOCK: under systemd LimitMEMLOCK=infinity) or leave serving.lock_memory false"
    )]
    LockMemory {
        /// Why not.
        why: String,
    },
    /// Another daemon already serves the prefix; checked before the state is touched.
    #[error(
        "prefix {prefix} is already served by {}: stop it first, or give this daemon another --service-prefix",
        if *.pid == 0 { "a process iceoryx2 does not name (another program, or another inhand version)".to_string() } else { format!("process {pid}") }
    )]
    PrefixServed {
        /// The prefix.
        prefix: String,
        /// The serving process (0 when it is not an inhand daemon iceoryx2 names).
        pid: u32,
    },
    /// iceoryx2 failed, or a thread could not be started.
    #[error("transport: {what}: {detail}")]
    Transport {
        /// What was being done.
        what: &'static str,
        /// The transport's error.
        detail: String,
    },
}

/// A transport error of `what`, for `map_err`.
pub(crate) fn transport<E: std::fmt::Debug>(what: &'static str) -> impl FnOnce(E) -> DaemonError {
    move |detail| DaemonError::Transport {
        what,
        detail: format!("{detail:?}"),
    }
}
