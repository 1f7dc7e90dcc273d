//! One planning session: every requested algorithm on one problem, each iteration handed to a
//! [`Recorder`] (the Rerun recording, or nothing), and the summary of all runs.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::config::Config;
use crate::planner::{self, IterationRecord, Run, RunSpec, Status};
use crate::report::{self, Document, ProblemJson, RunJson};
use crate::system::ControlSystem;

/// Receives every iteration of every run, and every finished run, of a system with `N` states,
/// `M` controls and `R` outputs.
pub trait Recorder<const N: usize, const M: usize, const R: usize> {
    /// Called once per θ-iteration; `Break` stops that run after this iteration.
    fn iteration(&mut self, run: &RunSpec, record: &IterationRecord<'_, N, M, R>) -> ControlFlow<()>;
    /// Called when a run has ended.
    fn finished(&mut self, _run: &Run<N, M, R>) {}
}

/// A recorder that records nothing.
pub struct NoRecording;

impl<const N: usize, const M: usize, const R: usize> Recorder<N, M, R> for NoRecording {
    fn iteration(&mut self, _: &RunSpec, _: &IterationRecord<'_, N, M, R>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// Wraps a recorder so that a raised flag (set by the Ctrl-C handler) stops every run after its
/// current iteration; the runs still end normally, so recordings close and summaries print.
pub struct Interruptible<'a, const N: usize, const M: usize, const R: usize> {
    inner: &'a mut dyn Recorder<N, M, R>,
    stop: &'a AtomicBool,
    /// Whether the flag stopped a run.
    pub interrupted: bool,
}

impl<'a, const N: usize, const M: usize, const R: usize> Interruptible<'a, N, M, R> {
    /// `inner`, stopped when `stop` is raised.
    pub fn new(inner: &'a mut dyn Recorder<N, M, R>, stop: &'a AtomicBool) -> Self {
        Self { inner, stop, interrupted: false }
    }
}

impl<const N: usize, const M: usize, const R: usize> Recorder<N, M, R> for Interruptible<'_, N, M, R> {
    fn iteration(&mut self, run: &RunSpec, record: &IterationRecord<'_, N, M, R>) -> ControlFlow<()> {
        let flow = self.inner.iteration(run, record);
        if self.stop.load(Ordering::SeqCst) {
            self.interrupted = true;
            return ControlFlow::Break(());
        }
        flow
    }

    fn finished(&mut self, run: &Run<N, M, R>) {
        self.inner.finished(run);
    }
}

/// Wraps a recorder with a progress line on stderr, at most once a second, for long runs
/// ("pinv: iteration 1200, ‖e‖ = 3.2e-3"). Silent unless enabled (the CLI enables it when stderr
/// is a terminal).
pub struct Progress<'a, const N: usize, const M: usize, const R: usize> {
    inner: &'a mut dyn Recorder<N, M, R>,
    enabled: bool,
    last: std::time::Instant,
    shown: bool,
}

impl<'a, const N: usize, const M: usize, const R: usize> Progress<'a, N, M, R> {
    /// `inner` with progress lines when `enabled`.
    pub fn new(inner: &'a mut dyn Recorder<N, M, R>, enabled: bool) -> Self {
        Self { inner, enabled, last: std::time::Instant::now(), shown: false }
    }
}

impl<const N: usize, const M: usize, const R: usize> Recorder<N, M, R> for Progress<'_, N, M, R> {
    fn iteration(&mut self, run: &RunSpec, record: &IterationRecord<'_, N, M, R>) -> ControlFlow<()> {
        if self.enabled && self.last.elapsed() >= std::time::Duration::from_secs(1) {
            self.last = std::time::Instant::now();
            self.shown = true;
            eprint!("\r{}: iteration {}, ‖e‖ = {:.3e}    ", run.name, record.index, record.error_norm);
        }
        self.inner.iteration(run, record)
    }

    fn finished(&mut self, run: &Run<N, M, R>) {
        if self.shown {
            eprintln!();
            self.shown = false;
        }
        self.inner.finished(run);
    }
}

/// Exit code when the exploration ran to its end (with `--require-convergence`: and every run
/// converged).
pub const EXIT_CONVERGED: u8 = 0;
/// Exit code for bad input (also clap's).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code with `--require-convergence` when some run did not converge or failed.
pub const EXIT_NOT_CONVERGED: u8 = 3;
/// Exit code for a runtime error (writing output, reaching a viewer).
pub const EXIT_RUNTIME_ERROR: u8 = 1;
/// Exit code after Ctrl-C (128 + SIGINT).
pub const EXIT_INTERRUPTED: u8 = 130;

/// The runs of one session.
pub struct Outcome<const N: usize, const M: usize, const R: usize> {
    /// One per requested algorithm, in order.
    pub runs: Vec<Run<N, M, R>>,
}

impl<const N: usize, const M: usize, const R: usize> Outcome<N, M, R> {
    /// The JSON document (`--json`).
    pub fn document<S: ControlSystem<N, M, R>>(&self, config: &Config<S, N, M, R>) -> Document {
        Document { problem: ProblemJson::new(config), runs: self.runs.iter().map(RunJson::new).collect() }
    }

    /// The tables for people.
    pub fn tables(&self, watch: Option<crate::system::Watch>) -> String {
        report::tables(&self.runs, watch)
    }

    /// 0 when the exploration ran to its end, whatever the runs' outcomes; with
    /// `require_convergence`, [`EXIT_NOT_CONVERGED`] unless every run converged.
    pub fn exit_code(&self, require_convergence: bool) -> u8 {
        if !require_convergence || self.runs.iter().all(|r| r.status == Status::Converged) {
            EXIT_CONVERGED
        } else {
            EXIT_NOT_CONVERGED
        }
    }
}

/// Runs every algorithm of `config` on its system, one after the other.
pub fn run<S, const N: usize, const M: usize, const R: usize>(
    config: &Config<S, N, M, R>,
    recorder: &mut dyn Recorder<N, M, R>,
) -> Outcome<N, M, R>
where
    S: ControlSystem<N, M, R>,
{
    let runs = config
        .runs
        .iter()
        .map(|spec| {
            let run = planner::solve(
                &config.system,
                &config.problem,
                &config.settings,
                spec.clone(),
                &config.lambda0,
                |rec| recorder.iteration(spec, rec),
            );
            recorder.finished(&run);
            run
        })
        .collect();
    Outcome { runs }
}
