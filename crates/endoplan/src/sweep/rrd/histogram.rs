//! The histogram of the sweep's converged runs' iterations, per algorithm in shared bins.

use endoplan_core::sweep::Outcome;

use crate::sweep::results::SweepResults;

/// Histogram of the converged runs' iterations, in at most 20 bins shared by all algorithms.
pub struct Histogram {
    /// Left edge of every bin.
    pub starts: Vec<f64>,
    /// Width of every bin (iterations).
    pub width: f64,
    /// Counts per algorithm and bin.
    pub counts: Vec<Vec<i64>>,
}

/// The histogram of the converged runs' iterations (None when no run converged).
pub fn histograms(results: &SweepResults) -> Option<Histogram> {
    let n = results.summary.algorithms.len();
    let iters = |a: usize| -> Vec<usize> {
        results
            .problems
            .iter()
            .filter_map(|p| p.runs.get(a))
            .filter(|r| matches!(r.outcome, Outcome::Clean | Outcome::ThroughWatched))
            .map(|r| r.json.iterations)
            .collect()
    };
    let all: Vec<Vec<usize>> = (0..n).map(iters).collect();
    let lo = *all.iter().flatten().min()?;
    let hi = *all.iter().flatten().max()?;
    let width = (hi - lo + 1).div_ceil(20).max(1);
    let bins = (hi - lo) / width + 1;
    let starts = (0..bins).map(|b| (lo + b * width) as f64).collect();
    let counts = all
        .iter()
        .map(|v| {
            let mut c = vec![0i64; bins];
            for &k in v {
                c[(k - lo) / width] += 1;
            }
            c
        })
        .collect();
    Some(Histogram { starts, width: width as f64, counts })
}
