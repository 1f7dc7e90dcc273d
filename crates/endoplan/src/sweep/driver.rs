//! `endoplan sweep`: the request with its outputs and shard, validated for its system before
//! anything is computed; the problems solved by the core ([`endoplan_core::sweep`]) with a
//! progress bar; and the requested files written.

use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use endoplan_core::model::{ControlSystem, SpeedHooks};
use endoplan_core::plan::Plan;
use endoplan_core::sweep::{self as core_sweep, ProblemSet, SweepProblem};
use endoplan_core::systems::{with_system, Visit};

use crate::sweep::error::SweepError;
use crate::sweep::files::{self, Outputs};
use crate::sweep::progress::progress_bar;
use crate::sweep::results::{SweepMeta, SweepResults};
use crate::sweep::shard::{self, Parameters};

/// What the user asks of a sweep, before validation (the CLI fills it).
#[derive(Debug, Clone, Default)]
pub struct SweepRequest {
    /// The problems: the single run's flags (the system, the target's coordinates that are not
    /// swept, q0, horizon, algorithms, …), what is swept (`--grid`, `--random`, `--seed`,
    /// `--box`, `--horizons`), the threads and the shard (`--shard K/N`: solve only the
    /// problems with index i mod N = K − 1).
    pub problems: ProblemSet,
    /// `--quiet`: no progress bar.
    pub quiet: bool,
    /// `--json FILE` (`-`: stdout).
    pub json: Option<PathBuf>,
    /// `--csv FILE` (`-`: stdout).
    pub csv: Option<PathBuf>,
    /// `--save FILE.rrd`.
    pub save: Option<PathBuf>,
}

/// A validated sweep of system `S`.
#[derive(Debug, Clone)]
pub struct SweepPlan<S, const N: usize, const M: usize, const R: usize> {
    /// The problems in order (only the shard's, with their indices in the full list).
    pub problems: Vec<SweepProblem<S, N, M, R>>,
    /// Worker threads (None: rayon's default).
    pub threads: Option<usize>,
    /// Whether to hide the progress bar.
    pub quiet: bool,
    /// Output files, validated.
    pub outputs: Outputs,
    /// What the sweep is: parameters, fingerprint, shard, size of the full list.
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
        // The base problem's flags first, then the sweep's own, as the messages' order.
        let core_sweep::Problems { base, mut problems } = self.problems.build(system)?;
        let shard = self.problems.shard;
        let outputs = Outputs::validate(self.json.clone(), self.csv.clone(), self.save.clone())?;
        let count = problems.len();
        let parameters = Parameters::of(self.problems.base.system, &base);
        let fingerprint = shard::fingerprint(&parameters, &problems);
        if let Some(s) = shard {
            problems.retain(|p| s.contains(p.index));
        }
        let plan = Some(Plan::of_problems(&self.problems).to_table());
        let meta = SweepMeta { parameters, fingerprint, shard, problem_count: count, plan };
        Ok(SweepPlan { problems, threads: self.problems.threads, quiet: self.quiet, outputs, meta })
    }

    /// Whether an output goes to stdout (`--json -`, `--csv -`): the summary table then goes to
    /// stderr.
    pub fn to_stdout(&self) -> bool {
        [&self.json, &self.csv].into_iter().flatten().any(|p| files::is_stdout(p))
    }
}

/// Solves every problem of `plan` in parallel (results in problem order) with a progress bar on
/// a terminal, and summarises them. When `stop` is raised (Ctrl-C), problems not yet finished are
/// left out and the results say so.
pub fn run<S, const N: usize, const M: usize, const R: usize>(
    plan: &SweepPlan<S, N, M, R>,
    stop: Option<&AtomicBool>,
) -> Result<SweepResults, SweepError>
where
    S: SpeedHooks<N, M, R> + Send + Sync,
{
    let visible = !plan.quiet && std::io::stderr().is_terminal();
    let bar = progress_bar(plan.problems.len(), plan.meta.shard, visible);
    let solved = core_sweep::solve_all(&plan.problems, plan.threads, stop, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let summary = core_sweep::summarize(&solved.problems);
    Ok(SweepResults {
        problems: solved.problems,
        summary,
        threads: solved.threads,
        elapsed: solved.elapsed,
        interrupted: solved.interrupted,
        meta: plan.meta.clone(),
    })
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

impl Visit for Job<'_> {
    type Output = Result<JobOutcome, SweepError>;
    fn visit<S, const N: usize, const M: usize, const R: usize>(self, sys: S) -> Self::Output
    where
        S: SpeedHooks<N, M, R> + Clone + Send + Sync + 'static,
    {
        let plan = self.request.validate_for(sys)?;
        let results = run(&plan, self.stop)?;
        let written = plan.outputs.write(&results);
        Ok((results, written))
    }
}

impl SweepRequest {
    /// Validates the request for its system (`problems.base.system`) and runs it as a [`Job`].
    pub fn run(&self, stop: Option<&AtomicBool>) -> Result<JobOutcome, SweepError> {
        with_system(self.problems.base.system, Job { request: self, stop })
    }
}

/// Validates `req`, runs the sweep (without interruption) and writes every requested output.
pub fn execute(req: &SweepRequest) -> Result<SweepResults, SweepError> {
    let (results, written) = req.run(None)?;
    written?;
    Ok(results)
}
