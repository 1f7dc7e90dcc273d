//! The paper's problem (Section 4) through the library: both inverses, with and without the pole
//! guard, and what their paths do at the pole. `cargo run --example paper`.

use std::f64::consts::FRAC_PI_4;
use std::ops::ControlFlow;

use endoplan_core::{solve, Algorithm, Problem, RollingBall, RunSpec, Settings};
use nalgebra::{DVector, SVector};

fn main() {
    let ball = RollingBall::default();
    let problem = Problem {
        q0: SVector::from([0.0, 0.0, 0.0, FRAC_PI_4, 0.0]),
        target: SVector::from([1.0, 1.0, -FRAC_PI_4]),
        horizon: 2.0,
        harmonics: 2,
        steps: 1000,
    };
    let settings = Settings::default(); // γ = 0.02, tol = 1e-4
    let mut lambda0 = DVector::zeros(10); // the paper's λ0 = (1, 0, …, 0)
    lambda0[0] = 1.0;
    for algorithm in [Algorithm::Pinv, Algorithm::Dc] {
        for pole_guard in [false, true] {
            let name = format!("{}{}", algorithm.key(), if pole_guard { "+guard" } else { "" });
            let spec = RunSpec { name, algorithm, pole_guard };
            let run = solve(&ball, &problem, &settings, spec, &lambda0, |_| ControlFlow::Continue(()));
            println!(
                "{:<11} {:?} after {} iterations, ‖e‖ = {:.2e}; final path crosses a pole {} times; {} of {} iterates crossed",
                run.spec.name,
                run.status,
                run.iterations,
                run.error_norm,
                run.crossings.len(),
                run.iterates_crossing,
                run.iterations + 1
            );
        }
    }
}
