//! The results of a sweep (or of merged shards): the rows and the summary, with what identifies
//! the sweep (its parameters, fingerprint and shard).

use std::time::Duration;

use endoplan_core::sweep::{ProblemResult, Summary};

use crate::sweep::shard::{Parameters, Shard};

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
    /// The plan of the sweep (a plan document's table; `None` for documents written before plan
    /// files).
    pub plan: Option<toml::Table>,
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
