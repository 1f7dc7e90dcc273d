//! `--theta-step adaptive`: the flow (3.4) integrated with error control, checked against what is
//! known of the flow itself — the exact exponential decay of e on a system whose end-point map is
//! linear, Newton's step at the cap, and the small-step limit of the paper's fixed step — and the
//! pole guard at tight tolerances in both modes.

use std::ops::ControlFlow;

use endoplan_core::config::Defaults;
use endoplan_core::method::planner::{self, Algorithm, Problem, RunSpec, Settings, Status, StopKind};
use endoplan_core::method::theta_step::{Pair, ThetaStep};
use endoplan_core::model::{ControlSystem, SpeedHooks, SystemInfo, Unwatched};
use endoplan_core::RollingBall;
use nalgebra::{DVector, SMatrix, SVector};

/// q' = u, y = q in the plane: K(λ) = q0 + ∫P λ dt is linear, J constant, so along the flow
/// de/dθ = J dλ/dθ = −γ e exactly: e(θ) = e0 exp(−γθ).
#[derive(Debug, Clone, Copy)]
struct Integrators;

impl ControlSystem<2, 2, 2> for Integrators {
    type Watched = Unwatched;
    fn g(&self, _: &SVector<f64, 2>) -> SMatrix<f64, 2, 2> {
        SMatrix::identity()
    }
    fn k(&self, q: &SVector<f64, 2>) -> SVector<f64, 2> {
        *q
    }
    fn a(&self, _: &SVector<f64, 2>, _: &SVector<f64, 2>) -> SMatrix<f64, 2, 2> {
        SMatrix::zeros()
    }
    fn c(&self, _: &SVector<f64, 2>) -> SMatrix<f64, 2, 2> {
        SMatrix::identity()
    }
    fn inertia(&self, _: &SVector<f64, 2>) -> SMatrix<f64, 2, 2> {
        SMatrix::identity()
    }
    fn ground_position(&self, q: &SVector<f64, 2>) -> [f64; 2] {
        [q[0], q[1]]
    }
    fn info(&self) -> SystemInfo {
        SystemInfo {
            key: "integrators",
            name: "two integrators",
            state: &["x", "y"],
            controls: &["u1", "u2"],
            output: &["x", "y"],
            q0: vec![0.0, 0.0],
            target: vec![1.0, -0.5],
            horizon: 1.0,
            watched: "nothing",
            source: "a test",
        }
    }
    fn watched(&self) -> Option<&Unwatched> {
        None
    }
}

impl SpeedHooks<2, 2, 2> for Integrators {}

/// Every accepted iterate's (θ, ‖e‖) of a run, and the run.
fn decay<S, const N: usize, const M: usize, const R: usize>(
    sys: &S,
    problem: &Problem<N, R>,
    settings: &Settings,
    spec: RunSpec,
    lambda0: &DVector<f64>,
) -> (Vec<(f64, f64)>, planner::Run<N, M, R>)
where
    S: SpeedHooks<N, M, R>,
{
    let mut norms = Vec::new();
    let run = planner::solve(sys, problem, settings, spec, lambda0, |rec| {
        norms.push(rec.error_norm);
        ControlFlow::Continue(())
    });
    let mut theta = 0.0;
    let mut points = Vec::new();
    for (i, e) in norms.into_iter().enumerate() {
        points.push((theta, e));
        theta += run.theta.delta_theta.get(i).copied().unwrap_or(0.0);
    }
    (points, run)
}

fn toy_problem() -> Problem<2, 2> {
    Problem { q0: SVector::zeros(), target: SVector::<f64, 2>::new(1.0, -0.5), horizon: 1.0, harmonics: 2, steps: 50 }
}

fn toy_lambda0() -> DVector<f64> {
    DVector::from_fn(10, |i, _| [0.3, -0.2, 0.1, 0.0, 0.05][i % 5] * if i < 5 { 1.0 } else { -1.0 })
}

/// The largest deviation of ‖e(θ)‖ from e0 exp(−γθ), relative to ‖e0‖ (the error is controlled
/// on λ, absolutely and relative to ‖λ‖, not relative to ‖e‖), over a run's iterates before its
/// steps near the cap (at the cap the step is Newton's, not the exponential), and how many.
fn deviation_from_the_exponential(pair: Pair, rtol: f64) -> (f64, usize) {
    let spec = RunSpec::from(Algorithm::Pinv);
    let gamma = 0.02;
    let settings =
        Settings { gamma, tol: 1e-12, theta_step: ThetaStep::Adaptive { rtol, pair }, ..Settings::default() };
    let (points, run) = decay(&Integrators, &toy_problem(), &settings, spec, &toy_lambda0());
    assert_eq!(run.status, Status::Converged, "{pair:?}: {:?}", run.reason);
    let e0 = points[0].1;
    let mut worst: f64 = 0.0;
    let mut compared = 0;
    for (i, &(theta, e)) in points.iter().enumerate() {
        if run.theta.delta_theta.get(i).is_none_or(|d| gamma * d > 0.5) {
            break;
        }
        worst = worst.max((e - e0 * (-gamma * theta).exp()).abs() / e0);
        compared += 1;
    }
    eprintln!("{pair:?} at RTOL {rtol:e}: {compared} iterates, largest relative deviation {worst:e}");
    (worst, compared)
}

#[test]
fn on_a_linear_end_point_map_the_adaptive_flow_decays_like_the_exact_exponential() {
    // e(θ) = e0 exp(−γθ) to about the tolerance for the third-order pair (measured 1.7e-6 of e0
    // at RTOL 1e-6, 1.9e-8 at 1e-8), to about √RTOL for Heun–Euler advancing with Euler (first
    // order: 3.8e-3 at 1e-4, 3.9e-4 at 1e-6), and closer at the tighter tolerance. (A rate 1 %
    // off would be off by 0.37 % of e0 at γθ = 1 already.)
    for (pair, loose, tight, bound) in
        [(Pair::BogackiShampine, 1e-6, 1e-8, 1e-5), (Pair::HeunEuler, 1e-4, 1e-6, 1e-2), (Pair::Heun, 1e-4, 1e-6, 1e-3)]
    {
        let (worst_loose, n_loose) = deviation_from_the_exponential(pair, loose);
        let (worst_tight, n_tight) = deviation_from_the_exponential(pair, tight);
        assert!(n_loose >= 10 && n_tight > n_loose, "{pair:?}: {n_loose}, {n_tight} iterates before the cap");
        assert!(worst_loose < bound, "{pair:?} at RTOL {loose:e}: {worst_loose:e}");
        assert!(
            worst_tight < worst_loose / 5.0,
            "{pair:?}: {worst_tight:e} at RTOL {tight:e}, {worst_loose:e} at {loose:e}"
        );
    }
}

#[test]
fn the_capped_heun_euler_step_is_newtons_step() {
    // On a linear map Newton's step lands on the solution: the Heun–Euler run ends with a step of
    // γΔθ = 1 and an error at rounding level, where the exponential would leave e0·e^-1.
    let spec = RunSpec::from(Algorithm::Pinv);
    let settings = Settings { tol: 1e-13, theta_step: ThetaStep::adaptive(1e-2), ..Settings::default() };
    let (points, run) = decay(&Integrators, &toy_problem(), &settings, spec, &toy_lambda0());
    assert_eq!(run.status, Status::Converged);
    let last = *run.theta.delta_theta.last().unwrap();
    assert!((settings.gamma * last - 1.0).abs() < 1e-12, "last step γΔθ = {}", settings.gamma * last);
    let before = points[points.len() - 2].1;
    assert!(run.error_norm < 1e-13 && before > 1e-8, "‖e‖ {before:e} → {:e} in one full step", run.error_norm);
}

#[test]
fn on_a_linear_map_the_default_pair_enters_newtons_tail_by_the_destination_test() {
    // J is constant, so the flow's path is straight and its end point is Newton's:
    // λ_∞ = λ_n − J#e_n from every λ_n. The destination test's D = ½‖J#(λ_N)e_n − J#(λ_n)e_n‖
    // is 0, so after the first accepted step of Bogacki–Shampine the next step is the full one,
    // which lands on the end point of the resolved flow; without the test (Bogacki–Shampine
    // alone) the controller takes many steps to grow to the cap.
    let spec = || RunSpec::from(Algorithm::Pinv);
    let run = |theta_step, tol| {
        let settings = Settings { tol, max_iter: 100_000, theta_step, ..Settings::default() };
        decay(&Integrators, &toy_problem(), &settings, spec(), &toy_lambda0()).1
    };
    let default = run(ThetaStep::adaptive(Defaults::THETA_RTOL), 1e-12);
    let resolved = run(ThetaStep::adaptive(1e-10), 1e-12);
    let bs3 = run(ThetaStep::Adaptive { rtol: Defaults::THETA_RTOL, pair: Pair::BogackiShampine }, 1e-12);
    assert_eq!(
        (default.status, resolved.status, bs3.status),
        (Status::Converged, Status::Converged, Status::Converged)
    );
    let steps = &default.theta.delta_theta;
    assert!(steps.len() <= 3 && (0.02 * steps[1] - 1.0).abs() < 1e-12, "Δθ {steps:?}");
    assert!(
        bs3.theta.accepted > 4 * default.theta.accepted,
        "{} against {}",
        bs3.theta.accepted,
        default.theta.accepted
    );
    let gap = (&default.lambda - &resolved.lambda).norm();
    assert!(gap < 1e-9 * resolved.lambda.norm(), "end points {gap:e} apart");
}

/// The paper's problem at N = 200.
fn paper(steps: usize) -> (Problem<5, 3>, DVector<f64>) {
    let problem = Problem {
        q0: SVector::from([0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.0]),
        target: SVector::from([1.0, 1.0, -std::f64::consts::FRAC_PI_4]),
        horizon: 2.0,
        harmonics: 2,
        steps,
    };
    let mut lambda0 = DVector::zeros(10);
    lambda0[0] = 1.0;
    (problem, lambda0)
}

#[test]
fn at_a_tight_rtol_the_adaptive_limit_is_the_fixed_steps_small_step_limit() {
    // The fixed step is Euler's method on the flow (step γ in η = γθ), so its end point moves
    // linearly in γ: its distance to the flow's end point halves with γ, and the Richardson
    // extrapolation 2λ(γ/2) − λ(γ) removes that first-order error. The adaptive end point at
    // RTOL 1e-8 is that limit. (The ball from q4 = π/4 to (0.5, 0.3, 0), whose flow stays clear of
    // the pole; on the paper's target the flow passes within 1e-4 of it within η = 0.04 and
    // γ = 0.001 is not yet in the linear regime: the notes have the figures.)
    let (mut problem, lambda0) = paper(200);
    problem.target = SVector::from([0.5, 0.3, 0.0]);
    let ball = RollingBall::default();
    let spec = RunSpec::from(Algorithm::Pinv);
    let end = |theta_step, gamma| {
        let settings = Settings { gamma, tol: 1e-10, max_iter: 100_000, theta_step, ..Settings::default() };
        let run = planner::solve(&ball, &problem, &settings, spec.clone(), &lambda0, |_| ControlFlow::Continue(()));
        assert_eq!(run.status, Status::Converged, "{theta_step:?}, γ = {gamma}: {:?}", run.reason);
        run.lambda
    };
    let flow = end(ThetaStep::adaptive(1e-8), 0.02);
    let looser = end(ThetaStep::adaptive(1e-6), 0.02);
    let coarse = end(ThetaStep::Fixed, 0.002);
    let fine = end(ThetaStep::Fixed, 0.001);
    let scale = flow.norm();
    let distance = |x: &DVector<f64>| (x - &flow).norm() / scale;
    let (d_coarse, d_fine, d_richardson) = (distance(&coarse), distance(&fine), distance(&(2.0 * &fine - &coarse)));
    eprintln!("to the adaptive end point: γ = 0.002 {d_coarse:e}, 0.001 {d_fine:e}, Richardson {d_richardson:e}, RTOL 1e-6 {:e}", distance(&looser));
    assert!((d_coarse / d_fine - 2.0).abs() < 0.05, "first order in γ: {d_coarse:e} / {d_fine:e}");
    assert!(d_richardson < d_fine / 20.0, "Richardson {d_richardson:e} against γ = 0.001 {d_fine:e}");
    assert!(distance(&looser) < 1e-5, "RTOL 1e-6 against 1e-8: {:e}", distance(&looser));
}

#[test]
fn guarded_runs_converge_to_1e_8_in_either_mode_without_crossing() {
    // Before the push faded with ‖e‖, the fixed-step pinv+guard took 16 694 iterations to 1e-8.
    // (With the fade in hand the fixed step's guarded runs take 934–1 341.)
    let (problem, lambda0) = paper(1000);
    let ball = RollingBall::default();
    let algorithms = [Algorithm::Pinv, Algorithm::PinvEuclidean, Algorithm::Dc, Algorithm::DcRestricted];
    for theta_step in [ThetaStep::Fixed, ThetaStep::adaptive(Defaults::THETA_RTOL)] {
        let cap = if theta_step == ThetaStep::Fixed { 2500 } else { 400 };
        for algorithm in algorithms {
            let spec = RunSpec { name: "guarded".into(), algorithm, pole_guard: true };
            let settings = Settings { tol: 1e-8, theta_step, ..Settings::default() };
            let run = planner::solve(&ball, &problem, &settings, spec, &lambda0, |_| ControlFlow::Continue(()));
            let what = format!("{algorithm:?} {theta_step:?}");
            assert_eq!(run.status, Status::Converged, "{what}: {:?}", run.reason);
            assert_eq!(run.iterates_crossing, 0, "{what}");
            assert!(run.iterations <= cap, "{what}: {} iterations", run.iterations);
        }
    }
}

#[test]
fn the_fixed_step_guard_keeps_its_push_through_the_early_motion() {
    // With the push fading from ‖e0‖ on, pinv+guard at the default settings grazed the pole on
    // these targets (the default grid's (0.2, 0.3) and two of `sweep --random 200 --seed 1`) and
    // failed for want of a crossing-free step after 95, 100 and 889 iterations.
    let (mut problem, lambda0) = paper(Defaults::STEPS);
    let ball = RollingBall::default();
    let psi = -std::f64::consts::FRAC_PI_4;
    for (x, y) in [(0.2, 0.3), (0.22915213732318485, 0.678791147797176), (1.840846429058404, 0.1652955096240869)] {
        problem.target = SVector::from([x, y, psi]);
        let spec = RunSpec { name: "pinv+guard".into(), algorithm: Algorithm::Pinv, pole_guard: true };
        let run = planner::solve(&ball, &problem, &Settings::default(), spec, &lambda0, |_| ControlFlow::Continue(()));
        assert_eq!(run.status, Status::Converged, "({x}, {y}): {:?}", run.reason);
        assert_eq!(run.iterates_crossing, 0, "({x}, {y})");
    }
}

#[test]
fn theta_step_values_are_parsed_written_back_and_bad_ones_refused() {
    let parse = |s: &str| s.parse::<ThetaStep>();
    assert_eq!(parse("fixed"), Ok(ThetaStep::Fixed));
    assert_eq!(
        parse("adaptive"),
        Ok(ThetaStep::Adaptive { rtol: Defaults::THETA_RTOL, pair: Pair::BogackiShampineNewton })
    );
    assert_eq!(parse("adaptive:1e-2"), Ok(ThetaStep::Adaptive { rtol: 1e-2, pair: Pair::HeunEuler }));
    assert_eq!(parse("adaptive:1e-3"), Ok(ThetaStep::Adaptive { rtol: 1e-3, pair: Pair::BogackiShampineNewton }));
    assert_eq!(parse("adaptive:1e-6"), Ok(ThetaStep::Adaptive { rtol: 1e-6, pair: Pair::BogackiShampine }));
    assert_eq!(parse("adaptive-euler:1e-6"), Ok(ThetaStep::Adaptive { rtol: 1e-6, pair: Pair::HeunEuler }));
    assert_eq!(parse("adaptive-heun"), Ok(ThetaStep::Adaptive { rtol: Defaults::THETA_RTOL, pair: Pair::Heun }));
    for bad in ["adaptive:0", "adaptive:2", "adaptive:nan", "adaptive:", "newton", "adaptive-rk4:1e-3", ""] {
        let e = parse(bad).expect_err(bad).to_string();
        assert!(e.contains("adaptive:RTOL") && !e.contains('\n'), "{bad}: {e}");
    }
    // Display writes what FromStr reads back, for every pair at RTOLs on both sides of the
    // pair-choosing threshold.
    for rtol in [1e-13, 1e-6, 1e-3, 0.0123, 1.0] {
        for pair in Pair::ALL {
            let t = ThetaStep::Adaptive { rtol, pair };
            assert_eq!(parse(&t.to_string()), Ok(t), "{t}");
        }
    }
    assert_eq!(parse(&Defaults::THETA_STEP.to_string()), Ok(Defaults::THETA_STEP));
}

/// q' = u, y = q² on the line, aiming at the unreachable y_d = −1: e = q(T)² + 1 never vanishes,
/// and the flow dq(T)/dη ∝ −(q² + 1)/(2q) runs into q(T) = 0 in finite η (from q = 1 at
/// η ≈ ln 2 ∕ (T∫φ²)), where J = 2q(T)·∂q(T)/∂λ vanishes and d = J#e blows up on either side.
#[derive(Debug, Clone, Copy)]
struct Square;

impl ControlSystem<1, 1, 1> for Square {
    type Watched = Unwatched;
    fn g(&self, _: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn k(&self, q: &SVector<f64, 1>) -> SVector<f64, 1> {
        SVector::from([q[0] * q[0]])
    }
    fn a(&self, _: &SVector<f64, 1>, _: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::zeros()
    }
    fn c(&self, q: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::from_element(2.0 * q[0])
    }
    fn inertia(&self, _: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::identity()
    }
    fn ground_position(&self, q: &SVector<f64, 1>) -> [f64; 2] {
        [q[0], 0.0]
    }
    fn info(&self) -> SystemInfo {
        SystemInfo {
            key: "square",
            name: "y = q²",
            state: &["q"],
            controls: &["u"],
            output: &["y"],
            q0: vec![1.0],
            target: vec![-1.0],
            horizon: 1.0,
            watched: "nothing",
            source: "a test",
        }
    }
    fn watched(&self) -> Option<&Unwatched> {
        None
    }
}

impl SpeedHooks<1, 1, 1> for Square {}

#[test]
fn a_flow_that_runs_into_a_singularity_stops_on_a_step_underflow() {
    // The error test fails at every step size once the stages straddle q(T) = 0 (d changes
    // sign and grows like 1/q): the run must end as a step underflow, not as a divergence, with
    // its last accepted q(T) at the singular point.
    let problem =
        Problem { q0: SVector::from([1.0]), target: SVector::from([-1.0]), horizon: 1.0, harmonics: 0, steps: 10 };
    let spec = RunSpec::from(Algorithm::PinvEuclidean);
    let lambda0 = DVector::from_element(1, 0.0);
    for pair in Pair::ALL {
        let settings =
            Settings { tol: 1e-8, theta_step: ThetaStep::Adaptive { rtol: 1e-6, pair }, ..Settings::default() };
        let run = planner::solve(&Square, &problem, &settings, spec.clone(), &lambda0, |_| ControlFlow::Continue(()));
        assert_eq!(run.status, Status::Failed, "{pair:?}: {:?}", run.reason);
        assert_eq!(run.reason.as_ref().map(|r| r.kind()), Some(StopKind::StepUnderflow), "{pair:?}: {:?}", run.reason);
        let q_end = run.trajectory.last().map_or(f64::NAN, |q| q[0]);
        assert!(q_end.abs() < 1e-3, "{pair:?}: the flow stopped at q(T) = {q_end:e}, not at its singular point 0");
        assert!(run.theta.error_rejections > 0, "{pair:?}");
    }
}

#[test]
fn the_papers_dc_flow_ends_on_the_pole_at_the_same_theta_star_as_it_is_resolved() {
    // The projected DC inverse needs F⁻¹ at every sample: its flow cannot pass a sample through
    // the pole, and ends there as a typed outcome with θ* located inside the step.
    let (problem, lambda0) = paper(Defaults::STEPS);
    let ball = RollingBall::default();
    let end = |rtol: f64| {
        let settings = Settings { tol: 1e-8, theta_step: ThetaStep::adaptive(rtol), ..Settings::default() };
        let run = planner::solve(&ball, &problem, &settings, Algorithm::Dc, &lambda0, |_| ControlFlow::Continue(()));
        assert_eq!(run.status, Status::Failed, "RTOL {rtol:e}: {:?}", run.reason);
        let Some(planner::StopReason::EndsOnWatchedSet { theta, tolerance, labels, margin, .. }) = run.reason.clone()
        else {
            panic!("RTOL {rtol:e}: {:?}", run.reason)
        };
        let last = run.events.last().expect("the ending is an event");
        assert_eq!(last.kind, endoplan_core::method::events::EventKind::SingularSet, "RTOL {rtol:e}");
        assert_eq!(last.theta, theta);
        assert!(tolerance <= rtol.max(1e-12) * 2.0 * theta, "RTOL {rtol:e}: ± {tolerance:e}");
        assert!(margin <= 1e-4, "RTOL {rtol:e}: the last path stays {margin:e} from the pole");
        // The run's θ reached is the near end of the bracket, within the tolerance of θ*.
        assert!((run.theta.theta - theta).abs() <= tolerance + 1e-12 * theta, "{} vs {theta}", run.theta.theta);
        (theta, labels)
    };
    let (resolved, labels) = end(1e-8);
    let (tight, tight_labels) = end(1e-4);
    let (default, default_labels) = end(Defaults::THETA_RTOL);
    eprintln!("θ*: RTOL 1e-8 {resolved}, 1e-4 {tight}, default {default}");
    assert_eq!(tight_labels, labels);
    assert_eq!(default_labels, labels);
    assert!((tight - resolved).abs() < 1e-3, "RTOL 1e-4 θ* {tight} vs resolved {resolved}");
    // The default RTOL's global error in λ moves θ* by about 4·RTOL (measured 15.8253 against
    // 15.8049 at RTOL 5e-3; Bogacki–Shampine at 3e-4…3e-3: 4.2–4.6·RTOL). Within 1e-3 takes
    // RTOL ≤ 2e-4, checked above at 1e-4.
    assert!((default - resolved).abs() < 6.0 * Defaults::THETA_RTOL, "default θ* {default} vs resolved {resolved}");
}

#[test]
fn the_fixed_step_reports_one_event_per_change_of_the_iterates_crossing_class() {
    // The paper's pinv at the paper's γ: the final path crosses N N S; each update whose path's
    // class differs from the one before holds exactly one located event (the report does not
    // touch the iterates), at a θ* inside that update.
    let (problem, lambda0) = paper(Defaults::STEPS);
    let ball = RollingBall::default();
    let mut classes: Vec<Vec<_>> = Vec::new();
    let run = planner::solve(&ball, &problem, &Settings::default(), Algorithm::Pinv, &lambda0, |r| {
        classes.push(r.crossings.iter().map(|c| c.kind).collect());
        ControlFlow::Continue(())
    });
    assert_eq!(run.status, Status::Converged);
    let changes: Vec<usize> = (1..classes.len()).filter(|&k| classes[k] != classes[k - 1]).map(|k| k - 1).collect();
    assert!(!changes.is_empty());
    let steps: Vec<usize> = run.events.iter().map(|e| e.step).collect();
    assert_eq!(steps, changes, "events in the updates where the class changes");
    for e in &run.events {
        let k = e.step as f64;
        assert!(e.theta > k && e.theta <= k + 1.0 + 1e-12, "θ* {} outside update {k}", e.theta);
        assert!(e.theta_tolerance <= 1e-3 * (1.0 + 1e-9), "± {}", e.theta_tolerance);
        assert_eq!(e.crossings, classes[e.step + 1], "the far side's class is the next iterate's");
    }
    assert_eq!(run.theta.k_evaluations, run.iterations + 1, "event passes are not K evaluations");
}
