//! `inhandd`: the inhand planner daemon.

use clap::Parser;
use inhand_daemon::{
    ConfigError, ConfigLayer, DaemonConfig, PlannerLayer, ServingLayer, ServingMode, Shutdown, run,
};
use std::path::PathBuf;
use std::process::ExitCode;

/// Keeps per-object grasp-sequence policies in memory and answers plan, rank,
/// classify and outcome requests over iceoryx2 shared memory.
#[derive(Parser, Debug)]
#[command(name = "inhandd", version = VERSION.as_str(), about, max_term_width = 100)]
struct Args {
    /// TOML configuration (every key is documented in `inhandd --help-config`).
    /// Without it, /etc/inhand/inhandd.toml and then $XDG_CONFIG_HOME/inhand/inhandd.toml
    /// (~/.config/inhand/inhandd.toml) are read if present, the later file's keys
    /// replacing the earlier's; flags replace both.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Where durable state lives (overrides the config's state_dir). Default: one
    /// directory per prefix, $XDG_STATE_HOME/inhand/<prefix> (or
    /// ~/.local/state/inhand/<prefix>), so a demo on its own prefix never writes into
    /// the robot's state.
    #[arg(long, value_name = "DIR")]
    state_dir: Option<PathBuf>,
    /// Service name prefix, so several daemons can coexist (overrides the config's).
    #[arg(long, value_name = "PREFIX")]
    service_prefix: Option<String>,
    /// Serving mode (overrides the config's): spin, event or adaptive.
    #[arg(long, value_name = "MODE")]
    mode: Option<String>,
    /// Start even if the log or the snapshots are damaged: damaged log segments are
    /// moved aside as *.damaged and what precedes the damage is kept.
    #[arg(long)]
    salvage: bool,
    /// Merge another robot's `inhand export-model --json` into this state at start
    /// (counts add; the same export twice adds nothing); repeatable.
    #[arg(long, value_name = "FILE")]
    import: Vec<PathBuf>,
    /// The hand planned for (overrides the config's planner.hand): a shipped profile
    /// (shadow, the default; allegro; see `inhand hands`) or a profile file.
    #[arg(long, value_name = "NAME|FILE")]
    hand: Option<String>,
    /// Print the documented configuration with its defaults and exit.
    #[arg(long)]
    help_config: bool,
}

/// `--version`: the release and the wire schema it serves.
static VERSION: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| {
    format!(
        "{} (wire schema {})",
        env!("CARGO_PKG_VERSION"),
        inhand_schemas::SCHEMA_VERSION
    )
});

/// Counts allocations on the request path for `inhand stats`.
#[global_allocator]
static ALLOCATOR: inhand_daemon::CountingAllocator = inhand_daemon::CountingAllocator;

const CONFIG_DOC: &str = include_str!("config.rs");

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(a) => a,
        Err(e)
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
            ) =>
        {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            let text = e.render().to_string();
            let line = text
                .lines()
                .next()
                .unwrap_or("invalid arguments")
                .trim_start_matches("error: ")
                .to_string();
            eprintln!("inhandd: {line}");
            return ExitCode::from(2);
        }
    };
    if args.help_config {
        // The documented keys are the //! block of config.rs between ```toml fences.
        let toml: Vec<&str> = CONFIG_DOC
            .lines()
            .skip_while(|l| !l.contains("```toml"))
            .skip(1)
            .take_while(|l| !l.contains("```"))
            .map(|l| l.trim_start_matches("//!").strip_prefix(' ').unwrap_or(""))
            .collect();
        println!("{}", toml.join("\n"));
        return ExitCode::SUCCESS;
    }
    // iceoryx2 logs on its own; keep it to errors unless IOX2_LOG_LEVEL says otherwise.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    if let Err(e) = init_logging() {
        eprintln!("inhandd: {e}");
        return ExitCode::from(2);
    }
    let config = match configuration(&args) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("inhandd: {e}");
            return ExitCode::from(2);
        }
    };
    let shutdown = Shutdown::new();
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        if let Err(e) = signal_hook::flag::register(signal, shutdown.flag()) {
            eprintln!("inhandd: cannot handle signal {signal}: {e}");
            return ExitCode::from(1);
        }
    }
    match run(&config, &shutdown) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("inhandd: {e}");
            ExitCode::from(exit_code(&e))
        }
    }
}

/// 4 for durable state that cannot be recovered as it is (damage, a state directory
/// another process holds, one that is unsafe), as `inhand` exits on state errors; 1
/// otherwise.
fn exit_code(error: &inhand_daemon::DaemonError) -> u8 {
    use inhand_state::StoreError;
    match error {
        inhand_daemon::DaemonError::Storage(
            StoreError::DamagedLog { .. }
            | StoreError::Corrupt { .. }
            | StoreError::Unrecoverable { .. }
            | StoreError::Catalog { .. },
        ) => 4,
        _ => 1,
    }
}

/// Logs to stderr at `$INHAND_LOG` (an env filter, `info` by default), as text or, with
/// `INHAND_LOG_FORMAT=json`, one JSON object per line (fields flattened beside
/// `timestamp`, `level`, `target` and `message`) for a log collector.
fn init_logging() -> Result<(), LogFormatError> {
    let filter = tracing_subscriber::EnvFilter::try_from_env("INHAND_LOG").unwrap_or_else(|_| "info".into());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    match std::env::var("INHAND_LOG_FORMAT").unwrap_or_default().as_str() {
        "" | "text" => builder
            .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
            .init(),
        "json" => builder.json().flatten_event(true).init(),
        other => return Err(LogFormatError(other.to_string())),
    }
    Ok(())
}

/// `INHAND_LOG_FORMAT` names no format.
#[derive(Debug, thiserror::Error)]
#[error("INHAND_LOG_FORMAT={0}: expected text or json")]
struct LogFormatError(String);

/// Where the configuration is looked for without `--config`, in the order read:
/// `/etc/inhand/inhandd.toml`, then `$XDG_CONFIG_HOME/inhand/inhandd.toml` (or
/// `~/.config/inhand/inhandd.toml`); a later file's keys replace an earlier one's.
fn config_search_path(env: impl Fn(&str) -> Option<std::ffi::OsString>) -> Vec<PathBuf> {
    let mut paths = vec![PathBuf::from("/etc/inhand/inhandd.toml")];
    let user = env("XDG_CONFIG_HOME")
        .filter(|d| !d.is_empty())
        .map(PathBuf::from)
        .or_else(|| {
            env("HOME")
                .filter(|h| !h.is_empty())
                .map(|h| PathBuf::from(h).join(".config"))
        });
    if let Some(dir) = user {
        paths.push(dir.join("inhand").join("inhandd.toml"));
    }
    paths
}

/// Why the configuration could not be read.
#[derive(Debug, thiserror::Error)]
enum ConfigurationError {
    /// A file could not be read.
    #[error("--config {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file's keys or values were refused.
    #[error("{path}: {source}")]
    File {
        /// The file.
        path: PathBuf,
        /// What was refused.
        source: ConfigError,
    },
    /// The environment's or the flags' values, or the merged configuration, were
    /// refused.
    #[error(transparent)]
    Refused(#[from] ConfigError),
}

/// The configuration's layers in order (the files, the environment, the flags), each
/// parsed on its own, then merged, validated and built.
fn configuration(args: &Args) -> Result<DaemonConfig, ConfigurationError> {
    let sources = match &args.config {
        Some(path) => vec![path.clone()],
        None => config_search_path(|key| std::env::var_os(key))
            .into_iter()
            .filter(|p| p.is_file())
            .collect(),
    };
    let mut layers = Vec::new();
    for path in &sources {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigurationError::Read {
            path: path.clone(),
            source,
        })?;
        let file = |source| ConfigurationError::File {
            path: path.clone(),
            source,
        };
        // Judged as written, so TOML's line numbers are the file's, and on its own, so
        // an error names its file (a state_dir may come from a later layer).
        let layer = ConfigLayer::from_toml(&text).map_err(file)?;
        match DaemonConfig::from_layers([layer.clone()]) {
            Ok(_) | Err(ConfigError::NoStateDir) => layers.push(layer),
            Err(e) => return Err(file(e)),
        }
    }
    if !sources.is_empty() {
        tracing::info!(files = %sources.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "), "configuration read");
    }
    layers.push(ConfigLayer::from_env(std::env::vars())?);
    layers.push(flags(args)?);
    let mut config = DaemonConfig::from_layers(layers)?;
    config.salvage = args.salvage;
    config.imports = args.import.clone();
    Ok(config)
}

/// The flags' layer.
fn flags(args: &Args) -> Result<ConfigLayer, ConfigError> {
    let mode = args
        .mode
        .as_deref()
        .map(|m| m.parse::<ServingMode>().map_err(ConfigError::Mode))
        .transpose()?;
    Ok(ConfigLayer {
        service_prefix: args.service_prefix.clone(),
        state_dir: args.state_dir.clone(),
        planner: PlannerLayer {
            hand: args.hand.clone(),
            ..Default::default()
        },
        serving: ServingLayer {
            mode,
            ..Default::default()
        },
        ..Default::default()
    })
}
