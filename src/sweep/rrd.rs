//! The sweep's Rerun recording (`--save FILE.rrd`): for each algorithm, side by side, the targets
//! on the ground plane coloured by outcome (green: converged without a pole; orange: converged
//! through a pole; red: failed; dark red: not converged) with a label holding the figures, and
//! the final ground path of every problem in the same colours; below, the iterations per problem
//! as scalar plots, a histogram of the converged runs' iterations per algorithm, and the summary
//! as text. With a swept ψ or several horizons, each (ψ, T) layer is lifted by a fixed height
//! above the previous one, so the layers do not hide each other.

use std::fs;
use std::path::Path;

use rerun::blueprint::{
    BarChartView, Blueprint, ContainerLike, Horizontal, Spatial3DView, TextDocumentView, TimeSeriesView, Vertical,
};
use rerun::{
    BarChart, Color, LineStrips3D, Points3D, RecordingStream, Scalars, SeriesLines, TextDocument, ViewCoordinates,
};

use super::output::temp_path;
use super::{Outcome, ProblemResult, SweepError, SweepResults};
use crate::recording::run_color;

/// Colour of an outcome.
pub fn colour(o: Outcome) -> Color {
    match o {
        Outcome::Clean => Color::from_rgb(40, 180, 60),
        Outcome::ThroughPole => Color::from_rgb(255, 150, 0),
        Outcome::Failed => Color::from_rgb(230, 30, 30),
        Outcome::NotConverged => Color::from_rgb(140, 20, 40),
    }
}

const LEGEND: &str = "green: converged, path without a pole crossing · orange: converged through a pole · \
red: failed · dark red: not converged (iteration cap)";

/// The label of one target for one algorithm: the figures of the run.
fn label(i: usize, p: &ProblemResult, a: usize) -> String {
    let Some(r) = p.runs.get(a) else { return String::new() };
    let j = &r.json;
    let north = j.crossings.iter().filter(|c| c.pole == crate::poles::Pole::North).count();
    let mut s = format!(
        "#{i} target ({:.3}, {:.3}, {:.3}) T {}: {} after {} it, ‖e‖ {}, {} crossing(s) ({} N, {} S), min|sin q4| {}, path {:.3}, energy {:.3}",
        p.target[0],
        p.target[1],
        p.target[2],
        p.horizon,
        r.outcome.word(),
        j.iterations,
        j.final_error.map_or("–".into(), |e| format!("{e:.2e}")),
        j.crossings.len(),
        north,
        j.crossings.len() - north,
        j.min_abs_sin_q4.map_or("–".into(), |v| format!("{v:.2e}")),
        j.path_length,
        j.control_energy
    );
    if let Some(reason) = &j.reason {
        s.push_str(" — ");
        s.push_str(reason);
    }
    s
}

/// Distinct (ψ, T) layers in order of first appearance, and each problem's layer.
fn layers(problems: &[ProblemResult]) -> Vec<usize> {
    let mut seen: Vec<(f64, f64)> = Vec::new();
    problems
        .iter()
        .map(|p| {
            let key = (p.target[2], p.horizon);
            match seen.iter().position(|&k| k == key) {
                Some(i) => i,
                None => {
                    seen.push(key);
                    seen.len() - 1
                }
            }
        })
        .collect()
}

/// A point radius that keeps neighbouring grid targets apart: a quarter of the typical spacing.
fn point_radius(problems: &[ProblemResult]) -> f32 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in problems {
        for k in 0..2 {
            lo[k] = lo[k].min(p.target[k]);
            hi[k] = hi[k].max(p.target[k]);
        }
    }
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let n = (problems.len() as f64).sqrt().max(1.0);
    let r = 0.25 * extent / n;
    if r.is_finite() && r > 0.0 {
        r as f32
    } else {
        0.02
    }
}

fn name(results: &SweepResults, a: usize) -> String {
    results.summary.algorithms.get(a).map_or_else(String::new, |s| format!("{} ({})", s.name, s.variant))
}

/// The run's entity path segment (its name with `+` as `-`, as in the single run).
fn key(results: &SweepResults, a: usize) -> String {
    results.summary.algorithms.get(a).map_or_else(|| "run".to_string(), |s| s.name.replace('+', "-"))
}

/// The layout: the algorithms' ground planes side by side, plots and summary below.
fn blueprint(results: &SweepResults) -> Blueprint {
    let n = results.summary.algorithms.len();
    let planes: Vec<ContainerLike> = (0..n)
        .map(|a| Spatial3DView::new(name(results, a)).with_origin(format!("/{}", key(results, a))).into())
        .collect();
    let mut below: Vec<ContainerLike> =
        vec![TimeSeriesView::new("iterations per problem").with_origin("/plots").into()];
    for a in 0..n {
        below.push(
            BarChartView::new(format!("iterations of converged runs: {}", name(results, a)))
                .with_origin(format!("/histograms/{}", key(results, a)))
                .into(),
        );
    }
    below.push(TextDocumentView::new("summary").with_origin("/summary").into());
    // The summary gets as much width as the plots together.
    let mut shares = vec![1.0f32; below.len() - 1];
    shares.push(below.len() as f32 - 1.0);
    Blueprint::new(
        Vertical::new([Horizontal::new(planes).into(), Horizontal::new(below).with_column_shares(shares).into()])
            .with_row_shares([3.0f32, 2.0]),
    )
}

/// Histogram of the converged runs' iterations, in at most 20 bins shared by all algorithms:
/// (bin starts, counts per algorithm).
pub fn histograms(results: &SweepResults) -> Option<(Vec<f64>, Vec<Vec<i64>>)> {
    let n = results.summary.algorithms.len();
    let iters = |a: usize| -> Vec<usize> {
        results
            .problems
            .iter()
            .filter_map(|p| p.runs.get(a))
            .filter(|r| matches!(r.outcome, Outcome::Clean | Outcome::ThroughPole))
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
    Some((starts, counts))
}

/// The summary as Markdown tables (the text tables wrap in a narrow view).
fn markdown(results: &SweepResults) -> String {
    use std::fmt::Write as _;
    let sm = &results.summary;
    let opt = |v: Option<f64>, d: usize| v.map_or_else(|| "–".to_string(), |v| format!("{v:.d$}"));
    let mut s = format!(
        "# endoplan sweep\n\n{} problems{}, {} threads, {:.1} s ({:.2} problems/s).\n\n{LEGEND}. \
         Select a target for its figures.\n\n\
         | algorithm | converged | through a pole (of converged) | cap | failed | iterations median / p90 | path median | energy median |\n\
         |---|---|---|---|---|---|---|---|\n",
        results.problems.len(),
        if results.interrupted { " (interrupted: partial)" } else { "" },
        results.threads,
        results.elapsed.as_secs_f64(),
        results.problems_per_second()
    );
    for a in &sm.algorithms {
        let _ = writeln!(
            s,
            "| {} ({}) | {}/{} | {} ({}) | {} | {} | {} / {} | {} | {} |",
            a.algorithm,
            a.variant,
            a.converged,
            a.runs,
            a.pole_share.map_or_else(|| "–".to_string(), |v| format!("{:.1} %", 100.0 * v)),
            a.converged_through_pole,
            a.not_converged,
            a.failed,
            opt(a.median_iterations, 1),
            opt(a.p90_iterations, 0),
            opt(a.median_path_length, 4),
            opt(a.median_control_energy, 2),
        );
    }
    if !sm.disagreements.is_empty() {
        let _ = write!(
            s,
            "\n## Largest disagreements\n\n| # | target (x, y, ψ) | T | {} | {} |\n|---|---|---|---|---|\n",
            name(results, 0),
            name(results, 1)
        );
        for d in &sm.disagreements {
            let cell = |k: usize| d.describe(k);
            let _ = writeln!(
                s,
                "| {} | ({:.3}, {:.3}, {:.3}) | {} | {} | {} |",
                d.problem,
                d.target[0],
                d.target[1],
                d.target[2],
                d.horizon,
                cell(0),
                cell(1)
            );
        }
    }
    s
}

fn log_all(rec: &RecordingStream, results: &SweepResults) -> Result<(), rerun::RecordingStreamError> {
    let problems = &results.problems;
    let layer = layers(problems);
    let radius = point_radius(problems);
    let lift = 8.0 * radius;
    let n_alg = results.summary.algorithms.len();
    for a in 0..n_alg {
        let k = key(results, a);
        rec.log_static(k.as_str(), &ViewCoordinates::RIGHT_HAND_Z_UP())?;
        let rows: Vec<(usize, &ProblemResult, &super::RunRow)> =
            problems.iter().enumerate().filter_map(|(i, p)| p.runs.get(a).map(|r| (i, p, r))).collect();
        let z = |i: usize| layer[i] as f32 * lift;
        rec.log_static(
            format!("{k}/targets"),
            &Points3D::new(rows.iter().map(|(i, p, _)| [p.target[0] as f32, p.target[1] as f32, z(*i)]))
                .with_colors(rows.iter().map(|(_, _, r)| colour(r.outcome)))
                .with_radii([radius])
                .with_labels(rows.iter().map(|(i, p, _)| label(*i, p, a)))
                .with_show_labels(false),
        )?;
        rec.log_static(
            format!("{k}/paths"),
            &LineStrips3D::new(rows.iter().map(|(i, _, r)| {
                let zi = z(*i);
                r.ground_path.iter().map(move |&[x, y]| [x, y, zi]).collect::<Vec<_>>()
            }))
            .with_colors(rows.iter().map(|(_, _, r)| colour(r.outcome)))
            .with_radii([0.15 * radius]),
        )?;
        let starts: Vec<[f32; 3]> = rows.iter().map(|(i, p, _)| [p.q0[0] as f32, p.q0[1] as f32, z(*i)]).collect();
        rec.log_static(
            format!("{k}/start"),
            &Points3D::new(starts).with_colors([Color::from_rgb(230, 230, 230)]).with_radii([0.8 * radius]),
        )?;
    }
    for a in 0..n_alg {
        rec.log_static(
            format!("plots/{}", key(results, a)),
            &SeriesLines::new().with_colors([run_color(a)]).with_names([name(results, a)]),
        )?;
    }
    for (i, p) in problems.iter().enumerate() {
        rec.set_time_sequence("problem", i as i64);
        for (a, r) in p.runs.iter().enumerate() {
            rec.log(format!("plots/{}", key(results, a)), &Scalars::new([r.json.iterations as f64]))?;
        }
    }
    if let Some((starts, counts)) = histograms(results) {
        for (a, c) in counts.iter().enumerate() {
            rec.log_static(
                format!("histograms/{}", key(results, a)),
                &BarChart::new(c.as_slice()).with_abscissa(starts.as_slice()).with_color(run_color(a)),
            )?;
        }
    }
    rec.log_static("summary", &TextDocument::from_markdown(markdown(results)))?;
    Ok(())
}

/// Writes the recording to `path` atomically: to a temporary file beside it, flushed and closed,
/// then renamed. The application id is "endoplan-sweep", not the single run's "endoplan", so the
/// viewer keeps a separate default layout for each (which is why [`crate::sinks::open`], fixed to
/// "endoplan", is not used here).
pub fn save(path: &Path, results: &SweepResults) -> Result<(), SweepError> {
    let tmp = temp_path(path);
    let result = (|| -> Result<(), String> {
        let rec = rerun::RecordingStreamBuilder::new("endoplan-sweep")
            .with_blueprint(blueprint(results))
            .save(&tmp)
            .map_err(|e| e.to_string())?;
        rec.set_log_time_enabled(false);
        rec.set_log_tick_enabled(false);
        log_all(&rec, results).map_err(|e| e.to_string())?;
        rec.flush_blocking().map_err(|e| e.to_string())?;
        drop(rec);
        fs::rename(&tmp, path).map_err(|e| e.to_string())
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(|detail| SweepError::Write { path: path.display().to_string(), detail })
}
