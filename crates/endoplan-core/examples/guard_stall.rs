//! Why the guarded fixed-step run stalled: along the guarded pseudoinverse's run on the paper's
//! problem (tol 1e-8), at every `EVERY`-th iterate, the sizes of the correction γJ#e and of the
//! full push γκ(I − J#J)G0⁻¹∇h, the effect of each on e when applied alone (the push's is second
//! order: halving it quarters it), the push's fade ρ (`guard::push_fade`) and the effect of the
//! push the run applies, ρ times the full one, and the contraction ‖e_{k+1}‖/‖e_k‖ (1 − γ = 0.98
//! for the correction alone).
//!
//! cargo run --example guard_stall -- [MAX_ITER] [EVERY] [THETA_STEP]

use std::ops::ControlFlow;

use endoplan_core::config::Request;
use endoplan_core::method::basis::FourierBasis;
use endoplan_core::method::guard;
use endoplan_core::method::integration::{Extras, Integrator};
use endoplan_core::method::planner::{self, Algorithm, RunSpec};
use endoplan_core::method::theta_step::{adaptive, fixed, ThetaStep};
use endoplan_core::numerics::spd::SpdFactor;
use endoplan_core::RollingBall;
use nalgebra::{DMatrix, DVector};

fn main() -> std::process::ExitCode {
    // Bad arguments are one line on stderr and exit code 2, like the CLI's.
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("guard_stall: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let max_iter: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3000);
    let every: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(100);
    let theta = args.get(3).map_or("fixed", String::as_str);
    let ball = RollingBall::default();
    let request = Request { tol: 1e-8, max_iter, ..Request::default() };
    let mut config = request.validate_for(ball)?;
    config.settings.theta_step = theta.parse::<ThetaStep>()?;
    let (problem, settings) = (config.problem.clone(), config.settings);
    let spec = RunSpec { name: "pinv+guard".into(), algorithm: Algorithm::Pinv, pole_guard: true };
    let mut history: Vec<(DVector<f64>, f64, Option<f64>)> = Vec::new();
    let run = planner::solve(&ball, &problem, &settings, spec, &config.lambda0, |rec| {
        history.push((rec.lambda.clone(), rec.error_norm, rec.min_margin));
        ControlFlow::Continue(())
    });
    println!("status {:?}, iterations {}, final ‖e‖ {:.3e}", run.status, run.iterations, run.error_norm);
    let basis = FourierBasis::new(2, problem.harmonics, problem.horizon);
    let gram = SpdFactor::new(&basis.gram(problem.steps), "G0")?;
    let mut it = Integrator::<5, 2, 3>::new(basis, problem.steps);
    let g = settings.gamma;
    println!(
        "{:>6} {:>10} {:>9} {:>10} {:>10} {:>11} {:>11} {:>11} {:>6} {:>9} {:>11} {:>8}",
        "k",
        "‖e‖",
        "margin",
        "‖γc‖",
        "‖γp‖",
        "Δe(corr)",
        "Δe(push)",
        "Δe(push/2)",
        "ratio",
        "ρ",
        "Δe(ρ push)",
        "contr."
    );
    let e0 = history.first().map_or(1.0, |h| h.1);
    // The push fade's onset of the stepping the run used.
    let onset = match settings.theta_step {
        ThetaStep::Fixed => fixed::PUSH_FADE_ONSET,
        ThetaStep::Adaptive { .. } => adaptive::PUSH_FADE_ONSET,
    };
    let err_of = |it: &mut Integrator<5, 2, 3>, l: &DVector<f64>| {
        it.forward(&ball, &problem.q0, l)?;
        Ok::<_, Box<dyn std::error::Error>>(it.output - problem.target)
    };
    for k in (0..history.len().saturating_sub(1)).step_by(every.max(1)) {
        let (lambda, e_norm, margin) = &history[k];
        it.evaluate(&ball, &problem.q0, lambda, Extras { barrier_gradient: true, ..Extras::default() })?;
        let e = it.output - problem.target;
        let j = it.jacobian.clone();
        let inv = planner::right_inverse(Algorithm::Pinv, &it, &gram)?;
        let c = DVector::from_column_slice((&inv.matrix * DMatrix::from_column_slice(3, 1, e.as_slice())).as_slice());
        let v = gram.solve_vector(&it.barrier_gradient);
        let p = (&v - &inv.matrix * (&j * &v)) * settings.pole_kappa;
        let de_corr = (err_of(&mut it, &(lambda - g * &c))? - e).norm();
        let de_push = (err_of(&mut it, &(lambda + g * &p))? - e).norm();
        let de_half = (err_of(&mut it, &(lambda + 0.5 * g * &p))? - e).norm();
        let rho = guard::push_fade(*e_norm, e0, onset);
        let de_applied = (err_of(&mut it, &(lambda + rho * g * &p))? - e).norm();
        let contraction = history[k + 1].1 / e_norm;
        println!(
"{k:>6} {e_norm:>10.3e} {:>9.2e} {:>10.3e} {:>10.3e} {de_corr:>11.3e} {de_push:>11.3e} {de_half:>11.3e} {:>6.2} {rho:>9.2e} {de_applied:>11.3e} {contraction:>8.4}",
            margin.unwrap_or(f64::NAN),
            g * c.norm(),
            g * p.norm(),
            de_push / de_half.max(1e-300),
        );
    }
    Ok(())
}
