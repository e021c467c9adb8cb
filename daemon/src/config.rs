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
//! pool_strength = 10.0        # k: an object's class pool in imaginary trials, (0, 1e9]:
//!                             # about this many own trials and an object's evidence
//!                             # weighs as much as its class-mates'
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
//!                             # solved by the worker thread on its query (under 1 ms at
//!                             # 792 states), then kept
//! # priority = 50             # run the request thread SCHED_FIFO at this priority,
//!                             # 1-99 (off by default; needs CAP_SYS_NICE or an
//!                             # RLIMIT_RTPRIO that allows it: LimitRTPRIO= under systemd)
//! lock_memory = false         # mlockall the daemon's pages, now and future, with the
//!                             # shared tables touched first (needs CAP_IPC_LOCK or an
//!                             # unlimited RLIMIT_MEMLOCK: LimitMEMLOCK=infinity)
//!
//! [learner]
//! queue_capacity = 1024       # outcome events waiting to be folded, 1-1000000
//! max_batch = 256             # events logged in one write (and one sync), 1-65536
//! max_unpublished_ms = 2      # outcome streams: how long acknowledged batches may wait
//!                             # for their re-solve and publish (plus that re-solve), 0-1000
//!                             # (0: every batch is published before it is acknowledged)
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
//!
//! Layers, each a [`ConfigLayer`] (every key optional), later ones replacing earlier
//! ones key by key: the defaults above, the configuration files, the environment
//! (`INHANDD_<KEY>`, a table's keys as `INHANDD_<TABLE>__<KEY>`:
//! `INHANDD_SERVING__MODE=spin`, `INHANDD_STATE_DIR=/var/lib/inhand`), the flags.
//! Each layer is parsed into its typed form on its own, so an error names where it
//! came from; the merged one is validated once and built.

use serde::Deserialize;
use std::path::PathBuf;
use std::time::Duration;

/// What an environment variable must start with to be a configuration key.
pub const ENV_PREFIX: &str = "INHANDD_";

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

/// A serving mode's name that is none of them.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown serving mode `{0}`, expected one of `spin`, `event`, `adaptive`")]
pub struct UnknownMode(pub String);

impl std::str::FromStr for ServingMode {
    type Err = UnknownMode;
    /// The configuration's spelling.
    fn from_str(text: &str) -> Result<ServingMode, UnknownMode> {
        match text {
            "spin" => Ok(ServingMode::Spin),
            "event" => Ok(ServingMode::Event),
            "adaptive" => Ok(ServingMode::Adaptive),
            _ => Err(UnknownMode(text.to_string())),
        }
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
    /// How long a stream's acknowledged batches may wait for their publish while more
    /// come (zero: never).
    pub max_unpublished: Duration,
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
    /// The request thread's SCHED_FIFO priority, if any.
    pub priority: Option<u8>,
    /// Lock every page of the daemon in memory (mlockall).
    pub lock_memory: bool,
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
    /// An environment variable of the configuration's prefix names no key, or its
    /// value is not one the key takes.
    #[error("config: environment {variable}: {message}")]
    Environment {
        /// The variable, e.g. `INHANDD_SERVING__MODE`.
        variable: String,
        /// What is wrong with it.
        message: String,
    },
    /// `--mode` names no serving mode.
    #[error("--mode {given}: {error}", given = .0.0, error = .0)]
    Mode(UnknownMode),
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

/// Defines a layer table: every key optional, and `over`, which lays one layer over
/// another key by key (nested tables merged the same way).
macro_rules! layer {
    ($(#[$doc:meta])* $name:ident { $($(#[$fdoc:meta])* $field:ident: $t:ty),* $(,)? } $(tables { $($(#[$tdoc:meta])* $table:ident: $tt:ty),* $(,)? })?) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Default, PartialEq, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            $($(#[$fdoc])* pub $field: Option<$t>,)*
            $($($(#[$tdoc])* #[serde(default)] pub $table: $tt,)*)?
        }

        impl $name {
            /// This layer over `below`: its keys where it has them, `below`'s
            /// elsewhere.
            pub fn over(self, below: $name) -> $name {
                $name {
                    $($field: self.$field.or(below.$field),)*
                    $($($table: self.$table.over(below.$table),)*)?
                }
            }
        }
    };
}

layer! {
    /// One layer of the configuration (a file, the environment, the flags): every key
    /// optional, laid over the layers below it with [`ConfigLayer::over`].
    ConfigLayer {
        /// `service_prefix`.
        service_prefix: String,
        /// `state_dir`.
        state_dir: PathBuf,
    }
    tables {
        /// `[planner]`.
        planner: PlannerLayer,
        /// `[serving]`.
        serving: ServingLayer,
        /// `[learner]`.
        learner: LearnerLayer,
        /// `[storage]`.
        storage: StorageLayer,
        /// `[log]`.
        log: LogLayer,
    }
}

layer! {
    /// `[planner]` of a layer.
    PlannerLayer {
        /// `horizon`.
        horizon: i64,
        /// `prior_weight`.
        prior_weight: f64,
        /// `policy_prior_weight`.
        policy_prior_weight: f64,
        /// `pool_strength`.
        pool_strength: f64,
        /// `simple_p`.
        simple_p: f64,
        /// `complex_p`.
        complex_p: f64,
        /// `prior_file`.
        prior_file: PathBuf,
        /// `poses_file`.
        poses_file: PathBuf,
        /// `hand`.
        hand: String,
    }
}

layer! {
    /// `[serving]` of a layer.
    ServingLayer {
        /// `mode`.
        mode: ServingMode,
        /// `spin_window_us`.
        spin_window_us: i64,
        /// `idle_wake_ms`.
        idle_wake_ms: i64,
        /// `max_clients`.
        max_clients: i64,
        /// `max_active_requests`.
        max_active_requests: i64,
        /// `cleanup_interval_ms`.
        cleanup_interval_ms: i64,
        /// `cpu`.
        cpu: i64,
        /// `policy_tables`.
        policy_tables: bool,
        /// `posed_tasks`.
        posed_tasks: i64,
        /// `priority`.
        priority: i64,
        /// `lock_memory`.
        lock_memory: bool,
    }
}

layer! {
    /// `[learner]` of a layer.
    LearnerLayer {
        /// `queue_capacity`.
        queue_capacity: i64,
        /// `max_batch`.
        max_batch: i64,
        /// `max_unpublished_ms`.
        max_unpublished_ms: i64,
    }
}

layer! {
    /// `[storage]` of a layer.
    StorageLayer {
        /// `durability`.
        durability: inhand_state::Durability,
        /// `snapshot_every`.
        snapshot_every: i64,
    }
}

layer! {
    /// `[log]` of a layer.
    LogLayer {
        /// `summary_interval_s`.
        summary_interval_s: i64,
    }
}

impl ConfigLayer {
    /// Parses a TOML layer (unknown keys refused).
    ///
    /// ```
    /// let layer = inhand_daemon::ConfigLayer::from_toml("[serving]\nmode = \"spin\"\n").unwrap();
    /// assert_eq!(layer.serving.mode, Some(inhand_daemon::ServingMode::Spin));
    /// assert!(inhand_daemon::ConfigLayer::from_toml("colour = 1\n").is_err());
    /// ```
    pub fn from_toml(text: &str) -> Result<ConfigLayer, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Syntax(e.to_string().trim_end().to_string()))
    }

    /// The layer of the environment's [`ENV_PREFIX`] variables: `INHANDD_<KEY>` for a
    /// top-level key, `INHANDD_<TABLE>__<KEY>` for a table's (any case). A value is an
    /// integer, a number, `true`/`false` or else a string, then judged by the key's
    /// type; a variable that names no key is refused.
    ///
    /// ```
    /// let vars = [("INHANDD_SERVING__MODE".to_string(), "spin".to_string()), ("INHANDD_PLANNER__HORIZON".into(), "5".into())];
    /// let layer = inhand_daemon::ConfigLayer::from_env(vars).unwrap();
    /// assert_eq!((layer.serving.mode, layer.planner.horizon), (Some(inhand_daemon::ServingMode::Spin), Some(5)));
    /// let bad = [("INHANDD_SERVING__COLOUR".to_string(), "1".to_string())];
    /// assert!(inhand_daemon::ConfigLayer::from_env(bad).unwrap_err().to_string().contains("INHANDD_SERVING__COLOUR"));
    /// ```
    pub fn from_env(vars: impl IntoIterator<Item = (String, String)>) -> Result<ConfigLayer, ConfigError> {
        let mut layer = ConfigLayer::default();
        for (variable, value) in vars {
            let Some(key) = variable.strip_prefix(ENV_PREFIX) else {
                continue;
            };
            let key = key.to_ascii_lowercase();
            let mut table = toml::Table::new();
            match key.split_once("__") {
                Some((section, name)) => {
                    let mut inner = toml::Table::new();
                    inner.insert(name.to_string(), env_value(&value));
                    table.insert(section.to_string(), toml::Value::Table(inner));
                }
                None => {
                    table.insert(key, env_value(&value));
                }
            }
            let one = ConfigLayer::deserialize(toml::Value::Table(table)).map_err(|e| {
                ConfigError::Environment {
                    variable: variable.clone(),
                    message: e.to_string().trim_end().to_string(),
                }
            })?;
            layer = one.over(layer);
        }
        Ok(layer)
    }
}

/// An environment variable's value as the TOML value it reads as.
fn env_value(text: &str) -> toml::Value {
    if let Ok(i) = text.parse::<i64>() {
        toml::Value::Integer(i)
    } else if let Ok(f) = text.parse::<f64>() {
        toml::Value::Float(f)
    } else if let Ok(b) = text.parse::<bool>() {
        toml::Value::Boolean(b)
    } else {
        toml::Value::String(text.to_string())
    }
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

/// A weight in (0, 1e9] (NaN fails).
fn weight(key: &'static str, value: Option<f64>, default: f64) -> Result<f64, ConfigError> {
    let w = value.unwrap_or(default);
    if w > 0.0 && w <= 1e9 {
        Ok(w)
    } else {
        Err(ConfigError::Range {
            key,
            value: w.to_string(),
            range: "(0, 1e9]",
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

/// The planner's settings of a layer, validated.
fn planner(p: &PlannerLayer) -> Result<inhand_policies::PlannerConfig, ConfigError> {
    let horizon = int(
        "planner.horizon",
        p.horizon,
        9,
        1,
        inhand_policies::MAX_HORIZON as i64,
        "1-32",
    )? as usize;
    let prior_weight = weight(
        "planner.prior_weight",
        p.prior_weight,
        inhand_policies::DEFAULT_PRIOR_WEIGHT,
    )?;
    let policy_prior_weight = weight(
        "planner.policy_prior_weight",
        p.policy_prior_weight,
        inhand_policies::DEFAULT_POLICY_PRIOR_WEIGHT,
    )?;
    let pool_strength = weight(
        "planner.pool_strength",
        p.pool_strength,
        inhand_policies::DEFAULT_POOL_STRENGTH,
    )?;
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
    Ok(inhand_policies::PlannerConfig {
        horizon,
        prior_weight,
        probabilities: inhand_policies::CategoryProbabilities { simple, complex },
        policy_prior_weight,
        pool_strength,
    })
}

/// The serving settings of a layer, validated, written into `config`.
fn serving(s: &ServingLayer, config: &mut DaemonConfig) -> Result<(), ConfigError> {
    config.services = inhand_schemas::services::ServiceSettings {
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
    config.mode = s.mode.unwrap_or(ServingMode::Adaptive);
    let us = int(
        "serving.spin_window_us",
        s.spin_window_us,
        2000,
        0,
        1_000_000,
        "0-1000000",
    )?;
    config.spin_window = Duration::from_micros(us);
    let ms = int("serving.idle_wake_ms", s.idle_wake_ms, 50, 1, 10_000, "1-10000")?;
    config.idle_wake = Duration::from_millis(ms);
    let ms = int(
        "serving.cleanup_interval_ms",
        s.cleanup_interval_ms,
        1000,
        10,
        600_000,
        "10-600000",
    )?;
    config.cleanup_interval = Duration::from_millis(ms);
    config.cpu = s
        .cpu
        .map(|c| int("serving.cpu", Some(c), 0, 0, 1023, "0-1023"))
        .transpose()?
        .map(|c| c as usize);
    config.policy_tables = s.policy_tables.unwrap_or(true);
    config.posed_tasks = int("serving.posed_tasks", s.posed_tasks, 64, 1, 4096, "1-4096")? as usize;
    config.priority = s
        .priority
        .map(|p| int("serving.priority", Some(p), 1, 1, 99, "1-99"))
        .transpose()?
        .map(|p| p as u8);
    config.lock_memory = s.lock_memory.unwrap_or(false);
    Ok(())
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
        DaemonConfig::from_layers([ConfigLayer::from_toml(text)?])
    }

    /// Lays `layers` over the defaults in order (each later one's keys replacing the
    /// earlier ones'), then validates and builds the result.
    ///
    /// ```
    /// use inhand_daemon::{ConfigLayer, DaemonConfig, ServingMode};
    /// let file = ConfigLayer::from_toml("[serving]\nmode = \"event\"\nmax_clients = 8\n").unwrap();
    /// let flags = ConfigLayer { serving: inhand_daemon::ServingLayer { mode: Some(ServingMode::Spin), ..Default::default() }, ..Default::default() };
    /// let config = DaemonConfig::from_layers([file, flags]).unwrap();
    /// assert_eq!((config.mode, config.services.max_clients), (ServingMode::Spin, 8));
    /// ```
    pub fn from_layers(layers: impl IntoIterator<Item = ConfigLayer>) -> Result<DaemonConfig, ConfigError> {
        let layer = layers
            .into_iter()
            .fold(ConfigLayer::default(), |below, above| above.over(below));
        let service_prefix = layer
            .service_prefix
            .unwrap_or_else(|| inhand_schemas::services::DEFAULT_PREFIX.into());
        if inhand_schemas::services::validate_prefix(&service_prefix).is_err() {
            return Err(ConfigError::Prefix(service_prefix));
        }
        let state_dir = match layer.state_dir {
            Some(d) => d,
            None => default_state_dir(&service_prefix).ok_or(ConfigError::NoStateDir)?,
        };
        let summary = int(
            "log.summary_interval_s",
            layer.log.summary_interval_s,
            60,
            0,
            86_400,
            "0-86400",
        )?;
        let mut config = DaemonConfig {
            service_prefix,
            state_dir,
            planner: planner(&layer.planner)?,
            prior_file: layer.planner.prior_file,
            poses_file: layer.planner.poses_file,
            hand: layer.planner.hand,
            mode: ServingMode::Adaptive,
            spin_window: Duration::ZERO,
            idle_wake: Duration::ZERO,
            services: Default::default(),
            cleanup_interval: Duration::ZERO,
            cpu: None,
            queue_capacity: int(
                "learner.queue_capacity",
                layer.learner.queue_capacity,
                1024,
                1,
                1_000_000,
                "1-1000000",
            )? as usize,
            max_batch: int(
                "learner.max_batch",
                layer.learner.max_batch,
                256,
                1,
                65_536,
                "1-65536",
            )? as usize,
            max_unpublished: Duration::from_millis(int(
                "learner.max_unpublished_ms",
                layer.learner.max_unpublished_ms,
                2,
                0,
                1000,
                "0-1000",
            )?),
            summary_interval: (summary > 0).then(|| Duration::from_secs(summary)),
            durability: layer
                .storage
                .durability
                .unwrap_or(inhand_state::Durability::Fsync),
            snapshot_every: int(
                "storage.snapshot_every",
                layer.storage.snapshot_every,
                10_000,
                1,
                100_000_000,
                "1-100000000",
            )?,
            policy_tables: true,
            posed_tasks: 0,
            priority: None,
            lock_memory: false,
            salvage: false,
            imports: Vec::new(),
        };
        serving(&layer.serving, &mut config)?;
        Ok(config)
    }
}
