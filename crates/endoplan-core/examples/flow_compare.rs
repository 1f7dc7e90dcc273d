//! The fixed step at several γ against the adaptive flow on the paper's problem, at equal
//! η = γθ: ‖λ_fixed(η) − λ_flow(η)‖ / max(1, ‖λ_flow‖), and both paths' smallest |sin q4| and
//! crossings (tol 1e-10).
//!
//! cargo run --example flow_compare -- RUN N RTOL GAMMA...
//! e.g. cargo run --example flow_compare -- pinv 200 1e-8 0.004 0.001 0.00025
use std::ops::ControlFlow;

use endoplan_core::config::Request;
use endoplan_core::method::planner;
use endoplan_core::method::theta_step::ThetaStep;
use endoplan_core::RollingBall;
use nalgebra::DVector;

/// (η, λ, ‖e‖, the path's smallest margin, its crossings) per accepted step.
type Trajectory = Vec<(f64, DVector<f64>, f64, f64, usize)>;

const USAGE: &str = "usage: flow_compare RUN N RTOL GAMMA...";

fn trajectory(run: &str, steps: usize, theta: &str, gamma: f64) -> Result<Trajectory, Box<dyn std::error::Error>> {
    let request =
        Request { algorithm: run.parse()?, steps, gamma, tol: 1e-10, max_iter: 100_000, ..Request::default() };
    let mut config = request.validate_for(RollingBall::default())?;
    config.settings.theta_step = theta.parse::<ThetaStep>()?;
    let mut rows = Vec::new();
    let r = planner::solve(
        &config.system,
        &config.problem,
        &config.settings,
        config.runs[0].clone(),
        &config.lambda0,
        |rec| {
            rows.push((rec.lambda.clone(), rec.error_norm, rec.min_margin.unwrap_or(f64::NAN), rec.crossings.len()));
            ControlFlow::Continue(())
        },
    );
    let mut eta = 0.0;
    let mut out = Vec::new();
    for (i, (l, e, m, c)) in rows.into_iter().enumerate() {
        out.push((eta, l, e, m, c));
        eta += gamma * r.theta.delta_theta.get(i).copied().unwrap_or(0.0);
    }
    Ok(out)
}

/// The entry nearest to η (a trajectory has at least λ0's).
fn at(traj: &Trajectory, eta: f64) -> Option<&(f64, DVector<f64>, f64, f64, usize)> {
    traj.iter().min_by(|a, b| (a.0 - eta).abs().total_cmp(&(b.0 - eta).abs()))
}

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
    if a.len() < 5 {
        return Err(USAGE.into());
    }
    let steps: usize = a[2].parse()?;
    let reference = trajectory(&a[1], steps, &format!("adaptive:{}", a[3]), 0.02)?;
    let mut fixed = Vec::new();
    for g in &a[4..] {
        fixed.push((g.clone(), trajectory(&a[1], steps, "fixed", g.parse()?)?));
    }
    for eta in [0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.15, 0.2, 0.3, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0] {
        let Some(r) = at(&reference, eta) else { return Err("the adaptive run recorded no step".into()) };
        print!("η {eta:>5} (ad η {:.4} ‖e‖ {:.2e} m {:.1e} c {})", r.0, r.2, r.3, r.4);
        for (g, f) in &fixed {
            let Some(x) = at(f, eta) else { continue };
            print!(" | γ {g}: Δλ {:.2e} m {:.1e} c {}", (&x.1 - &r.1).norm() / r.1.norm().max(1.0), x.3, x.4);
        }
        println!();
    }
    Ok(())
}
