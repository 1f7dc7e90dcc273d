//! One run on the paper's problem, step by step: θ, Δθ, ‖e‖, the path's smallest |sin q4|, the
//! rejections so far and the crossings of the path, every EVERY-th accepted step (N RK4 steps).
//!
//! cargo run --example theta_trace -- RUN THETA_STEP TOL [EVERY [N]]
//! e.g. cargo run --example theta_trace -- dc adaptive:1e-8 1e-4 1 1000
use std::ops::ControlFlow;

use endoplan_core::config::Request;
use endoplan_core::method::planner;
use endoplan_core::RollingBall;

const USAGE: &str = "usage: theta_trace RUN THETA_STEP TOL [EVERY [N]]";

fn main() -> std::process::ExitCode {
    // Bad arguments are one line on stderr and exit code 2, like the CLI's.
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
    if a.len() < 4 {
        return Err(USAGE.into());
    }
    let every: usize = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(1);
    let request = Request {
        algorithm: a[1].parse()?,
        theta_step: a[2].parse()?,
        tol: a[3].parse()?,
        steps: a.get(5).and_then(|s| s.parse().ok()).unwrap_or(1000),
        ..Request::default()
    };
    let config = request.validate_for(RollingBall::default())?;
    let mut rows = Vec::new();
    let run = planner::solve(
        &config.system,
        &config.problem,
        &config.settings,
        config.runs[0].clone(),
        &config.lambda0,
        |r| {
            rows.push((r.index, r.error_norm, r.min_margin.unwrap_or(f64::NAN), r.rejected_steps, r.crossings.len()));
            ControlFlow::Continue(())
        },
    );
    let mut theta = 0.0;
    for (i, (k, e, m, rej, c)) in rows.iter().enumerate() {
        let dt = run.theta.delta_theta.get(i).copied().unwrap_or(f64::NAN);
        if i % every == 0 || i + 1 == rows.len() {
            println!(
                "{k:>6} θ {theta:>9.3} Δθ {dt:>9.2e} ‖e‖ {e:>9.2e} margin {m:>9.2e} rejected {rej:>6} crossings {c}"
            );
        }
        theta += dt;
    }
    println!(
        "{:?} {:?} K {} J {}",
        run.status,
        run.reason.map(|r| r.to_string()),
        run.theta.k_evaluations,
        run.theta.j_evaluations
    );
    Ok(())
}
