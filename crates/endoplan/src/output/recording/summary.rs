//! The summary document of the recording (`/summary`): the results table, then the problem's
//! parameters, the runs' details and their θ-stepping; and how a run ended, in a few words.

use std::fmt::Write as _;

use endoplan_core::method::planner::{Status, StopReason};
use endoplan_core::report::{status_word, ProblemJson, RunJson};

/// How a run ended, in a few words: `converged in 479`, `cap 2000`, `interrupted at 12`,
/// `failed at 4: singular D`.
pub fn outcome_text(status: Status, reason: Option<&StopReason>, iterations: usize) -> String {
    let failed = |k: &usize, what: &str| format!("failed at {k}: {what}");
    match reason {
        None if status == Status::Converged => format!("converged in {iterations}"),
        None => format!("{} after {iterations}", status_word(status)),
        Some(StopReason::IterationCap { max_iter }) => format!("cap {max_iter}"),
        Some(StopReason::Interrupted { k }) => format!("interrupted at {k}"),
        Some(StopReason::Diverged { k, .. }) => failed(k, "diverged"),
        Some(StopReason::InertiaSingular { k, .. }) => failed(k, "singular F(q)"),
        Some(StopReason::BarrierUndefined { k, .. }) => failed(k, "path on the watched set"),
        Some(StopReason::SingularJacobian { k, .. }) => failed(k, "singular J W⁻¹ Jᵀ"),
        Some(StopReason::SingularMobility { k, .. }) => failed(k, "singular D"),
        Some(StopReason::SingularMetric { k, .. }) => failed(k, "singular metric"),
        Some(StopReason::NoCrossingFreeStep { k, .. }) => failed(k, "no crossing-free step"),
        Some(StopReason::EndsOnWatchedSet { k, theta, .. }) => {
            format!("ends on the watched set at θ* = {theta:.4} (iteration {k})")
        }
        Some(StopReason::StepUnderflow { k, .. }) => failed(k, "θ-step underflow"),
    }
}

/// The markdown of `/summary`: first the results (one short row per finished run, `outcome`
/// the short status), then the parameters and the details.
pub fn summary_markdown(p: &ProblemJson, runs: &[(RunJson, String)]) -> String {
    let mut s = String::new();
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", ");
    let names: Vec<&str> = runs.iter().map(|(r, _)| r.name.as_str()).collect();
    let _ = writeln!(s, "# endoplan: {}\n", if names.is_empty() { "running…".into() } else { names.join(" vs ") });
    if !runs.is_empty() {
        let margin = p.margin.unwrap_or("margin").replace('|', "\\|");
        let _ = writeln!(s, "| run | status | iter. | cross. | min {margin} | iterates crossing | rej. |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|");
        for (r, outcome) in runs {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {}/{} | {} |",
                r.name,
                outcome,
                r.iterations,
                r.crossings.len(),
                r.min_margin.map_or("—".into(), |m| format!("{m:.1e}")),
                r.iterates_crossing,
                r.iterations + 1,
                r.rejected_steps,
            );
        }
    }
    resolution_markdown(&mut s, runs);
    let _ = writeln!(s, "\n## The problem ({})\n", p.system);
    let _ = writeln!(s, "| parameter | value |\n|---|---|");
    let _ = writeln!(s, "| q0 = ({}) | ({}) |", p.state.join(", "), list(&p.q0));
    let _ = writeln!(s, "| target y_d = ({}) | ({}) |", p.output.join(", "), list(&p.target));
    let _ = writeln!(s, "| horizon T | {} |", p.horizon);
    let _ = writeln!(s, "| harmonics h (s = {}) | {} |", p.parameters, p.harmonics);
    let _ = writeln!(s, "| RK4 steps N | {} |", p.steps);
    let _ = writeln!(s, "| γ, tol, max iter | {}, {:e}, {} |", p.gamma, p.tol, p.max_iter);
    let _ = writeln!(s, "| λ0 | ({}) |", list(&p.lambda0));
    if runs.is_empty() {
        return s;
    }
    let _ = writeln!(s, "\n## Details\n");
    let _ = writeln!(s, "| run (variant) | final ‖e‖ | crossings (t*) | path length | ∫\\|u\\|² | time [s] |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (r, _) in runs {
        let crossings: Vec<String> = r.crossings.iter().map(|c| format!("{} {:.3}", c.label, c.t)).collect();
        let _ = writeln!(
            s,
            "| {} ({}) | {} | {} | {:.4} | {:.4} | {:.3} |",
            r.name,
            r.variant,
            r.final_error.map_or("—".into(), |e| format!("{e:.3e}")),
            if crossings.is_empty() { "—".into() } else { crossings.join(", ") },
            r.path_length,
            r.control_energy,
            r.wall_time_s,
        );
    }
    theta_markdown(&mut s, runs);
    for (r, _) in runs {
        if let Some(reason) = &r.reason {
            let _ = writeln!(s, "\n**{}**: {reason}", r.name);
        }
    }
    s
}

/// The resolution verdict of each run (`--check-resolution`; nothing without it): a badge and
/// the second solve's setting and outcome class.
fn resolution_markdown(s: &mut String, runs: &[(RunJson, String)]) {
    if runs.iter().all(|(r, _)| r.resolution.is_none()) {
        return;
    }
    let _ = writeln!(s, "\n**Resolution check** (each run solved again at a tighter θ-step):\n");
    for (r, _) in runs {
        let (Some(resolved), Some(c)) = (r.resolved, &r.resolution) else { continue };
        let badge = if resolved { "✅ resolved" } else { "⚠️ UNRESOLVED: the outcome depends on the step" };
        let kind = c.reason_kind.map_or(String::new(), |k| format!(" ({k})"));
        let labels = if c.crossings.is_empty() { "no crossing".to_string() } else { c.crossings.join(" ") };
        let _ = writeln!(
            s,
            "- **{}**: {badge} — at {}: {}{kind}, {labels}; {} K evaluations",
            r.name,
            c.theta_step,
            status_word(c.status),
            c.k_evaluations
        );
    }
}

/// The θ-stepping of each run (`--theta-step`): accepted steps, rejections by cause, K and J
/// evaluations and the θ reached, as a markdown table.
fn theta_markdown(s: &mut String, runs: &[(RunJson, String)]) {
    let _ = writeln!(s, "\n## θ-stepping\n");
    let _ = writeln!(
        s,
        "| run | θ-step | accepted | rejected: error / crossing / undefined | K / J evaluations | θ reached |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (r, _) in runs {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} / {} / {} | {} / {} | {:.4} |",
            r.name,
            r.theta_step.as_str(),
            r.accepted_steps,
            r.error_rejections,
            r.crossing_rejections,
            r.undefined_rejections,
            r.k_evaluations,
            r.j_evaluations,
            r.theta_reached,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcomes_read_in_a_few_words() {
        assert_eq!(outcome_text(Status::Converged, None, 479), "converged in 479");
        let cap = StopReason::IterationCap { max_iter: 2000 };
        assert_eq!(outcome_text(Status::NotConverged, Some(&cap), 2000), "cap 2000");
        let d = StopReason::Diverged { k: 7, detail: "x".into() };
        assert_eq!(outcome_text(Status::Failed, Some(&d), 7), "failed at 7: diverged");
    }
}
