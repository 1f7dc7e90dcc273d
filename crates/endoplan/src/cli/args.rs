//! The command line: every flag and subcommand. The planning and sweep parameters are the
//! core's declaration ([`crate::cli::params`]: each parses straight into the core's types); the
//! flags here are the command's own (outputs, sinks, recording).

use clap::{Args, Parser, Subcommand};
use endoplan_core::config::{Defaults, RecordEvery};

pub use crate::cli::params::{PlanArgs, ProblemArgs};

/// Plans the motion of a non-holonomic system (by default the paper's rolling ball) with the
/// Jacobian pseudoinverse and the dynamically consistent Jacobian inverse, and reports (and
/// records) every iteration.
#[derive(Debug, Parser)]
#[command(name = "endoplan", version, about, args_conflicts_with_subcommands = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Run the plan in FILE: a plan document (TOML, docs/cli.md "Plan files"), or the plan that a
    /// `--json` document or an .rrd recording of endoplan carries. Flags given beside it override
    /// its values.
    #[arg(long = "plan", value_name = "FILE")]
    pub plan_file: Option<std::path::PathBuf>,
    /// Write the effective plan of this command line (with --plan: the file's values and the
    /// flags over them) to FILE as a plan document, and run nothing (`-`: standard output).
    #[arg(long, value_name = "FILE")]
    pub write_plan: Option<std::path::PathBuf>,
    /// Print the results as one JSON document on stdout instead of the tables (without a sink
    /// flag, nothing is recorded).
    #[arg(long)]
    pub json: bool,
    /// Record in full (path, body, crossings, curves) λ_0, every K-th iterate and the last; the
    /// metrics, the JSON and the tables still cover every iterate. K in 1..=100000, or auto:
    /// every iterate below 200, every 10th below 2000, every 100th beyond.
    #[arg(long, value_name = "K|auto", default_value_t = Defaults::RECORD_EVERY, allow_hyphen_values = true)]
    pub record_every: RecordEvery,
    /// Exit with code 3 unless every run converged (for CI); without it, a finished
    /// exploration exits 0 whatever the runs' outcomes.
    #[arg(long)]
    pub require_convergence: bool,
    /// Record nothing (no viewer, no file): for scripts that only want the tables or --json.
    #[arg(long, conflicts_with_all = ["save", "spawn", "connect", "stdout"])]
    pub no_record: bool,
    #[command(flatten)]
    pub sinks: SinkArgs,
}

/// Where the Rerun recording goes: Rerun's `RerunArgs` sinks, less its server flags (`--bind`,
/// `--newest-first`, `--server-memory-limit`), which only act with `--serve` and so did nothing
/// in this build. Without any of these (and without --json): spawn the viewer if `rerun` is on
/// PATH, else save to endoplan.rrd. Several may be given at once.
#[derive(Debug, Clone, Args)]
pub struct SinkArgs {
    /// Save the recording to an .rrd file (written atomically).
    #[arg(long, value_name = "FILE.rrd")]
    pub save: Option<std::path::PathBuf>,
    /// Start a Rerun Viewer process and stream the recording to it.
    #[arg(long)]
    pub spawn: bool,
    /// Stream to a running viewer (default rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, value_name = "URL", num_args = 0..=1)]
    pub connect: Option<Option<String>>,
    /// Write the recording to stdout, to be piped into `rerun -` (the tables go to stderr).
    #[arg(long, short = 'o')]
    pub stdout: bool,
}

/// Subcommands; without one, `endoplan` solves the single problem of the flags.
// Parsed once per process: the size difference between the variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Solve many problems (a grid and/or random targets) with every algorithm in parallel and
    /// summarise how often each converges, crosses its system's watched set (the ball's poles), or
    /// fails.
    Sweep(SweepArgs),
    /// Recombine the JSON files of `endoplan sweep --shard K/N` into the document of one
    /// unsharded sweep (rows in problem order, the summary recomputed) and print its summary.
    Merge(MergeArgs),
    /// List the systems `--system` takes, with their state, controls, output, watched set and
    /// default problem.
    Systems(SystemsArgs),
}

/// `endoplan systems`: the table, or only the keys.
#[derive(Debug, Args)]
pub struct SystemsArgs {
    /// Print only the keys `--system` takes, one per line (for scripts: `.ci/run` loops over them).
    #[arg(long)]
    pub keys: bool,
}

/// `endoplan merge`: the shards' files and the outputs of the merged sweep.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The JSON files of the shards (`endoplan sweep --shard K/N --json FILE`), every K once.
    #[arg(value_name = "FILE.json")]
    pub files: Vec<std::path::PathBuf>,
    #[command(flatten)]
    pub outputs: SweepOutputArgs,
}

/// The outputs of a sweep, or of the merged shards (the same document as one unsharded sweep).
#[derive(Debug, Args)]
pub struct SweepOutputArgs {
    /// Write every problem's row and the summary as JSON to FILE (`-`: standard output, and
    /// the summary table to standard error).
    #[arg(long, value_name = "FILE")]
    pub json: Option<std::path::PathBuf>,
    /// Write one CSV line per problem and algorithm to FILE (`-`: standard output, and the
    /// summary table to standard error).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<std::path::PathBuf>,
    /// Write a Rerun recording of the outcomes to FILE.rrd.
    #[arg(long, value_name = "FILE.rrd")]
    pub save: Option<std::path::PathBuf>,
}

/// `endoplan sweep`: the single run's problem flags plus the problem set and the outputs.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The problem flags and the sweep's (`--grid`, `--random`, `--seed`, `--box`,
    /// `--horizons`, `--threads`, `--shard`).
    #[command(flatten)]
    pub problems: ProblemArgs,
    /// Take the problem and the sweep's parameters from the plan in FILE (a plan document, a
    /// `--json` document or an .rrd recording); flags given beside it override its values.
    #[arg(long = "plan", value_name = "FILE")]
    pub plan_file: Option<std::path::PathBuf>,
    /// Write the effective plan of this command line to FILE and run nothing (`-`: standard
    /// output).
    #[arg(long, value_name = "FILE")]
    pub write_plan: Option<std::path::PathBuf>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    #[command(flatten)]
    pub outputs: SweepOutputArgs,
}
