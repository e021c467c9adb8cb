//! `inhand-bench`: the latency harness behind `inhand bench`, and the helper
//! processes it starts (an echo server and a Unix-socket server, load clients).
//!
//! A binary of its own so the user-facing `inhand` command does not link histograms,
//! core pinning or the daemon's handlers; `inhand bench` runs it with the same flags.

mod echo;
mod inproc;
mod load;
mod measure;
mod pingpong;
mod processes;
mod python;
mod run;
mod shm;
mod uds;
mod view;

use clap::{Args, Parser, Subcommand};
use inhand_cli::output::Failure;
use std::process::ExitCode;

/// Planning latency over every transport (each serving mode of inhandd, an iceoryx2
/// echo server, a Unix socket, in process, a core ping-pong, the seed's Python), with
/// ratios measured in the same run.
#[derive(Parser, Debug)]
#[command(
    name = "inhand bench",
    bin_name = "inhand bench",
    version,
    max_term_width = 100,
    args_conflicts_with_subcommands = true
)]
struct Cli {
    /// Start temporary daemons (each serving mode) and baseline servers; without it,
    /// measure the daemon at --service-prefix.
    #[arg(long)]
    spawn: bool,
    /// A short run (seconds): the smoke test CI runs.
    #[arg(long)]
    quick: bool,
    /// Only the in-process rows: the planning core's cost without any transport (no
    /// daemon needed).
    #[arg(long, conflicts_with = "spawn")]
    in_process: bool,
    /// Client processes in the load variants.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u64).range(1..=16))]
    clients: u64,
    /// Outcome events per second in the background-stream variants.
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    events_per_s: u64,
    /// Print one JSON document on stdout instead of the table.
    #[arg(long)]
    json: bool,
    /// The daemon to measure without --spawn (as given to `inhandd --service-prefix`).
    #[arg(long, value_name = "PREFIX", default_value = inhand_schemas::services::DEFAULT_PREFIX)]
    service_prefix: String,
    #[command(subcommand)]
    helper: Option<Helper>,
}

#[derive(Subcommand, Debug)]
enum Helper {
    /// (Started by the harness.) An echo server or a Unix-socket planning server.
    #[command(hide = true)]
    Server(ServerArgs),
    /// (Started by the harness.) One client process of a load variant.
    #[command(hide = true)]
    Client(ClientArgs),
    /// (Started by the harness.) Plans through the policy-table view.
    #[command(hide = true)]
    View(ViewArgs),
    /// (Started by the harness.) Spins THREADS threads until SIGTERM: the CPU hog of
    /// the plan-hog rows.
    #[command(hide = true)]
    Hog {
        /// Spinning threads.
        threads: usize,
    },
}

#[derive(Args, Debug)]
struct ViewArgs {
    /// The daemon's prefix.
    prefix: String,
    /// Plans after warm-up.
    iterations: u64,
    /// Generations whose first use to time (0: none; the daemon learns outcomes).
    first_use: u64,
}

#[derive(Args, Debug)]
struct ServerArgs {
    /// Answer every endpoint at this prefix without planning (the transport floor).
    #[arg(long, value_name = "PREFIX", conflicts_with = "uds")]
    echo: Option<String>,
    /// Serve plan, rank and classify over a Unix socket at this path.
    #[arg(long, value_name = "PATH")]
    uds: Option<String>,
}

#[derive(Args, Debug)]
struct ClientArgs {
    /// The daemon's prefix.
    prefix: String,
    /// The query kind.
    query: String,
    /// Iterations after warm-up.
    iterations: u64,
}

fn main() -> ExitCode {
    // iceoryx2's own log lines would break the one-line error contract.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Fatal);
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let result = match &cli.helper {
        Some(Helper::Server(args)) => match (&args.echo, &args.uds) {
            (Some(prefix), _) => echo::serve_echo(prefix),
            (_, Some(path)) => uds::serve_uds(path),
            _ => Err(Failure::input("server needs --echo PREFIX or --uds PATH")),
        },
        Some(Helper::Client(args)) => shm::bench_client(&args.prefix, &args.query, args.iterations),
        Some(Helper::View(args)) => view::bench_view(&args.prefix, args.iterations, args.first_use),
        Some(Helper::Hog { threads }) => load::hog(*threads),
        None => run::run(
            &run::BenchOptions {
                spawn: cli.spawn,
                quick: cli.quick,
                in_process: cli.in_process,
                clients: cli.clients,
                events_per_s: cli.events_per_s,
                prefix: cli.service_prefix.clone(),
            },
            cli.json,
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("inhand bench: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
