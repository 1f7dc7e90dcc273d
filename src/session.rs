//! One planning session: every requested algorithm on one problem, each iteration handed to a
//! [`Recorder`] (the Rerun recording, or nothing), and the summary of all runs.

use std::ops::ControlFlow;

use crate::ball::{self, RollingBall};
use crate::config::Config;
use crate::planner::{self, Algorithm, IterationRecord, Run, Status};
use crate::report::{self, Document, ProblemJson, RunJson};

/// A run of the rolling ball.
pub type BallRun = Run<{ ball::N }, { ball::M }, { ball::R }>;
/// An iteration of the rolling ball.
pub type BallIteration<'a> = IterationRecord<'a, { ball::N }, { ball::M }, { ball::R }>;

/// Receives every iteration of every run, and every finished run.
pub trait Recorder {
    /// Called once per θ-iteration; `Break` stops that run after this iteration.
    fn iteration(&mut self, algorithm: Algorithm, record: &BallIteration<'_>) -> ControlFlow<()>;
    /// Called when a run has ended.
    fn finished(&mut self, _run: &BallRun) {}
}

/// A recorder that records nothing.
pub struct NoRecording;

impl Recorder for NoRecording {
    fn iteration(&mut self, _: Algorithm, _: &BallIteration<'_>) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// Exit code when every run converged.
pub const EXIT_CONVERGED: u8 = 0;
/// Exit code for bad input (also clap's).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code when some run did not converge or failed.
pub const EXIT_NOT_CONVERGED: u8 = 3;

/// The runs of one session.
pub struct Outcome {
    /// One per requested algorithm, in order.
    pub runs: Vec<BallRun>,
}

impl Outcome {
    /// The JSON document (`--json`).
    pub fn document(&self, config: &Config) -> Document {
        Document { problem: ProblemJson::new(config), runs: self.runs.iter().map(RunJson::new).collect() }
    }

    /// The tables for people.
    pub fn tables(&self) -> String {
        report::tables(&self.runs)
    }

    /// 0 if every run converged, else [`EXIT_NOT_CONVERGED`].
    pub fn exit_code(&self) -> u8 {
        if self.runs.iter().all(|r| r.status == Status::Converged) {
            EXIT_CONVERGED
        } else {
            EXIT_NOT_CONVERGED
        }
    }
}

/// Runs every algorithm of `config` on the rolling ball, one after the other.
pub fn run(config: &Config, recorder: &mut dyn Recorder) -> Outcome {
    let ball = RollingBall::default();
    let runs = config
        .algorithms
        .iter()
        .map(|&alg| {
            let run = planner::solve(&ball, &config.problem, &config.settings, alg, &config.lambda0, |rec| {
                recorder.iteration(alg, rec)
            });
            recorder.finished(&run);
            run
        })
        .collect();
    Outcome { runs }
}
