//! The `endoplan` command: parses arguments and calls the library.

use std::io::{IsTerminal as _, Write as _};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Result;
use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};

use endoplan::config::{self, Request};
use endoplan::planner::{DcVariant, PinvVariant};
use endoplan::session;
use endoplan::single::SingleRun;
use endoplan::sinks;
use endoplan::systems;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OnOff {
    On,
    Off,
}

/// A comma-separated list of numbers ("1,1,-0.785"), kept as one value.
#[derive(Debug, Clone, PartialEq)]
struct Numbers(Vec<f64>);

/// A count flag's value, checked by config.rs's own range check (the one place ranges live).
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
struct PlanArgs {
    /// The system: ball (the paper's rolling ball), unicycle, car-trailer or arm3; `endoplan
    /// systems` lists them with their state, controls, output and defaults.
    #[arg(long, value_name = "NAME", default_value = systems::DEFAULT_SYSTEM)]
    system: String,
    /// The runs side by side, 1 to 4, comma-separated: pinv, dc (variants from --pinv, --dc),
    /// pinv-euclidean, dc-restricted, each optionally +guard (pole guard on); both = pinv,dc.
    #[arg(long, value_name = "RUN,...", default_value = "pinv,dc")]
    algorithm: String,
    /// Pole guard for every run: a null-space barrier away from the system's watched set (the
    /// ball's poles sin q4 = 0) and rejection of steps whose path crosses it (off: the paper's
    /// algorithms).
    #[arg(long, value_enum, default_value = "off")]
    pole_guard: OnOff,
    /// Gain κ of the pole guard's barrier, in (0, 1e6].
    #[arg(long, default_value_t = endoplan::planner::DEFAULT_POLE_KAPPA, allow_hyphen_values = true)]
    pole_kappa: f64,
    /// Damped least squares for every inverse: none (the paper's), adaptive (μ from the smallest
    /// singular value of the equilibrated Γ; adaptive:EPS:MU_MAX sets ε and μ_max), or a fixed μ.
    #[arg(long, value_name = "none|adaptive[:EPS:MU_MAX]|MU", default_value = "none", allow_hyphen_values = true)]
    damping: String,
    /// Desired output y_d at T, r numbers (default: the system's; the ball's is the paper's
    /// (x, y, ψ) = (1, 1, −π/4)).
    #[arg(long, value_name = "Y1,...,Yr", value_parser = parse_list, allow_hyphen_values = true)]
    target: Option<Numbers>,
    /// Initial state q0, n numbers (default: the system's; the ball's is (0, 0, 0, π/4, 0)).
    #[arg(long, value_name = "Q1,...,Qn", value_parser = parse_list, allow_hyphen_values = true)]
    q0: Option<Numbers>,
    /// Horizon T in [0.001, 1000] (default: the system's; the ball's is 2).
    #[arg(long, allow_hyphen_values = true)]
    horizon: Option<f64>,
    /// Highest harmonic h of the Fourier controls, 0..=20 (s = m(2h+1) parameters).
    #[arg(long, default_value_t = 2, allow_hyphen_values = true,
          value_parser = count("harmonics", 0, config::HARMONICS_MAX))]
    harmonics: usize,
    /// RK4 steps N on [0, T], 10..=100000.
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true,
          value_parser = count("steps", config::STEPS_RANGE.0, config::STEPS_RANGE.1))]
    steps: usize,
    /// Step γ of the algorithm, in (0, 1].
    #[arg(long, default_value_t = 0.02, allow_hyphen_values = true)]
    gamma: f64,
    /// Stop when ‖K(λ) − y_d‖ < tol; tol in [1e-13, 1000].
    #[arg(long, default_value_t = 1e-4, allow_hyphen_values = true)]
    tol: f64,
    /// Most updates per run, 0..=100000.
    #[arg(long, default_value_t = config::DEFAULT_MAX_ITER, allow_hyphen_values = true,
          value_parser = count("max-iter", 0, config::MAX_ITER_MAX))]
    max_iter: usize,
    /// Metric of the pseudoinverse: l2 (W = ∫PᵀP) or euclidean (W = I).
    #[arg(long, value_enum, default_value = "l2")]
    pinv: PinvVariant,
    /// DC inverse: projected (3.9/3.10 projected onto the basis) or restricted (W = ∫PᵀFP).
    #[arg(long, value_enum, default_value = "projected")]
    dc: DcVariant,
    /// Initial λ0, s = m(2h+1) numbers (default: the paper's (1, 0, …, 0)).
    #[arg(long, value_name = "L1,...,Ls", value_parser = parse_list, allow_hyphen_values = true)]
    lambda0: Option<Numbers>,
}

impl PlanArgs {
    fn request(&self) -> Request {
        Request {
            algorithm: self.algorithm.clone(),
            pole_guard: self.pole_guard == OnOff::On,
            pole_kappa: self.pole_kappa,
            damping: self.damping.clone(),
            pinv: self.pinv,
            dc: self.dc,
            system: self.system.clone(),
            target: self.target.as_ref().map(|t| t.0.clone()),
            q0: self.q0.as_ref().map(|q| q.0.clone()),
            horizon: self.horizon,
            harmonics: self.harmonics,
            steps: self.steps,
            gamma: self.gamma,
            tol: self.tol,
            max_iter: self.max_iter,
            lambda0: self.lambda0.as_ref().map(|l| l.0.clone()),
        }
    }
}

/// Plans the motion of a non-holonomic system (by default the paper's rolling ball) with the
/// Jacobian pseudoinverse and the dynamically consistent Jacobian inverse, and reports (and
/// records) every iteration.
#[derive(Debug, Parser)]
#[command(name = "endoplan", version, about, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    plan: PlanArgs,
    /// Print the results as one JSON document on stdout instead of the tables (without a sink
    /// flag, nothing is recorded).
    #[arg(long)]
    json: bool,
    /// Record in full (path, ball, poles, curves) λ_0, every K-th iterate and the last; the
    /// metrics, the JSON and the tables still cover every iterate. K in 1..=100000, or auto:
    /// every iterate below 200, every 10th below 2000, every 100th beyond.
    #[arg(long, value_name = "K|auto", default_value = "auto", allow_hyphen_values = true)]
    record_every: String,
    /// Exit with code 3 unless every run converged (for CI); without it, a finished
    /// exploration exits 0 whatever the runs' outcomes.
    #[arg(long)]
    require_convergence: bool,
    /// Record nothing (no viewer, no file): for scripts that only want the tables or --json.
    #[arg(long, conflicts_with_all = ["save", "spawn", "connect", "stdout"])]
    no_record: bool,
    #[command(flatten)]
    sinks: SinkArgs,
}

/// Where the Rerun recording goes: Rerun's `RerunArgs` sinks, less its server flags (`--bind`,
/// `--newest-first`, `--server-memory-limit`), which only act with `--serve` and so did nothing
/// in this build. Without any of these (and without --json): spawn the viewer if `rerun` is on
/// PATH, else save to endoplan.rrd. Several may be given at once.
#[derive(Debug, Clone, Args)]
struct SinkArgs {
    /// Save the recording to an .rrd file (written atomically).
    #[arg(long, value_name = "FILE.rrd")]
    save: Option<std::path::PathBuf>,
    /// Start a Rerun Viewer process and stream the recording to it.
    #[arg(long)]
    spawn: bool,
    /// Stream to a running viewer (default rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, value_name = "URL", num_args = 0..=1)]
    connect: Option<Option<String>>,
    /// Write the recording to stdout, to be piped into `rerun -` (the tables go to stderr).
    #[arg(long, short = 'o')]
    stdout: bool,
}

/// Subcommands; without one, `endoplan` solves the single problem of the flags.
// Parsed once per process: the size difference between the variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Subcommand)]
enum Command {
    /// Solve many problems (a grid and/or random targets) with every algorithm in parallel and
    /// summarise how often each converges, rolls through a pole, or fails.
    Sweep(SweepArgs),
    /// Recombine the JSON files of `endoplan sweep --shard K/N` into the document of one
    /// unsharded sweep (rows in problem order, the summary recomputed) and print its summary.
    Merge(MergeArgs),
    /// List the systems `--system` takes, with their state, controls, output, watched set and
    /// default problem.
    Systems,
}

/// `endoplan merge`: the shards' files and the outputs of the merged sweep.
#[derive(Debug, Args)]
struct MergeArgs {
    /// The JSON files of the shards (`endoplan sweep --shard K/N --json FILE`), every K once.
    #[arg(value_name = "FILE.json")]
    files: Vec<std::path::PathBuf>,
    #[command(flatten)]
    outputs: SweepOutputArgs,
}

/// The outputs of a sweep, or of the merged shards (the same document as one unsharded sweep).
#[derive(Debug, Args)]
struct SweepOutputArgs {
    /// Write every problem's row and the summary as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    json: Option<std::path::PathBuf>,
    /// Write one CSV line per problem and algorithm to FILE.
    #[arg(long, value_name = "FILE")]
    csv: Option<std::path::PathBuf>,
    /// Write a Rerun recording of the outcomes to FILE.rrd.
    #[arg(long, value_name = "FILE.rrd")]
    save: Option<std::path::PathBuf>,
}

/// `endoplan sweep`: the single run's problem flags plus the problem set and the outputs.
#[derive(Debug, Args)]
struct SweepArgs {
    #[command(flatten)]
    plan: PlanArgs,
    /// Grid of targets over the output's coordinates in order (the ball's x, y[, ψ]): NA values
    /// from A0 to A1 for the first, NB from B0 to B1 for the second, optionally more; the others
    /// from --target. Default (without --grid and --random): 0.1:2:20,0.1:2:20.
    #[arg(long, value_name = "A0:A1:NA,B0:B1:NB[,...]", allow_hyphen_values = true)]
    grid: Option<String>,
    /// N random targets drawn uniformly from --box (SplitMix64 seeded with --seed).
    #[arg(long, allow_hyphen_values = true, value_name = "N")]
    random: Option<usize>,
    /// Seed of the random targets.
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    seed: u64,
    /// Box of the random targets over the output's coordinates in order (default 0:2,0:2, the
    /// others from --target).
    #[arg(long = "box", value_name = "A0:A1,B0:B1[,...]", allow_hyphen_values = true)]
    random_box: Option<String>,
    /// Solve every target for each of these horizons (default: --horizon).
    #[arg(long, value_name = "T1,T2,...", value_parser = parse_list)]
    horizons: Option<Numbers>,
    /// Worker threads, 1..=256 (default: RAYON_NUM_THREADS, else one per core).
    #[arg(long, allow_hyphen_values = true, value_name = "N")]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
    #[command(flatten)]
    outputs: SweepOutputArgs,
    /// Solve only shard K of N: the problems whose index i (0-based, in the order of the full
    /// list) has i mod N = K − 1; 1 ≤ K ≤ N ≤ 100000. Recombine the shards with `endoplan merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
}

/// Runs `endoplan sweep` and prints its summary.
fn run_sweep(args: &SweepArgs) -> Result<ExitCode> {
    let request = endoplan::sweep::SweepRequest {
        base: args.plan.request(),
        grid: args.grid.clone(),
        random: args.random,
        seed: args.seed,
        random_box: args.random_box.clone(),
        horizons: args.horizons.as_ref().map(|h| h.0.clone()),
        threads: args.threads,
        quiet: args.quiet,
        json: args.outputs.json.clone(),
        csv: args.outputs.csv.clone(),
        save: args.outputs.save.clone(),
        shard: args.shard.clone(),
    };
    let (results, written) = request.run(Some(interrupt_flag()))?;
    print_stdout(&results.table())?;
    if let Err(e) = written {
        eprintln!("error: {e}");
        return Ok(ExitCode::from(session::EXIT_RUNTIME_ERROR));
    }
    if results.interrupted {
        eprintln!("interrupted: the sweep above covers only the problems finished before Ctrl-C");
        return Ok(ExitCode::from(session::EXIT_INTERRUPTED));
    }
    Ok(ExitCode::SUCCESS)
}

/// Runs `endoplan merge`: refuses (exit 2, nothing written) unless the files are every shard of
/// one sweep, then writes the requested files and prints the summary.
fn run_merge(args: &MergeArgs) -> Result<ExitCode> {
    let request = endoplan::sweep::merge::MergeRequest {
        files: args.files.clone(),
        json: args.outputs.json.clone(),
        csv: args.outputs.csv.clone(),
        save: args.outputs.save.clone(),
    };
    let (results, outputs) = request.run()?;
    if let Err(e) = outputs.write(&results) {
        eprintln!("error: {e}");
        return Ok(ExitCode::from(session::EXIT_RUNTIME_ERROR));
    }
    print_stdout(&results.table())?;
    Ok(ExitCode::SUCCESS)
}

impl SinkArgs {
    fn request(&self) -> sinks::SinkRequest {
        sinks::SinkRequest {
            save: self.save.clone(),
            spawn: self.spawn,
            connect: self.connect.clone(),
            stdout: self.stdout,
        }
    }

    fn any(&self) -> bool {
        self.save.is_some() || self.spawn || self.connect.is_some() || self.stdout
    }
}

fn run(cli: &Cli) -> Result<ExitCode> {
    match &cli.command {
        Some(Command::Sweep(args)) => return run_sweep(args),
        Some(Command::Merge(args)) => return run_merge(args),
        Some(Command::Systems) => {
            print_stdout(&systems::table())?;
            return Ok(ExitCode::SUCCESS);
        }
        None => {}
    }
    let request = cli.plan.request();
    let single = SingleRun {
        request: &request,
        record_every: &cli.record_every,
        record: !cli.no_record && (!cli.json || cli.sinks.any()),
        sinks: cli.sinks.request(),
        json: cli.json,
        require_convergence: cli.require_convergence,
        progress: std::io::stderr().is_terminal(),
        stop: interrupt_flag(),
    };
    let finished = match single.run() {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(ExitCode::from(e.exit_code()));
        }
    };
    if cli.sinks.stdout && !cli.no_record {
        // stdout carries the recording (`--stdout`): the tables go to stderr.
        eprint!("{}", finished.text);
    } else {
        print_stdout(&finished.text)?;
    }
    if finished.interrupted {
        eprintln!("interrupted: the summary above is partial");
        return Ok(ExitCode::from(session::EXIT_INTERRUPTED));
    }
    Ok(ExitCode::from(finished.exit_code))
}

/// The flag Ctrl-C raises: the first press stops after the current iteration, a second one
/// exits at once.
fn interrupt_flag() -> &'static AtomicBool {
    static STOP: AtomicBool = AtomicBool::new(false);
    let installed = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(i32::from(session::EXIT_INTERRUPTED));
        }
        eprintln!("Ctrl-C: stopping after the current iteration (press again to quit at once)");
    });
    if let Err(e) = installed {
        eprintln!("warning: Ctrl-C handler not installed: {e}");
    }
    &STOP
}

/// Prints to stdout; a closed pipe (`endoplan --json | head`) is not an error.
fn print_stdout(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

fn main() -> ExitCode {
    let parsed = Cli::command().try_get_matches().and_then(|m| Cli::from_arg_matches(&m));
    let cli = match parsed {
        Ok(parsed) => parsed,
        Err(e) => {
            if !e.use_stderr() {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            // clap's errors span several lines: join those before the blank line (the problem and
            // any "[possible values: …]") into one, and drop the "For more information" tip.
            let text = e.to_string();
            let line: Vec<&str> = text.lines().map(str::trim).take_while(|l| !l.is_empty()).collect();
            eprintln!("{}", line.join(" "));
            return ExitCode::from(session::EXIT_BAD_INPUT);
        }
    };
    match run(&cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
