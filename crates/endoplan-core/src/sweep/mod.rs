//! The computation of a sweep: a set of planning problems — a grid and/or random targets over one
//! or more horizons ([`spec`], [`problems`]) — each solved by every requested run exactly as the
//! single run solves it, in parallel across problems with rayon when the `rayon` feature is on
//! (every problem single-threaded and deterministic, results kept in problem order, [`solve`]),
//! and summarised per run ([`summary`]). A shard of the problems is [`shard`]'s; the files, the
//! progress bar, the shards' fingerprint and the recording are the application's.

pub mod error;
pub mod problems;
pub mod rows;
pub mod shard;
pub mod solve;
pub mod spec;
pub mod summary;

pub use error::SweepError;
pub use problems::{ProblemSet, Problems, SweepProblem};
pub use rows::{ground_path, Outcome, ProblemResult, RunRow, PATH_POINTS};
pub use shard::Shard;
pub use solve::{solve_all, solve_problem, Solved, THREADS_MAX};
pub use spec::{Grid, TargetBox};
pub use summary::{summarize, Summary};
