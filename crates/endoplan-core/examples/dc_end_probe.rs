//! The projected DC's vector field d(λ) = J#_DC(λ)e(λ) where its resolved flow ends on the paper's
//! problem: from the last λ that run evaluated, along λ(s) = λ − s·d(λ), per s the node of the
//! path nearest to the pole (index and sin q4 there), ‖d(λ(s))‖ and the angle between d(λ(s))
//! and d(λ) — is the field continuous across the hypersurface sin q4(t_j) = 0?
//!
//! cargo run --release --example dc_end_probe -- THETA_STEP S_MAX POINTS
//! e.g. cargo run --release --example dc_end_probe -- adaptive:1e-8 1e-3 60
use std::ops::ControlFlow;

use endoplan_core::config::Request;
use endoplan_core::method::basis::FourierBasis;
use endoplan_core::method::integration::Integrator;
use endoplan_core::method::planner::{self, right_inverse};
use endoplan_core::numerics::spd::SpdFactor;
use endoplan_core::RollingBall;
use nalgebra::{DMatrix, DVector};

const USAGE: &str = "usage: dc_end_probe THETA_STEP S_MAX POINTS";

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
    let s_max: f64 = a[2].parse()?;
    let points: usize = a[3].parse()?;
    let request = Request { algorithm: "dc".parse()?, theta_step: a[1].parse()?, ..Request::default() };
    let config = request.validate_for(RollingBall::default())?;
    let mut last = None;
    let run = planner::solve(
        &config.system,
        &config.problem,
        &config.settings,
        config.runs[0].clone(),
        &config.lambda0,
        |r| {
            last = Some(r.lambda.clone());
            ControlFlow::Continue(())
        },
    );
    println!("run: {:?} {:?} θ {:.6}", run.status, run.reason.map(|r| r.to_string()), run.theta.theta);
    let lambda = last.ok_or("no iterate")?;
    let p = &config.problem;
    let basis = FourierBasis::new(2, p.harmonics, p.horizon);
    let gram = SpdFactor::new(&basis.gram(p.steps), "G0")?;
    let mut it = Integrator::<5, 2, 3>::new(basis, p.steps);
    let algorithm = config.runs[0].algorithm;
    let extras = endoplan_core::method::integration::Extras { dc_projected: true, ..Default::default() };
    let mut field = |l: &DVector<f64>| -> Result<(DVector<f64>, usize, f64), String> {
        it.evaluate(&config.system, &p.q0, l, extras).map_err(|e| e.to_string())?;
        let inv = right_inverse(algorithm, &it, &gram).map_err(|e| e.to_string())?;
        let e = it.output - p.target;
        let d = &inv.matrix * DMatrix::from_column_slice(3, 1, e.as_slice());
        let (j, m) = it
            .trajectory
            .iter()
            .enumerate()
            .map(|(j, q)| (j, q[3].sin()))
            .min_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
            .unwrap_or((0, f64::NAN));
        Ok((DVector::from_column_slice(d.as_slice()), j, m))
    };
    let (d0, j0, m0) = field(&lambda)?;
    println!("s 0: node {j0} sin q4 {m0:.3e} ‖d‖ {:.4e}", d0.norm());
    for i in 0..=points {
        // s from −s_max to s_max, denser near 0: s = ±s_max·10^(−6(1 − |x|)).
        let x = 2.0 * i as f64 / points as f64 - 1.0;
        let s = x.signum() * s_max * 10f64.powf(-6.0 * (1.0 - x.abs()));
        let l = &lambda - &d0 * s;
        match field(&l) {
            Ok((d, j, m)) => {
                let cos = d.dot(&d0) / (d.norm() * d0.norm());
                println!(
                    "s {s:>+11.3e}: node {j:>4} sin q4 {m:>+11.3e} ‖d‖ {:>10.4e} angle to d(0) {:>9.3e} rad",
                    d.norm(),
                    cos.clamp(-1.0, 1.0).acos()
                );
            }
            Err(e) => println!("s {s:>+11.3e}: undefined: {e}"),
        }
    }
    Ok(())
}
