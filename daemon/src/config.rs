//! The daemon's configuration: parsed from TOML (unknown keys rejected), then
//! validated (ranges written so that NaN fails), then built into [`DaemonConfig`].
//!
//! Every key, with its default:
//!
//! ```toml
//! service_prefix = "inhand"   # services are <prefix>/plan, <prefix>/rank, ...
//! state_dir = "..."           # default $XDG_STATE_HOME/inhand/<prefix> or ~/.local/state/inhand/<prefix>
//!
//! [planner]
//! horizon = 9                 # most transitions in a plan, 1-32
//! prior_weight = 10.0         # ha: the prior's weight in imaginary attempts, (0, 1e9]
//! policy_prior_weight = 30.0  # h: the weight of the Algorithm 1 policy that human
//!                             # demonstrations update, in imaginary demonstrations, (0, 1e9]
//! simple_p = 0.8              # p of an "a" transition, [0, 1]
//! complex_p = 0.2             # p of an "h" transition, [0, simple_p]
//! # prior_file = "my_prior.txt"   # an expert table instead of the shipped one
//! # poses_file = "poses.toml" # pose classes per object class instead of the shipped
//!                             # policies/data/poses.toml (`inhand` names poses by the
//!                             # shipped file, and refuses a daemon with others)
//! # hand = "shadow"           # the hand planned for: a shipped profile (shadow, the
//!                             # default; allegro; `inhand hands`) or a profile file
//!
//! [serving]
//! mode = "adaptive"           # "spin" | "event" | "adaptive"
//! spin_window_us = 2000       # adaptive: spin this long after the last query, 0-1000000
//! idle_wake_ms = 50           # longest sleep between housekeeping rounds, 1-10000
//! max_clients = 32            # client ports per service, 1-1024
//! max_active_requests = 4     # requests in flight per client and service, 1-64
//! cleanup_interval_ms = 1000  # how often dead clients' slots are reclaimed, 10-600000
//! # cpu = 1                   # pin the request thread to this CPU (for spin mode), 0-1023
//! policy_tables = true        # publish every generation's policy tables on <prefix>/policies,
//!                             # for clients' in-place plan views (about 1 MB per sample)
//! posed_tasks = 64            # posed plan tasks (grasp and pose) kept solved, 1-4096:
//!                             # each takes 11 x 33 x (states + 1) bytes (288 KB for an
//!                             # object of 792 states), made at start; a task not kept is
//!                             # solved on its query (under 1 ms at 792 states)
//!
//! [learner]
//! queue_capacity = 1024       # outcome events waiting to be folded, 1-1000000
//! max_batch = 256             # events folded before one re-solve and publish, 1-65536
//!
//! [storage]
//! durability = "fsync"        # "fsync": acknowledged events survive a power cut;
//!                             # "os": they survive a crash or kill -9 of the daemon, but
//!                             # the last events may be lost on power loss
//! snapshot_every = 10000      # events between snapshots of the learned counts, 1-100000000
//!
//! [log]
//! summary_interval_s = 60     # periodic summary line; 0 = off, up to 86400
//! ```

use serde::Deserialize;
use std::path::PathBuf;
use std::time::Duration;

/// How the request loop waits for work.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ServingMode {
    /// Busy-poll: lowest latency, one core at 100%.
    Spin,
    /// Sleep until a client's notification.
    Event,
    /// Spin for `spin_window` after the last query, then sleep (answering events does
    /// not extend it: their answers wait for the learner, which wakes the thread).
    Adaptive,
}

impl std::fmt::Display for ServingMode {
    /// The configuration's spelling: `spin`, `event` or `adaptive`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ServingMode::Spin => "spin",
            ServingMode::Event => "event",
            ServingMode::Adaptive => "adaptive",
        })
    }
}

impl ServingMode {
    /// The wire code.
    pub fn code(self) -> u32 {
        match self {
            ServingMode::Spin => inhand_schemas::serving_mode::SPIN,
            ServingMode::Event => inhand_schemas::serving_mode::EVENT,
            ServingMode::Adaptive => inhand_schemas::serving_mode::ADAPTIVE,
        }
    }
}

/// A validated configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct DaemonConfig {
    /// Service name prefix.
    pub service_prefix: String,
    /// Where durable state lives.
    pub state_dir: PathBuf,
    /// Planner settings.
    pub planner: inhand_policies::PlannerConfig,
    /// An expert table file, instead of the shipped prior.
    pub prior_file: Option<PathBuf>,
    /// A pose file, instead of the shipped pose classes.
    pub poses_file: Option<PathBuf>,
    /// The hand planned for: a shipped profile's name or a profile file (`None`: the
    /// Shadow hand).
    pub hand: Option<String>,
    /// Serving mode.
    pub mode: ServingMode,
    /// Adaptive mode's spin window.
    pub spin_window: Duration,
    /// Longest sleep between housekeeping rounds.
    pub idle_wake: Duration,
    /// Service limits.
    pub services: inhand_schemas::services::ServiceSettings,
    /// Dead-client cleanup period.
    pub cleanup_interval: Duration,
    /// The CPU the request thread is pinned to, if any.
    pub cpu: Option<usize>,
    /// Learner queue capacity.
    pub queue_capacity: usize,
    /// Events per fold batch.
    pub max_batch: usize,
    /// Summary line period; `None` = off.
    pub summary_interval: Option<Duration>,
    /// When an outcome counts as stored.
    pub durability: inhand_state::Durability,
    /// Events between snapshots.
    pub snapshot_every: u64,
    /// Publish every generation's policy tables on `P/policies`.
    pub policy_tables: bool,
    /// Posed plan tasks kept solved.
    pub posed_tasks: usize,
    /// Start despite a damaged log or snapshot, moving the damaged files aside.
    pub salvage: bool,
    /// Other robots' exports to merge in at start (`--import`).
    pub imports: Vec<PathBuf>,
}

impl Default for DaemonConfig {
    fn default() -> Self {
        DaemonConfig::from_toml("").expect("the defaults are valid")
    }
}

/// Why a configuration was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// Not TOML of the documented shape (unknown keys included).
    #[error("config: {0}")]
    Syntax(String),
    /// A value is out of range.
    #[error("config: {key} = {value} is outside {range}")]
    Range {
        /// The key, e.g. `planner.horizon`.
        key: &'static str,
        /// The value given.
        value: String,
        /// The allowed range.
        range: &'static str,
    },
    /// The service prefix is not usable.
    #[error("config: service_prefix '{0}' must be 1-200 characters of letters, digits and -_./")]
    Prefix(String),
    /// No state directory given and no home to put one in.
    #[error("config: no state_dir given and neither XDG_STATE_HOME nor HOME is set")]
    NoStateDir,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawConfig {
    service_prefix: Option<String>,
    state_dir: Option<PathBuf>,
    #[serde(default)]
    planner: RawPlanner,
    #[serde(default)]
    serving: RawServing,
    #[serde(default)]
    learner: RawLearner,
    #[serde(default)]
    storage: RawStorage,
    #[serde(default)]
    log: RawLog,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawStorage {
    durability: Option<inhand_state::Durability>,
    snapshot_every: Option<i64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawPlanner {
    horizon: Option<i64>,
    prior_weight: Option<f64>,
    policy_prior_weight: Option<f64>,
    simple_p: Option<f64>,
    complex_p: Option<f64>,
    prior_file: Option<PathBuf>,
    poses_file: Option<PathBuf>,
    hand: Option<String>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawServing {
    mode: Option<ServingMode>,
    spin_window_us: Option<i64>,
    idle_wake_ms: Option<i64>,
    max_clients: Option<i64>,
    max_active_requests: Option<i64>,
    cleanup_interval_ms: Option<i64>,
    cpu: Option<i64>,
    policy_tables: Option<bool>,
    posed_tasks: Option<i64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawLearner {
    queue_capacity: Option<i64>,
    max_batch: Option<i64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawLog {
    summary_interval_s: Option<i64>,
}

fn int(
    key: &'static str,
    value: Option<i64>,
    default: i64,
    lo: i64,
    hi: i64,
    range: &'static str,
) -> Result<u64, ConfigError> {
    let v = value.unwrap_or(default);
    if (lo..=hi).contains(&v) {
        Ok(v as u64)
    } else {
        Err(ConfigError::Range {
            key,
            value: v.to_string(),
            range,
        })
    }
}

/// The default state directory of the daemon serving `prefix`:
/// `$XDG_STATE_HOME/inhand/<prefix>`, else `~/.local/state/inhand/<prefix>`, so
/// daemons on different prefixes (a demo beside the robot's) never share state.
///
/// ```
/// // SAFETY of the test: no other thread reads the environment here.
/// unsafe { std::env::set_var("XDG_STATE_HOME", "/var/lib/robot") };
/// let dir = inhand_daemon::default_state_dir("demo").unwrap();
/// assert_eq!(dir, std::path::PathBuf::from("/var/lib/robot/inhand/demo"));
/// let odd = inhand_daemon::default_state_dir("../x").unwrap();
/// assert_eq!(odd, std::path::PathBuf::from("/var/lib/robot/inhand/..%2Fx"));
/// ```
pub fn default_state_dir(prefix: &str) -> Option<PathBuf> {
    let non_empty = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    let base = non_empty("XDG_STATE_HOME")
        .map(|d| d.join("inhand"))
        .or_else(|| non_empty("HOME").map(|h| h.join(".local/state/inhand")))?;
    // Before state was per prefix, the default prefix's state lived in `inhand/` itself.
    if prefix == inhand_schemas::services::DEFAULT_PREFIX && base.join("ORIGIN").is_file() {
        return Some(base);
    }
    Some(base.join(prefix_component(prefix)))
}

/// A prefix as one path component: `/` (allowed in prefixes) and `%` escaped, and
/// `.`/`..` spelled out, so no prefix can name a directory outside `inhand/`.
fn prefix_component(prefix: &str) -> String {
    match prefix {
        "." => "%2E".into(),
        ".." => "%2E%2E".into(),
        _ => prefix.replace('%', "%25").replace('/', "%2F"),
    }
}

impl DaemonConfig {
    /// Parses and validates a TOML configuration (empty text = all defaults).
    ///
    /// ```
    /// let config = inhand_daemon::DaemonConfig::from_toml("[planner]\nhorizon = 5\n").unwrap();
    /// assert_eq!(config.planner.horizon, 5);
    /// assert!(inhand_daemon::DaemonConfig::from_toml("[planner]\nprior_weight = nan\n").is_err());
    /// assert!(inhand_daemon::DaemonConfig::from_toml("colour = 1\n").is_err());
    /// ```
    pub fn from_toml(text: &str) -> Result<DaemonConfig, ConfigError> {
        let raw: RawConfig =
            toml::from_str(text).map_err(|e| ConfigError::Syntax(e.to_string().trim_end().to_string()))?;
        let service_prefix = raw
            .service_prefix
            .unwrap_or_else(|| inhand_schemas::services::DEFAULT_PREFIX.into());
        if inhand_schemas::services::validate_prefix(&service_prefix).is_err() {
            return Err(ConfigError::Prefix(service_prefix));
        }
        let state_dir = match raw.state_dir {
            Some(d) => d,
            None => default_state_dir(&service_prefix).ok_or(ConfigError::NoStateDir)?,
        };
        let p = &raw.planner;
        let horizon = int(
            "planner.horizon",
            p.horizon,
            9,
            1,
            inhand_policies::MAX_HORIZON as i64,
            "1-32",
        )? as usize;
        let prior_weight = p.prior_weight.unwrap_or(inhand_policies::DEFAULT_PRIOR_WEIGHT);
        if !(prior_weight > 0.0 && prior_weight <= 1e9) {
            return Err(ConfigError::Range {
                key: "planner.prior_weight",
                value: prior_weight.to_string(),
                range: "(0, 1e9]",
            });
        }
        let policy_prior_weight = p
            .policy_prior_weight
            .unwrap_or(inhand_policies::DEFAULT_POLICY_PRIOR_WEIGHT);
        if !(policy_prior_weight > 0.0 && policy_prior_weight <= 1e9) {
            return Err(ConfigError::Range {
                key: "planner.policy_prior_weight",
                value: policy_prior_weight.to_string(),
                range: "(0, 1e9]",
            });
        }
        let simple = p.simple_p.unwrap_or(0.8);
        if !(0.0..=1.0).contains(&simple) {
            return Err(ConfigError::Range {
                key: "planner.simple_p",
                value: simple.to_string(),
                range: "[0, 1]",
            });
        }
        let complex = p.complex_p.unwrap_or(0.2);
        if !(0.0 <= complex && complex <= simple) {
            return Err(ConfigError::Range {
                key: "planner.complex_p",
                value: complex.to_string(),
                range: "[0, simple_p]",
            });
        }
        let s = &raw.serving;
        let services = inhand_schemas::services::ServiceSettings {
            max_clients: int("serving.max_clients", s.max_clients, 32, 1, 1024, "1-1024")? as usize,
            max_active_requests_per_client: int(
                "serving.max_active_requests",
                s.max_active_requests,
                4,
                1,
                64,
                "1-64",
            )? as usize,
        };
        let summary = int(
            "log.summary_interval_s",
            raw.log.summary_interval_s,
            60,
            0,
            86_400,
            "0-86400",
        )?;
        Ok(DaemonConfig {
            service_prefix,
            state_dir,
            planner: inhand_policies::PlannerConfig {
                horizon,
                prior_weight,
                probabilities: inhand_policies::CategoryProbabilities { simple, complex },
                policy_prior_weight,
            },
            prior_file: raw.planner.prior_file,
            poses_file: raw.planner.poses_file,
            hand: raw.planner.hand,
            mode: s.mode.unwrap_or(ServingMode::Adaptive),
            spin_window: Duration::from_micros(int(
                "serving.spin_window_us",
                s.spin_window_us,
                2000,
                0,
                1_000_000,
                "0-1000000",
            )?),
            idle_wake: Duration::from_millis(int(
                "serving.idle_wake_ms",
                s.idle_wake_ms,
                50,
                1,
                10_000,
                "1-10000",
            )?),
            services,
            cleanup_interval: Duration::from_millis(int(
                "serving.cleanup_interval_ms",
                s.cleanup_interval_ms,
                1000,
                10,
                600_000,
                "10-600000",
            )?),
            cpu: s
                .cpu
                .map(|c| int("serving.cpu", Some(c), 0, 0, 1023, "0-1023"))
                .transpose()?
                .map(|c| c as usize),
            queue_capacity: int(
                "learner.queue_capacity",
                raw.learner.queue_capacity,
                1024,
                1,
                1_000_000,
                "1-1000000",
            )? as usize,
            max_batch: int(
                "learner.max_batch",
                raw.learner.max_batch,
                256,
                1,
                65_536,
                "1-65536",
            )? as usize,
            summary_interval: (summary > 0).then(|| Duration::from_secs(summary)),
            durability: raw.storage.durability.unwrap_or(inhand_state::Durability::Fsync),
            snapshot_every: int(
                "storage.snapshot_every",
                raw.storage.snapshot_every,
                10_000,
                1,
                100_000_000,
                "1-100000000",
            )?,
            policy_tables: s.policy_tables.unwrap_or(true),
            posed_tasks: int("serving.posed_tasks", s.posed_tasks, 64, 1, 4096, "1-4096")? as usize,
            salvage: false,
            imports: Vec::new(),
        })
    }
}
