//! Solving a sweep's problems: each exactly as the single run does, all of them in parallel with
//! rayon (the `rayon` feature) or one after the other.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::model::SpeedHooks;
use crate::session::{self, NoRecording};
use crate::sweep::error::SweepError;
use crate::sweep::problems::SweepProblem;
use crate::sweep::rows::{ProblemResult, RunRow};

/// Most worker threads a sweep accepts.
pub use crate::config::ranges::THREADS_MAX;

/// Solves one problem with every algorithm of its configuration, exactly as the single run does;
/// None when `stop` was raised before or while it ran (the problem is then left out).
pub fn solve_problem<S, const N: usize, const M: usize, const R: usize>(
    p: &SweepProblem<S, N, M, R>,
    stop: Option<&AtomicBool>,
) -> Option<ProblemResult>
where
    S: SpeedHooks<N, M, R>,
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

/// The problems a [`solve_all`] finished, in problem order.
#[derive(Debug, Clone)]
pub struct Solved {
    /// One per finished problem, in problem order.
    pub problems: Vec<ProblemResult>,
    /// Threads that solved them.
    pub threads: usize,
    /// Time for the whole set.
    pub elapsed: Duration,
    /// Whether `stop` left problems out.
    pub interrupted: bool,
}

/// Solves every problem (in parallel on `threads` workers, or rayon's default, with the `rayon`
/// feature; one after the other without it), calling `done` after each; results in problem
/// order. When `stop` is raised (Ctrl-C), problems not yet finished are left out and the result
/// says so.
pub fn solve_all<S, const N: usize, const M: usize, const R: usize>(
    problems: &[SweepProblem<S, N, M, R>],
    threads: Option<usize>,
    stop: Option<&AtomicBool>,
    done: &(dyn Fn() + Sync),
) -> Result<Solved, SweepError>
where
    S: SpeedHooks<N, M, R> + Send + Sync,
{
    let start = Instant::now();
    let (solved, threads) = solve_each(problems, threads, stop, done)?;
    let elapsed = start.elapsed();
    let interrupted = solved.iter().any(Option::is_none);
    let problems = solved.into_iter().flatten().collect();
    Ok(Solved { problems, threads, elapsed, interrupted })
}

/// [`solve_problem`] of each problem on a rayon pool, and the number of its threads.
#[cfg(feature = "rayon")]
fn solve_each<S, const N: usize, const M: usize, const R: usize>(
    problems: &[SweepProblem<S, N, M, R>],
    threads: Option<usize>,
    stop: Option<&AtomicBool>,
    done: &(dyn Fn() + Sync),
) -> Result<(Vec<Option<ProblemResult>>, usize), SweepError>
where
    S: SpeedHooks<N, M, R> + Send + Sync,
{
    use rayon::prelude::*;
    let solve = || -> (Vec<Option<ProblemResult>>, usize) {
        let results = problems
            .par_iter()
            .map(|p| {
                let r = solve_problem(p, stop);
                done();
                r
            })
            .collect();
        (results, rayon::current_num_threads())
    };
    match threads {
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| SweepError::Threads { threads: n, detail: e.to_string() })?
            .install(solve)),
        None => Ok(solve()),
    }
}

/// [`solve_problem`] of each problem, one after the other (without the `rayon` feature).
#[cfg(not(feature = "rayon"))]
fn solve_each<S, const N: usize, const M: usize, const R: usize>(
    problems: &[SweepProblem<S, N, M, R>],
    _threads: Option<usize>,
    stop: Option<&AtomicBool>,
    done: &(dyn Fn() + Sync),
) -> Result<(Vec<Option<ProblemResult>>, usize), SweepError>
where
    S: SpeedHooks<N, M, R> + Send + Sync,
{
    let results = problems
        .iter()
        .map(|p| {
            let r = solve_problem(p, stop);
            done();
            r
        })
        .collect();
    Ok((results, 1))
}
