//! The sweep's summary: per algorithm, the success rate, the share of converged solutions whose
//! path crosses the watched set (the ball: a pole), median and 90th-percentile iterations, median path length and control
//! energy; and the problems on which two algorithms disagree most.

use std::fmt::Write as _;

use crate::method::planner::{Family, Status, Variant};
use crate::sweep::rows::{Outcome, ProblemResult, RunRow};

/// How many disagreements the summary lists.
pub const DISAGREEMENTS_SHOWN: usize = 5;

/// The median of `v` (the mean of the two middle values for an even count); None when empty.
pub fn median(v: &[f64]) -> Option<f64> {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(s[n / 2]),
        _ => Some(0.5 * (s[n / 2 - 1] + s[n / 2])),
    }
}

/// The `p`-th percentile of `v` by the nearest-rank method: the smallest value with at least p %
/// of the values at or below it; None when empty.
pub fn percentile(v: &[f64], p: f64) -> Option<f64> {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return None;
    }
    let rank = ((p / 100.0) * s.len() as f64).ceil() as usize;
    Some(s[rank.clamp(1, s.len()) - 1])
}

/// One algorithm's figures over the whole sweep.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct AlgorithmSummary {
    /// The run's name ("pinv", "dc+guard", …).
    pub name: String,
    /// "pinv" or "dc".
    pub algorithm: Family,
    /// Its variant.
    pub variant: Variant,
    /// Problems run.
    pub runs: usize,
    /// Runs that converged.
    pub converged: usize,
    /// Converged runs whose final path crosses the watched set.
    pub converged_through_watched: usize,
    /// Converged runs none of whose iterates λ_0..λ_K had a path through the watched set.
    pub converged_never_crossed: usize,
    /// Runs that hit the iteration cap.
    pub not_converged: usize,
    /// Runs that failed.
    pub failed: usize,
    /// converged / runs.
    pub success_rate: f64,
    /// converged_through_watched / converged (null when nothing converged).
    pub through_watched_share: Option<f64>,
    /// Runs whose final path (converged or not) crosses the watched set, / runs.
    pub through_watched_share_all_runs: f64,
    /// Median iterations of the converged runs.
    pub median_iterations: Option<f64>,
    /// 90th percentile (nearest rank) of the converged runs' iterations.
    pub p90_iterations: Option<f64>,
    /// Median path length of the converged runs.
    pub median_path_length: Option<f64>,
    /// Median control energy ∫|u|² dt of the converged runs.
    pub median_control_energy: Option<f64>,
    /// Median over all runs of the smallest margin over every iterate's path (`min_margin_all`;
    /// null for a system without a watched set).
    pub median_min_margin_all: Option<f64>,
    /// 10th percentile (nearest rank) over all runs of `min_margin_all`.
    pub p10_min_margin_all: Option<f64>,
    /// Median over all runs of the rejected steps.
    pub median_rejected_steps: Option<f64>,
    /// `--check-resolution`: the share of the runs with a verdict whose outcome class the
    /// tighter θ-step confirmed (absent without the check).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub resolved_share: Option<f64>,
    /// `--check-resolution`: the median over the runs with a verdict of (K evaluations of both
    /// solves) / (K evaluations of the run): what the check costs (absent without the check).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub median_check_cost: Option<f64>,
}

/// A problem on which the first two algorithms' results differ.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Disagreement {
    /// Index of the problem in the sweep's full problem list.
    pub problem: usize,
    /// Its target.
    pub target: Vec<f64>,
    /// Its horizon.
    pub horizon: f64,
    /// Whether the outcomes (clean / through the watched set / not converged / failed) differ.
    pub outcomes_differ: bool,
    /// Whether both converged, one of them through the watched set and the other not: the disagreement
    /// the paper's claim is about.
    pub watched_disagreement: bool,
    /// |L_a − L_b| / max(L_a, L_b) of the two final paths.
    pub path_length_difference: f64,
    /// Each algorithm's outcome word.
    pub outcomes: Vec<&'static str>,
    /// Each algorithm's iterations.
    pub iterations: Vec<usize>,
    /// Each algorithm's path length.
    pub path_lengths: Vec<f64>,
    /// `--check-resolution`: each algorithm's verdict (null where it has none; absent without the
    /// check).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub resolved: Option<Vec<Option<bool>>>,
}

impl Disagreement {
    /// Algorithm `k`'s side of the disagreement: "outcome, N it, L length", marked "UNRESOLVED"
    /// where the resolution check found that its outcome depends on the step.
    pub fn describe(&self, k: usize) -> String {
        let unresolved = self.resolved.as_ref().and_then(|v| v.get(k).copied().flatten()) == Some(false);
        format!(
            "{}, {} it, L {:.3}{}",
            self.outcomes.get(k).copied().unwrap_or(""),
            self.iterations.get(k).copied().unwrap_or(0),
            self.path_lengths.get(k).copied().unwrap_or(f64::NAN),
            if unresolved { ", UNRESOLVED" } else { "" }
        )
    }
}

/// Everything the summary says.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Summary {
    /// Number of problems.
    pub problems: usize,
    /// One entry per algorithm, in run order.
    pub algorithms: Vec<AlgorithmSummary>,
    /// The problems where the first two algorithms disagree most: both converged but only one
    /// through the watched set first, then other differing outcomes, then by relative difference of the
    /// path lengths (empty with one algorithm).
    pub disagreements: Vec<Disagreement>,
}

/// The summary of `results` (each with the same algorithms in the same order).
pub fn summarize(results: &[ProblemResult]) -> Summary {
    let n_alg = results.first().map_or(0, |r| r.runs.len());
    let algorithms = (0..n_alg)
        .filter_map(|a| {
            let runs: Vec<_> = results.iter().filter_map(|r| r.runs.get(a)).collect();
            let conv: Vec<_> = runs.iter().filter(|r| r.json.status == Status::Converged).collect();
            let through = conv.iter().filter(|r| !r.json.crossings.is_empty()).count();
            let not_converged = runs.iter().filter(|r| r.json.status == Status::NotConverged).count();
            let failed = runs.iter().filter(|r| r.json.status == Status::Failed).count();
            let crossing = runs.iter().filter(|r| !r.json.crossings.is_empty()).count();
            let iters: Vec<f64> = conv.iter().map(|r| r.json.iterations as f64).collect();
            let lengths: Vec<f64> = conv.iter().map(|r| r.json.path_length).collect();
            let energies: Vec<f64> = conv.iter().map(|r| r.json.control_energy).collect();
            let first = runs.first()?;
            let never_crossed = conv.iter().filter(|r| r.json.iterates_crossing == 0).count();
            let margins: Vec<f64> = runs.iter().filter_map(|r| r.json.min_margin_all).collect();
            let rejected: Vec<f64> = runs.iter().map(|r| r.json.rejected_steps as f64).collect();
            let (resolved_share, median_check_cost) = check_figures(&runs);
            Some(AlgorithmSummary {
                name: first.json.name.clone(),
                converged_never_crossed: never_crossed,
                algorithm: first.json.algorithm,
                variant: first.json.variant,
                runs: runs.len(),
                converged: conv.len(),
                converged_through_watched: through,
                not_converged,
                failed,
                success_rate: ratio(conv.len(), runs.len()).unwrap_or(0.0),
                through_watched_share: ratio(through, conv.len()),
                through_watched_share_all_runs: ratio(crossing, runs.len()).unwrap_or(0.0),
                median_iterations: median(&iters),
                p90_iterations: percentile(&iters, 90.0),
                median_path_length: median(&lengths),
                median_control_energy: median(&energies),
                median_min_margin_all: median(&margins),
                p10_min_margin_all: percentile(&margins, 10.0),
                median_rejected_steps: median(&rejected),
                resolved_share,
                median_check_cost,
            })
        })
        .collect();
    let disagreements = if n_alg >= 2 { disagreements(results) } else { Vec::new() };
    Summary { problems: results.len(), algorithms, disagreements }
}

/// The resolved share and the median cost of the check over the runs with a verdict (None, None
/// without one).
fn check_figures(runs: &[&RunRow]) -> (Option<f64>, Option<f64>) {
    let checked: Vec<_> =
        runs.iter().filter_map(|r| Some((r.json.resolved?, r.json.resolution.as_ref()?, r))).collect();
    let resolved = checked.iter().filter(|c| c.0).count();
    let cost: Vec<f64> = checked
        .iter()
        .map(|(_, c, r)| (r.json.k_evaluations + c.k_evaluations) as f64 / r.json.k_evaluations.max(1) as f64)
        .collect();
    (ratio(resolved, checked.len()), median(&cost))
}

fn ratio(a: usize, b: usize) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

fn disagreements(results: &[ProblemResult]) -> Vec<Disagreement> {
    let mut all: Vec<Disagreement> = results
        .iter()
        .filter_map(|r| {
            let (a, b) = (r.runs.first()?, r.runs.get(1)?);
            let (la, lb) = (a.json.path_length, b.json.path_length);
            let scale = la.max(lb);
            let diff = if scale > 0.0 { (la - lb).abs() / scale } else { 0.0 };
            let outcomes_differ = a.outcome != b.outcome;
            let watched_disagreement = matches!(
                (a.outcome, b.outcome),
                (Outcome::Clean, Outcome::ThroughWatched) | (Outcome::ThroughWatched, Outcome::Clean)
            );
            if !outcomes_differ && diff == 0.0 {
                return None;
            }
            Some(Disagreement {
                problem: r.index,
                target: r.target.clone(),
                horizon: r.horizon,
                outcomes_differ,
                watched_disagreement,
                path_length_difference: diff,
                outcomes: r.runs.iter().map(|x| x.outcome.word()).collect(),
                iterations: r.runs.iter().map(|x| x.json.iterations).collect(),
                path_lengths: r.runs.iter().map(|x| x.json.path_length).collect(),
                resolved: r
                    .runs
                    .iter()
                    .any(|x| x.json.resolved.is_some())
                    .then(|| r.runs.iter().map(|x| x.json.resolved).collect()),
            })
        })
        .collect();
    // Both converged but only one through the watched set first, then any other differing outcome, then
    // the relative path-length difference; stable, so ties keep problem order.
    all.sort_by(|x, y| {
        y.watched_disagreement
            .cmp(&x.watched_disagreement)
            .then(y.outcomes_differ.cmp(&x.outcomes_differ))
            .then(y.path_length_difference.total_cmp(&x.path_length_difference))
    });
    all.truncate(DISAGREEMENTS_SHOWN);
    all
}

fn pct(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_string(), |v| format!("{:.1} %", 100.0 * v))
}

fn sci(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_string(), |v| format!("{v:.2e}"))
}

fn num(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".to_string(), |v| format!("{v:.digits$}"))
}

impl Summary {
    /// The summary as text tables for people.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{:<28} {:>6} {:>10} {:>15} {:>14} {:>10} {:>8} {:>9} {:>9} {:>10} {:>11} {:>11} {:>11} {:>8}",
            "run",
            "runs",
            "converged",
            "through watched",
            "never crossed",
            "not conv.",
            "failed",
            "iter med",
            "iter p90",
            "path med",
            "energy med",
            "margin med",
            "margin p10",
            "rej. med"
        );
        for a in &self.algorithms {
            let _ = writeln!(
                s,
                "{:<28} {:>6} {:>10} {:>15} {:>14} {:>10} {:>8} {:>9} {:>9} {:>10} {:>11} {:>11} {:>11} {:>8}",
                format!("{} ({})", a.name, a.variant),
                a.runs,
                pct(Some(a.success_rate)),
                pct(a.through_watched_share),
                format!("{}/{}", a.converged_never_crossed, a.runs),
                a.not_converged,
                a.failed,
                num(a.median_iterations, 1),
                num(a.p90_iterations, 0),
                num(a.median_path_length, 4),
                num(a.median_control_energy, 4),
                sci(a.median_min_margin_all),
                sci(a.p10_min_margin_all),
                num(a.median_rejected_steps, 1),
            );
        }
        let _ = writeln!(
            s,
            "converged = success rate; through watched = share of the converged runs whose final path crosses the\n\
             watched set (the ball's poles); never crossed = converged runs none of whose iterates crossed it (of all runs);\n\
             iterations, path length and energy are over the converged runs; margin med/p10 = median and 10th\n\
             percentile over all runs of the smallest margin over every iterate's path (min_margin_all);\n\
             rej. med = median of the rejected steps over all runs."
        );
        self.check_table(&mut s);
        self.disagreement_table(&mut s);
        s
    }

    /// The resolution check's rows (`--check-resolution`; nothing without it): per run, the share
    /// of resolved outcomes and the median cost of the check.
    fn check_table(&self, s: &mut String) {
        if self.algorithms.iter().all(|a| a.resolved_share.is_none()) {
            return;
        }
        let _ = writeln!(s, "\nresolution check (each run solved again at a tighter θ-step):");
        let _ = writeln!(s, "{:<28} {:>10} {:>14}", "run", "resolved", "cost med");
        for a in &self.algorithms {
            let cost = a.median_check_cost.map_or_else(|| "–".to_string(), |c| format!("{c:.2}× K"));
            let _ =
                writeln!(s, "{:<28} {:>10} {:>14}", format!("{} ({})", a.name, a.variant), pct(a.resolved_share), cost);
        }
        let _ = writeln!(
            s,
            "resolved = share of the runs whose outcome class (status, stop kind, crossing labels) the tighter step\n\
             confirms; cost med = median of the K evaluations of both solves over those of the run alone."
        );
    }

    /// The largest disagreements between the first two runs, as a text table (nothing when there
    /// are none).
    fn disagreement_table(&self, s: &mut String) {
        if !self.disagreements.is_empty() {
            let names: Vec<String> =
                self.algorithms.iter().take(2).map(|a| format!("{} ({})", a.name, a.variant)).collect();
            let _ =
                writeln!(s, "\nlargest disagreements (converged with vs without a crossing first, then other differing outcomes, then relative path-length difference):");
            let _ = writeln!(
                s,
                "{:>6}  {:<28} {:>6}  {:<34} {:<34}",
                "#",
                "target",
                "T",
                names.first().map_or("", String::as_str),
                names.get(1).map_or("", String::as_str)
            );
            for d in &self.disagreements {
                let cell = |k: usize| d.describe(k);
                let _ = writeln!(
                    s,
                    "{:>6}  {:<28} {:>6}  {:<34} {:<34}",
                    d.problem,
                    format!("({})", d.target.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>().join(", ")),
                    format!("{}", d.horizon),
                    cell(0),
                    cell(1)
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_percentile_follow_their_definitions() {
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[3.0]), Some(3.0));
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&[5.0, 1.0, 3.0]), Some(3.0));
        // Nearest rank on 1..=10: p90 is the 9th value, p91 the 10th, p10 the 1st.
        let v: Vec<f64> = (1..=10).rev().map(f64::from).collect();
        assert_eq!(percentile(&v, 90.0), Some(9.0));
        assert_eq!(percentile(&v, 91.0), Some(10.0));
        assert_eq!(percentile(&v, 10.0), Some(1.0));
        assert_eq!(percentile(&v, 0.0), Some(1.0));
        assert_eq!(percentile(&[7.0], 90.0), Some(7.0));
        assert_eq!(percentile(&[], 90.0), None);
    }
}
