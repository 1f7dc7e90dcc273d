//! Is the guarded flow stiff where it creeps along the pole? On the paper's problem, the guarded
//! run RUN at THETA_STEP is stopped after STEPS accepted steps; at its last λ the guarded vector
//! field f(λ) = −(J#e − κρ(I − J#_W J)W⁻¹∇h) (in η = γθ) is differentiated by central differences
//! (step DELTA), and the eigenvalues of ∂f/∂λ are printed with the step limits of explicit
//! stability they imply, beside the run's last Δη.
//!
//! cargo run --release --example guard_stiffness -- RUN THETA_STEP STEPS [DELTA]
//! e.g. cargo run --release --example guard_stiffness -- pinv+guard adaptive:1e-8 3000 1e-9
use std::ops::ControlFlow;

use endoplan_core::config::Request;
use endoplan_core::method::algorithm::{Algorithm, PinvVariant};
use endoplan_core::method::basis::FourierBasis;
use endoplan_core::method::guard;
use endoplan_core::method::integration::{Extras, Integrator};
use endoplan_core::method::inverse::{weighted_right_inverse, Damping, Weight};
use endoplan_core::method::planner;
use endoplan_core::numerics::spd::SpdFactor;
use endoplan_core::RollingBall;
use nalgebra::{DMatrix, DVector};

const USAGE: &str = "usage: guard_stiffness RUN THETA_STEP STEPS [DELTA]";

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
    if a.len() < 4 {
        return Err(USAGE.into());
    }
    let delta: f64 = a.get(4).map_or(Ok(1e-9), |s| s.parse())?;
    let request =
        Request { algorithm: a[1].parse()?, theta_step: a[2].parse()?, max_iter: a[3].parse()?, ..Request::default() };
    let config = request.validate_for(RollingBall::default())?;
    let spec = config.runs[0].clone();
    let mut last = None;
    let mut e0 = f64::NAN;
    let run = planner::solve(&config.system, &config.problem, &config.settings, spec.clone(), &config.lambda0, |r| {
        if r.index == 0 {
            e0 = r.error_norm;
        }
        last = Some((r.lambda.clone(), r.min_margin.unwrap_or(f64::NAN)));
        ControlFlow::Continue(())
    });
    let (lambda, margin) = last.ok_or("no iterate")?;
    let last_eta = run.theta.delta_theta.last().copied().unwrap_or(f64::NAN) * config.settings.gamma;
    println!("θ {:.4}, margin {margin:.3e}, last Δη {last_eta:.3e}", run.theta.theta);
    let p = &config.problem;
    let basis = FourierBasis::new(2, p.harmonics, p.horizon);
    let gram = SpdFactor::new(&basis.gram(p.steps), "G0")?;
    let mut it = Integrator::<5, 2, 3>::new(basis, p.steps);
    let kappa = config.settings.pole_kappa;
    let w = match spec.algorithm {
        Algorithm::Pinv(PinvVariant::Euclidean) => Weight::Identity,
        Algorithm::Pinv(PinvVariant::L2) => Weight::Matrix(&gram),
        _ => return Err("only the pseudoinverses".into()),
    };
    let extras = Extras { barrier: true, ..Extras::default() };
    let mut field = |l: &DVector<f64>| -> Result<(DVector<f64>, DVector<f64>), String> {
        it.evaluate(&config.system, &p.q0, l, extras).map_err(|e| e.to_string())?;
        let inv = weighted_right_inverse(&it.jacobian, &w, Damping::None).map_err(|e| e.to_string())?;
        let e = it.output - p.target;
        let rho = guard::push_fade(e.norm(), e0, config.settings.theta_step);
        let corr = &inv.matrix * DMatrix::from_column_slice(3, 1, e.as_slice());
        let push = guard::null_space_barrier(&it.jacobian, &w, &it.barrier_gradient, Damping::None)
            .map_err(|e| e.to_string())?
            * (kappa * rho);
        Ok((-DVector::from_column_slice(corr.as_slice()), push))
    };
    let (c0, p0) = field(&lambda)?;
    println!(
        "‖correction‖ {:.3e}, ‖push‖ {:.3e}, cos(correction, push) {:.3}",
        c0.norm(),
        p0.norm(),
        c0.dot(&p0) / (c0.norm() * p0.norm())
    );
    let s = lambda.len();
    let mut jac = DMatrix::zeros(s, s);
    let mut jac_push = DMatrix::zeros(s, s);
    for k in 0..s {
        let mut lp = lambda.clone();
        let mut lm = lambda.clone();
        lp[k] += delta;
        lm[k] -= delta;
        let (cp, pp) = field(&lp)?;
        let (cm, pm) = field(&lm)?;
        let col = ((&cp + &pp) - (&cm + &pm)) / (2.0 * delta);
        jac.set_column(k, &col);
        jac_push.set_column(k, &((&pp - &pm) / (2.0 * delta)));
    }
    for (name, m) in [("∂f/∂λ", jac), ("∂push/∂λ", jac_push)] {
        let mut ev: Vec<_> = m.complex_eigenvalues().iter().copied().collect();
        ev.sort_by(|x, y| y.norm().total_cmp(&x.norm()));
        let top = ev[0];
        println!(
            "{name}: largest |μ| {:.3e} (μ = {:.3e}{:+.3e}i); Euler's stability Δη ≤ {:.3e}, BS3's ≤ {:.3e}",
            top.norm(),
            top.re,
            top.im,
            2.0 * -top.re / top.norm_sqr(),
            2.51 / top.norm()
        );
        let rest: Vec<String> = ev.iter().take(5).map(|z| format!("{:.2e}{:+.2e}i", z.re, z.im)).collect();
        println!("  largest five: {}", rest.join(", "));
    }
    Ok(())
}
