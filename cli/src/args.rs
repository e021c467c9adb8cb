//! Command-line arguments: parsed by clap into typed values, grasps and objects
//! resolved while parsing so a bad value fails naming its flag.

use clap::{Args, Parser, Subcommand, ValueEnum};
use inhand_policies::{
    Candidate, DEFAULT_QUALITY_THRESHOLD, DEFAULT_QUALITY_WEIGHT, DEFAULT_RELEVANCE_THRESHOLD, GraspId,
    MAX_ALTERNATIVES, ObjectCatalog, ObjectId, Taxonomy,
};
use std::sync::OnceLock;

/// Grasp-sequence planner for in-hand manipulation with anthropomorphic robot hands.
#[derive(Parser, Debug)]
#[command(name = "inhand", version, about, max_term_width = 100)]
pub struct Cli {
    /// Compute in this process instead of asking the inhandd daemon.
    #[arg(long, global = true)]
    pub offline: bool,
    /// Print one JSON document on stdout instead of tables.
    #[arg(long, global = true)]
    pub json: bool,
    /// Expert prior table to use instead of the shipped one (half-matrix N/a/h form;
    /// see `inhand prior`); with --offline only (a daemon has its own).
    #[arg(long, global = true, value_name = "FILE")]
    pub prior: Option<std::path::PathBuf>,
    /// With --offline: read the learned model from this state directory (read-only;
    /// not while a daemon owns it).
    #[arg(long, global = true, value_name = "DIR")]
    pub state_dir: Option<std::path::PathBuf>,
    /// The daemon's service prefix (as given to `inhandd --service-prefix`).
    #[arg(long, global = true, value_name = "PREFIX", default_value = inhand_schemas::services::DEFAULT_PREFIX)]
    pub service_prefix: String,
    /// How long to wait for each daemon answer, in milliseconds.
    #[arg(long, global = true, value_name = "MS", default_value_t = 2000,
          value_parser = clap::value_parser!(u64).range(1..=600_000))]
    pub timeout_ms: u64,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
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
    /// What to learn next: the parent sets to ask a human to demonstrate (highest
    /// normalised entropy), or with --trials the transitions to try on the robot.
    Suggest(SuggestArgs),
    /// The expert prior table: print it, derive it from the rules, explain a pair.
    Prior(PriorArgs),
    /// Report an executed transition to the daemon's learner.
    Report(ReportArgs),
    /// Report a human demonstration (a grasp sequence, the last grasp the task) to
    /// the daemon's learner.
    Demonstrate(DemonstrateArgs),
    /// The daemon's statistics.
    Stats,
    /// Planning latency over every transport, with baselines from the same run (runs
    /// `inhand-bench`; `inhand bench --help` lists its flags).
    #[command(disable_help_flag = true)]
    Bench(BenchArgs),
    /// The learning experiments: from a simulated teacher, from a simulated robot.
    #[command(subcommand)]
    Experiment(ExperimentCommand),
    /// The grasp taxonomy.
    Grasps,
    /// The object classes, their members and compatible grasps.
    Objects,
}

#[derive(Args, Debug)]
pub struct PlanArgs {
    /// Object class or member object, e.g. pen, "test tube", can.
    #[arg(long, value_parser = parse_object, required_unless_present = "batch")]
    pub object: Option<ObjectId>,
    /// Current grasp: id 1-33 or name, e.g. 8 or prismatic-2-finger.
    #[arg(long, value_parser = parse_grasp, required_unless_present = "batch")]
    pub from: Option<GraspId>,
    /// Task grasp: id 1-33 or name.
    #[arg(long, value_parser = parse_grasp, required_unless_present = "batch")]
    pub to: Option<GraspId>,
    /// A transition not to use, FROM-TO (e.g. 6-22); repeatable.
    #[arg(long, value_parser = parse_transition, value_name = "FROM-TO")]
    pub exclude: Vec<(GraspId, GraspId)>,
    /// A grasp not to pass through; repeatable.
    #[arg(long, value_parser = parse_grasp, value_name = "GRASP")]
    pub avoid: Vec<GraspId>,
    /// Also list the K best distinct sequences (1-16).
    #[arg(long, value_name = "K", allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(1..=MAX_ALTERNATIVES as i64))]
    pub alternatives: Option<u16>,
    /// Most transitions in a plan (1-32; default 9, the seed's D).
    #[arg(long, value_name = "D", allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(1..=32))]
    pub horizon: Option<u16>,
    /// Which policy to follow: the learned model's optimum, or the greedy walk of the
    /// policy learned from human demonstrations.
    #[arg(long, value_enum, default_value = "model")]
    pub policy: PolicyChoice,
    /// Read one JSON request per stdin line, write one JSON result per line.
    #[arg(long, conflicts_with_all = ["object", "from", "to", "exclude", "avoid", "alternatives", "horizon", "policy"])]
    pub batch: bool,
}

/// The policy a plan follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PolicyChoice {
    /// The optimal policy of the learned transition model.
    Model,
    /// The greedy walk of the policy learned from demonstrations (eq. 4.23).
    Demonstrated,
}

impl PolicyChoice {
    /// Its name in JSON documents.
    pub fn name(self) -> &'static str {
        match self {
            PolicyChoice::Model => "model",
            PolicyChoice::Demonstrated => "demonstrated",
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Method {
    /// Quality threshold, then relevance (the seed's choice).
    QualityFirst,
    /// Relevance threshold, then quality.
    RelevanceFirst,
    /// Weighted sum of quality and relevance.
    Weighted,
}

#[derive(Args, Debug)]
pub struct RankArgs {
    /// Object class or member object.
    #[arg(long, value_parser = parse_object)]
    pub object: ObjectId,
    /// Task grasp: id 1-33 or name.
    #[arg(long, value_parser = parse_grasp)]
    pub task: GraspId,
    /// A candidate: GRASP[:QUALITY[:ID]], quality in [0, 1], id a whole number; repeatable.
    #[arg(long, value_parser = parse_candidate, value_name = "GRASP[:QUALITY[:ID]]", required = true)]
    pub candidate: Vec<Candidate>,
    /// How quality and relevance merge.
    #[arg(long, value_enum, default_value = "quality-first")]
    pub method: Method,
    /// Quality threshold of quality-first.
    #[arg(long, value_parser = parse_unit, allow_negative_numbers = true, default_value_t = DEFAULT_QUALITY_THRESHOLD)]
    pub quality_threshold: f64,
    /// Relevance threshold of relevance-first.
    #[arg(long, value_parser = parse_unit, allow_negative_numbers = true, default_value_t = DEFAULT_RELEVANCE_THRESHOLD)]
    pub relevance_threshold: f64,
    /// Weight of quality in weighted (relevance gets 1 - w).
    #[arg(long, value_parser = parse_unit, allow_negative_numbers = true, default_value_t = DEFAULT_QUALITY_WEIGHT)]
    pub quality_weight: f64,
}

#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("result").required(true).args(["success", "failure"])))]
pub struct ReportArgs {
    /// Object class or member object.
    #[arg(long, value_parser = parse_object)]
    pub object: ObjectId,
    /// Grasp before the attempt.
    #[arg(long, value_parser = parse_grasp)]
    pub from: GraspId,
    /// Grasp aimed at.
    #[arg(long, value_parser = parse_grasp)]
    pub to: GraspId,
    /// The transition reached its grasp.
    #[arg(long)]
    pub success: bool,
    /// The transition failed.
    #[arg(long)]
    pub failure: bool,
}

#[derive(Args, Debug)]
pub struct DemonstrateArgs {
    /// Object class or member object.
    #[arg(long, value_parser = parse_object)]
    pub object: ObjectId,
    /// The grasps the human went through, comma-separated ids or names, first to last
    /// (the last is the task grasp), e.g. 8,6,22,2,15.
    #[arg(long, value_parser = parse_sequence, value_name = "G,G,...")]
    pub sequence: Sequence,
}

/// A grasp sequence given on the command line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sequence(pub Vec<GraspId>);

/// `inhand bench`'s own flags, passed to the `inhand-bench` harness as they are.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// The harness's flags (`--spawn`, `--quick`, `--clients N`, `--events-per-s R`).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "FLAGS")]
    pub args: Vec<String>,
}

#[derive(Subcommand, Debug)]
pub enum ExperimentCommand {
    /// Learning a policy from a simulated teacher's demonstrations (5.1.1).
    Teacher(TeacherArgs),
    /// Learning P from a simulated robot's trials: random, active and policy counts.
    SelfExperience(SelfExperienceArgs),
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum SelectionArg {
    /// Parent sets at random.
    Batch,
    /// The highest normalised entropy.
    Active,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum ObserveArg {
    /// The first transition of each demonstrated sequence.
    First,
    /// All of them.
    All,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum TeacherArg {
    /// Draws from its policy.
    Stochastic,
    /// Always its best action.
    Greedy,
}

#[derive(Args, Debug)]
pub struct TeacherArgs {
    /// Object class.
    #[arg(long, value_parser = parse_object, default_value = "orange")]
    pub object: ObjectId,
    /// How parent sets are chosen; repeat to overlay configurations.
    #[arg(long, value_enum, default_values_t = [SelectionArg::Batch])]
    pub selection: Vec<SelectionArg>,
    /// Parent sets per round; repeat to overlay configurations.
    #[arg(long, default_values_t = [100u64], value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub set_size: Vec<u64>,
    /// Which transitions of a demonstration are learned from.
    #[arg(long, value_enum, default_value = "all")]
    pub observe: ObserveArg,
    /// The teacher's behaviour.
    #[arg(long, value_enum, default_value = "stochastic")]
    pub teacher: TeacherArg,
    /// Transitions to observe.
    #[arg(long, default_value_t = 80_000, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub transitions: u64,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A short run (5,000 transitions).
    #[arg(long)]
    pub quick: bool,
    /// Draw the curves into this PNG file.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<String>,
}

#[derive(Args, Debug)]
pub struct SelfExperienceArgs {
    /// Object class.
    #[arg(long, value_parser = parse_object, default_value = "orange")]
    pub object: ObjectId,
    /// Physical trials per strategy.
    #[arg(long, default_value_t = 1_000, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub trials: u64,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A short run (200 trials).
    #[arg(long)]
    pub quick: bool,
    /// Draw the curves into this PNG file.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<String>,
}

#[derive(Args, Debug)]
pub struct ClassifyArgs {
    /// Cylinder diameter in millimetres.
    #[arg(long, value_parser = parse_length, allow_negative_numbers = true)]
    pub diameter_mm: f64,
    /// Cylinder length in millimetres.
    #[arg(long, value_parser = parse_length, allow_negative_numbers = true)]
    pub length_mm: f64,
}

#[derive(Args, Debug)]
pub struct SuggestArgs {
    /// Object class or member object.
    #[arg(long, value_parser = parse_object)]
    pub object: ObjectId,
    /// How many suggestions.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub count: u64,
    /// Suggest transitions to try on the robot (from the learned model) instead of
    /// parent sets to demonstrate.
    #[arg(long)]
    pub trials: bool,
}

#[derive(Args, Debug)]
pub struct GraphArgs {
    /// Object class; without it, the object-independent prior.
    #[arg(long, value_parser = parse_object)]
    pub object: Option<ObjectId>,
}

#[derive(Args, Debug)]
pub struct PriorArgs {
    /// Print the table derived from the taxonomy by the rules of PRIOR.md.
    #[arg(long)]
    pub derive: bool,
    /// Explain how the rules classify one pair, e.g. 22-2.
    #[arg(long, value_parser = parse_transition, value_name = "A-B", conflicts_with = "derive")]
    pub explain: Option<(GraspId, GraspId)>,
}

pub fn taxonomy() -> &'static Taxonomy {
    static TAXONOMY: OnceLock<Taxonomy> = OnceLock::new();
    TAXONOMY.get_or_init(Taxonomy::shipped)
}

pub fn catalog() -> &'static ObjectCatalog {
    static CATALOG: OnceLock<ObjectCatalog> = OnceLock::new();
    CATALOG.get_or_init(|| ObjectCatalog::shipped(taxonomy()))
}

pub fn parse_grasp(text: &str) -> Result<GraspId, String> {
    taxonomy().parse_grasp(text).map_err(|e| e.to_string())
}

pub fn parse_sequence(text: &str) -> Result<Sequence, String> {
    let grasps = text
        .split(',')
        .enumerate()
        .map(|(i, g)| parse_grasp(g.trim()).map_err(|e| format!("grasp {} of the sequence: {e}", i + 1)))
        .collect::<Result<Vec<_>, String>>()?;
    if grasps.len() < 2 {
        return Err("a demonstration has at least two grasps (one transition), e.g. 8,6,22,2,15".into());
    }
    if grasps.len() > inhand_policies::MAX_PLAN_LEN {
        return Err(format!(
            "{} grasps; a demonstration has at most {}",
            grasps.len(),
            inhand_policies::MAX_PLAN_LEN
        ));
    }
    Ok(Sequence(grasps))
}

pub fn parse_object(text: &str) -> Result<ObjectId, String> {
    catalog().resolve(text).map_err(|e| e.to_string())
}

pub fn parse_transition(text: &str) -> Result<(GraspId, GraspId), String> {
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

pub fn parse_unit(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("'{text}' is not a number in [0, 1]")),
    }
}

pub fn parse_length(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 10_000.0 => Ok(v),
        _ => Err(format!("'{text}' is not a length in (0, 10000] mm")),
    }
}

pub fn parse_candidate(text: &str) -> Result<Candidate, String> {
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
