//! `inhand`: plan grasp sequences, rank initial grasps, classify objects.

use clap::{Args, Parser, Subcommand, ValueEnum};
use inhand_client::report;
use inhand_policies::{
    Candidate, DEFAULT_QUALITY_THRESHOLD, DEFAULT_QUALITY_WEIGHT, DEFAULT_RELEVANCE_THRESHOLD, ExpertTable,
    GraspId, MAX_ALTERNATIVES, MAX_CANDIDATES, MergeMethod, ObjectCatalog, ObjectId, Plan, PlanRequest,
    Planner, PlannerConfig, RankedCandidate, SHIPPED_PRIOR_HEADER, Taxonomy, derive_pair, derive_table,
    transition_graph_dot,
};
use serde::Deserialize;
use serde_json::{Value, json};
use std::io::{BufRead, Write};
use std::process::ExitCode;
use std::sync::OnceLock;

/// Grasp-sequence planner for in-hand manipulation with anthropomorphic robot hands.
#[derive(Parser, Debug)]
#[command(name = "inhand", version, about, max_term_width = 100)]
struct Cli {
    /// Compute in this process instead of asking the inhandd daemon.
    #[arg(long, global = true)]
    offline: bool,
    /// Print one JSON document on stdout instead of tables.
    #[arg(long, global = true)]
    json: bool,
    /// Expert prior table to use instead of the shipped one (half-matrix N/a/h form;
    /// see `inhand prior`).
    #[arg(long, global = true, value_name = "FILE")]
    prior: Option<std::path::PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The most likely grasp sequence from the current grasp to the task grasp.
    Plan(PlanArgs),
    /// Rank candidate initial grasps by how likely they lead to the task grasp.
    Rank(RankArgs),
    /// Classify a cylinder (diameter, length) into an object class (naive Bayes).
    Classify(ClassifyArgs),
    /// Key grasps of the object-independent prior: linkability and walk frequency.
    KeyGrasps,
    /// The whole model: grasps, object classes and every transition probability.
    ExportModel,
    /// The transition graph as Graphviz DOT.
    Graph(GraphArgs),
    /// The expert prior table: print it, derive it from the rules, explain a pair.
    Prior(PriorArgs),
    /// The grasp taxonomy.
    Grasps,
    /// The object classes, their members and compatible grasps.
    Objects,
}

#[derive(Args, Debug)]
struct PlanArgs {
    /// Object class or member object, e.g. pen, "test tube", can.
    #[arg(long, value_parser = parse_object, required_unless_present = "batch")]
    object: Option<ObjectId>,
    /// Current grasp: id 1-33 or name, e.g. 8 or prismatic-2-finger.
    #[arg(long, value_parser = parse_grasp, required_unless_present = "batch")]
    from: Option<GraspId>,
    /// Task grasp: id 1-33 or name.
    #[arg(long, value_parser = parse_grasp, required_unless_present = "batch")]
    to: Option<GraspId>,
    /// A transition not to use, FROM-TO (e.g. 6-22); repeatable.
    #[arg(long, value_parser = parse_transition, value_name = "FROM-TO")]
    exclude: Vec<(GraspId, GraspId)>,
    /// A grasp not to pass through; repeatable.
    #[arg(long, value_parser = parse_grasp, value_name = "GRASP")]
    avoid: Vec<GraspId>,
    /// Also list the K best distinct sequences (1-16).
    #[arg(long, value_name = "K", allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(1..=MAX_ALTERNATIVES as i64))]
    alternatives: Option<u16>,
    /// Most transitions in a plan (1-32; default 9, the seed's D).
    #[arg(long, value_name = "D", allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(1..=32))]
    horizon: Option<u16>,
    /// Read one JSON request per stdin line, write one JSON result per line.
    #[arg(long, conflicts_with_all = ["object", "from", "to", "exclude", "avoid", "alternatives", "horizon"])]
    batch: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Method {
    /// Quality threshold, then relevance (the seed's choice).
    QualityFirst,
    /// Relevance threshold, then quality.
    RelevanceFirst,
    /// Weighted sum of quality and relevance.
    Weighted,
}

#[derive(Args, Debug)]
struct RankArgs {
    /// Object class or member object.
    #[arg(long, value_parser = parse_object)]
    object: ObjectId,
    /// Task grasp: id 1-33 or name.
    #[arg(long, value_parser = parse_grasp)]
    task: GraspId,
    /// A candidate: GRASP[:QUALITY[:ID]], quality in [0, 1], id a whole number; repeatable.
    #[arg(long, value_parser = parse_candidate, value_name = "GRASP[:QUALITY[:ID]]", required = true)]
    candidate: Vec<Candidate>,
    /// How quality and relevance merge.
    #[arg(long, value_enum, default_value = "quality-first")]
    method: Method,
    /// Quality threshold of quality-first.
    #[arg(long, value_parser = parse_unit, allow_negative_numbers = true, default_value_t = DEFAULT_QUALITY_THRESHOLD)]
    quality_threshold: f64,
    /// Relevance threshold of relevance-first.
    #[arg(long, value_parser = parse_unit, allow_negative_numbers = true, default_value_t = DEFAULT_RELEVANCE_THRESHOLD)]
    relevance_threshold: f64,
    /// Weight of quality in weighted (relevance gets 1 - w).
    #[arg(long, value_parser = parse_unit, allow_negative_numbers = true, default_value_t = DEFAULT_QUALITY_WEIGHT)]
    quality_weight: f64,
}

#[derive(Args, Debug)]
struct ClassifyArgs {
    /// Cylinder diameter in millimetres.
    #[arg(long, value_parser = parse_length, allow_negative_numbers = true)]
    diameter_mm: f64,
    /// Cylinder length in millimetres.
    #[arg(long, value_parser = parse_length, allow_negative_numbers = true)]
    length_mm: f64,
}

#[derive(Args, Debug)]
struct GraphArgs {
    /// Object class; without it, the object-independent prior.
    #[arg(long, value_parser = parse_object)]
    object: Option<ObjectId>,
}

#[derive(Args, Debug)]
struct PriorArgs {
    /// Print the table derived from the taxonomy by the rules of PRIOR.md.
    #[arg(long)]
    derive: bool,
    /// Explain how the rules classify one pair, e.g. 22-2.
    #[arg(long, value_parser = parse_transition, value_name = "A-B", conflicts_with = "derive")]
    explain: Option<(GraspId, GraspId)>,
}

fn taxonomy() -> &'static Taxonomy {
    static TAXONOMY: OnceLock<Taxonomy> = OnceLock::new();
    TAXONOMY.get_or_init(Taxonomy::shipped)
}

fn catalog() -> &'static ObjectCatalog {
    static CATALOG: OnceLock<ObjectCatalog> = OnceLock::new();
    CATALOG.get_or_init(|| ObjectCatalog::shipped(taxonomy()))
}

fn parse_grasp(text: &str) -> Result<GraspId, String> {
    taxonomy().parse_grasp(text).map_err(|e| e.to_string())
}

fn parse_object(text: &str) -> Result<ObjectId, String> {
    catalog().resolve(text).map_err(|e| e.to_string())
}

fn parse_transition(text: &str) -> Result<(GraspId, GraspId), String> {
    let (a, b) = text
        .split_once('-')
        .filter(|(a, b)| {
            !a.is_empty() && !b.is_empty() && a.trim().parse::<u8>().is_ok() && b.trim().parse::<u8>().is_ok()
        })
        .ok_or_else(|| format!("'{text}' is not a transition FROM-TO of grasp ids, such as 6-22"))?;
    let (a, b) = (parse_grasp(a)?, parse_grasp(b)?);
    if a == b {
        return Err(format!(
            "'{text}' goes from a grasp to itself; staying is not a transition"
        ));
    }
    Ok((a, b))
}

fn parse_unit(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("'{text}' is not a number in [0, 1]")),
    }
}

fn parse_length(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 10_000.0 => Ok(v),
        _ => Err(format!("'{text}' is not a length in (0, 10000] mm")),
    }
}

fn parse_candidate(text: &str) -> Result<Candidate, String> {
    let mut parts = text.split(':');
    let grasp = parse_grasp(parts.next().unwrap_or(""))?;
    let quality = parts
        .next()
        .map(|q| parse_unit(q).map_err(|e| format!("quality {e}")))
        .transpose()?;
    let id = parts
        .next()
        .map(|id| {
            id.trim()
                .parse::<u64>()
                .map_err(|_| format!("id '{id}' is not a whole number"))
        })
        .transpose()?;
    if parts.next().is_some() {
        return Err(format!("'{text}' has more than GRASP:QUALITY:ID"));
    }
    Ok(Candidate { grasp, quality, id })
}

/// An error meant for the user: one line, exit code 2 (invalid input) or 1.
struct Failure {
    code: u8,
    message: String,
}

impl Failure {
    fn input(message: impl Into<String>) -> Failure {
        Failure {
            code: 2,
            message: message.into(),
        }
    }
}

fn main() -> ExitCode {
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
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("inhand: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// The planner for this invocation; `--prior` is read only by commands that plan.
fn build_planner(cli: &Cli, needs_prior: bool) -> Result<Planner, Failure> {
    let prior = cli.prior.as_ref().filter(|_| needs_prior);
    let table = match prior {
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
        let flag = prior
            .as_ref()
            .map(|p| format!("--prior {}: ", p.display()))
            .unwrap_or_default();
        Failure::input(format!("{flag}{e}"))
    })
}

fn run(cli: Cli) -> Result<(), Failure> {
    let needs_planner = !matches!(
        cli.command,
        Command::Grasps | Command::Objects | Command::Classify(_)
    );
    if !cli.offline && needs_planner {
        return Err(Failure::input(
            "this version computes in-process only: pass --offline (the inhandd daemon arrives in a later version)",
        ));
    }
    let planner = build_planner(&cli, needs_planner)?;
    let out = std::io::stdout();
    let mut out = out.lock();
    let write = |out: &mut dyn Write, text: &str| -> Result<(), Failure> {
        out.write_all(text.as_bytes()).map_err(|e| Failure {
            code: 1,
            message: format!("writing output: {e}"),
        })
    };
    match &cli.command {
        Command::Plan(args) if args.batch => return batch(&planner, &mut out),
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
                run_plan(&planner, &request, args.alternatives.map(usize::from)).map_err(Failure::input)?;
            if cli.json {
                let doc = report::plan(
                    &planner,
                    request.object,
                    request.from,
                    request.to,
                    &plan,
                    alternatives.as_deref(),
                );
                write(&mut out, &format!("{doc}\n"))?;
            } else {
                write(
                    &mut out,
                    &human_plan(&planner, &request, &plan, alternatives.as_deref()),
                )?;
            }
        }
        Command::Rank(args) => {
            if args.candidate.len() > MAX_CANDIDATES {
                return Err(Failure::input(format!(
                    "--candidate given {} times; at most {MAX_CANDIDATES}",
                    args.candidate.len()
                )));
            }
            let (method, name) = match args.method {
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
            };
            let mut ranked = vec![RankedCandidate::EMPTY; args.candidate.len()];
            let n = planner
                .rank(args.object, args.task, &args.candidate, method, &mut ranked)
                .map_err(|e| Failure::input(e.to_string()))?;
            let ranked = &ranked[..n];
            if cli.json {
                write(
                    &mut out,
                    &format!(
                        "{}\n",
                        report::rank(&planner, args.object, args.task, name, ranked)
                    ),
                )?;
            } else {
                write(&mut out, &human_rank(&planner, args, name, ranked))?;
            }
        }
        Command::Classify(args) => {
            let c = planner
                .objects()
                .classify(args.diameter_mm, args.length_mm)
                .map_err(|e| Failure::input(e.to_string()))?;
            let posterior = &c.posterior[..c.count];
            if cli.json {
                write(
                    &mut out,
                    &format!("{}\n", report::classify(&planner, c.class, posterior)),
                )?;
            } else {
                let mut text = String::new();
                let class = planner
                    .objects()
                    .class(c.class)
                    .map(|c| c.name.as_str())
                    .unwrap_or("");
                text.push_str(&format!(
                    "cylinder {} x {} mm: {class}\n",
                    args.diameter_mm, args.length_mm
                ));
                for (class, p) in planner.objects().classes().iter().zip(posterior) {
                    text.push_str(&format!("  {:<12} {:>8.4}\n", class.slug, p));
                }
                write(&mut out, &text)?;
            }
        }
        Command::KeyGrasps => {
            let ranking = planner.key_grasps();
            if cli.json {
                write(&mut out, &format!("{}\n", report::key_grasps(&planner, &ranking)))?;
            } else {
                let mut text = format!(
                    "{:>4}  {:<24} {:>11} {:>9} {:>7}\n",
                    "rank", "grasp", "linkability", "frequency", "score"
                );
                for (k, s) in ranking.iter().enumerate() {
                    let g = GraspId::from_index(s.state);
                    let name = planner.taxonomy().grasp(g).map(|g| g.name.as_str()).unwrap_or("");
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
                write(&mut out, &text)?;
            }
        }
        Command::ExportModel => {
            let doc = report::export_model(&planner);
            let text = if cli.json {
                format!("{doc}\n")
            } else {
                serde_json::to_string_pretty(&doc).unwrap_or_default() + "\n"
            };
            write(&mut out, &text)?;
        }
        Command::Graph(args) => {
            let (title, matrix) = match args.object {
                Some(object) => {
                    let class = planner
                        .objects()
                        .class(object)
                        .map(|c| c.name.clone())
                        .unwrap_or_default();
                    (class, planner.model().matrix(object).unwrap_or(&[]).to_vec())
                }
                None => ("object-independent prior".to_string(), planner.prior_matrix()),
            };
            let dot = transition_graph_dot(&title, planner.taxonomy(), &matrix);
            if cli.json {
                write(&mut out, &format!("{}\n", json!({"title": title, "dot": dot})))?;
            } else {
                write(&mut out, &dot)?;
            }
        }
        Command::Prior(args) => {
            let text = if let Some((a, b)) = args.explain {
                let (ga, gb) = (taxonomy().grasp(a), taxonomy().grasp(b));
                let (Some(ga), Some(gb)) = (ga, gb) else {
                    return Err(Failure::input("--explain: unknown grasp"));
                };
                let d = derive_pair(ga, gb);
                if cli.json {
                    format!(
                        "{}\n",
                        json!({"a": a.0, "b": b.0, "category": d.category.symbol().to_string(),
                               "actions": d.actions, "reasons": d.reasons,
                               "in_use": planner.prior_table().get(a, b).symbol().to_string()})
                    )
                } else {
                    let mut text = format!("{} {} <-> {} {}\n", a, ga.name, b, gb.name);
                    for r in &d.reasons {
                        text.push_str(&format!("  {r}\n"));
                    }
                    text.push_str(&format!(
                        "  rules give {}; the table in use has {}\n",
                        d.category.symbol(),
                        planner.prior_table().get(a, b).symbol()
                    ));
                    text
                }
            } else {
                let table = if args.derive {
                    derive_table(taxonomy())
                } else {
                    planner.prior_table().clone()
                };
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
            };
            write(&mut out, &text)?;
        }
        Command::Grasps => {
            let text = if cli.json {
                let grasps: Vec<Value> = taxonomy()
                    .grasps()
                    .iter()
                    .map(|g| {
                        json!({"id": g.id.0, "name": g.name, "slug": g.slug,
                            "type": format!("{:?}", g.kind).to_lowercase(),
                            "opposition": format!("{:?}", g.opposition).to_lowercase(),
                            "thumb": format!("{:?}", g.thumb).to_lowercase(),
                            "vf1": g.vf1.to_string(), "vf2": g.vf2.to_string(),
                            "vf3": g.vf3.map(|v| v.to_string())})
                    })
                    .collect();
                format!("{}\n", json!({"grasps": grasps, "failure_state": "phi"}))
            } else {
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
                        format!("{:?}", g.kind).to_lowercase(),
                        format!("{:?}", g.opposition).to_lowercase(),
                        format!("{:?}", g.thumb).to_lowercase(),
                        g.vf1.to_string(),
                        g.vf2.to_string(),
                        g.vf3.map(|v| v.to_string()).unwrap_or_default()
                    ));
                }
                text.push_str("plus the failure state (phi): absorbing, reached when a transition fails\n");
                text
            };
            write(&mut out, &text)?;
        }
        Command::Objects => {
            let text = if cli.json {
                let classes: Vec<Value> = catalog()
                    .classes()
                    .iter()
                    .map(|c| {
                        json!({"name": c.slug, "title": c.name, "members": c.members,
                            "compatible": c.compatible_grasps().iter().map(|g| g.0).collect::<Vec<_>>(),
                            "diameter_mm": {"mean": c.diameter_mm.mean, "variance": c.diameter_mm.variance},
                            "length_mm": {"mean": c.length_mm.mean, "variance": c.length_mm.variance}})
                    })
                    .collect();
                format!("{}\n", json!({"objects": classes}))
            } else {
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
            };
            write(&mut out, &text)?;
        }
    }
    Ok(())
}

fn run_plan(
    planner: &Planner,
    request: &PlanRequest<'_>,
    alternatives: Option<usize>,
) -> Result<(Plan, Option<Vec<Plan>>), String> {
    let mut scratch = planner.scratch();
    match alternatives {
        None => Ok((
            planner.plan(request, &mut scratch).map_err(|e| e.to_string())?,
            None,
        )),
        Some(k) => {
            let mut out = vec![Plan::UNREACHABLE; k];
            let found = planner
                .alternatives(request, k, &mut scratch, &mut out)
                .map_err(|e| e.to_string())?;
            out.truncate(found);
            let best = out.first().copied().unwrap_or(Plan::UNREACHABLE);
            Ok((best, Some(out)))
        }
    }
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
    let grasps = planner.grasps(plan);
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
            let seq: Vec<String> = planner.grasps(a).iter().map(|g| g.to_string()).collect();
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

fn human_rank(planner: &Planner, args: &RankArgs, method: &str, ranked: &[RankedCandidate]) -> String {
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
        let seq: Vec<String> = planner.grasps(&r.plan).iter().map(|g| g.to_string()).collect();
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
}

fn batch_line(planner: &Planner, line: &str) -> Result<Value, String> {
    let request: BatchRequest = serde_json::from_str(line).map_err(|e| format!("bad request: {e}"))?;
    let object = parse_object(&request.object).map_err(|e| format!("object: {e}"))?;
    let from = request.from.resolve("from")?;
    let to = request.to.resolve("to")?;
    let excluded = request
        .exclude
        .iter()
        .map(|(a, b)| Ok((a.resolve("exclude")?, b.resolve("exclude")?)))
        .collect::<Result<Vec<_>, String>>()?;
    let avoided = request
        .avoid
        .iter()
        .map(|g| g.resolve("avoid"))
        .collect::<Result<Vec<_>, String>>()?;
    let horizon = request
        .horizon
        .map(|h| {
            usize::try_from(h)
                .ok()
                .filter(|h| (1..=32).contains(h))
                .ok_or(format!("horizon: {h} is not in 1-32"))
        })
        .transpose()?;
    let alternatives = request
        .alternatives
        .map(|k| {
            usize::try_from(k)
                .ok()
                .filter(|k| (1..=MAX_ALTERNATIVES).contains(k))
                .ok_or(format!("alternatives: {k} is not in 1-{MAX_ALTERNATIVES}"))
        })
        .transpose()?;
    let plan_request = PlanRequest {
        object,
        from,
        to,
        excluded: &excluded,
        avoided: &avoided,
        horizon,
    };
    let (plan, alternatives) = run_plan(planner, &plan_request, alternatives)?;
    Ok(report::plan(
        planner,
        object,
        from,
        to,
        &plan,
        alternatives.as_deref(),
    ))
}

fn batch(planner: &Planner, out: &mut dyn Write) -> Result<(), Failure> {
    let stdin = std::io::stdin();
    for line in stdin.lock().lines() {
        let line = line.map_err(|e| Failure {
            code: 1,
            message: format!("reading stdin: {e}"),
        })?;
        let doc = batch_line(planner, &line).unwrap_or_else(|e| json!({"error": e}));
        writeln!(out, "{doc}").map_err(|e| Failure {
            code: 1,
            message: format!("writing output: {e}"),
        })?;
    }
    Ok(())
}
