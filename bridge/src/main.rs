//! `inhand-bridge`: fleet learning and ROS 2 services over Zenoh, beside `inhandd` on
//! each robot.
//!
//! Why a process of its own: Zenoh brings an async runtime (tokio) and a network
//! stack; the daemon's real-time process hosts neither. The bridge talks to its
//! daemon through the client library over shared memory (one thread owns the client,
//! [`daemon`]), shares this robot's own learned counts and imports the other robots'
//! ([`fleet`]), serves the ROS 2 interface of `ros/inhand_msgs` as rmw_zenoh maps it
//! ([`ros`]), and serves `P/fleet` so `inhand fleet` can list the robots
//! ([`fleet_service`]). `main` is glue: flags, the configuration, logging, the
//! Zenoh session, the tasks, and a clean stop on SIGTERM or SIGINT.
//!
//! Dependencies: `zenoh` (the network: peers, routers, liveliness, queries; TLS and
//! access control by its own configuration), `tokio` (zenoh's runtime, and the
//! signals), `inhand-client`/`inhand-schemas` (the daemon), `serde`/`serde_json`/`toml`
//! (the fleet document and the configuration), `clap`, `tracing`, `thiserror`,
//! `bytemuck` (zeroed boxes for the 272 KiB import request), `cdr-encoding` and
//! `byteorder` (ROS 2 payloads), `sha2` (RIHS01 type hashes).

mod config;
mod daemon;
mod fleet;
mod fleet_service;
mod ros;

use clap::Parser;
use config::{BridgeConfig, ZenohConfig};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Fleet learning over Zenoh beside inhandd: shares this robot's learned counts and
/// imports the other robots'.
#[derive(Parser, Debug)]
#[command(name = "inhand-bridge", version)]
struct Args {
    /// TOML configuration (every key is documented in `inhand-bridge --help-config`).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// The daemon's service prefix (overrides the config's).
    #[arg(long, value_name = "PREFIX")]
    service_prefix: Option<String>,
    /// This robot's name in the fleet (overrides the config's).
    #[arg(long, value_name = "NAME")]
    robot: Option<String>,
    /// Print the documented configuration with its defaults and exit.
    #[arg(long)]
    help_config: bool,
}

/// Why the bridge could not start or run.
#[derive(Debug, thiserror::Error)]
enum BridgeError {
    /// Zenoh's configuration file was refused.
    #[error("zenoh.config_file {path}: {error}")]
    ZenohFile {
        /// The file.
        path: PathBuf,
        /// Zenoh's words.
        error: String,
    },
    /// A setting Zenoh refused.
    #[error("zenoh setting {key} = {value}: {error}")]
    ZenohSetting {
        /// Zenoh's key.
        key: String,
        /// The value, as JSON5.
        value: String,
        /// Zenoh's words.
        error: String,
    },
    /// The session could not be opened.
    #[error("cannot open the Zenoh session: {0}")]
    Session(String),
    /// A thread or the signal handler could not be started.
    #[error(transparent)]
    Start(#[from] std::io::Error),
    /// The session did not close.
    #[error("closing the Zenoh session: {0}")]
    Close(String),
}

fn zenoh_config(z: &ZenohConfig) -> Result<zenoh::Config, BridgeError> {
    let mut c = match &z.config_file {
        Some(path) => zenoh::Config::from_file(path).map_err(|e| BridgeError::ZenohFile {
            path: path.clone(),
            error: e.to_string(),
        })?,
        None => zenoh::Config::default(),
    };
    let set = |c: &mut zenoh::Config, key: &str, value: String| {
        c.insert_json5(key, &value)
            .map_err(|e| BridgeError::ZenohSetting {
                key: key.to_string(),
                error: e.to_string(),
                value,
            })
    };
    set(&mut c, "mode", format!("{:?}", z.mode))?;
    if !z.connect.is_empty() {
        set(
            &mut c,
            "connect/endpoints",
            serde_json::to_string(&z.connect).unwrap_or_default(),
        )?;
    }
    if !z.listen.is_empty() {
        set(
            &mut c,
            "listen/endpoints",
            serde_json::to_string(&z.listen).unwrap_or_default(),
        )?;
    }
    set(
        &mut c,
        "scouting/multicast/enabled",
        z.multicast_scouting.to_string(),
    )?;
    Ok(c)
}

async fn run(config: BridgeConfig) -> Result<(), BridgeError> {
    let session = zenoh::open(zenoh_config(&config.zenoh)?)
        .await
        .map_err(|e| BridgeError::Session(e.to_string()))?;
    let daemon = daemon::DaemonLink::start(config.service_prefix.clone())?;
    let view = fleet::SharedView::default();
    let stop_threads = Arc::new(AtomicBool::new(false));
    let server = fleet_service::spawn(config.service_prefix.clone(), view.clone(), stop_threads.clone())?;
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    tracing::info!(
        robot = config.robot,
        prefix = config.service_prefix,
        mode = config.zenoh.mode,
        connect = %config.zenoh.connect.join(","),
        listen = %config.zenoh.listen.join(","),
        multicast_scouting = config.zenoh.multicast_scouting,
        "bridge started"
    );
    let fleet = config.fleet.enabled.then(|| {
        tokio::spawn(fleet::run(
            session.clone(),
            config.fleet.clone(),
            config.robot.clone(),
            daemon.clone(),
            view.clone(),
            stop_rx.clone(),
        ))
    });
    let ros = config.ros.enabled.then(|| {
        tokio::spawn(ros::node::run(
            session.clone(),
            config.ros.clone(),
            daemon.clone(),
            stop_rx,
        ))
    });
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())?;
    tokio::select! {
        _ = term.recv() => tracing::info!("SIGTERM: stopping"),
        _ = tokio::signal::ctrl_c() => tracing::info!("SIGINT: stopping"),
    }
    let _ = stop_tx.send(true);
    for (what, task) in [("fleet", fleet), ("ROS 2", ros)] {
        let Some(task) = task else { continue };
        match task.await {
            Ok(Err(e)) => tracing::error!(error = %e, "the {what} task failed"),
            Err(e) => tracing::error!(error = %e, "the {what} task panicked"),
            Ok(Ok(())) => {}
        }
    }
    stop_threads.store(true, Ordering::Relaxed);
    let _ = server.join();
    session
        .close()
        .await
        .map_err(|e| BridgeError::Close(e.to_string()))?;
    tracing::info!("stopped");
    Ok(())
}

fn main() -> ExitCode {
    let args = Args::parse();
    if args.help_config {
        print!("{}", config::DOCUMENTED);
        return ExitCode::SUCCESS;
    }
    // As inhandd logs: $INHAND_LOG filters, INHAND_LOG_FORMAT=json for a collector.
    let filter = tracing_subscriber::EnvFilter::try_from_env("INHAND_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,zenoh=warn"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    match std::env::var("INHAND_LOG_FORMAT").unwrap_or_default().as_str() {
        "" | "text" => builder.init(),
        "json" => builder.json().flatten_event(true).init(),
        other => {
            eprintln!("inhand-bridge: INHAND_LOG_FORMAT={other}: expected text or json");
            return ExitCode::from(2);
        }
    }
    let loaded = match &args.config {
        Some(path) => BridgeConfig::load(path),
        None => BridgeConfig::defaults(),
    };
    let mut config = match loaded {
        Ok(c) => c,
        Err(e) => {
            eprintln!("inhand-bridge: {e}");
            return ExitCode::from(2);
        }
    };
    if let Some(prefix) = args.service_prefix {
        config.service_prefix = prefix;
    }
    if let Some(robot) = args.robot {
        if let Err(e) = config::check_robot(&robot) {
            eprintln!("inhand-bridge: --robot: {e}");
            return ExitCode::from(2);
        }
        config.robot = robot;
    }
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("inhand-bridge: cannot start the runtime: {e}");
            return ExitCode::from(1);
        }
    };
    match runtime.block_on(run(config)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("inhand-bridge: {e}");
            ExitCode::from(1)
        }
    }
}
