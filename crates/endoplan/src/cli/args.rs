//! The command line: every flag and subcommand, parsed by clap straight into the core's types
//! (the system, the inverses' variants) where the core has them.

use std::ffi::OsStr;
use std::marker::PhantomData;
use std::str::FromStr;

use clap::builder::{PossibleValue, TypedValueParser};
use clap::{Args, Parser, Subcommand, ValueEnum};
use endoplan_core::config::{self, Defaults, RecordEvery, Request, RunList};
use endoplan_core::method::inverse::Damping;
use endoplan_core::method::planner::{DcVariant, PinvVariant};
use endoplan_core::method::theta_step::ThetaStep;
use endoplan_core::systems::SystemKey;

/// A value parser for a core type with a fixed set of words: clap lists `names` in the help, and
/// the type's own `FromStr` parses (so the message is the core's, naming what is accepted).
#[derive(Debug)]
pub struct Choice<T> {
    names: &'static [&'static str],
    parsed: PhantomData<fn() -> T>,
}

impl<T> Clone for Choice<T> {
    fn clone(&self) -> Self {
        Self { names: self.names, parsed: PhantomData }
    }
}

impl<T> Choice<T> {
    /// The parser of a type whose words are `names`.
    pub fn new(names: &'static [&'static str]) -> Self {
        Self { names, parsed: PhantomData }
    }
}

impl<T> TypedValueParser for Choice<T>
where
    T: FromStr + Clone + Send + Sync + 'static,
    T::Err: std::fmt::Display,
{
    type Value = T;

    fn parse_ref(&self, cmd: &clap::Command, arg: Option<&clap::Arg>, value: &OsStr) -> Result<T, clap::Error> {
        let text = value.to_string_lossy();
        text.parse::<T>().map_err(|e| {
            let flag = arg.map_or_else(|| "the value".to_string(), |a| format!("'{a}'"));
            clap::Error::raw(clap::error::ErrorKind::InvalidValue, format!("invalid value '{text}' for {flag}: {e}\n"))
                .with_cmd(cmd)
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(self.names.iter().map(PossibleValue::new)))
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

/// A comma-separated list of numbers ("1,1,-0.785"), kept as one value.
#[derive(Debug, Clone, PartialEq)]
pub struct Numbers(pub Vec<f64>);

/// A count flag's value, checked by the core's own range check (the one place ranges live).
fn count(flag: &'static str, lo: usize, hi: usize) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync {
    move |s| config::parse_count(flag, s, lo, hi).map_err(|e| e.to_string())
}

fn parse_list(s: &str) -> Result<Numbers, String> {
    s.split(',')
        .map(|p| p.trim().parse::<f64>().map_err(|_| format!("'{}' is not a number", p.trim())))
        .collect::<Result<Vec<_>, _>>()
        .map(Numbers)
}

/// The planning problem and the algorithm's settings (defaults: the paper's Section 4).
#[derive(Debug, Clone, Args)]
pub struct PlanArgs {
    /// The system (ball: the paper's rolling ball); `endoplan systems` lists them with their
    /// state, controls, output and defaults.
    #[arg(long, value_name = "NAME", default_value_t = Defaults::SYSTEM, value_parser = Choice::<SystemKey>::new(SystemKey::NAMES))]
    pub system: SystemKey,
    /// The runs side by side, 1 to 4, comma-separated: pinv, dc (variants from --pinv, --dc),
    /// pinv-euclidean, dc-restricted, each optionally +guard (pole guard on); both = pinv,dc.
    #[arg(long, value_name = "RUN,...", default_value_t = Defaults::runs())]
    pub algorithm: RunList,
    /// Pole guard for every run: a null-space barrier away from the system's watched set (the
    /// ball's poles sin q4 = 0) and rejection of steps whose path crosses it (off: the paper's
    /// algorithms).
    #[arg(long, value_enum, default_value = "off")]
    pub pole_guard: OnOff,
    /// Gain κ of the pole guard's barrier, in (0, 1e6].
    #[arg(long, default_value_t = Defaults::POLE_KAPPA, allow_hyphen_values = true)]
    pub pole_kappa: f64,
    /// Damped least squares for every inverse: none (the paper's), adaptive (μ from the smallest
    /// singular value of the equilibrated Γ; adaptive:EPS:MU_MAX sets ε and μ_max), or a fixed μ.
    #[arg(long, value_name = "none|adaptive[:EPS:MU_MAX]|MU", default_value_t = Defaults::DAMPING, allow_hyphen_values = true)]
    pub damping: Damping,
    /// Desired output y_d at T, r numbers (default: the system's; the ball's is the paper's
    /// (x, y, ψ) = (1, 1, −π/4)).
    #[arg(long, value_name = "Y1,...,Yr", value_parser = parse_list, allow_hyphen_values = true)]
    pub target: Option<Numbers>,
    /// Initial state q0, n numbers (default: the system's; the ball's is (0, 0, 0, π/4, 0)).
    #[arg(long, value_name = "Q1,...,Qn", value_parser = parse_list, allow_hyphen_values = true)]
    pub q0: Option<Numbers>,
    /// Horizon T in [0.001, 1000] (default: the system's; the ball's is 2).
    #[arg(long, allow_hyphen_values = true)]
    pub horizon: Option<f64>,
    /// Highest harmonic h of the Fourier controls, 0..=20 (s = m(2h+1) parameters).
    #[arg(long, default_value_t = Defaults::HARMONICS, allow_hyphen_values = true,
          value_parser = count("harmonics", 0, config::HARMONICS_MAX))]
    pub harmonics: usize,
    /// RK4 steps N on [0, T], 10..=100000.
    #[arg(long, default_value_t = Defaults::STEPS, allow_hyphen_values = true,
          value_parser = count("steps", config::STEPS_RANGE.0, config::STEPS_RANGE.1))]
    pub steps: usize,
    /// Step γ of the algorithm, in (0, 1].
    #[arg(long, default_value_t = Defaults::GAMMA, allow_hyphen_values = true)]
    pub gamma: f64,
    /// Stop when ‖K(λ) − y_d‖ < tol; tol in [1e-13, 1000].
    #[arg(long, default_value_t = Defaults::TOL, allow_hyphen_values = true)]
    pub tol: f64,
    /// Most updates per run, 0..=100000.
    #[arg(long, default_value_t = Defaults::MAX_ITER, allow_hyphen_values = true,
          value_parser = count("max-iter", 0, config::MAX_ITER_MAX))]
    pub max_iter: usize,
    /// Metric of the pseudoinverse: l2 (W = ∫PᵀP) or euclidean (W = I).
    #[arg(long, default_value_t = Defaults::PINV, value_parser = Choice::<PinvVariant>::new(PinvVariant::NAMES))]
    pub pinv: PinvVariant,
    /// DC inverse: projected (3.9/3.10 projected onto the basis) or restricted (W = ∫PᵀFP).
    #[arg(long, default_value_t = Defaults::DC, value_parser = Choice::<DcVariant>::new(DcVariant::NAMES))]
    pub dc: DcVariant,
    /// Initial λ0, s = m(2h+1) numbers (default: the paper's (1, 0, …, 0)).
    #[arg(long, value_name = "L1,...,Ls", value_parser = parse_list, allow_hyphen_values = true)]
    pub lambda0: Option<Numbers>,
    /// How θ is stepped: fixed (the paper's λ ← λ − γJ#e) or adaptive[:RTOL] (the flow
    /// dλ/dθ = −γJ#e integrated with error control on λ, RTOL in [1e-13, 1], default 1e-2;
    /// steps γΔθ ≤ 1); adaptive-euler|adaptive-heun|adaptive-bs3[:RTOL] force the pair.
    #[arg(long, value_name = "fixed|adaptive[:RTOL]", default_value_t = Defaults::THETA_STEP)]
    pub theta_step: ThetaStep,
}

impl PlanArgs {
    /// The planning request of these flags.
    pub fn request(&self) -> Request {
        Request {
            algorithm: self.algorithm.clone(),
            pole_guard: self.pole_guard == OnOff::On,
            pole_kappa: self.pole_kappa,
            damping: self.damping,
            pinv: self.pinv,
            dc: self.dc,
            system: self.system,
            target: self.target.as_ref().map(|t| t.0.clone()),
            q0: self.q0.as_ref().map(|q| q.0.clone()),
            horizon: self.horizon,
            harmonics: self.harmonics,
            steps: self.steps,
            gamma: self.gamma,
            tol: self.tol,
            max_iter: self.max_iter,
            lambda0: self.lambda0.as_ref().map(|l| l.0.clone()),
            theta_step: self.theta_step,
        }
    }
}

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
    /// Write every problem's row and the summary as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub json: Option<std::path::PathBuf>,
    /// Write one CSV line per problem and algorithm to FILE.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<std::path::PathBuf>,
    /// Write a Rerun recording of the outcomes to FILE.rrd.
    #[arg(long, value_name = "FILE.rrd")]
    pub save: Option<std::path::PathBuf>,
}

/// `endoplan sweep`: the single run's problem flags plus the problem set and the outputs.
#[derive(Debug, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Grid of targets over the output's coordinates in order (the ball's x, y[, ψ]): NA values
    /// from A0 to A1 for the first, NB from B0 to B1 for the second, optionally more; the others
    /// from --target. Default (without --grid and --random): 0.1:2:20,0.1:2:20.
    #[arg(long, value_name = "A0:A1:NA,B0:B1:NB[,...]", allow_hyphen_values = true)]
    pub grid: Option<String>,
    /// N random targets drawn uniformly from --box (SplitMix64 seeded with --seed).
    #[arg(long, allow_hyphen_values = true, value_name = "N")]
    pub random: Option<usize>,
    /// Seed of the random targets.
    #[arg(long, allow_hyphen_values = true, default_value_t = Defaults::SEED)]
    pub seed: u64,
    /// Box of the random targets over the output's coordinates in order (default 0:2,0:2, the
    /// others from --target).
    #[arg(long = "box", value_name = "A0:A1,B0:B1[,...]", allow_hyphen_values = true)]
    pub random_box: Option<String>,
    /// Solve every target for each of these horizons (default: --horizon).
    #[arg(long, value_name = "T1,T2,...", value_parser = parse_list)]
    pub horizons: Option<Numbers>,
    /// Worker threads, 1..=256 (default: RAYON_NUM_THREADS, else one per core).
    #[arg(long, allow_hyphen_values = true, value_name = "N")]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    #[command(flatten)]
    pub outputs: SweepOutputArgs,
    /// Solve only shard K of N: the problems whose index i (0-based, in the order of the full
    /// list) has i mod N = K − 1; 1 ≤ K ≤ N ≤ 100000. Recombine the shards with `endoplan merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
}
