//! One planning session: every requested algorithm on one problem, each iteration handed to a
//! [`Recorder`] (the Rerun recording, or nothing), and the summary of all runs.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::config::Config;
use crate::method::planner::{self, IterationRecord, Run, RunSpec, Status, StopReason};
use crate::method::resolution;
use crate::model::{SpeedHooks, Watch};
use crate::report::{self, Document, ProblemJson, SingleRunJson};

/// Receives every iteration of every run, and every finished run, of a system with `N` states,
/// `M` controls and `R` outputs.
pub trait Recorder<const N: usize, const M: usize, const R: usize> {
    /// Called once per θ-iteration of the session's run number `index` (its position in the
    /// configuration's runs), `run`; `Break` stops that run after this iteration.
    fn iteration(&mut self, index: usize, run: &RunSpec, record: &IterationRecord<'_, N, M, R>) -> ControlFlow<()>;
    /// Called when run number `index` has ended (with its resolution verdict, if asked for).
    fn finished(&mut self, _index: usize, _run: &Run<N, M, R>) {}
    /// Called once per iteration of the second solve of run number `index`
    /// (`--check-resolution`); `Break` stops it (the run then has no verdict).
    fn check_iteration(&mut self, _index: usize) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// A recorder that records nothing.
pub struct NoRecording;

impl<const N: usize, const M: usize, const R: usize> Recorder<N, M, R> for NoRecording {
    fn iteration(&mut self, _: usize, _: &RunSpec, _: &IterationRecord<'_, N, M, R>) -> ControlFlow<()> {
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
    fn iteration(&mut self, index: usize, run: &RunSpec, record: &IterationRecord<'_, N, M, R>) -> ControlFlow<()> {
        let flow = self.inner.iteration(index, run, record);
        if self.stop.load(Ordering::SeqCst) {
            self.interrupted = true;
            return ControlFlow::Break(());
        }
        flow
    }

    fn finished(&mut self, index: usize, run: &Run<N, M, R>) {
        self.inner.finished(index, run);
    }

    fn check_iteration(&mut self, index: usize) -> ControlFlow<()> {
        let flow = self.inner.check_iteration(index);
        if self.stop.load(Ordering::SeqCst) {
            self.interrupted = true;
            return ControlFlow::Break(());
        }
        flow
    }
}

/// The runs of one session.
pub struct Outcome<const N: usize, const M: usize, const R: usize> {
    /// One per requested algorithm, in order.
    pub runs: Vec<Run<N, M, R>>,
}

impl<const N: usize, const M: usize, const R: usize> Outcome<N, M, R> {
    /// The JSON document (`--json`).
    pub fn document<S: SpeedHooks<N, M, R>>(&self, config: &Config<S, N, M, R>) -> Document {
        let watch = config.system.watch();
        Document {
            problem: ProblemJson::new(config),
            runs: self.runs.iter().map(|r| SingleRunJson::new(r, watch)).collect(),
        }
    }

    /// The tables for people.
    pub fn tables(&self, watch: Option<Watch>) -> String {
        report::tables(&self.runs, watch)
    }

    /// Whether every run converged.
    pub fn all_converged(&self) -> bool {
        self.runs.iter().all(|r| r.status == Status::Converged)
    }
}

/// Runs every algorithm of `config` on its system, one after the other; with
/// `config.check_resolution`, solves each again at the tighter θ-step
/// ([`resolution::check`]) before the recorder hears that it finished.
pub fn run<S, const N: usize, const M: usize, const R: usize>(
    config: &Config<S, N, M, R>,
    recorder: &mut dyn Recorder<N, M, R>,
) -> Outcome<N, M, R>
where
    S: SpeedHooks<N, M, R>,
{
    let runs = config
        .runs
        .iter()
        .enumerate()
        .map(|(index, spec)| {
            let mut run = planner::solve(
                &config.system,
                &config.problem,
                &config.settings,
                spec.clone(),
                &config.lambda0,
                |rec| recorder.iteration(index, spec, rec),
            );
            let interrupted = matches!(run.reason, Some(StopReason::Interrupted { .. }));
            if config.check_resolution && !interrupted {
                let (sys, problem, settings) = (&config.system, &config.problem, &config.settings);
                run.resolution = resolution::check(sys, problem, settings, &run, &config.lambda0, |_| {
                    recorder.check_iteration(index)
                });
            }
            recorder.finished(index, &run);
            run
        })
        .collect();
    Outcome { runs }
}
