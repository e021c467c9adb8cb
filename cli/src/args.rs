//! Command-line arguments: parsed by clap into typed values, grasps and objects
//! resolved while parsing so a bad value fails naming its flag. Every subcommand's
//! help lists its own flags, then the global ones, and ends with two examples and the
//! exit codes.

use clap::{Args, Parser, Subcommand, ValueEnum};
use inhand_policies::{
    DEFAULT_QUALITY_THRESHOLD, DEFAULT_QUALITY_WEIGHT, DEFAULT_RELEVANCE_THRESHOLD, GraspId,
    MAX_ALTERNATIVES, ObjectId,
};

/// The end of a subcommand's help: two examples and the exit codes.
macro_rules! examples {
    ($first:literal, $second:literal) => {
        concat!(
            "Examples:\n  ",
            $first,
            "\n  ",
            $second,
            "\n\nExit codes: 0 answered (an unreachable task is an answer; a closed stdout ends quietly), 1 any other failure (writing a file or a plot), 2 invalid input (flags, values, the prefix, a request the planner refuses), 3 the daemon cannot be used (not running, another version or catalog, another user's, full), 4 the --state-dir cannot be used (in use by a daemon, missing, damaged, unsafe)."
        )
    };
}

/// The one-line description of inhand, for `inhand --help`.
const ABOUT: &str =
    "inhand: plans how a robot hand regrasps an object, from the grasp it holds to the grasp its task needs.";

/// `--version`: the release and the wire schema it speaks (a daemon of another
/// schema is refused at connect).
pub static VERSION: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| {
    format!(
        "{} (wire schema {})",
        env!("CARGO_PKG_VERSION"),
        inhand_schemas::SCHEMA_VERSION
    )
});

/// The `inhand` command line.
#[derive(Parser, Debug)]
#[command(name = "inhand", version = VERSION.as_str(), about = ABOUT, max_term_width = 100,
          after_help = "Answers come from the inhandd daemon at --service-prefix, or from this process with --offline.\nExit codes: 0 answered (an unreachable task is an answer; a closed stdout ends quietly), 1 any other failure (writing a file or a plot), 2 invalid input (flags, values, the prefix, a request the planner refuses), 3 the daemon cannot be used (not running, another version or catalog, another user's, full), 4 the --state-dir cannot be used (in use by a daemon, missing, damaged, unsafe).")]
pub struct Cli {
    /// Compute in this process instead of asking the inhandd daemon.
    #[arg(long, global = true, help_heading = "Global options")]
    pub offline: bool,
    /// Print one JSON document on stdout instead of tables.
    #[arg(long, global = true, help_heading = "Global options")]
    pub json: bool,
    /// Expert prior table to use instead of the shipped one (half-matrix N/a/h form;
    /// see `inhand prior`); with --offline only (a daemon has its own).
    #[arg(long, global = true, value_name = "FILE", help_heading = "Global options")]
    pub prior: Option<std::path::PathBuf>,
    /// The hand to plan for: a shipped profile (shadow, the default; allegro; see
    /// `inhand hands`) or a profile file. With a daemon, the hand it was started with
    /// when that is a profile file of its own (checked against the daemon's catalog;
    /// the shipped hands are recognised without it).
    #[arg(
        long,
        global = true,
        value_name = "NAME|FILE",
        help_heading = "Global options"
    )]
    pub hand: Option<String>,
    /// With --offline: read the learned model from this state directory (read-only;
    /// not while a daemon owns it).
    #[arg(long, global = true, value_name = "DIR", help_heading = "Global options")]
    pub state_dir: Option<std::path::PathBuf>,
    /// The daemon's service prefix (as given to `inhandd --service-prefix`).
    #[arg(long, global = true, value_name = "PREFIX", default_value = inhand_schemas::services::DEFAULT_PREFIX,
          help_heading = "Global options")]
    pub service_prefix: String,
    /// How long to wait for each daemon answer, in milliseconds.
    #[arg(long, global = true, value_name = "MS", default_value_t = 2000,
          value_parser = clap::value_parser!(u64).range(1..=600_000), help_heading = "Global options")]
    pub timeout_ms: u64,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// The most likely grasp sequence from the current grasp to the task grasp.
    #[command(
        override_usage = "inhand plan --object <OBJECT> --from <GRASP> --to <GRASP> [OPTIONS]\n       inhand plan --batch < requests.jsonl",
        after_help = examples!(
            "inhand plan --object \"test tube\" --from 8 --to 15",
            "inhand plan --object pen --from 8 --to 15 --exclude 6-22 --alternatives 2"
        )
    )]
    Plan(PlanArgs),
    /// Rank candidate initial grasps by how likely they lead to the task grasp.
    #[command(
        override_usage = "inhand rank --object <OBJECT> --task <GRASP[@POSE]> --candidate <GRASP[@POSE][:QUALITY[:ID]]>... [OPTIONS]\n       inhand rank --object <OBJECT> --task <GRASP[@POSE]> --candidates <FILE|-> [OPTIONS]",
        after_help = examples!(
        "inhand rank --object can --task 8 --candidate 9:0.7 --candidate 6:0.9",
        "inhand rank --object can --task 8 --candidates synthesis.csv   (grasp,quality,id lines; JSON too; - for stdin)"
    ))]
    Rank(RankArgs),
    /// Classify a cylinder (diameter, length) into an object class (naive Bayes), or
    /// fit one to a segmented point cloud first.
    #[command(
        override_usage = "inhand classify --diameter-mm <D> --length-mm <L>\n       inhand classify --cloud <FILE> [--units m|mm]",
        after_help = examples!(
        "inhand classify --diameter-mm 15 --length-mm 130",
        "inhand --json classify --cloud can.pcd --units m   (PLY, PCD or XYZ; a cylinder fitted, then classified)"
    ))]
    Classify(ClassifyArgs),
    /// Key grasps of the object-independent prior: linkability and walk frequency;
    /// with --object, key states (grasp@pose) of that object's augmented model.
    #[command(after_help = examples!(
        "inhand key-grasps",
        "inhand --offline key-grasps --object pen --walk-steps 10000   (the pen's states, the seed's sampled walk)"
    ))]
    KeyGrasps(KeyGraspsArgs),
    /// The whole model: grasps, object classes and every transition probability.
    #[command(after_help = examples!(
        "inhand --json export-model > robot-a.json   (then on robot B: inhandd --import robot-a.json)",
        "inhand --offline --state-dir ~/.local/state/inhand/inhand --json export-model"
    ))]
    ExportModel,
    /// The transition graph as Graphviz DOT.
    #[command(after_help = examples!("inhand graph --object pen | dot -Tpng > pen.png", "inhand --offline graph"))]
    Graph(GraphArgs),
    /// What to learn next: the parent sets to ask a human to demonstrate (highest
    /// normalised entropy), or with --trials the transitions to try on the robot.
    #[command(after_help = examples!("inhand suggest --object orange", "inhand suggest --object can --trials --count 10"))]
    Suggest(SuggestArgs),
    /// The expert prior table: print it, derive it from the rules, explain a pair.
    #[command(after_help = examples!("inhand prior", "inhand prior --explain 22-2"))]
    Prior(PriorArgs),
    /// Report an executed transition to the daemon's learner.
    #[command(
        override_usage = "inhand report --object <OBJECT> --from <GRASP[@POSE]> --to <GRASP[@POSE]> <--success|--failure> [OPTIONS]\n       inhand report --batch < outcomes.jsonl",
        after_help = examples!(
        "inhand report --object can --from 9 --to 8 --success",
        "inhand report --batch < outcomes.jsonl   ({\"object\":\"can\",\"from\":9,\"to\":8,\"success\":true} per line)"
    ))]
    Report(ReportArgs),
    /// Report a human demonstration (a grasp sequence, the last grasp the task) to
    /// the daemon's learner.
    #[command(after_help = examples!(
        "inhand demonstrate --object pen --sequence 8,6,22,5,15",
        "inhand demonstrate --object \"test tube\" --sequence prismatic-2-finger,fixed-hook"
    ))]
    Demonstrate(DemonstrateArgs),
    /// The daemon's statistics, and the other robots it imported counts from.
    #[command(after_help = examples!("inhand stats", "inhand --json --service-prefix robot-a stats --watch"))]
    Stats(StatsArgs),
    /// The model's changes as they happen: one line per new generation (which objects
    /// changed, events folded, fingerprint), JSON lines with --json.
    #[command(after_help = examples!("inhand watch", "inhand --json watch --count 10 --for-s 60"))]
    Watch(WatchArgs),
    /// A simulation farm: thousands of simulated hands execute the daemon's plans
    /// against a hidden ground truth and stream their outcomes to it; shows the learned
    /// model's distance to the truth against outcomes folded. Point it at a daemon of
    /// its own, never the robot's.
    #[command(after_help = examples!(
        "inhandd --service-prefix sim --state-dir /tmp/inhand-sim &",
        "inhand --service-prefix sim sim --hands 4096 --outcomes 1000000 --plot sim.png"
    ))]
    Sim(SimArgs),
    /// The robots the fleet bridge (`inhand-bridge`) beside the daemon sees: present or
    /// not, their last published sequence, and how far behind this model is of each.
    #[command(after_help = examples!("inhand fleet", "inhand --json fleet"))]
    Fleet,
    /// Planning latency over every transport, with baselines from the same run (runs
    /// `inhand-bench`; `inhand bench --help` lists its flags).
    #[command(disable_help_flag = true)]
    Bench(BenchArgs),
    /// The learning experiments: from a simulated teacher, from a simulated robot.
    #[command(subcommand, after_help = examples!(
        "inhand experiment teacher --plot teacher.png",
        "inhand --json experiment self-experience --trials 300"
    ))]
    Experiment(ExperimentCommand),
    /// The grasp taxonomy.
    #[command(after_help = examples!("inhand grasps", "inhand --json grasps"))]
    Grasps,
    /// The object classes, their members and compatible grasps.
    #[command(after_help = examples!("inhand objects", "inhand --json objects"))]
    Objects,
    /// A shell completion script for inhand, on stdout.
    #[command(after_help = examples!(
        "inhand completions bash > ~/.local/share/bash-completion/completions/inhand",
        "inhand completions zsh > ~/.zfunc/_inhand   (fish: ~/.config/fish/completions/inhand.fish)"
    ))]
    Completions(CompletionsArgs),
    /// The manual page of inhand (roff), on stdout.
    #[command(after_help = examples!(
        "inhand man > ~/.local/share/man/man1/inhand.1",
        "inhand man | man -l -"
    ))]
    Man,
    /// The shipped hand profiles: their parts, the grasps each holds and why not the rest.
    #[command(after_help = examples!("inhand hands", "inhand --offline --hand allegro plan --object pen --from 8 --to 15"))]
    Hands,
}

/// Flags of `inhand completions`.
#[derive(Args, Debug)]
pub struct CompletionsArgs {
    /// The shell.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// Flags of `inhand stats`.
#[derive(Args, Debug)]
pub struct StatsArgs {
    /// Print the statistics again after every model update, until interrupted (or
    /// --count updates, or --for-s seconds).
    #[arg(long)]
    pub watch: bool,
    /// With --watch: the updates, as `inhand watch` takes them.
    #[command(flatten)]
    pub until: WatchArgs,
}

/// Flags of `inhand watch`.
#[derive(Args, Debug)]
pub struct WatchArgs {
    /// Stop after N updates.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub count: Option<u64>,
    /// Stop after S seconds.
    #[arg(long, value_name = "S", value_parser = parse_seconds)]
    pub for_s: Option<f64>,
}

/// Flags of `inhand sim`.
#[derive(Args, Debug)]
pub struct SimArgs {
    /// Simulated hands, each holding one object (the classes in turn).
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub hands: u64,
    /// Outcomes to stream.
    #[arg(long, default_value_t = 200_000, value_parser = clap::value_parser!(u64).range(1..=1_000_000_000))]
    pub outcomes: u64,
    /// Checkpoints at which the learned model is compared with the truth.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub points: u64,
    /// Standard deviation of the truth's noise around the prior, 0-0.5.
    #[arg(long, default_value_t = 0.2, value_parser = parse_spread)]
    pub spread: f64,
    /// Share of the prior's transitions impossible for the simulated hand, 0-1.
    #[arg(long, default_value_t = 0.1, value_parser = parse_share)]
    pub broken: f64,
    /// Chance that a hand tries another allowed transition instead of its plan's step, 0-1.
    #[arg(long, default_value_t = 0.2, value_parser = parse_share)]
    pub explore: f64,
    /// Random seed (the truth and the hands).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Draw the distance against outcomes into this file (.png or .svg).
    #[arg(long, value_name = "FILE.png|FILE.svg")]
    pub plot: Option<String>,
}

/// A share in 0..=1 (NaN refused).
fn parse_share(text: &str) -> Result<f64, crate::values::ValueError> {
    crate::values::parse_fraction(text, 1.0)
}

/// A spread in 0..=0.5 (NaN refused).
fn parse_spread(text: &str) -> Result<f64, crate::values::ValueError> {
    crate::values::parse_fraction(text, 0.5)
}

/// Flags of `inhand plan`.
#[derive(Args, Debug)]
pub struct PlanArgs {
    /// Object class or member object, e.g. pen, "test tube", can.
    #[arg(long, value_parser = parse_object, required_unless_present = "batch")]
    pub object: Option<ObjectId>,
    /// Current grasp: id 1-33 or name, e.g. 8 or prismatic-2-finger; GRASP@POSE names
    /// its pose class too (8@across+; without one, the object's default pose).
    #[arg(long, value_parser = parse_posed_grasp, value_name = "GRASP[@POSE]", required_unless_present = "batch")]
    pub from: Option<PosedGrasp>,
    /// Task grasp: id 1-33 or name; GRASP@POSE for one pose class (without one, any).
    #[arg(long, value_parser = parse_posed_grasp, value_name = "GRASP[@POSE]", required_unless_present = "batch")]
    pub to: Option<PosedGrasp>,
    /// A transition not to use, FROM-TO (e.g. 6-22); repeatable.
    #[arg(long, value_parser = parse_transition, value_name = "FROM-TO")]
    pub exclude: Vec<(GraspId, GraspId)>,
    /// A grasp not to pass through; repeatable. Avoiding the start grasp means never
    /// coming back to it (the hand holds it already); the task grasp cannot be avoided.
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

impl From<PolicyChoice> for inhand_schemas::Policy {
    fn from(choice: PolicyChoice) -> inhand_schemas::Policy {
        match choice {
            PolicyChoice::Model => inhand_schemas::Policy::Model,
            PolicyChoice::Demonstrated => inhand_schemas::Policy::Demonstrated,
        }
    }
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

/// How quality and relevance merge, on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Method {
    /// Quality threshold, then relevance (the seed's choice).
    QualityFirst,
    /// Relevance threshold, then quality.
    RelevanceFirst,
    /// Weighted sum of quality and relevance.
    Weighted,
}

/// Flags of `inhand rank`.
#[derive(Args, Debug, Clone)]
pub struct RankArgs {
    /// Object class or member object.
    #[arg(long, value_parser = parse_object)]
    pub object: ObjectId,
    /// Task grasp: id 1-33 or name; GRASP@POSE for one pose class (without one, any).
    #[arg(long, value_parser = parse_posed_grasp, value_name = "GRASP[@POSE]")]
    pub task: PosedGrasp,
    /// A candidate: GRASP[@POSE][:QUALITY[:ID]], quality in [0, 1], id a whole number;
    /// repeatable. A pose anywhere ranks over grasps and poses (a candidate without
    /// one is in the class's default pose).
    #[arg(long, value_parser = parse_posed_candidate, value_name = "GRASP[@POSE][:QUALITY[:ID]]",
          required_unless_present = "candidates")]
    pub candidate: Vec<PosedCandidate>,
    /// Candidates from a file, or stdin with `-`: JSON (an array of {"grasp", "quality",
    /// "id"}) or CSV (grasp,quality,id per line); added after any --candidate.
    #[arg(long, value_name = "FILE|-")]
    pub candidates: Option<std::path::PathBuf>,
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

/// Flags of `inhand report`.
#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("result").args(["success", "failure"])))]
pub struct ReportArgs {
    /// Object class or member object.
    #[arg(long, value_parser = parse_object, required_unless_present = "batch")]
    pub object: Option<ObjectId>,
    /// Grasp before the attempt; GRASP@POSE names its pose class too (14@along+).
    #[arg(long, value_parser = parse_posed_grasp, value_name = "GRASP[@POSE]", required_unless_present = "batch")]
    pub from: Option<PosedGrasp>,
    /// Grasp aimed at; GRASP@POSE for its pose class. The same grasp in another pose
    /// class is an in-hand rotation (--from 14@along+ --to 14@across+); a grasp change
    /// keeps its pose class.
    #[arg(long, value_parser = parse_posed_grasp, value_name = "GRASP[@POSE]", required_unless_present = "batch")]
    pub to: Option<PosedGrasp>,
    /// The transition reached its grasp.
    #[arg(long, required_unless_present_any = ["failure", "batch"])]
    pub success: bool,
    /// The transition failed.
    #[arg(long)]
    pub failure: bool,
    /// The action sequence the executor ran, comma-separated action names (one of the
    /// sequences the hand offers for the transition, e.g. synergy-gait); without it the
    /// trial counts for the sequence the plan named.
    #[arg(long, value_parser = parse_actions, value_name = "A,B,...")]
    pub actions: Option<inhand_policies::ActionSequence>,
    /// Read one JSON report per stdin line ({"object", "from", "to", "success",
    /// "actions"}), write one JSON answer (or refusal) per line, in order.
    #[arg(long, conflicts_with_all = ["object", "from", "to", "success", "failure", "actions"])]
    pub batch: bool,
}

/// Flags of `inhand demonstrate`.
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

/// `inhand bench`'s own flags, passed to the `inhand-bench` harness as they are.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// The harness's flags (`--spawn`, `--quick`, `--clients N`, `--events-per-s R`).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "FLAGS")]
    pub args: Vec<String>,
}

/// The experiments.
#[derive(Subcommand, Debug)]
pub enum ExperimentCommand {
    /// Learning a policy from a simulated teacher's demonstrations (5.1.1).
    #[command(after_help = examples!(
        "inhand experiment teacher --selection batch --selection active --plot teacher.png",
        "inhand --json experiment teacher --observe first --set-size 1 --set-size 10"
    ))]
    Teacher(TeacherArgs),
    /// Learning P from a simulated robot's trials: random, active and policy counts.
    #[command(after_help = examples!(
        "inhand experiment self-experience --plot self-experience.png",
        "inhand --json experiment self-experience --object can --trials 300 --seed 7"
    ))]
    SelfExperience(SelfExperienceArgs),
    /// Objects of one class whose true transitions differ, learned per object pooled
    /// with the class, per class only and per object alone, from the same trials.
    #[command(after_help = examples!(
        "inhand experiment pooling --seeds 5 --plot pooling.png",
        "inhand --json experiment pooling --class ladle --objects 12 --object-spread 0.05"
    ))]
    Pooling(PoolingArgs),
}

/// How parent sets are chosen, on the command line.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum SelectionArg {
    /// Parent sets at random.
    Batch,
    /// The highest normalised entropy.
    Active,
}

/// What a demonstration teaches, on the command line.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum ObserveArg {
    /// The first transition of each demonstrated sequence.
    First,
    /// All of them.
    All,
}

/// How the simulated teacher chooses, on the command line.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum TeacherArg {
    /// Draws from its policy.
    Stochastic,
    /// Always its best action.
    Greedy,
}

/// Flags of `inhand experiment teacher`.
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
    /// Seeds to run, from --seed on: the curves are their mean, the plot shows the
    /// band from the lowest to the highest (1-100).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub seeds: u64,
    /// A short run (5,000 transitions).
    #[arg(long)]
    pub quick: bool,
    /// Draw the curves into this file (.png or .svg).
    #[arg(long, value_name = "FILE.png|FILE.svg")]
    pub plot: Option<String>,
}

/// Flags of `inhand key-grasps`.
#[derive(Args, Debug)]
pub struct KeyGraspsArgs {
    /// Sample the frequency from a random walk of this many steps, as the seed did
    /// (it ran 10,000), instead of the walk's exact long-run frequency.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
    pub walk_steps: Option<u64>,
    /// Random seed of the sampled walk (it starts at grasp 9).
    #[arg(long, default_value_t = 1, requires = "walk_steps")]
    pub seed: u64,
    /// Rank the states (grasp@pose) of this object class's augmented model, as this
    /// process has it (the hand's rotations, a --state-dir's counts), instead of the
    /// grasps of the object-independent prior. Offline only.
    #[arg(long, value_parser = parse_object)]
    pub object: Option<ObjectId>,
}

/// Flags of `inhand experiment self-experience`.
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
    /// Seeds to run, from --seed on: the curves are their mean, the plot shows the
    /// band from the lowest to the highest (1-100).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub seeds: u64,
    /// A short run (200 trials).
    #[arg(long)]
    pub quick: bool,
    /// Draw the curves into this file (.png or .svg).
    #[arg(long, value_name = "FILE.png|FILE.svg")]
    pub plot: Option<String>,
}

/// Flags of `inhand experiment pooling`.
#[derive(Args, Debug)]
pub struct PoolingArgs {
    /// Object class whose prior the simulated objects start from.
    #[arg(long, value_parser = parse_object, default_value = "pen")]
    pub class: ObjectId,
    /// Simulated objects in the class (2-1000); object k is tried with weight 1 / (k + 1).
    #[arg(long, default_value_t = 6, value_parser = clap::value_parser!(u64).range(2..=1000))]
    pub objects: u64,
    /// How far the class's true probabilities are from the prior: a uniform noise of
    /// this half-width on each feasible transition (0-0.5).
    #[arg(long, default_value_t = 0.2, value_parser = parse_spread)]
    pub class_spread: f64,
    /// How far each object's are from its class's (0-0.5).
    #[arg(long, default_value_t = 0.15, value_parser = parse_spread)]
    pub object_spread: f64,
    /// The pool strength k: the class's evidence weighs like this many of an
    /// object's own trials.
    #[arg(long, default_value_t = inhand_policies::DEFAULT_POOL_STRENGTH, value_parser = crate::values::parse_strength)]
    pub strength: f64,
    /// Trials in all, over every object.
    #[arg(long, default_value_t = 20_000, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub trials: u64,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Seeds to run, from --seed on: each draws its own objects and trials; the
    /// curves are their mean, the plot shows the pooled band (1-100).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub seeds: u64,
    /// A short run (2,000 trials).
    #[arg(long)]
    pub quick: bool,
    /// Draw the curves into this file (.png or .svg).
    #[arg(long, value_name = "FILE.png|FILE.svg")]
    pub plot: Option<String>,
}

/// Flags of `inhand classify`.
#[derive(Args, Debug)]
pub struct ClassifyArgs {
    /// Cylinder diameter in millimetres.
    #[arg(long, value_parser = parse_length, allow_negative_numbers = true, required_unless_present = "cloud", conflicts_with = "cloud")]
    pub diameter_mm: Option<f64>,
    /// Cylinder length in millimetres.
    #[arg(long, value_parser = parse_length, allow_negative_numbers = true, required_unless_present = "cloud", conflicts_with = "cloud")]
    pub length_mm: Option<f64>,
    /// A segmented point cloud of the object (PLY or PCD, ASCII or binary, or XYZ
    /// text): a cylinder is fitted to it (or, when none fits, the cylinder
    /// approximation of its extents) and its dimensions classified.
    #[arg(long, value_name = "FILE")]
    pub cloud: Option<std::path::PathBuf>,
    /// The cloud's units.
    #[arg(long, value_enum, default_value = "mm", requires = "cloud")]
    pub units: CloudUnits,
}

/// A point cloud file's units.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CloudUnits {
    /// Metres (most depth camera software).
    M,
    /// Millimetres.
    Mm,
}

/// Flags of `inhand suggest`.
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

/// Flags of `inhand graph`.
#[derive(Args, Debug)]
pub struct GraphArgs {
    /// Object class; without it, the object-independent prior.
    #[arg(long, value_parser = parse_object)]
    pub object: Option<ObjectId>,
    /// Leave out pairs of grasps whose probability is below this (0-1).
    #[arg(long, default_value_t = 0.0, value_parser = parse_unit, value_name = "P")]
    pub min_p: f64,
    /// Draw the plan from one grasp to another in bold (needs --object).
    #[arg(long, num_args = 2, value_names = ["FROM", "TO"], value_parser = parse_grasp, requires = "object")]
    pub plan: Option<Vec<GraspId>>,
    /// Show where the learned model moved from the prior: colour (blue up, vermillion
    /// down) and thickness by the change, the prior's value in the label (needs --object).
    #[arg(long, requires = "object")]
    pub learned: bool,
}

/// Flags of `inhand prior`.
#[derive(Args, Debug)]
pub struct PriorArgs {
    /// Print the table derived from the taxonomy by the rules of PRIOR.md.
    #[arg(long)]
    pub derive: bool,
    /// Explain how the rules classify one pair, e.g. 22-2.
    #[arg(long, value_parser = parse_transition, value_name = "A-B", conflicts_with = "derive")]
    pub explain: Option<(GraspId, GraspId)>,
}

pub use crate::values::{
    PosedCandidate, PosedGrasp, Sequence, ValueError, catalog, parse_actions, parse_candidate, parse_grasp,
    parse_length, parse_object, parse_posed_candidate, parse_posed_grasp, parse_seconds, parse_sequence,
    parse_transition, parse_unit, taxonomy,
};
