//! `inhandd`: the inhand planner daemon.

use clap::Parser;
use inhand_daemon::{ConfigError, DaemonConfig, Shutdown, run};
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
    let mut overrides = String::new();
    if let Some(p) = &args.service_prefix {
        overrides.push_str(&format!("service_prefix = {}\n", toml_string(p)));
    }
    if let Some(d) = &args.state_dir {
        overrides.push_str(&format!("state_dir = {}\n", toml_string(&d.to_string_lossy())));
    }
    let sources = match &args.config {
        Some(path) => vec![path.clone()],
        None => config_search_path(|key| std::env::var_os(key))
            .into_iter()
            .filter(|p| p.is_file())
            .collect(),
    };
    // Each file is judged on its own, so an error names its file; then the later
    // files' keys replace the earlier ones', and the flags replace both.
    let mut layered = toml::Table::new();
    for path in &sources {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("inhandd: --config {}: {e}", path.display());
                return ExitCode::from(2);
            }
        };
        // Judged as written, so TOML's line numbers are the file's; a state_dir may
        // come from a later file or a flag.
        let parsed = match DaemonConfig::from_toml(&text) {
            Ok(_) | Err(ConfigError::NoStateDir) => {
                toml::from_str::<toml::Table>(&text).map_err(|e| ConfigError::Syntax(e.to_string()))
            }
            Err(e) => Err(e),
        };
        match parsed {
            Ok(table) => layer(&mut layered, table),
            Err(e) => {
                eprintln!("inhandd: {}: {e}", path.display());
                return ExitCode::from(2);
            }
        }
    }
    if !sources.is_empty() {
        tracing::info!(files = %sources.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "), "configuration read");
    }
    let text = toml::to_string(&layered).unwrap_or_default();
    let config = DaemonConfig::from_toml(&merge(&text, &overrides)).and_then(|mut c| {
        c.salvage = args.salvage;
        c.imports = args.import.clone();
        if let Some(hand) = &args.hand {
            c.hand = Some(hand.clone());
        }
        if let Some(mode) = &args.mode {
            c.mode = DaemonConfig::from_toml(&format!("[serving]\nmode = {}\n", toml_string(mode)))?.mode;
        }
        Ok(c)
    });
    let config = match config {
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
            ExitCode::from(1)
        }
    }
}

/// Logs to stderr at `$INHAND_LOG` (an env filter, `info` by default), as text or, with
/// `INHAND_LOG_FORMAT=json`, one JSON object per line (fields flattened beside
/// `timestamp`, `level`, `target` and `message`) for a log collector.
fn init_logging() -> Result<(), String> {
    let filter = tracing_subscriber::EnvFilter::try_from_env("INHAND_LOG").unwrap_or_else(|_| "info".into());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    match std::env::var("INHAND_LOG_FORMAT").unwrap_or_default().as_str() {
        "" | "text" => builder
            .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
            .init(),
        "json" => builder.json().flatten_event(true).init(),
        other => return Err(format!("INHAND_LOG_FORMAT={other}: expected text or json")),
    }
    Ok(())
}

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

/// Lays `top` over `base`: tables merge key by key, any other value replaces.
fn layer(base: &mut toml::Table, top: toml::Table) {
    for (key, value) in top {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(below)), toml::Value::Table(above)) => layer(below, above),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// Top-level keys from the command line replace the file's: they go first, and the
/// file's own top-level lines for the same keys are dropped.
fn merge(file: &str, overrides: &str) -> String {
    let keys: Vec<&str> = overrides
        .lines()
        .filter_map(|l| l.split('=').next())
        .map(str::trim)
        .collect();
    let mut in_table = false;
    let kept: Vec<&str> = file
        .lines()
        .filter(|l| {
            let t = l.trim_start();
            if t.starts_with('[') {
                in_table = true;
            }
            in_table
                || !keys
                    .iter()
                    .any(|k| t.split('=').next().map(str::trim) == Some(*k))
        })
        .collect();
    format!("{overrides}{}\n", kept.join("\n"))
}
