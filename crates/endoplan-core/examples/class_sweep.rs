//! Outcome classes over random targets, one run after the other on one thread: per problem and
//! run one tab-separated line (index, target, run, θ-step, status, reason kind, the final path's
//! crossing labels, accepted steps, K and J evaluations, θ reached, ‖e‖, final and smallest
//! margin, crossing rejections, wall seconds) on stdout, flushed per line.
//!
//! cargo run --release --example class_sweep -- RUNS THETA_STEP N SEED [MAX_ITER [TOL [FIRST]]]
//! e.g. cargo run --release --example class_sweep -- pinv,dc,pinv+guard adaptive:1e-8 100 1 20000
use std::io::Write;

use endoplan_core::config::Request;
use endoplan_core::sweep::problems::ProblemSet;
use endoplan_core::sweep::solve::solve_problem;
use endoplan_core::RollingBall;

const USAGE: &str = "usage: class_sweep RUNS THETA_STEP N SEED [MAX_ITER [TOL [FIRST]]]";

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}: {e}", env!("CARGO_CRATE_NAME"));
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 5 {
        return Err(USAGE.into());
    }
    let arg = |i: usize| a.get(i).map(String::as_str);
    let base = Request {
        algorithm: a[1].parse()?,
        theta_step: a[2].parse()?,
        max_iter: arg(5).map_or(Ok(20_000), str::parse)?,
        tol: arg(6).map_or(Ok(1e-4), str::parse)?,
        ..Request::default()
    };
    let first: usize = arg(7).map_or(Ok(0), str::parse)?;
    let set = ProblemSet { base, random: Some(a[3].parse()?), seed: a[4].parse()?, ..ProblemSet::default() };
    let problems = set.build(RollingBall::default())?;
    let mut out = std::io::stdout().lock();
    for p in problems.problems.iter().skip(first) {
        let Some(result) = solve_problem(p, None) else { continue };
        for row in &result.runs {
            let j = &row.json;
            let labels: String = j.crossings.iter().map(|c| c.label.as_str()).collect::<Vec<_>>().join("");
            let labels = if labels.is_empty() { "-".to_string() } else { labels };
            writeln!(
                out,
                "{}\t{:.6}\t{:.6}\t{}\t{}\t{:?}\t{}\t{}\t{}\t{}\t{}\t{:.6}\t{:.3e}\t{:.3e}\t{:.3e}\t{}\t{:.3}",
                p.index,
                p.target[0],
                p.target[1],
                j.name,
                a[2],
                j.status,
                j.reason_kind.map_or("-", |k| k.as_str()),
                labels,
                j.accepted_steps,
                j.k_evaluations,
                j.j_evaluations,
                j.theta_reached,
                j.final_error.unwrap_or(f64::NAN),
                j.min_margin.unwrap_or(f64::NAN),
                j.min_margin_all.unwrap_or(f64::NAN),
                j.crossing_rejections,
                j.wall_time_s,
            )?;
            out.flush()?;
        }
    }
    Ok(())
}
