//! `inhand`: plan grasp sequences, rank initial grasps, classify objects, report
//! outcomes; answered by the `inhandd` daemon, or in this process with `--offline`.

mod args;
mod backend;
mod experiment;
mod report;

use args::{Cli, Command, Method, PolicyChoice, RankArgs, catalog, parse_grasp, parse_object, taxonomy};
use backend::{Backend, Failure};
use clap::Parser;
use inhand_cli::output::write;
use inhand_policies::{
    ExpertTable, GraspId, MAX_ALTERNATIVES, MAX_CANDIDATES, MergeMethod, ObjectId, Outcome, Plan,
    PlanRequest, Planner, PlannerConfig, SHIPPED_PRIOR_HEADER, derive_pair, derive_table, key_grasps,
    transition_graph_dot,
};
use report::{ModelView, RankRow};
use serde::Deserialize;
use serde_json::{Value, json};
use std::io::{BufRead, Write};
use std::process::ExitCode;

fn main() -> ExitCode {
    // iceoryx2's own log lines would break the one-line error contract; IOX2_LOG_LEVEL
    // still turns them on.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Fatal);
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
            ) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            // One line naming the flag and the value; clap's usage block follows
            // only with --help.
            let rendered = e.render().to_string();
            let message: Vec<&str> = rendered
                .lines()
                .map(str::trim)
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .filter(|l| !l.is_empty() && !l.starts_with("tip:"))
                .collect();
            eprintln!("inhand: {}", message.join(" ").trim_start_matches("error: "));
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(code) => ExitCode::from(code),
        Err(f) => {
            eprintln!("inhand: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

fn offline_planner(cli: &Cli) -> Result<Planner, Failure> {
    let table = match &cli.prior {
        None => ExpertTable::shipped(),
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| Failure::input(format!("--prior {}: {e}", path.display())))?;
            ExpertTable::parse(&text)
                .map_err(|e| Failure::input(format!("--prior {}: {e}", path.display())))?
        }
    };
    Planner::new(
        taxonomy().clone(),
        catalog().clone(),
        table,
        PlannerConfig::default(),
    )
    .map_err(|e| {
        let flag = cli
            .prior
            .as_ref()
            .map(|p| format!("--prior {}: ", p.display()))
            .unwrap_or_default();
        Failure::input(format!("{flag}{e}"))
    })
}

/// Reads a state directory (read-only, not while a daemon owns it) into `planner`.
fn load_state(dir: &std::path::Path, planner: &mut Planner) -> Result<report::Learned, Failure> {
    let at = |e: inhand_state::StoreError| Failure::other(format!("--state-dir {}: {e}", dir.display()));
    let (dir, origin) = inhand_state::StateDir::open_read_only(dir).map_err(at)?;
    let (ledger, _) = inhand_state::recover(
        &dir,
        planner.catalog_fingerprint(),
        inhand_state::RecoverMode::ReadOnly,
    )
    .map_err(at)?;
    planner
        .add_observed(&ledger.observed())
        .map_err(|(i, e)| Failure::other(format!("--state-dir {}: entry {i}: {e}", dir.display())))?;
    planner
        .add_demonstrated(&ledger.demonstrations.demonstrated())
        .map_err(|(i, e)| {
            Failure::other(format!(
                "--state-dir {}: demonstration entry {i}: {e}",
                dir.display()
            ))
        })?;
    Ok(report::Learned {
        origin,
        last_sequence: ledger.last_seq,
        own: ledger.own,
    })
}

fn emit(cli: &Cli, doc: Value, human: impl FnOnce() -> String) -> Result<(), Failure> {
    if cli.json {
        write(&format!("{doc}\n"))
    } else {
        write(&human())
    }
}

/// Runs one command; returns the exit code (batch mode may end in 3 after answering
/// every line).
fn run(cli: Cli) -> Result<u8, Failure> {
    // Checked here, not by clap: a global flag given after the subcommand would not
    // see an --offline given before it.
    if !cli.offline {
        if cli.prior.is_some() {
            return Err(Failure::input(
                "--prior needs --offline (a daemon uses its planner.prior_file)",
            ));
        }
        if cli.state_dir.is_some() {
            return Err(Failure::input(
                "--state-dir needs --offline (a daemon reads its own state directory)",
            ));
        }
    }
    // Listings need no planner at all.
    match &cli.command {
        Command::Grasps => return list_grasps(&cli).map(|_| 0),
        Command::Objects => return list_objects(&cli).map(|_| 0),
        Command::Prior(args) if args.derive || args.explain.is_some() => {
            return prior_rules(&cli, args).map(|_| 0);
        }
        Command::Bench(args) => return bench(&cli, &args.args),
        Command::Experiment(args::ExperimentCommand::Teacher(a)) => {
            use inhand_policies::sim::{Observe, Selection, TeacherBehaviour};
            let mut runs = Vec::new();
            for selection in &a.selection {
                for &set_size in &a.set_size {
                    runs.push(experiment::TeacherRun {
                        selection: if *selection == args::SelectionArg::Active {
                            Selection::Active
                        } else {
                            Selection::Batch
                        },
                        set_size: set_size as usize,
                        observe: if a.observe == args::ObserveArg::First {
                            Observe::First
                        } else {
                            Observe::All
                        },
                        behaviour: if a.teacher == args::TeacherArg::Greedy {
                            TeacherBehaviour::Greedy
                        } else {
                            TeacherBehaviour::Stochastic
                        },
                    });
                }
            }
            let transitions = if a.quick {
                a.transitions.min(5_000)
            } else {
                a.transitions
            };
            return experiment::teacher(a.object, &runs, transitions, a.seed, cli.json, a.plot.as_deref())
                .map(|_| 0);
        }
        Command::Experiment(args::ExperimentCommand::SelfExperience(a)) => {
            let trials = if a.quick { a.trials.min(200) } else { a.trials };
            return experiment::self_experience(a.object, trials, a.seed, cli.json, a.plot.as_deref())
                .map(|_| 0);
        }
        _ => {}
    }
    let mut backend = if cli.offline {
        let mut planner = offline_planner(&cli)?;
        let learned = match &cli.state_dir {
            Some(dir) => Some(load_state(dir, &mut planner)?),
            None => None,
        };
        Backend::Offline(planner, learned)
    } else {
        Backend::connect(
            &cli.service_prefix,
            std::time::Duration::from_millis(cli.timeout_ms),
        )?
    };
    match &cli.command {
        Command::Plan(args) if args.batch => return batch(&mut backend),
        Command::Plan(args) => {
            let request = PlanRequest {
                object: args
                    .object
                    .ok_or_else(|| Failure::input("--object is required"))?,
                from: args.from.ok_or_else(|| Failure::input("--from is required"))?,
                to: args.to.ok_or_else(|| Failure::input("--to is required"))?,
                excluded: &args.exclude,
                avoided: &args.avoid,
                horizon: args.horizon.map(usize::from),
            };
            let (plan, alternatives) =
                backend.plan(&request, args.alternatives.map(usize::from), args.policy)?;
            let local = backend.local();
            let mut doc = report::plan(
                local.objects(),
                request.object,
                request.from,
                request.to,
                &plan,
                alternatives.as_deref(),
            );
            doc["policy"] = json!(args.policy.name());
            emit(&cli, doc, || {
                let text = human_plan(local, &request, &plan, alternatives.as_deref());
                match args.policy {
                    PolicyChoice::Model => text,
                    PolicyChoice::Demonstrated => {
                        format!("{text}(the demonstrated policy's walk; probabilities from the model)\n")
                    }
                }
            })?;
        }
        Command::Rank(args) => {
            if args.candidate.len() > MAX_CANDIDATES {
                return Err(Failure::input(format!(
                    "--candidate given {} times; at most {MAX_CANDIDATES}",
                    args.candidate.len()
                )));
            }
            let (method, name) = merge_method(args);
            let ranked = backend.rank(args.object, args.task, &args.candidate, method)?;
            let local = backend.local();
            let doc = report::rank(local.objects(), args.object, args.task, name, &ranked);
            emit(&cli, doc, || human_rank(local, args, name, &ranked))?;
        }
        Command::Classify(args) => {
            let (class, posterior) = backend.classify(args.diameter_mm, args.length_mm)?;
            let objects = backend.local().objects();
            emit(&cli, report::classify(objects, class, &posterior), || {
                let name = objects.class(class).map(|c| c.name.as_str()).unwrap_or("");
                let mut text = format!("cylinder {} x {} mm: {name}\n", args.diameter_mm, args.length_mm);
                for (c, p) in objects.classes().iter().zip(&posterior) {
                    text.push_str(&format!("  {:<12} {:>8.4}\n", c.slug, p));
                }
                text
            })?;
        }
        Command::KeyGrasps => {
            let model = backend.model()?;
            let ranking = key_grasps(model.table.len(), &model.prior_matrix());
            emit(&cli, report::key_grasps(taxonomy(), &ranking), || {
                let mut text = format!(
                    "{:>4}  {:<24} {:>11} {:>9} {:>7}\n",
                    "rank", "grasp", "linkability", "frequency", "score"
                );
                for (k, s) in ranking.iter().enumerate() {
                    let Some(g) = GraspId::from_index(s.state) else {
                        continue;
                    };
                    let name = taxonomy().grasp(g).map(|g| g.name.as_str()).unwrap_or("");
                    text.push_str(&format!(
                        "{:>4}  {:>2} {:<21} {:>11.2} {:>9.2} {:>7.2}\n",
                        k + 1,
                        g,
                        name,
                        s.linkability,
                        s.frequency,
                        s.score
                    ));
                }
                text.push_str(&format!("frequency: {}\n", report::FREQUENCY_METHOD));
                text
            })?;
        }
        Command::ExportModel => {
            let model = backend.model()?;
            let doc = report::export_model(taxonomy(), catalog(), &model);
            let text = if cli.json {
                serde_json::to_string(&doc)
            } else {
                serde_json::to_string_pretty(&doc)
            }
            .map_err(|e| Failure::other(format!("writing the model: {e}")))?
                + "\n";
            write(&text)?;
        }
        Command::Suggest(args) => {
            let model = backend.model()?;
            let doc = suggest(&model, args)?;
            emit(&cli, doc.clone(), || human_suggest(&doc))?;
        }
        Command::Graph(args) => {
            let model = backend.model()?;
            let (title, matrix) = graph_matrix(&model, args.object);
            let dot = transition_graph_dot(&title, taxonomy(), &matrix);
            emit(&cli, json!({"title": title, "dot": dot}), || dot.clone())?;
        }
        Command::Prior(_) => {
            let model = backend.model()?;
            write(&prior_text(&cli, &model.table))?;
        }
        Command::Report(args) => {
            let outcome = Outcome {
                object: args.object,
                from: args.from,
                to: args.to,
                success: args.success,
            };
            if args.from == args.to {
                return Err(Failure::input(
                    "--from and --to are the same grasp: staying is not a transition",
                ));
            }
            let generation = backend.report(outcome)?;
            emit(&cli, json!({"accepted": true, "generation": generation}), || {
                format!("accepted: folded into model generation {generation}\n")
            })?;
        }
        Command::Demonstrate(args) => {
            let sequence = &args.sequence.0;
            let generation = backend.demonstrate(args.object, sequence)?;
            let slug = catalog()
                .class(args.object)
                .map(|c| c.slug.clone())
                .unwrap_or_default();
            let ids: Vec<u8> = sequence.iter().map(|g| g.get()).collect();
            let doc = json!({"accepted": true, "generation": generation, "object": slug,
                             "sequence": ids, "transitions": sequence.len() - 1});
            emit(&cli, doc, || {
                format!(
                    "accepted: {} transitions of {slug} counted into generation {generation}\n",
                    sequence.len() - 1
                )
            })?;
        }
        Command::Stats => {
            let (generation, stats) = backend.stats()?;
            let doc = report::stats(generation, &stats);
            emit(&cli, doc.clone(), || human_stats(&doc))?;
        }
        Command::Grasps | Command::Objects | Command::Bench(_) | Command::Experiment(_) => {
            unreachable!("handled above")
        }
    }
    Ok(0)
}

/// `inhand bench`: runs the `inhand-bench` harness next to this binary with the same
/// flags (and the global --json and --service-prefix), and exits with its code.
fn bench(cli: &Cli, args: &[String]) -> Result<u8, Failure> {
    let harness = std::env::current_exe()
        .map_err(|e| Failure::other(format!("finding inhand-bench: {e}")))?
        .with_file_name("inhand-bench");
    let mut command = std::process::Command::new(&harness);
    command.args(args);
    // Global flags given before `bench`; after it they are already in `args`.
    let given = |flag: &str| {
        args.iter()
            .any(|a| a == flag || a.starts_with(&format!("{flag}=")))
    };
    if !given("--service-prefix") {
        command.args(["--service-prefix", &cli.service_prefix]);
    }
    if cli.json && !given("--json") {
        command.arg("--json");
    }
    let status = command.status().map_err(|e| {
        Failure::other(format!(
            "inhand bench runs {}: {e}; build it with `cargo build -p inhand-benches`",
            harness.display()
        ))
    })?;
    Ok(status.code().and_then(|c| u8::try_from(c).ok()).unwrap_or(1))
}

/// The suggestions of `inhand suggest`, from a model (offline or the daemon's).
fn suggest(model: &ModelView, args: &args::SuggestArgs) -> Result<Value, Failure> {
    let object = args.object;
    let slug = catalog()
        .class(object)
        .map(|c| c.slug.clone())
        .unwrap_or_default();
    // The model as counts on its prior, so posteriors are known.
    let core = model.planner(taxonomy(), catalog()).map_err(Failure::other)?;
    let count = args.count as usize;
    if args.trials {
        let ranked = inhand_policies::rank_trials(core.model(), object, core.horizon());
        let entries: Vec<Value> = ranked
            .iter()
            .take(count)
            .map(|&(i, j, score)| {
                let (a, s) = core.model().observed_at(object, i, j);
                let p = core
                    .model()
                    .matrix(object)
                    .map_or(0.0, |m| m[i * core.taxonomy().len() + j]);
                json!({"from": i + 1, "to": j + 1, "score": score, "p": p, "attempts": a, "successes": s})
            })
            .collect();
        return Ok(json!({"object": slug, "trials": entries}));
    }
    let policy = core
        .demonstrated_policy(object)
        .ok_or_else(|| Failure::other("unknown object"))?;
    let entries: Vec<Value> = policy
        .most_uncertain(count)
        .iter()
        .map(|&(state, task)| {
            json!({"state": state + 1, "task": task + 1,
                   "normalised_entropy": policy.normalised_entropy(state, task),
                   "demonstrated": policy.demonstrations().total(state, task)})
        })
        .collect();
    Ok(json!({"object": slug, "parent_sets": entries,
              "demonstrated_transitions": policy.demonstrations().transitions()}))
}

fn human_suggest(doc: &Value) -> String {
    let mut text = format!("{}:\n", doc["object"].as_str().unwrap_or(""));
    if let Some(trials) = doc["trials"].as_array() {
        text.push_str("try next (transition, score, p, attempts/successes):\n");
        for t in trials {
            text.push_str(&format!(
                "  {:>2} -> {:<2}  {:.4}  p = {:.3}  {}/{}\n",
                t["from"],
                t["to"],
                t["score"].as_f64().unwrap_or(0.0),
                t["p"].as_f64().unwrap_or(0.0),
                t["attempts"],
                t["successes"]
            ));
        }
    } else if let Some(sets) = doc["parent_sets"].as_array() {
        text.push_str(&format!(
            "ask a human to demonstrate next (from grasp, task grasp, H', choices already shown; {} demonstrated transitions so far):\n",
            doc["demonstrated_transitions"]
        ));
        for s in sets {
            text.push_str(&format!(
                "  {:>2} -> task {:<2}  {:.3}  {}\n",
                s["state"],
                s["task"],
                s["normalised_entropy"].as_f64().unwrap_or(0.0),
                s["demonstrated"]
            ));
        }
    }
    text
}

fn merge_method(args: &RankArgs) -> (MergeMethod, &'static str) {
    match args.method {
        Method::QualityFirst => (
            MergeMethod::QualityFirst {
                threshold: args.quality_threshold,
            },
            "quality-first",
        ),
        Method::RelevanceFirst => (
            MergeMethod::RelevanceFirst {
                threshold: args.relevance_threshold,
            },
            "relevance-first",
        ),
        Method::Weighted => (
            MergeMethod::Weighted {
                quality_weight: args.quality_weight,
            },
            "weighted",
        ),
    }
}

fn graph_matrix(model: &ModelView, object: Option<ObjectId>) -> (String, Vec<f64>) {
    match object {
        Some(object) => {
            let title = catalog()
                .class(object)
                .map(|c| c.name.clone())
                .unwrap_or_default();
            (title, model.p.get(object.index()).cloned().unwrap_or_default())
        }
        None => ("object-independent prior".to_string(), model.prior_matrix()),
    }
}

fn prior_text(cli: &Cli, table: &ExpertTable) -> String {
    let text = table.to_text(SHIPPED_PRIOR_HEADER);
    if cli.json {
        let counts: serde_json::Map<String, Value> = table
            .counts()
            .iter()
            .map(|(c, n)| (c.symbol().to_string(), json!(n)))
            .collect();
        format!(
            "{}\n",
            json!({"grasps": table.len(), "counts": counts, "table": text})
        )
    } else {
        text
    }
}

/// `prior --derive` and `prior --explain` read only the rules and the taxonomy (and,
/// for --explain, the table in use: the shipped one, or --prior's).
fn prior_rules(cli: &Cli, args: &args::PriorArgs) -> Result<(), Failure> {
    if args.derive {
        return write(&prior_text(cli, &derive_table(taxonomy())));
    }
    let Some((a, b)) = args.explain else { return Ok(()) };
    let (Some(ga), Some(gb)) = (taxonomy().grasp(a), taxonomy().grasp(b)) else {
        return Err(Failure::input("--explain: unknown grasp"));
    };
    let in_use = if cli.offline {
        offline_planner(cli)?.prior_table().get(a, b)
    } else {
        ExpertTable::shipped().get(a, b)
    };
    let d = derive_pair(ga, gb);
    emit(
        cli,
        json!({"a": a.get(), "b": b.get(), "category": d.category.symbol().to_string(), "actions": d.actions,
               "reasons": d.reasons, "in_use": in_use.symbol().to_string()}),
        || {
            let mut text = format!("{} {} <-> {} {}\n", a, ga.name, b, gb.name);
            for r in &d.reasons {
                text.push_str(&format!("  {r}\n"));
            }
            text.push_str(&format!(
                "  rules give {}; the table in use has {}\n",
                d.category.symbol(),
                in_use.symbol()
            ));
            text
        },
    )
}

fn list_grasps(cli: &Cli) -> Result<(), Failure> {
    let lower = |d: &dyn std::fmt::Debug| format!("{d:?}").to_lowercase();
    let grasps: Vec<Value> = taxonomy()
        .grasps()
        .iter()
        .map(|g| {
            json!({"id": g.id.get(), "name": g.name, "slug": g.slug, "type": lower(&g.kind),
                "opposition": lower(&g.opposition), "thumb": lower(&g.thumb),
                "vf1": g.vf1.to_string(), "vf2": g.vf2.to_string(), "vf3": g.vf3.map(|v| v.to_string())})
        })
        .collect();
    emit(cli, json!({"grasps": grasps, "failure_state": "phi"}), || {
        let mut text = format!(
            "{:>2}  {:<23} {:<24} {:<12} {:<10} {:<9} {:<4} {:<4} {}\n",
            "id", "name", "slug", "type", "opposition", "thumb", "vf1", "vf2", "vf3"
        );
        for g in taxonomy().grasps() {
            text.push_str(&format!(
                "{:>2}  {:<23} {:<24} {:<12} {:<10} {:<9} {:<4} {:<4} {}\n",
                g.id,
                g.name,
                g.slug,
                lower(&g.kind),
                lower(&g.opposition),
                lower(&g.thumb),
                g.vf1.to_string(),
                g.vf2.to_string(),
                g.vf3.map(|v| v.to_string()).unwrap_or_default()
            ));
        }
        text.push_str("plus the failure state (phi): absorbing, reached when a transition fails\n");
        text
    })
}

fn list_objects(cli: &Cli) -> Result<(), Failure> {
    let classes: Vec<Value> = catalog()
        .classes()
        .iter()
        .map(|c| {
            json!({"name": c.slug, "title": c.name, "members": c.members,
                "compatible": c.compatible_grasps().iter().map(|g| g.get()).collect::<Vec<_>>(),
                "diameter_mm": {"mean": c.diameter_mm.mean, "variance": c.diameter_mm.variance},
                "length_mm": {"mean": c.length_mm.mean, "variance": c.length_mm.variance}})
        })
        .collect();
    emit(cli, json!({"objects": classes}), || {
        let mut text = String::new();
        for c in catalog().classes() {
            let grasps: Vec<String> = c.compatible_grasps().iter().map(|g| g.to_string()).collect();
            text.push_str(&format!(
                "{:<11} {}\n            members: {}\n            grasps: {}\n",
                c.slug,
                c.name,
                c.members.join(", "),
                grasps.join(" ")
            ));
        }
        text
    })
}

fn grasp_label(planner: &Planner, g: GraspId) -> String {
    format!(
        "{} {}",
        g,
        planner
            .taxonomy()
            .grasp(g)
            .map(|g| g.name.as_str())
            .unwrap_or("?")
    )
}

fn human_plan(
    planner: &Planner,
    request: &PlanRequest<'_>,
    plan: &Plan,
    alternatives: Option<&[Plan]>,
) -> String {
    let class = planner
        .objects()
        .class(request.object)
        .map(|c| c.slug.as_str())
        .unwrap_or("");
    let mut text = format!(
        "{class}: {} -> {}\n",
        grasp_label(planner, request.from),
        grasp_label(planner, request.to)
    );
    if plan.is_unreachable() {
        text.push_str("unreachable: no sequence with success probability above 0");
        text.push_str(&format!(
            " within {} transitions\n",
            request.horizon.unwrap_or(planner.horizon())
        ));
        return text;
    }
    text.push_str(&format!(
        "success probability {:.4} in {} transition{}\n",
        plan.probability(),
        plan.transitions(),
        if plan.transitions() == 1 { "" } else { "s" }
    ));
    let grasps = plan.grasps().collect::<Vec<_>>();
    for (k, (w, p)) in grasps.windows(2).zip(plan.step_probabilities()).enumerate() {
        text.push_str(&format!(
            "  {}. {:<26} -> {:<26} p = {:.3}\n",
            k + 1,
            grasp_label(planner, w[0]),
            grasp_label(planner, w[1]),
            p
        ));
    }
    if let Some(alternatives) = alternatives {
        text.push_str("alternatives:\n");
        for (k, a) in alternatives.iter().enumerate() {
            let seq: Vec<String> = a
                .grasps()
                .collect::<Vec<_>>()
                .iter()
                .map(|g| g.to_string())
                .collect();
            text.push_str(&format!(
                "  {}. {:.4}  {}\n",
                k + 1,
                a.probability(),
                seq.join(" -> ")
            ));
        }
    }
    text
}

fn human_rank(planner: &Planner, args: &RankArgs, method: &str, ranked: &[RankRow]) -> String {
    let class = planner
        .objects()
        .class(args.object)
        .map(|c| c.slug.as_str())
        .unwrap_or("");
    let mut text = format!("{class}: task {} ({method})\n", grasp_label(planner, args.task));
    text.push_str(&format!(
        "{:>4}  {:<26} {:>7} {:>9} {:>6}  sequence\n",
        "rank", "grasp", "quality", "relevance", "id"
    ));
    for (k, r) in ranked.iter().enumerate() {
        let seq: Vec<String> = r
            .plan
            .grasps()
            .collect::<Vec<_>>()
            .iter()
            .map(|g| g.to_string())
            .collect();
        text.push_str(&format!(
            "{:>4}  {:<26} {:>7} {:>9.4} {:>6}  {}{}\n",
            k + 1,
            grasp_label(planner, r.candidate.grasp),
            r.candidate
                .quality
                .map(|q| format!("{q:.3}"))
                .unwrap_or_else(|| "-".into()),
            r.relevance,
            r.candidate
                .id
                .map(|i| i.to_string())
                .unwrap_or_else(|| "-".into()),
            if seq.is_empty() {
                "unreachable".to_string()
            } else {
                seq.join(" -> ")
            },
            if r.selected { "" } else { "  (below threshold)" }
        ));
    }
    text
}

fn human_stats(doc: &Value) -> String {
    let mut text = format!(
        "inhandd pid {} ({}), up {:.1} s, model generation {}, fingerprint {}\n",
        doc["pid"],
        doc["serving_mode"].as_str().unwrap_or(""),
        doc["uptime_s"].as_f64().unwrap_or(0.0),
        doc["generation"],
        doc["model_fingerprint"].as_str().unwrap_or("")
    );
    text.push_str(&format!(
        "events folded {}, learner queue {}/{}\n",
        doc["events_folded"], doc["queue_depth"], doc["queue_capacity"]
    ));
    text.push_str(&format!(
        "{:<14} {:>8} {:>8} {:>9} {:>9} {:>9}\n",
        "kind", "ok", "errors", "p50 us", "p99 us", "max us"
    ));
    if let (Some(requests), Some(latency)) = (doc["requests"].as_object(), doc["latency"].as_object()) {
        for (kind, by_status) in requests {
            let ok = by_status["ok"].as_u64().unwrap_or(0);
            let all: u64 = by_status
                .as_object()
                .map_or(0, |m| m.values().filter_map(Value::as_u64).sum());
            let l = &latency[kind];
            text.push_str(&format!(
                "{:<14} {:>8} {:>8} {:>9.1} {:>9.1} {:>9.1}\n",
                kind,
                ok,
                all - ok,
                l["p50_us"].as_f64().unwrap_or(0.0),
                l["p99_us"].as_f64().unwrap_or(0.0),
                l["max_us"].as_f64().unwrap_or(0.0)
            ));
        }
    }
    text
}
/// A grasp in a batch request: an id or a name.
#[derive(Deserialize)]
#[serde(untagged)]
enum GraspRef {
    Id(i64),
    Name(String),
}

impl GraspRef {
    fn resolve(&self, field: &str) -> Result<GraspId, String> {
        match self {
            GraspRef::Id(n) => parse_grasp(&n.to_string()),
            GraspRef::Name(s) => parse_grasp(s),
        }
        .map_err(|e| format!("{field}: {e}"))
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BatchRequest {
    object: String,
    from: GraspRef,
    to: GraspRef,
    #[serde(default)]
    exclude: Vec<(GraspRef, GraspRef)>,
    #[serde(default)]
    avoid: Vec<GraspRef>,
    alternatives: Option<i64>,
    horizon: Option<i64>,
    #[serde(default)]
    policy: Option<String>,
}

/// One batch line: `Err((code, message))` for a bad line (code 2) or an unreachable
/// daemon (code 3).
fn batch_line(backend: &mut Backend, line: &str) -> Result<Value, (u8, String)> {
    let bad = |m: String| (2u8, m);
    let request: BatchRequest = serde_json::from_str(line).map_err(|e| bad(format!("bad request: {e}")))?;
    let object = parse_object(&request.object).map_err(|e| bad(format!("object: {e}")))?;
    let from = request.from.resolve("from").map_err(bad)?;
    let to = request.to.resolve("to").map_err(bad)?;
    let excluded = request
        .exclude
        .iter()
        .map(|(a, b)| Ok((a.resolve("exclude")?, b.resolve("exclude")?)))
        .collect::<Result<Vec<_>, String>>()
        .map_err(bad)?;
    let avoided = request
        .avoid
        .iter()
        .map(|g| g.resolve("avoid"))
        .collect::<Result<Vec<_>, String>>()
        .map_err(bad)?;
    let horizon = request
        .horizon
        .map(|h| {
            usize::try_from(h)
                .ok()
                .filter(|h| (1..=32).contains(h))
                .ok_or(format!("horizon: {h} is not in 1-32"))
        })
        .transpose()
        .map_err(bad)?;
    let alternatives = request
        .alternatives
        .map(|k| {
            usize::try_from(k)
                .ok()
                .filter(|k| (1..=MAX_ALTERNATIVES).contains(k))
                .ok_or(format!("alternatives: {k} is not in 1-{MAX_ALTERNATIVES}"))
        })
        .transpose()
        .map_err(bad)?;
    let policy = match request.policy.as_deref() {
        None | Some("model") => PolicyChoice::Model,
        Some("demonstrated") => PolicyChoice::Demonstrated,
        Some(other) => return Err(bad(format!("policy: '{other}' is not model or demonstrated"))),
    };
    let plan_request = PlanRequest {
        object,
        from,
        to,
        excluded: &excluded,
        avoided: &avoided,
        horizon,
    };
    let (plan, alternatives) = backend
        .plan(&plan_request, alternatives, policy)
        .map_err(|f| (f.code, f.message))?;
    let mut doc = report::plan(
        backend.local().objects(),
        object,
        from,
        to,
        &plan,
        alternatives.as_deref(),
    );
    doc["policy"] = json!(policy.name());
    Ok(doc)
}

/// One JSON request per stdin line, one JSON answer per stdout line in the same order;
/// a bad line answers `{"error": ...}` and the rest still run. Exits 3 at the end if
/// the daemon could not be reached for some line.
fn batch(backend: &mut Backend) -> Result<u8, Failure> {
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    let mut code = 0;
    for line in stdin.lock().lines() {
        let line = line.map_err(|e| Failure::other(format!("reading stdin: {e}")))?;
        let doc = batch_line(backend, &line).unwrap_or_else(|(c, e)| {
            if c == 3 {
                code = 3;
            }
            json!({"error": e})
        });
        writeln!(out, "{doc}").map_err(|e| Failure::other(format!("writing output: {e}")))?;
    }
    Ok(code)
}
