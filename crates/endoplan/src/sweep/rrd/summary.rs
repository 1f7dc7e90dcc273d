//! The sweep recording's texts: the summary document (`/summary`, Markdown tables) and the label
//! of each target on the maps (the figures of its run).

use endoplan_core::sweep::ProblemResult;

use crate::sweep::results::SweepResults;

/// The legend of the outcome colours, in words.
pub(super) const LEGEND: &str =
    "green: converged, path without a crossing of the watched set (the ball's poles) · orange: converged through it · \
red: failed · magenta: failed where the flow ends on the watched set (θ*) · dark red: not converged (iteration cap)";

/// Algorithm `a`'s name and variant, "pinv (L2)".
pub(super) fn name(results: &SweepResults, a: usize) -> String {
    results.summary.algorithms.get(a).map_or_else(String::new, |s| format!("{} ({})", s.name, s.variant))
}

/// The label of one target for one algorithm: the figures of the run.
pub(super) fn label(i: usize, p: &ProblemResult, a: usize) -> String {
    let Some(r) = p.runs.get(a) else { return String::new() };
    let j = &r.json;
    let labels: Vec<&str> = j.crossings.iter().map(|c| c.label.as_str()).collect();
    let mut s = format!(
        "#{i} target {} T {}: {} after {} it, ‖e‖ {}, {} crossing(s) ({}), min margin {}, path {:.3}, energy {:.3}",
        point(&p.target),
        p.horizon,
        r.outcome.word(),
        j.iterations,
        j.final_error.map_or("–".into(), |e| format!("{e:.2e}")),
        j.crossings.len(),
        labels.join(" "),
        j.min_margin.map_or("–".into(), |v| format!("{v:.2e}")),
        j.path_length,
        j.control_energy
    );
    if let Some(reason) = &j.reason {
        s.push_str(" — ");
        s.push_str(reason);
    }
    s
}

/// A target as "(1.000, 1.000, -0.785)".
pub(super) fn point(t: &[f64]) -> String {
    format!("({})", t.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>().join(", "))
}

/// The summary as Markdown tables (the text tables wrap in a narrow view).
pub(super) fn markdown(results: &SweepResults) -> String {
    use std::fmt::Write as _;
    let sm = &results.summary;
    let opt = |v: Option<f64>, d: usize| v.map_or_else(|| "–".to_string(), |v| format!("{v:.d$}"));
    let sci = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |v| format!("{v:.2e}"));
    let mut s = format!(
        "# endoplan sweep\n\n{} problems{}, {} threads, {:.1} s ({:.2} problems/s).\n\n{LEGEND}. \
         Select a target for its figures.\n\n\
         | algorithm | converged | through the watched set (of converged) | cap | failed | iterations median / p90 | path median | energy median | min margin, all iterates: median / p10 | rejected median |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        results.problems.len(),
        if results.interrupted { " (interrupted: partial)" } else { "" },
        results.threads,
        results.elapsed.as_secs_f64(),
        results.problems_per_second()
    );
    for a in &sm.algorithms {
        let _ = writeln!(
            s,
            "| {} ({}) | {}/{} | {} ({}) | {} | {} | {} / {} | {} | {} | {} / {} | {} |",
            a.algorithm,
            a.variant,
            a.converged,
            a.runs,
            a.through_watched_share.map_or_else(|| "–".to_string(), |v| format!("{:.1} %", 100.0 * v)),
            a.converged_through_watched,
            a.not_converged,
            a.failed,
            opt(a.median_iterations, 1),
            opt(a.p90_iterations, 0),
            opt(a.median_path_length, 4),
            opt(a.median_control_energy, 2),
            sci(a.median_min_margin_all),
            sci(a.p10_min_margin_all),
            opt(a.median_rejected_steps, 1),
        );
    }
    if !sm.disagreements.is_empty() {
        let _ = write!(
            s,
            "\n## Largest disagreements\n\n| # | target | T | {} | {} |\n|---|---|---|---|---|\n",
            name(results, 0),
            name(results, 1)
        );
        for d in &sm.disagreements {
            let cell = |k: usize| d.describe(k);
            let _ = writeln!(s, "| {} | {} | {} | {} | {} |", d.problem, point(&d.target), d.horizon, cell(0), cell(1));
        }
    }
    s
}
