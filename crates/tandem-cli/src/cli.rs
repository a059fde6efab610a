//! The command-line flags (clap derive), parsed into raw values, and the value types of the
//! flags; `commands` and `solve` turn them into validated configurations.

use std::path::PathBuf;
use std::str::FromStr;

use clap::{Args, Parser, Subcommand, ValueEnum};
use tandem_humans::HumanKind;
use tandem_humans::fit::FitKind;
use tandem_pomdp::parse_bytes;
use tandem_solvers::{Target, parse_target_gap};

use crate::progress::ProgressMode;

/// The hand-written robots `simulate` and `watch` can run instead of a policy file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BaselineArg {
    /// The nearest floor object that is not the human's most likely intention, then the
    /// box (scenarios only; plans nothing, enumerates nothing).
    Greedy,
}

/// The formats `tandem export` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExportFormat {
    /// Cassandra's `.pomdp`.
    Pomdp,
    /// SARSOP's `.pomdpx` (XML): a scenario's observed part as a fully observed variable.
    Pomdpx,
}

/// The formats `tandem export-policy` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PolicyFormat {
    /// SARSOP's `.policy` (XML alpha vectors, an action and an observed value each).
    Sarsop,
}

/// The gap at b0 at which the heuristic search stops: absolute, or relative to the lower
/// bound (written with a `%`), as the catalog's [`parse_target_gap`] reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetGap(pub Target);

/// A target gap that is not a non-negative number (with an optional `%`).
#[derive(Clone, Debug, thiserror::Error)]
#[error("`{0}` is not a gap: give a number at least 0, like 1e-3, or a percentage, like 1%")]
pub struct BadGap(String);

impl FromStr for TargetGap {
    type Err = BadGap;

    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        parse_target_gap(s)
            .map(TargetGap)
            .map_err(|_| BadGap(s.to_string()))
    }
}

/// A robot that shares a mission with a human, but not a plan: model it as a POMDP over the
/// human's intention, solve it, and simulate it against scripted humans.
///
/// MODEL is an embedded scenario (`tandem scenarios` lists them; `paper` when omitted), a
/// scenario TOML file, a Cassandra `.pomdp` file or a SARSOP `.pomdpx` file.
#[derive(Debug, Parser)]
#[command(
    name = "tandem",
    version,
    propagate_version = true,
    max_term_width = 100
)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
    /// Progress on stderr: auto (bars on a terminal only), plain (log lines, at most one a
    /// second) or none.
    #[arg(
        long,
        global = true,
        display_order = 1000,
        value_enum,
        value_name = "MODE",
        default_value = "auto",
        hide_possible_values = true
    )]
    pub progress: ProgressMode,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the embedded scenarios.
    Scenarios,
    /// List the solvers, what each is and the settings it takes.
    Solvers {
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Print an embedded scenario as TOML (a starting point for your own).
    ///
    /// In a scenario file `name`, `width`, `height`, `box`, `objects`, `robot_start`,
    /// `human_start`, `discount` and `horizon` are required; a cell is exactly two integers
    /// `[x, y]`. These have defaults: `walls` (none), and the sections `[rewards]` and
    /// `[human_model]`, each of which, or any key of which, may be left out for the paper's
    /// values: deliver = 10, complete = 50, bump = -1, collision = -50, human_blocked = -20,
    /// took_intended = -50; rationality = 2, redraw_beta = 1, idle = 0.1, switch = 0.05.
    /// Unknown keys are errors.
    Scenario {
        /// The scenario's name, e.g. `paper` or `grid-8`.
        name: String,
    },
    /// Show a model's sizes, and for a scenario a drawing of its grid.
    Info(InfoArgs),
    /// Solve a model and write the policy to a file.
    Solve(Box<SolveArgs>),
    /// Simulate a policy for many episodes and report every metric with its 95% interval.
    Simulate(SimulateArgs),
    /// The paper's experiment in one command: solve with QMDP, MMDP and the belief-MDP, and
    /// simulate each against each human.
    Run(RunArgs),
    /// Watch one episode step by step: the grid, the robot's belief, actions and events.
    Watch(WatchArgs),
    /// Write a model in another format (`.pomdp` or `.pomdpx`, for other POMDP solvers).
    Export(ExportArgs),
    /// Write a policy's alpha vectors as a SARSOP `.policy` file (for pomdpsim, pomdpeval or
    /// SARSOP.jl); `simulate` and `watch` read such files back with `--policy`.
    ExportPolicy(ExportPolicyArgs),
    /// Fit human types to recorded episodes (`simulate --traces`) and write them as a
    /// scenario's `[[human_types]]`.
    Fit(FitArgs),
    /// Run a sweep file (scenarios x robots x humans x seeds) and print its summary.
    ///
    /// With -o, one row per episode goes to a Parquet dataset there, partitioned by
    /// scenario and resumed on a rerun. The sweep runs in the Python package (`python3 -m
    /// tandem.sweep`, or TANDEM_PYTHON's interpreter), which must be installed with pyarrow.
    Sweep(SweepArgs),
    /// Run a study with people: a web page where a person plays the human beside the robot,
    /// every step recorded in a database (the studio).
    ///
    /// Prints `listening on http://HOST:PORT` and `admin token: TOKEN` (random, or
    /// $TANDEM_ADMIN_TOKEN) once it serves; Ctrl-C stops it, every acknowledged step saved.
    /// Without STUDY it serves the default study: paper, a QMDP robot, the belief shown, 3
    /// episodes. `docs/studio.md` describes the study file.
    Serve(ServeArgs),
    /// A study's database: export it for `tandem fit`.
    Study {
        /// What to do.
        #[command(subcommand)]
        command: StudyCommand,
    },
}

/// `tandem sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The sweep file (TOML: scenarios, robots, humans, episodes, seeds; see
    /// docs/python-stack.md).
    pub file: PathBuf,
    /// The dataset's directory, partitioned by scenario (resumed if it holds part of the
    /// sweep).
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Threads on this machine [default: every core].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=256), conflicts_with_all = ["dask", "ray"])]
    pub workers: Option<u32>,
    /// Run on the Dask scheduler at this address.
    #[arg(long, value_name = "ADDRESS", conflicts_with = "ray")]
    pub dask: Option<String>,
    /// Run on Ray (RAY_ADDRESS's cluster, or a local Ray).
    #[arg(long)]
    pub ray: bool,
    /// The most memory a model or a solve may take, e.g. 500M or 16G.
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes, default_value = "8G")]
    pub max_memory: u64,
    /// Print the summary as JSON lines (one per scenario, robot, human, seed and metric).
    #[arg(long)]
    pub json: bool,
}

/// `tandem serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// The study file (TOML) [default: the default study].
    #[arg(value_name = "STUDY.toml")]
    pub study: Option<PathBuf>,
    /// Where to listen, HOST:PORT (127.0.0.1:0 picks a free port). Loopback by default: only
    /// this machine reaches it until you give another address, such as 0.0.0.0:8080, behind
    /// a TLS proxy.
    #[arg(long, value_name = "ADDR", default_value = tandem_studio::DEFAULT_ADDR)]
    pub addr: String,
    /// The database (SQLite, created if missing; a restart on it resumes every session)
    /// [default: the study file with the extension .db, or tandem-studio.db].
    #[arg(long, value_name = "FILE")]
    pub db: Option<PathBuf>,
    /// A traces file (`tandem simulate --traces`) to step through at /replay/file-K.
    #[arg(long, value_name = "FILE")]
    pub replay: Option<PathBuf>,
    /// The most memory a model, a solve or a file read may take, e.g. 500M or 16G.
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes, default_value = "8G")]
    pub max_memory: u64,
}

/// `tandem study`'s subcommands.
#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// Write every finished episode of a study's database as JSON lines: the format `tandem
    /// simulate --traces` writes, with participant, condition, robot and wall-clock times;
    /// `tandem fit` reads it as it is.
    Export(StudyExportArgs),
}

/// `tandem study export`.
#[derive(Debug, Args)]
pub struct StudyExportArgs {
    /// The database (`tandem serve --db`).
    pub db: PathBuf,
    /// The output file (written by the rule of every output file).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
}

/// Flags shared by the commands that build a model.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// An embedded scenario, a scenario TOML file, a .pomdp or a .pomdpx file [default:
    /// paper].
    pub model: Option<String>,
    /// The most memory a model or belief grid may take (and pbvi, perseus or sarsop may grow to before stopping), e.g. 500M or 16G.
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes, default_value = "8G")]
    pub max_memory: u64,
}

/// `tandem info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `tandem solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The solver and its own settings.
    #[command(flatten)]
    pub solver: SolverArgs,
    /// The belief-MDP's grid resolution m (vertices have every b(y) in {0, 1/m, ..., 1}).
    #[arg(long, value_name = "M")]
    pub resolution: Option<u32>,
    /// Stop when the residual is at most this: the largest change of a value in a sweep (for
    /// pbvi and perseus, at a belief point; for exact, anywhere on the belief simplex); every
    /// solver but sarsop, which stops at --target-gap [default: 1e-6].
    #[arg(long, value_name = "E", allow_negative_numbers = true)]
    pub epsilon: Option<f64>,
    /// Stop after this many seconds with the best policy so far.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub time_limit: Option<f64>,
    /// Stop after this many iterations with the best policy so far.
    #[arg(long, value_name = "N")]
    pub max_iterations: Option<u64>,
    /// Sweep order of value iteration: gauss-seidel (in place) or jacobi (parallel)
    /// [default: gauss-seidel].
    #[arg(long, value_name = "KIND")]
    pub sweep: Option<String>,
    /// Worker threads for parallel sweeps [default: all cores].
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
    /// Where to write the policy (atomically: a temporary file, then a rename).
    #[arg(short, long, value_name = "POLICY")]
    pub output: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The solver flags of `tandem solve`: which solver, and the settings of the point-based,
/// search and online solvers (each refused with a solver it does not apply to).
#[derive(Clone, Debug, Args)]
pub struct SolverArgs {
    /// The solver: one of `tandem solvers` (qmdp, mmdp for scenarios, belief-mdp, fib,
    /// blind, pbvi, perseus, sarsop, exact for tiny models, pomcp and belief-tree (also
    /// called online), which plan at every step and never enumerate a scenario,
    /// value-iteration).
    #[arg(long, value_name = "NAME")]
    pub solver: String,
    /// The seed of pbvi's and perseus's exploration and of pomcp's and belief-tree's estimate at
    /// b0 [default: 0].
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Belief points: pbvi grows its set to at most N, perseus collects N [default: 1000].
    #[arg(long, value_name = "N")]
    pub points: Option<usize>,
    /// sarsop: stop once the bound gap at b0 is at most G, or G% of the lower bound with a
    /// `%` (as in 1e-3 or 1%) [default: 1e-3].
    #[arg(long, value_name = "G", allow_negative_numbers = true)]
    pub target_gap: Option<TargetGap>,
    /// sarsop: the upper bound between its belief points, sawtooth or lp (linear
    /// programming where a belief has at most 16 non-zero entries) [default: sawtooth].
    #[arg(long, value_name = "KIND")]
    pub upper: Option<String>,
    /// pomcp and belief-tree: simulations per decision, the same plan for the same seed
    /// [default: 1000].
    #[arg(long, value_name = "N", conflicts_with = "time_per_step")]
    pub simulations: Option<u32>,
    /// belief-tree: plan for MS milliseconds per decision instead (anytime; results then depend
    /// on the machine and its load, and are not reproducible).
    #[arg(long, value_name = "MS")]
    pub time_per_step: Option<u64>,
    /// pomcp: states drawn from the belief at each decision [default: the simulations].
    #[arg(long, value_name = "N")]
    pub particles: Option<u32>,
    /// pomcp and belief-tree: the most steps a simulation takes [default: until γ^t < 0.01, at
    /// most 1000].
    #[arg(long, value_name = "D")]
    pub depth: Option<u32>,
    /// pomcp and belief-tree: the most steps of a rollout from a new node before its value is
    /// taken [default: 0, the model's value at once; pomcp's uniform rollouts: the depth].
    #[arg(long, value_name = "D")]
    pub rollout_depth: Option<u32>,
    /// pomcp: model (the model's exact expected rewards, its actions and values in
    /// rollouts) or uniform (sampled rewards, random rollouts) [default: model].
    #[arg(long, value_name = "KIND")]
    pub rollout: Option<String>,
    /// The UCB1 exploration constant; pomcp: absolute [default: (max R - min R) / 10 of the
    /// model]; belief-tree: relative to max R - min R [default: 0.1].
    #[arg(long, value_name = "C", allow_negative_numbers = true)]
    pub exploration: Option<f64>,
    /// belief-tree: the most memory one decision's search tree may take, e.g. 64M [default:
    /// 256MiB].
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes)]
    pub decision_memory: Option<u64>,
}

impl SolverArgs {
    /// The solver `name` with none of its own settings given.
    pub fn named(name: &str) -> Self {
        SolverArgs {
            solver: name.to_string(),
            seed: None,
            points: None,
            target_gap: None,
            upper: None,
            simulations: None,
            time_per_step: None,
            particles: None,
            depth: None,
            rollout_depth: None,
            rollout: None,
            exploration: None,
            decision_memory: None,
        }
    }
}

/// `tandem simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The policy file (from `tandem solve`).
    #[arg(long, value_name = "POLICY", required_unless_present = "baseline")]
    pub policy: Option<PathBuf>,
    /// Instead of a policy file, a hand-written robot: greedy (scenarios only).
    #[arg(
        long,
        value_name = "ROBOT",
        value_enum,
        conflicts_with = "policy",
        hide_possible_values = true
    )]
    pub baseline: Option<BaselineArg>,
    /// The human: random, closest-first, model, fickle or fickle:P (scenarios only).
    #[arg(long, value_name = "H")]
    pub human: Option<HumanKind>,
    /// How many episodes.
    #[arg(long, value_name = "N", default_value_t = 1000)]
    pub episodes: u64,
    /// The batch seed (printed with the results): the same seed gives the same numbers on any
    /// number of threads.
    #[arg(long, value_name = "S", default_value_t = 2009)]
    pub seed: u64,
    /// Worker threads [default: all cores].
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
    /// Steps before an episode is cut off [default: the scenario's horizon; for a .pomdp
    /// file, the steps until the discount falls below 1e-3].
    #[arg(long, value_name = "H")]
    pub horizon: Option<u32>,
    /// Print one JSON object instead of a table.
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// Print the table as CSV.
    #[arg(long)]
    pub csv: bool,
    /// Also write every episode to FILE, one JSON line each (the x of each step and both
    /// actions), for `tandem fit` (scenarios only).
    #[arg(long, value_name = "FILE")]
    pub traces: Option<PathBuf>,
}

/// `tandem run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Episodes per solver and human.
    #[arg(long, value_name = "N", default_value_t = 1000)]
    pub episodes: u64,
    /// The batch seed.
    #[arg(long, value_name = "S", default_value_t = 2009)]
    pub seed: u64,
    /// The belief-MDP's grid resolution.
    #[arg(long, value_name = "M", default_value_t = 2)]
    pub resolution: u32,
    /// The solvers' residual target.
    #[arg(long, value_name = "E", default_value_t = 1e-6)]
    pub epsilon: f64,
    /// Steps before an episode is cut off [default: as for `simulate`].
    #[arg(long, value_name = "H")]
    pub horizon: Option<u32>,
    /// Worker threads [default: all cores].
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `tandem watch`.
#[derive(Debug, Args)]
pub struct WatchArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The policy file (from `tandem solve`).
    #[arg(long, value_name = "POLICY", required_unless_present = "baseline")]
    pub policy: Option<PathBuf>,
    /// Instead of a policy file, a hand-written robot: greedy (scenarios only).
    #[arg(
        long,
        value_name = "ROBOT",
        value_enum,
        conflicts_with = "policy",
        hide_possible_values = true
    )]
    pub baseline: Option<BaselineArg>,
    /// The human: random, closest-first, model, fickle or fickle:P (scenarios only).
    #[arg(long, value_name = "H")]
    pub human: Option<HumanKind>,
    /// The seed of the episode.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Milliseconds between frames when drawing in place.
    #[arg(long, value_name = "MS", default_value_t = 400)]
    pub delay: u64,
    /// Print every frame one after another, without terminal control codes (the default when
    /// stdout is not a terminal, or TERM=dumb).
    #[arg(long)]
    pub frames: bool,
    /// Steps before the episode is cut off [default: as for `simulate`].
    #[arg(long, value_name = "H")]
    pub horizon: Option<u32>,
}

/// `tandem export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The output format: pomdp (Cassandra's format) or pomdpx (SARSOP's XML format).
    #[arg(long, value_name = "FORMAT", value_enum, hide_possible_values = true)]
    pub format: ExportFormat,
    /// The output file (written atomically).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
}

/// `tandem export-policy`.
#[derive(Debug, Args)]
pub struct ExportPolicyArgs {
    /// The policy file (from `tandem solve` with a solver that has alpha vectors).
    pub policy: PathBuf,
    /// The model it was solved for.
    #[command(flatten)]
    pub model: ModelArgs,
    /// The output format: sarsop (SARSOP's `.policy` XML).
    #[arg(long, value_name = "FORMAT", value_enum, hide_possible_values = true)]
    pub format: PolicyFormat,
    /// The output file (written by the rule of every output file).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
}

/// `tandem fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// The scenario the episodes were recorded on: an embedded name or a scenario TOML file.
    pub scenario: String,
    /// Traces files (JSON lines, one episode a line, as `tandem simulate --traces` writes).
    #[arg(required = true, value_name = "TRACES")]
    pub traces: Vec<PathBuf>,
    /// The number of types K, fitted by EM over episodes when above 1.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub types: usize,
    /// The kinds a type may take, comma-separated: boltzmann, closest-first, random, fickle.
    #[arg(
        long,
        value_name = "KINDS",
        value_delimiter = ',',
        default_value = "boltzmann,closest-first,random"
    )]
    pub kinds: Vec<FitKind>,
    /// The seed of the starts of several types of one kind.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Where to write the scenario with the fitted `[[human_types]]` (a scenario file that
    /// `tandem solve` takes), atomically.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// The most memory the traces may take when read (a stream, such as a pipe, is read to
    /// at most this), e.g. 500M or 16G.
    #[arg(long, value_name = "SIZE", value_parser = parse_bytes, default_value = "8G")]
    pub max_memory: u64,
}
