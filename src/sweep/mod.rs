//! The sweep (`endoplan sweep`): many planning problems — a grid and/or random targets, over one
//! or more horizons — each solved by every requested algorithm, in parallel across problems with
//! rayon (every problem single-threaded and deterministic, results kept in problem order), then
//! summarised per algorithm and written as a table, JSON, CSV and a Rerun recording.

pub mod merge;
pub mod output;
pub mod rrd;
pub mod shard;
pub mod spec;
pub mod summary;

use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;

use crate::config::{check_count, check_range, Config, ConfigError, Request, HORIZON_RANGE};
use crate::planner::Run;
use crate::planner::Status;
use crate::report::RunJson;
use crate::session::{self, NoRecording};
use crate::system::ControlSystem;

pub use shard::{Parameters, Shard};
pub use spec::{Grid, TargetBox};
pub use summary::Summary;

/// Most worker threads `--threads` accepts.
pub const THREADS_MAX: usize = 256;
/// Most points kept of each final ground path (for the recording).
pub const PATH_POINTS: usize = 200;

/// Why a sweep could not be set up or its results not written.
#[derive(Debug, Error)]
pub enum SweepError {
    /// A malformed or out-of-range problem-set specification.
    #[error("--{flag} '{spec}': {problem}; expected {expected}")]
    BadSpec {
        /// The flag.
        flag: &'static str,
        /// The value as given.
        spec: String,
        /// What is wrong with it.
        problem: String,
        /// The accepted form and ranges.
        expected: String,
    },
    /// A count outside its range.
    #[error("--{flag} {value} is out of range: expected {range}")]
    OutOfRange {
        /// The flag.
        flag: &'static str,
        /// The value as given.
        value: String,
        /// The accepted range.
        range: String,
    },
    /// The whole set is too large.
    #[error("the sweep has {count} problems ({targets} targets × {horizons} horizons): at most {max} are accepted")]
    TooMany {
        /// Targets × horizons.
        count: usize,
        /// Number of targets.
        targets: usize,
        /// Number of horizons.
        horizons: usize,
        /// The limit.
        max: usize,
    },
    /// A problem flag is out of range.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// An output path cannot be used.
    #[error("--{flag} {path}: {problem}")]
    BadOutput {
        /// The flag.
        flag: &'static str,
        /// The path as given.
        path: String,
        /// What is wrong with it.
        problem: String,
    },
    /// Writing an output failed.
    #[error("cannot write {path}: {detail}")]
    Write {
        /// The file.
        path: String,
        /// The cause.
        detail: String,
    },
    /// The worker pool could not be started.
    #[error("cannot start {threads} worker threads: {detail}")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// The cause.
        detail: String,
    },
}

/// What the user asks of a sweep, before validation (the CLI fills it).
#[derive(Debug, Clone, Default)]
pub struct SweepRequest {
    /// The problem flags shared with the single run (the system, the target's coordinates that
    /// are not swept, q0, horizon, algorithms, …).
    pub base: Request,
    /// `--grid A0:A1:NA,B0:B1:NB[,…]` over the output's coordinates.
    pub grid: Option<String>,
    /// `--random N`.
    pub random: Option<usize>,
    /// `--seed S`.
    pub seed: u64,
    /// `--box A0:A1,B0:B1[,…]` for the random targets.
    pub random_box: Option<String>,
    /// `--horizons T1,T2,…` (else the base horizon).
    pub horizons: Option<Vec<f64>>,
    /// `--threads N` (else rayon's default, which honours `RAYON_NUM_THREADS`).
    pub threads: Option<usize>,
    /// `--quiet`: no progress bar.
    pub quiet: bool,
    /// `--json FILE`.
    pub json: Option<PathBuf>,
    /// `--csv FILE`.
    pub csv: Option<PathBuf>,
    /// `--save FILE.rrd`.
    pub save: Option<PathBuf>,
    /// `--shard K/N`: solve only the problems with index i mod N = K − 1.
    pub shard: Option<String>,
}

/// The default grid: the output's first two coordinates (the ball's x, y) over [0.1, 2] in
/// steps of 0.1, 20 × 20 = 400 targets (the paper's (1, 1) among them), the rest of `--target`.
/// Its time with the default runs is in the README.
pub const DEFAULT_GRID: &str = "0.1:2:20,0.1:2:20";
/// The default box for random targets: the first two output coordinates in [0, 2].
pub const DEFAULT_BOX: &str = "0:2,0:2";

/// One problem of a sweep of system `S`.
#[derive(Debug, Clone)]
pub struct SweepProblem<S, const N: usize, const M: usize, const R: usize> {
    /// Its index in the full problem list (0-based).
    pub index: usize,
    /// y_d.
    pub target: Vec<f64>,
    /// T.
    pub horizon: f64,
    /// The validated single-run configuration of this problem.
    pub config: Config<S, N, M, R>,
}

/// A validated sweep of system `S`.
#[derive(Debug, Clone)]
pub struct SweepPlan<S, const N: usize, const M: usize, const R: usize> {
    /// The problems in order.
    pub problems: Vec<SweepProblem<S, N, M, R>>,
    /// Worker threads (None: rayon's default).
    pub threads: Option<usize>,
    /// Whether to hide the progress bar.
    pub quiet: bool,
    /// Output files, validated.
    pub outputs: output::Outputs,
    /// What the sweep is: parameters, fingerprint, shard, size of the full list.
    pub meta: SweepMeta,
}

/// What identifies a sweep's results: the shared parameters, the fingerprint of the full problem
/// list, the shard (None: the whole list) and the number of problems in the full list.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepMeta {
    /// The shared parameters.
    pub parameters: Parameters,
    /// The fingerprint of the parameters and the full problem list ([`shard::fingerprint`]).
    pub fingerprint: String,
    /// `--shard K/N`, if given.
    pub shard: Option<Shard>,
    /// Problems in the full list (all shards).
    pub problem_count: usize,
}

/// How a run ended, as the sweep classifies it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Converged, final path without a pole crossing.
    Clean,
    /// Converged, final path through a pole.
    ThroughPole,
    /// Hit the iteration cap.
    NotConverged,
    /// Failed.
    Failed,
}

impl Outcome {
    /// The outcome of a run with `status` and `crossings` pole crossings.
    pub fn of(status: Status, crossings: usize) -> Self {
        match status {
            Status::Converged if crossings == 0 => Outcome::Clean,
            Status::Converged => Outcome::ThroughPole,
            Status::NotConverged => Outcome::NotConverged,
            Status::Failed => Outcome::Failed,
        }
    }
}

/// One algorithm's result on one problem, kept small: the JSON run object and the final ground
/// path thinned to at most [`PATH_POINTS`] points.
#[derive(Debug, Clone)]
pub struct RunRow {
    /// The same object as the single run's `--json` run.
    pub json: RunJson,
    /// Its classification.
    pub outcome: Outcome,
    /// (x, y) of the final path.
    pub ground_path: Vec<[f32; 2]>,
}

impl RunRow {
    /// The row of `run` of `system`.
    pub fn new<S, const N: usize, const M: usize, const R: usize>(system: &S, run: &Run<N, M, R>) -> Self
    where
        S: ControlSystem<N, M, R>,
    {
        let json = RunJson::new(run);
        let outcome = Outcome::of(run.status, run.crossings.len());
        Self { json, outcome, ground_path: ground_path(system, &run.trajectory) }
    }
}

/// The ground positions of `trajectory`, thinned to at most [`PATH_POINTS`] points (plus the
/// last).
pub fn ground_path<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    trajectory: &[nalgebra::SVector<f64, N>],
) -> Vec<[f32; 2]>
where
    S: crate::system::ControlSystem<N, M, R> + ?Sized,
{
    let n = trajectory.len();
    let stride = n.div_ceil(PATH_POINTS).max(1);
    let at = |q: &nalgebra::SVector<f64, N>| {
        let [x, y] = sys.ground_position(q);
        Some([x as f32, y as f32])
    };
    let mut path: Vec<[f32; 2]> = trajectory.iter().step_by(stride).filter_map(at).collect();
    if let Some(last) = trajectory.last() {
        if !(n - 1).is_multiple_of(stride) {
            path.extend(at(last));
        }
    }
    path
}

/// Every algorithm's result on one problem.
#[derive(Debug, Clone)]
pub struct ProblemResult {
    /// Its index in the full problem list.
    pub index: usize,
    /// y_d.
    pub target: Vec<f64>,
    /// q0.
    pub q0: Vec<f64>,
    /// T.
    pub horizon: f64,
    /// One row per algorithm, in run order.
    pub runs: Vec<RunRow>,
}

/// The results of a sweep.
#[derive(Debug, Clone)]
pub struct SweepResults {
    /// One per problem, in problem order.
    pub problems: Vec<ProblemResult>,
    /// Their summary.
    pub summary: Summary,
    /// Threads that solved them.
    pub threads: usize,
    /// Time for the whole set.
    pub elapsed: Duration,
    /// Whether Ctrl-C left problems out.
    pub interrupted: bool,
    /// What the sweep is.
    pub meta: SweepMeta,
}

impl SweepRequest {
    /// Checks every value against `system`, builds every problem's configuration and checks the
    /// output paths, before anything is computed. With `--shard K/N` only that shard's problems
    /// are kept, each with its index in the full list, and the fingerprint covers the full list.
    pub fn validate_for<S, const N: usize, const M: usize, const R: usize>(
        &self,
        system: S,
    ) -> Result<SweepPlan<S, N, M, R>, SweepError>
    where
        S: ControlSystem<N, M, R> + Clone,
    {
        let base = self.base.validate_for(system.clone())?;
        let names = system.info().output;
        if let Some(t) = self.threads {
            check_count("threads", t, 1, THREADS_MAX)?;
        }
        let shard = self.shard.as_deref().map(shard::parse_shard).transpose()?;
        let base_target: Vec<f64> = base.problem.target.iter().copied().collect();
        let targets = self.targets(&base_target, names)?;
        let horizons = self.horizons(base.problem.horizon)?;
        let count = targets.len().saturating_mul(horizons.len());
        if count > spec::PROBLEMS_MAX {
            return Err(SweepError::TooMany {
                count,
                targets: targets.len(),
                horizons: horizons.len(),
                max: spec::PROBLEMS_MAX,
            });
        }
        let outputs = output::Outputs::validate(self.json.clone(), self.csv.clone(), self.save.clone())?;
        let mut problems = Vec::with_capacity(count);
        for target in &targets {
            for &horizon in &horizons {
                let mut req = self.base.clone();
                req.target = Some(target.clone());
                req.horizon = Some(horizon);
                let index = problems.len();
                let config = req.validate_for(system.clone())?;
                problems.push(SweepProblem { index, target: target.clone(), horizon, config });
            }
        }
        let parameters = Parameters::of(&base);
        let fingerprint = shard::fingerprint(&parameters, &problems);
        if let Some(s) = shard {
            problems.retain(|p| s.contains(p.index));
        }
        let meta = SweepMeta { parameters, fingerprint, shard, problem_count: count };
        Ok(SweepPlan { problems, threads: self.threads, quiet: self.quiet, outputs, meta })
    }

    /// The targets of `--grid` and `--random` (else the default grid) over the output
    /// coordinates `names`, with `base`'s values where they are not swept.
    fn targets(&self, base: &[f64], names: &[&str]) -> Result<Vec<Vec<f64>>, SweepError> {
        if self.random_box.is_some() && self.random.is_none() {
            return Err(SweepError::BadSpec {
                flag: "box",
                spec: self.random_box.clone().unwrap_or_default(),
                problem: "a box needs random targets".into(),
                expected: "--random N with it".into(),
            });
        }
        let mut targets = Vec::new();
        if let Some(g) = &self.grid {
            targets.extend(spec::parse_grid(g, names)?.targets(base));
        }
        if let Some(n) = self.random {
            check_count("random", n, 1, spec::RANDOM_MAX)?;
            let b = spec::parse_box(self.random_box.as_deref().unwrap_or(DEFAULT_BOX), names)?;
            targets.extend(b.draw(n, self.seed, base));
        }
        if self.grid.is_none() && self.random.is_none() {
            targets.extend(spec::parse_grid(DEFAULT_GRID, names)?.targets(base));
        }
        Ok(targets)
    }

    /// The horizons of `--horizons` (else `base`).
    fn horizons(&self, base: f64) -> Result<Vec<f64>, SweepError> {
        let Some(h) = &self.horizons else { return Ok(vec![base]) };
        if h.is_empty() || h.len() > 100 {
            return Err(SweepError::OutOfRange {
                flag: "horizons",
                value: format!("({} values)", h.len()),
                range: "1 to 100 comma-separated horizons".into(),
            });
        }
        for &t in h {
            check_range("horizons", t, HORIZON_RANGE.0, HORIZON_RANGE.1, false)?;
        }
        Ok(h.clone())
    }
}

/// Solves one problem with every algorithm of its configuration, exactly as the single run does;
/// None when `stop` was raised before or while it ran (the problem is then left out).
pub fn solve_problem<S, const N: usize, const M: usize, const R: usize>(
    p: &SweepProblem<S, N, M, R>,
    stop: Option<&AtomicBool>,
) -> Option<ProblemResult>
where
    S: ControlSystem<N, M, R>,
{
    let never = AtomicBool::new(false);
    let stop = stop.unwrap_or(&never);
    if stop.load(Ordering::SeqCst) {
        return None;
    }
    let mut recorder = NoRecording;
    let mut guarded = session::Interruptible::new(&mut recorder, stop);
    let outcome = session::run(&p.config, &mut guarded);
    if guarded.interrupted {
        return None;
    }
    Some(ProblemResult {
        index: p.index,
        target: p.target.clone(),
        q0: p.config.problem.q0.iter().copied().collect(),
        horizon: p.horizon,
        runs: outcome.runs.iter().map(|r| RunRow::new(&p.config.system, r)).collect(),
    })
}

/// Solves every problem of `plan` in parallel (results in problem order) and summarises them.
/// When `stop` is raised (Ctrl-C), problems not yet finished are left out and the results say
/// so.
pub fn run<S, const N: usize, const M: usize, const R: usize>(
    plan: &SweepPlan<S, N, M, R>,
    stop: Option<&AtomicBool>,
) -> Result<SweepResults, SweepError>
where
    S: ControlSystem<N, M, R> + Send + Sync,
{
    let visible = !plan.quiet && std::io::stderr().is_terminal();
    let bar = progress_bar(plan.problems.len(), plan.meta.shard, visible);
    let solve_all = || -> (Vec<Option<ProblemResult>>, usize) {
        let results = plan
            .problems
            .par_iter()
            .map(|p| {
                let r = solve_problem(p, stop);
                bar.inc(1);
                r
            })
            .collect();
        (results, rayon::current_num_threads())
    };
    let start = Instant::now();
    let (solved, threads) = match plan.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| SweepError::Threads { threads: n, detail: e.to_string() })?
            .install(solve_all),
        None => solve_all(),
    };
    let elapsed = start.elapsed();
    bar.finish_and_clear();
    let interrupted = solved.iter().any(Option::is_none);
    let problems: Vec<ProblemResult> = solved.into_iter().flatten().collect();
    let summary = summary::summarize(&problems);
    Ok(SweepResults { problems, summary, threads, elapsed, interrupted, meta: plan.meta.clone() })
}

/// The template of the sweep's progress bar: problems done of the total, problems per second,
/// elapsed and estimated time left; the bar takes the rest of the terminal's width.
pub const PROGRESS_TEMPLATE: &str =
    "{prefix}{wide_bar} {pos}/{len} problems  {rate}  {elapsed_precise} elapsed  {eta_precise} left";

/// The progress bar's style: [`PROGRESS_TEMPLATE`], `{rate}` as "1.23/s" (problems per second).
pub fn progress_style() -> Result<ProgressStyle, indicatif::style::TemplateError> {
    Ok(ProgressStyle::with_template(PROGRESS_TEMPLATE)?.with_key(
        "rate",
        |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = write!(w, "{:.2}/s", state.per_sec());
        },
    ))
}

/// The progress bar of `len` problems on stderr, or a hidden one unless `visible`; redrawn twice
/// a second so that the elapsed time and the estimate move while long problems run.
pub fn progress_bar(len: usize, shard: Option<Shard>, visible: bool) -> ProgressBar {
    if !visible {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr());
    if let Ok(style) = progress_style() {
        b.set_style(style);
    }
    if let Some(s) = shard {
        b.set_prefix(format!("shard {s}  "));
    }
    b.enable_steady_tick(Duration::from_millis(500));
    b
}

/// A sweep to run for the system its request names: validate, solve every problem (until
/// `stop` is raised), and write the requested outputs. Output errors come back with the results,
/// so that the summary can still be shown.
pub struct Job<'a> {
    /// The request.
    pub request: &'a SweepRequest,
    /// Ctrl-C's flag.
    pub stop: Option<&'a AtomicBool>,
}

/// The results of a [`Job`] and the error of writing its outputs, if any.
pub type JobOutcome = (SweepResults, Result<(), SweepError>);

impl crate::systems::Visit for Job<'_> {
    type Output = Result<JobOutcome, SweepError>;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: ControlSystem<N, M, R> + Clone + Send + Sync + 'static,
    {
        let plan = self.request.validate_for(sys)?;
        let results = run(&plan, self.stop)?;
        let written = plan.outputs.write(&results);
        Ok((results, written))
    }
}

impl SweepRequest {
    /// Validates the request for its system (`base.system`) and runs it as a [`Job`].
    pub fn run(&self, stop: Option<&AtomicBool>) -> Result<JobOutcome, SweepError> {
        crate::systems::with_system(&self.base.system, Job { request: self, stop })?
    }
}

/// Validates `req`, runs the sweep (without interruption) and writes every requested output.
pub fn execute(req: &SweepRequest) -> Result<SweepResults, SweepError> {
    let (results, written) = req.run(None)?;
    written?;
    Ok(results)
}

impl SweepResults {
    /// Problems solved per second of wall time.
    pub fn problems_per_second(&self) -> f64 {
        self.problems.len() as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }

    /// The report for people: the header line and the summary table.
    pub fn table(&self) -> String {
        let algs = self.summary.algorithms.len();
        let shard = match self.meta.shard {
            Some(s) => format!(" (shard {s} of {} problems)", self.meta.problem_count),
            None => String::new(),
        };
        format!(
            "sweep: {} problem{}{}{} × {} algorithm{}, {} thread{}, {:.1} s ({:.2} problems/s)\n\n{}",
            self.problems.len(),
            if self.problems.len() == 1 { "" } else { "s" },
            shard,
            if self.interrupted { " (interrupted: partial)" } else { "" },
            algs,
            if algs == 1 { "" } else { "s" },
            self.threads,
            if self.threads == 1 { "" } else { "s" },
            self.elapsed.as_secs_f64(),
            self.problems_per_second(),
            self.summary.table()
        )
    }
}
