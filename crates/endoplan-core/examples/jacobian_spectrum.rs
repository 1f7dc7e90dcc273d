//! The singular values σ₁ ≥ … ≥ σ_r of the Jacobian J on the paper's problem, at λ0 and at the
//! final λ of every run of a single run's `--json` document, with γσᵢ²: the factor by which one
//! step of a direction with J·J# = JJᵀ (the Jacobian transpose) shrinks the error along the i-th
//! singular direction to first order (a right inverse shrinks it by γ along every one), and the
//! fixed step is stable only while γσ₁² < 2.
//!
//! cargo run -- --json --no-record --algorithm transpose > t.json
//! cargo run -p endoplan-core --example jacobian_spectrum -- t.json

use endoplan_core::config::Request;
use endoplan_core::method::basis::FourierBasis;
use endoplan_core::method::integration::{Extras, Integrator};
use endoplan_core::RollingBall;
use nalgebra::DVector;

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("jacobian_spectrum: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).ok_or("usage: jacobian_spectrum DOCUMENT.json")?;
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path)?)?;
    let config = Request::default().validate_for(RollingBall::default())?;
    let (problem, gamma) = (&config.problem, config.settings.gamma);
    let mut it = Integrator::<5, 2, 3>::new(FourierBasis::new(2, problem.harmonics, problem.horizon), problem.steps);
    let mut at = vec![("λ0".to_string(), config.lambda0.clone())];
    for run in doc["runs"].as_array().ok_or("no runs in the document")? {
        let lambda: Option<Vec<f64>> = run["lambda"].as_array().map(|v| v.iter().filter_map(|x| x.as_f64()).collect());
        let name = run["name"].as_str().unwrap_or("?");
        at.push((format!("{name}, final λ"), DVector::from_vec(lambda.ok_or("a run without λ")?)));
    }
    for (what, lambda) in at {
        if lambda.len() != config.lambda0.len() {
            return Err(format!(
                "{what}: λ has {} entries, the paper's problem {}",
                lambda.len(),
                config.lambda0.len()
            )
            .into());
        }
        it.evaluate(&config.system, &problem.q0, &lambda, Extras::NONE)?;
        let mut sigma: Vec<f64> = it.jacobian.clone().singular_values().iter().copied().collect();
        sigma.sort_by(|a, b| b.total_cmp(a));
        let rates: Vec<String> = sigma.iter().map(|s| format!("{:.2e}", gamma * s * s)).collect();
        let sigma: Vec<String> = sigma.iter().map(|s| format!("{s:.4}")).collect();
        let e = (it.output - problem.target).norm();
        println!("{what}: ‖e‖ {e:.3e}, σ(J) = {}, γσ² = {}", sigma.join(", "), rates.join(", "));
    }
    Ok(())
}
