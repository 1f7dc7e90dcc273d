//! The `endoplan` command: parses arguments and calls the library.

use std::process::ExitCode;

use anyhow::Result;
use clap::{Args, Parser, ValueEnum};

use endoplan::config::{Request, Which};
use endoplan::planner::{DcVariant, PinvVariant};
use endoplan::session;

#[derive(Debug, Clone, Copy, ValueEnum)]
enum AlgorithmArg {
    Pinv,
    Dc,
    Both,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum PinvArg {
    L2,
    Euclidean,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum DcArg {
    Projected,
    Restricted,
}

/// A comma-separated list of numbers ("1,1,-0.785"), kept as one value.
#[derive(Debug, Clone, PartialEq)]
struct Numbers(Vec<f64>);

fn parse_list(s: &str) -> Result<Numbers, String> {
    s.split(',')
        .map(|p| p.trim().parse::<f64>().map_err(|_| format!("'{}' is not a number", p.trim())))
        .collect::<Result<Vec<_>, _>>()
        .map(Numbers)
}

/// The planning problem and the algorithm's settings (defaults: the paper's Section 4).
#[derive(Debug, Clone, Args)]
struct PlanArgs {
    /// Which inverse to run.
    #[arg(long, value_enum, default_value = "both")]
    algorithm: AlgorithmArg,
    /// Desired output y_d = (x, y, ψ) at T.
    #[arg(long, value_name = "X,Y,PSI", value_parser = parse_list, allow_hyphen_values = true,
          default_value = "1,1,-0.7853981633974483")]
    target: Numbers,
    /// Initial state q0 = (x, y, φ, θ, ψ).
    #[arg(long, value_name = "Q1,...,Q5", value_parser = parse_list, allow_hyphen_values = true,
          default_value = "0,0,0,0.7853981633974483,0")]
    q0: Numbers,
    /// Horizon T in [0.001, 1000].
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    horizon: f64,
    /// Highest harmonic h of the Fourier controls, 0..=20 (s = 2(2h+1) parameters).
    #[arg(long, default_value_t = 2)]
    harmonics: usize,
    /// RK4 steps N on [0, T], 10..=100000.
    #[arg(long, default_value_t = 1000)]
    steps: usize,
    /// Step γ of the algorithm, in (0, 1].
    #[arg(long, default_value_t = 0.02, allow_hyphen_values = true)]
    gamma: f64,
    /// Stop when ‖K(λ) − y_d‖ < tol; tol in [1e-13, 1000].
    #[arg(long, default_value_t = 1e-4, allow_hyphen_values = true)]
    tol: f64,
    /// Most updates per algorithm, 0..=100000.
    #[arg(long, default_value_t = 2000)]
    max_iter: usize,
    /// Metric of the pseudoinverse: l2 (W = ∫PᵀP) or euclidean (W = I).
    #[arg(long, value_enum, default_value = "l2")]
    pinv: PinvArg,
    /// DC inverse: projected (3.9/3.10 projected onto the basis) or restricted (W = ∫PᵀFP).
    #[arg(long, value_enum, default_value = "projected")]
    dc: DcArg,
    /// Initial λ0, s = 2(2h+1) numbers (default: the paper's (1, 0, …, 0)).
    #[arg(long, value_name = "L1,...,Ls", value_parser = parse_list, allow_hyphen_values = true)]
    lambda0: Option<Numbers>,
}

impl PlanArgs {
    fn request(&self) -> Request {
        Request {
            which: match self.algorithm {
                AlgorithmArg::Pinv => Which::Pinv,
                AlgorithmArg::Dc => Which::Dc,
                AlgorithmArg::Both => Which::Both,
            },
            pinv: match self.pinv {
                PinvArg::L2 => PinvVariant::L2,
                PinvArg::Euclidean => PinvVariant::Euclidean,
            },
            dc: match self.dc {
                DcArg::Projected => DcVariant::Projected,
                DcArg::Restricted => DcVariant::Restricted,
            },
            target: self.target.0.clone(),
            q0: self.q0.0.clone(),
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

/// Plans the motion of the rolling ball with the Jacobian pseudoinverse and the dynamically
/// consistent Jacobian inverse, and reports (and records) every iteration.
#[derive(Debug, Parser)]
#[command(name = "endoplan", version, about)]
struct Cli {
    #[command(flatten)]
    plan: PlanArgs,
    /// Print the results as one JSON document on stdout instead of the tables.
    #[arg(long)]
    json: bool,
}

fn run(cli: &Cli) -> Result<ExitCode> {
    let config = cli.plan.request().validate()?;
    let outcome = session::run(&config, &mut session::NoRecording);
    if cli.json {
        println!("{}", serde_json::to_string_pretty(&outcome.document(&config))?);
    } else {
        print!("{}", outcome.tables());
    }
    Ok(ExitCode::from(outcome.exit_code()))
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            if !e.use_stderr() {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            // clap's errors are several lines; keep the first, which names the problem.
            let text = e.to_string();
            eprintln!("{}", text.lines().next().unwrap_or("invalid arguments"));
            return ExitCode::from(2);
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
