//! `inhandd`: the inhand planner daemon.

use clap::Parser;
use inhand_daemon::{DaemonConfig, Shutdown, run};
use std::path::PathBuf;
use std::process::ExitCode;

/// Keeps per-object grasp-sequence policies in memory and answers plan, rank,
/// classify and outcome requests over iceoryx2 shared memory.
#[derive(Parser, Debug)]
#[command(name = "inhandd", version, about, max_term_width = 100)]
struct Args {
    /// TOML configuration (every key is documented in `inhandd --help-config`).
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
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("INHAND_LOG").unwrap_or_else(|_| "info".into()),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let mut text = String::new();
    if let Some(path) = &args.config {
        match std::fs::read_to_string(path) {
            Ok(t) => text = t,
            Err(e) => {
                eprintln!("inhandd: --config {}: {e}", path.display());
                return ExitCode::from(2);
            }
        }
    }
    let mut overrides = String::new();
    if let Some(p) = &args.service_prefix {
        overrides.push_str(&format!("service_prefix = {}\n", toml_string(p)));
    }
    if let Some(d) = &args.state_dir {
        overrides.push_str(&format!("state_dir = {}\n", toml_string(&d.to_string_lossy())));
    }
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
            let source = args
                .config
                .as_ref()
                .map(|p| format!("{}: ", p.display()))
                .unwrap_or_default();
            eprintln!("inhandd: {source}{e}");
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
