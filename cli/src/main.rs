//! `inhand`: plan grasp sequences, rank initial grasps, classify objects, report
//! outcomes and demonstrations; answered by the `inhandd` daemon, or in this process
//! with `--offline`. Glue only: parse, pick the backend, run a command, print.

use clap::{CommandFactory, Parser};
use inhand_cli::args::{Cli, Command, ExperimentCommand};
use inhand_cli::backend::Backend;
use inhand_cli::commands::{
    bench, classify, demonstrate, experiment, export_model, fleet, graph, hands, key_grasps, listing, plan,
    pooling, prior, rank, report, sim, stats, suggest, watch,
};
use inhand_cli::output::{Failure, print, write};
use std::process::ExitCode;

fn main() -> ExitCode {
    // iceoryx2's own log lines would break the one-line error contract; IOX2_LOG_LEVEL
    // still turns them on.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Fatal);
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage_error(&e),
    };
    let json = cli.json;
    match run(cli) {
        Ok(code) => ExitCode::from(code),
        Err(f) => fail(&f, json),
    }
}

/// Prints a failure: one line on stderr, and with `--json` its document on stdout.
fn fail(f: &Failure, json: bool) -> ExitCode {
    if f.is_quiet() {
        return ExitCode::from(f.code);
    }
    eprintln!("inhand: {}", f.message);
    if json {
        let _ = write(&format!("{}\n", f.document()));
    }
    ExitCode::from(f.code)
}

/// A flag clap refused, as one line naming the flag and the value (clap's usage block
/// follows only with --help); help and version print and succeed.
fn usage_error(e: &clap::Error) -> ExitCode {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
        let _ = e.print();
        return ExitCode::SUCCESS;
    }
    let rendered = e.render().to_string();
    let message: Vec<&str> = rendered
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty() && !l.starts_with("tip:"))
        .collect();
    // The flag at fault, without its dashes and value name: "--object <OBJECT>" -> "object".
    let field = match e.get(ContextKind::InvalidArg) {
        Some(ContextValue::String(arg)) => arg
            .split_whitespace()
            .next()
            .map(|a| a.trim_start_matches('-').to_string()),
        Some(ContextValue::Strings(args)) => args
            .first()
            .and_then(|a| a.split_whitespace().next())
            .map(|a| a.trim_start_matches('-').to_string()),
        _ => None,
    };
    let failure = Failure {
        code: 2,
        message: message.join(" ").trim_start_matches("error: ").to_string(),
        field,
    };
    let json = std::env::args().skip(1).any(|a| a == "--json");
    fail(&failure, json)
}

/// Runs one command; returns the exit code (batch mode may end in 3 after answering
/// every line, and `bench` passes the harness's on).
fn run(cli: Cli) -> Result<u8, Failure> {
    // Checked here, not by clap: a global flag given after the subcommand would not
    // see an --offline given before it.
    if !cli.offline {
        if cli.prior.is_some() {
            return Err(
                Failure::input("--prior needs --offline (a daemon uses its planner.prior_file)")
                    .about("prior"),
            );
        }
        if cli.state_dir.is_some() {
            return Err(Failure::input(
                "--state-dir needs --offline (a daemon reads its own state directory)",
            )
            .about("state-dir"));
        }
    }
    let json = cli.json;
    // What needs no planner at all.
    match &cli.command {
        Command::Grasps => return print(&listing::Grasps, json).map(|_| 0),
        Command::Objects => return print(&listing::Objects, json).map(|_| 0),
        Command::Hands => return print(&hands::Hands::shipped(), json).map(|_| 0),
        Command::Completions(args) => {
            let mut script = Vec::new();
            clap_complete::generate(args.shell, &mut Cli::command(), "inhand", &mut script);
            return write(&String::from_utf8_lossy(&script)).map(|_| 0);
        }
        Command::Man => {
            let mut page = Vec::new();
            clap_mangen::Man::new(Cli::command())
                .render(&mut page)
                .map_err(|e| Failure::other(format!("writing the manual page: {e}")))?;
            return write(&String::from_utf8_lossy(&page)).map(|_| 0);
        }
        Command::Prior(args) if args.derive => return print(&prior::derived(), json).map(|_| 0),
        Command::Bench(args) => return bench::run(&args.args, json, &cli.service_prefix),
        Command::Experiment(ExperimentCommand::Teacher(a)) => {
            return print(&experiment::teacher(a, json)?, json).map(|_| 0);
        }
        Command::Sim(_) => sim::check_prefix(&cli.service_prefix)?,
        Command::Experiment(ExperimentCommand::SelfExperience(a)) => {
            return print(&experiment::self_experience(a, json)?, json).map(|_| 0);
        }
        Command::Experiment(ExperimentCommand::Pooling(a)) => {
            return print(&pooling::pooling(a, json)?, json).map(|_| 0);
        }
        _ => {}
    }
    let mut backend = if cli.offline {
        let hand = cli.hand.as_deref().map(hands::resolve).transpose()?;
        Backend::offline(cli.prior.as_deref(), hand.as_ref(), cli.state_dir.as_deref())?
    } else if let Command::Prior(args) = &cli.command
        && args.explain.is_some()
    {
        // --explain compares with the table in use: the shipped one, without --offline.
        Backend::offline(None, None, None)?
    } else {
        // With a daemon, --hand names the hand it was started with (a profile file
        // of its own; the shipped hands are found without it).
        let hand = cli.hand.as_deref().map(hands::resolve).transpose()?;
        Backend::connect(
            &cli.service_prefix,
            std::time::Duration::from_millis(cli.timeout_ms),
            hand.as_ref(),
        )?
    };
    match &cli.command {
        Command::Plan(args) if args.batch => return plan::batch(&mut backend),
        Command::Report(args) if args.batch => return report::batch(&mut backend),
        Command::Plan(args) => print(&plan::run(args, &mut backend)?, json)?,
        Command::Rank(args) => print(&rank::run(args, &mut backend)?, json)?,
        Command::Classify(args) => print(&classify::run(args, &mut backend)?, json)?,
        Command::KeyGrasps(args) => print(&key_grasps::run(&mut backend, args)?, json)?,
        Command::ExportModel => print(&export_model::run(&mut backend)?, json)?,
        Command::Suggest(args) => print(&suggest::run(args, &mut backend)?, json)?,
        Command::Graph(args) => print(&graph::run(args, &mut backend)?, json)?,
        Command::Prior(args) if args.explain.is_some() => {
            let table = backend.local().prior_table().clone();
            print(&prior::explain(args, |a, b| Ok(table.get(a, b)))?, json)?
        }
        Command::Prior(_) => print(&prior::table(&mut backend)?, json)?,
        Command::Report(args) => print(&report::run(args, &mut backend)?, json)?,
        Command::Demonstrate(args) => print(&demonstrate::run(args, &mut backend)?, json)?,
        Command::Stats(args) if args.watch => return watch::run(&args.until, &mut backend, json, true),
        Command::Stats(_) => print(&stats::run(&mut backend)?, json)?,
        Command::Watch(args) => return watch::run(args, &mut backend, json, false),
        Command::Fleet => print(&fleet::run(&mut backend)?, json)?,
        Command::Sim(args) => print(&sim::run(args, &mut backend, &cli.service_prefix, json)?, json)?,
        Command::Grasps
        | Command::Objects
        | Command::Hands
        | Command::Bench(_)
        | Command::Experiment(_)
        | Command::Completions(_)
        | Command::Man => {
            return Err(Failure::other("handled before a backend is made"));
        }
    }
    Ok(0)
}
