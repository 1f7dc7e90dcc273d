//! The steppers' contract with the driver: one accepted step of at most the Δθ the driver
//! allows, counted once, with the integrator left at λ_{n+1}.

use nalgebra::DVector;

use crate::config::Request;
use crate::method::algorithm::{Algorithm, RunSpec};
use crate::method::basis::FourierBasis;
use crate::method::integration::Integrator;
use crate::method::step::{Iterate, Tally};
use crate::method::theta_step::adaptive::AdaptiveStep;
use crate::method::theta_step::fixed::FixedStep;
use crate::method::theta_step::stepper::{Flow, ThetaStepper};
use crate::method::theta_step::Pair;
use crate::numerics::spd::SpdFactor;
use crate::systems::ball::RollingBall;

/// Takes one step of `stepper` from the paper's λ0 with the bound `max_delta_theta`: (λ0's
/// iterate, its direction's correction, λ1, the Δθ counted, the integrator's λ1 output).
fn one_step<T: ThetaStepper>(
    mut stepper: T,
    max_delta_theta: f64,
) -> (DVector<f64>, DVector<f64>, DVector<f64>, Vec<f64>, bool) {
    let config = Request::default().validate_for(RollingBall::default()).unwrap();
    let (problem, settings) = (&config.problem, &config.settings);
    let spec = RunSpec::from(Algorithm::Pinv);
    let basis = FourierBasis::new(2, problem.harmonics, problem.horizon);
    let gram = SpdFactor::new(&basis.gram(problem.steps), "G0").unwrap();
    let mut it = Integrator::<5, 2, 3>::new(basis, problem.steps);
    let mut tally = Tally::default();
    it.evaluate(&config.system, &problem.q0, &config.lambda0, spec.extras()).unwrap();
    let x = Iterate::of(&config.system, &it, &config.lambda0, &problem.target);
    let mut flow = Flow {
        sys: &config.system,
        problem,
        settings,
        spec: &spec,
        gram: &gram,
        it: &mut it,
        tally: &mut tally,
        initial_error: 1.0,
        locator: None,
        spare: Vec::new(),
    };
    let d = flow.direction(&x.error, 0, stepper.push_fade_onset()).unwrap();
    stepper.begin(&x, Some(&d));
    let next = stepper.step(&mut flow, &x, &d, 0, max_delta_theta).ok().unwrap().next;
    let at_next = flow.it.output - problem.target == next.error;
    (x.lambda, d.correction, next.lambda, tally.theta.delta_theta, at_next)
}

#[test]
fn the_fixed_step_takes_the_full_step_or_the_bound() {
    let gamma = Request::default().gamma;
    let (l0, c, l1, dt, at_next) = one_step(FixedStep, f64::INFINITY);
    assert_eq!(dt, [1.0]);
    assert_eq!(l1, &l0 - gamma * &c);
    assert!(at_next, "the integrator holds λ1");
    let (l0, c, l1, dt, _) = one_step(FixedStep, 0.25);
    assert_eq!(dt, [0.25]);
    assert!((&l1 - (&l0 - 0.25 * gamma * &c)).norm() < 1e-15 * l0.norm());
}

#[test]
fn the_adaptive_step_keeps_within_the_bound() {
    let (_, _, _, free, at_next) = one_step(AdaptiveStep::new(1e-2, Pair::HeunEuler), f64::INFINITY);
    assert!(at_next, "the integrator holds λ1");
    assert_eq!(free.len(), 1);
    let bound = 0.5 * free[0];
    let (_, _, _, bounded, _) = one_step(AdaptiveStep::new(1e-2, Pair::HeunEuler), bound);
    assert!(bounded.len() == 1 && bounded[0] > 0.0 && bounded[0] <= bound, "Δθ {bounded:?}, bound {bound}");
}

#[test]
fn the_resolved_guarded_pseudoinverse_crosses_its_stiff_layer_in_the_linearly_implicit_step() {
    // The paper's pinv+guard at adaptive:1e-8 creeps along the pole with explicit steps at their
    // stability limit (25 187 accepted steps before the linearly implicit step); with it, it
    // converges within 20 000 steps, never an iterate crossing, and the stiff steps are counted.
    use crate::method::planner::solve;
    use crate::method::run::Status;
    use crate::method::theta_step::ThetaStep;
    let request = Request { theta_step: ThetaStep::adaptive(1e-8), max_iter: 20_000, ..Request::default() };
    let config = request.validate_for(RollingBall::default()).unwrap();
    let spec = RunSpec { name: "pinv+guard".into(), algorithm: Algorithm::Pinv, pole_guard: true };
    let run = solve(&config.system, &config.problem, &config.settings, spec, &config.lambda0, |_| {
        std::ops::ControlFlow::Continue(())
    });
    assert_eq!(run.status, Status::Converged, "{:?}", run.reason);
    assert_eq!(run.iterates_crossing, 0);
    assert!(run.theta.stiff_steps > 0 && run.theta.stiff_steps < run.theta.accepted);
}

/// `pinv+guard` at adaptive:1e-8 with the sweep's cap of 20 000 steps, to `target` (a problem of
/// `sweep --random 100 --seed 1`).
fn resolved_guarded_pinv(target: [f64; 2]) -> crate::method::run::Run<5, 2, 3> {
    use crate::method::planner::solve;
    use crate::method::theta_step::ThetaStep;
    let request = Request {
        theta_step: ThetaStep::adaptive(1e-8),
        max_iter: 20_000,
        target: Some(vec![target[0], target[1], -std::f64::consts::FRAC_PI_4]),
        ..Request::default()
    };
    let config = request.validate_for(RollingBall::default()).unwrap();
    let spec = RunSpec { name: "pinv+guard".into(), algorithm: Algorithm::Pinv, pole_guard: true };
    solve(&config.system, &config.problem, &config.settings, spec, &config.lambda0, |_| {
        std::ops::ControlFlow::Continue(())
    })
}

#[test]
fn a_resolved_guarded_run_that_slides_along_the_pole_finishes_within_20000_steps() {
    // Problem 0: its flow slides along the pole at |dλ/dη| ≈ 100 for θ ≈ 2.5–6 and 20–25; with
    // the order-2 ROS2 in the layer it stopped at the cap at θ = 59 (‖e‖ = 0.64), with ROS34PW2
    // it converges (3894 steps with the rank-one model, docs/theta-flow.md).
    let run = resolved_guarded_pinv([1.1331231503445618, 1.4915635145254023]);
    assert_eq!(run.status, crate::method::run::Status::Converged, "{:?}", run.reason);
    assert_eq!(run.iterates_crossing, 0);
    assert!(run.theta.stiff_steps > 0 && run.theta.accepted < 20_000);
}

#[test]
fn a_resolved_guarded_run_near_the_pole_at_three_nodes_finishes_within_20000_steps() {
    // Problem 97: its path runs within 6e-8 of the pole with three stiff eigenvalues (−1.35e9,
    // −2.3e7, −1.3e6 per unit η); a rank-one model left the second to the explicit part of the
    // step, which bound Δη at ≈ 1e-7 and stopped the run at the cap at θ = 2.45; the model of
    // the three heaviest nodes converges (8419 steps).
    let run = resolved_guarded_pinv([0.3068040429602332, 1.963111352147594]);
    assert_eq!(run.status, crate::method::run::Status::Converged, "{:?}", run.reason);
    assert_eq!(run.iterates_crossing, 0);
    assert!(run.theta.stiff_steps > 0 && run.theta.accepted < 20_000);
}
