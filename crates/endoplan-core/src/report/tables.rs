//! The summary of a planning session for people: one table per run.

use std::fmt::Write as _;

use crate::method::events::Event;
use crate::method::planner::{Run, Status};
use crate::method::resolution::Resolution;
use crate::method::theta_step::{ThetaStats, ThetaStep};
use crate::model::Watch;

/// The status word of a run.
pub fn status_word(status: Status) -> &'static str {
    match status {
        Status::Converged => "converged",
        Status::NotConverged => "not converged",
        Status::Failed => "failed",
    }
}

/// One human-readable table per run; `watch` names the crossings and the margin (a system
/// without a watched set has no crossing rows).
pub fn tables<const N: usize, const M: usize, const R: usize>(runs: &[Run<N, M, R>], watch: Option<Watch>) -> String {
    let mut s = String::new();
    let width = watch.map_or(0, |w| w.margin.chars().count().max(w.name.chars().count() + 6) + 6).max(18);
    let row = |s: &mut String, label: &str, value: String| {
        let _ = writeln!(s, "  {label:<width$}  {value}");
    };
    for run in runs {
        let alg = run.spec.algorithm;
        let guard = if run.spec.pole_guard { ", pole guard on" } else { "" };
        let _ = writeln!(s, "== {}: {} ({}{guard})", run.spec.name, alg.label(), alg.variant());
        let status = match &run.reason {
            Some(r) => format!("{} — {r}", status_word(run.status)),
            None => status_word(run.status).to_string(),
        };
        row(&mut s, "status", status);
        row(&mut s, "iterations", run.iterations.to_string());
        let error = if run.error_norm.is_finite() {
            format!("{:.3e}", run.error_norm)
        } else {
            "n/a (no λ was evaluated in full)".into()
        };
        row(&mut s, "final error ‖e‖", error);
        if let Some(w) = watch {
            row(&mut s, &format!("{} crossings", w.name), run.crossings.len().to_string());
            const SHOWN: usize = 10;
            for c in run.crossings.iter().take(SHOWN) {
                let label = w.label(c.kind);
                let _ = writeln!(s, "    {label} at t* = {:.4}  (x, y) = ({:.4}, {:.4})", c.t, c.x, c.y);
            }
            if run.crossings.len() > SHOWN {
                let _ = writeln!(s, "    … and {} more", run.crossings.len() - SHOWN);
            }
            if let Some(m) = run.min_margin {
                row(&mut s, &format!("min {}", w.margin), format!("{m:.3e}"));
            }
            row(&mut s, "iterates crossing", format!("{} of {}", run.iterates_crossing, run.iterations + 1));
            if let Some(m) = run.min_margin_all {
                row(&mut s, &format!("min {}, all", w.margin), format!("{m:.3e}   (over every iterate's path)"));
            }
        }
        row(&mut s, "rejected steps", run.rejected_steps.to_string());
        if let Some(value) = events_row(&run.events, watch) {
            row(&mut s, "events", value);
        }
        for (label, value) in theta_rows(&run.theta) {
            row(&mut s, label, value);
        }
        if let Some(r) = &run.resolution {
            row(&mut s, "resolution", resolution_row(r, watch));
        }
        row(&mut s, "path length", format!("{:.4}", run.path_length));
        row(&mut s, "control energy", format!("{:.4}   (∫|u|² dt)", run.control_energy));
        row(&mut s, "wall time", format!("{:.3} s", run.wall_time.as_secs_f64()));
    }
    s
}

/// The events row: how many, and the first few with their θ* and place (None without events).
pub fn events_row(events: &[Event], watch: Option<Watch>) -> Option<String> {
    const SHOWN: usize = 3;
    if events.is_empty() {
        return None;
    }
    let mut v = format!("{} located", events.len());
    for e in events.iter().take(SHOWN) {
        let label = watch.map_or("", |w| w.label(e.watched));
        let _ = write!(v, "; {} {label} at θ* = {:.6} (t* = {:.4})", e.kind.as_str().replace('_', " "), e.theta, e.t);
    }
    if events.len() > SHOWN {
        let _ = write!(v, "; … {} more", events.len() - SHOWN);
    }
    Some(v)
}

/// The resolution row (`--check-resolution`): the verdict, and the second solve's setting,
/// outcome class and cost.
pub fn resolution_row(r: &Resolution, watch: Option<Watch>) -> String {
    let verdict = if r.resolved { "resolved" } else { "UNRESOLVED: the outcome depends on the step" };
    let labels: Vec<&str> = r.class.crossings.iter().map(|&k| watch.map_or("?", |w| w.label(k))).collect();
    let labels = if labels.is_empty() { "no crossing".to_string() } else { labels.join(" ") };
    let mut class = status_word(r.class.status).to_string();
    if let Some(kind) = r.class.reason_kind {
        let _ = write!(class, " ({kind}");
        if let Some(t) = r.theta_star {
            let _ = write!(class, " at θ* = {t:.4}");
        }
        class.push(')');
    }
    format!(
        "{verdict} — at --theta-step {}: {class}, {labels}; {} iterations, {} evaluations of K",
        r.setting, r.iterations, r.k_evaluations
    )
}

/// The rows of an adaptive run's θ-stepping (none for the fixed step, whose table is the
/// paper's): the mode, θ reached, accepted and rejected steps, evaluations, the smallest Δθ.
pub fn theta_rows(stats: &ThetaStats) -> Vec<(&'static str, String)> {
    let ThetaStep::Adaptive { rtol, pair } = stats.mode else { return Vec::new() };
    let mut rows = vec![
        ("θ-step", format!("adaptive, {} (RTOL {rtol:e})", pair.name())),
        ("θ reached", format!("{:.4}", stats.theta)),
        (
            "steps",
            format!(
                "{} accepted; rejected: {} error, {} crossing, {} undefined",
                stats.accepted, stats.error_rejections, stats.crossing_rejections, stats.undefined_rejections
            ),
        ),
        ("evaluations", format!("{} of K, {} of J", stats.k_evaluations, stats.j_evaluations)),
    ];
    if let Some((i, dt, at)) = stats.smallest_step() {
        rows.push(("smallest Δθ", format!("{dt:.3e} (step {i}, at θ = {at:.4})")));
    }
    rows
}
