//! Divergence through the library's public planner, on systems made to blow up (the rolling
//! ball's kinematics are bounded, so no validated CLI input makes its state overflow): the
//! planner stops with "diverged at iteration k" and keeps the last finite iteration.

use std::ops::ControlFlow;

use endoplan_core::method::planner::{self, Algorithm, Problem, Settings, Status};
use endoplan_core::model::{ControlSystem, SpeedHooks, SystemInfo, Unwatched};
use nalgebra::{DVector, SMatrix, SVector};

/// What a test system says of itself (nothing the planner reads).
fn test_info(name: &'static str) -> SystemInfo {
    SystemInfo {
        key: name,
        name,
        state: &[],
        controls: &[],
        output: &[],
        q0: Vec::new(),
        target: Vec::new(),
        horizon: 1.0,
        watched: "nothing",
        source: "a test",
    }
}

/// q' = q·u, y = q: q(T) = q0·exp(∫u), which overflows for large λ.
struct Exponential;

impl ControlSystem<1, 1, 1> for Exponential {
    type Watched = Unwatched;
    fn name(&self) -> &'static str {
        "exponential"
    }
    fn info(&self) -> SystemInfo {
        test_info("exponential")
    }
    fn ground_position(&self, q: &SVector<f64, 1>) -> [f64; 2] {
        [q[0], 0.0]
    }
    fn g(&self, q: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::from_element(q[0])
    }
    fn k(&self, q: &SVector<f64, 1>) -> SVector<f64, 1> {
        *q
    }
    fn a(&self, _q: &SVector<f64, 1>, u: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::from_element(u[0])
    }
    fn c(&self, _q: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::from_element(1.0)
    }
    fn inertia(&self, _q: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::from_element(1.0)
    }
    fn watched(&self) -> Option<&Unwatched> {
        None
    }
}

impl SpeedHooks<1, 1, 1> for Exponential {}

/// q' = q²·u: blows up in finite time for q0·∫u ≥ 1.
struct Riccati;

impl ControlSystem<1, 1, 1> for Riccati {
    type Watched = Unwatched;
    fn name(&self) -> &'static str {
        "riccati"
    }
    fn info(&self) -> SystemInfo {
        test_info("riccati")
    }
    fn ground_position(&self, q: &SVector<f64, 1>) -> [f64; 2] {
        [q[0], 0.0]
    }
    fn g(&self, q: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::from_element(q[0] * q[0])
    }
    fn k(&self, q: &SVector<f64, 1>) -> SVector<f64, 1> {
        *q
    }
    fn a(&self, q: &SVector<f64, 1>, u: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::from_element(2.0 * q[0] * u[0])
    }
    fn c(&self, _q: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::from_element(1.0)
    }
    fn inertia(&self, _q: &SVector<f64, 1>) -> SMatrix<f64, 1, 1> {
        SMatrix::from_element(1.0)
    }
    fn watched(&self) -> Option<&Unwatched> {
        None
    }
}

impl SpeedHooks<1, 1, 1> for Riccati {}

const ALL: [Algorithm; 4] = [Algorithm::Pinv, Algorithm::PinvEuclidean, Algorithm::Dc, Algorithm::DcRestricted];

fn problem(q0: f64, target: f64) -> Problem<1, 1> {
    Problem {
        q0: SVector::from_element(q0),
        target: SVector::from_element(target),
        horizon: 1.0,
        harmonics: 1,
        steps: 200,
    }
}

#[test]
fn an_overflowing_step_stops_at_its_iteration_and_keeps_the_last_finite_one() {
    // From λ = 0 (q(T) = 1) towards y_d = 1e300, one full step sets λ_{1,0} ≈ 1e300 and
    // exp(1e300) overflows at iteration 1.
    for alg in ALL {
        let settings = Settings { gamma: 1.0, tol: 1e-6, max_iter: 50, ..Settings::default() };
        let mut last_seen = None;
        let run = planner::solve(&Exponential, &problem(1.0, 1e300), &settings, alg, &DVector::zeros(3), |rec| {
            assert!(rec.error_norm.is_finite());
            last_seen = Some(rec.index);
            ControlFlow::Continue(())
        });
        assert_eq!(run.status, Status::Failed, "{alg:?}");
        let reason = run.reason.as_ref().map(ToString::to_string).unwrap_or_default();
        assert!(reason.contains("diverged at iteration 1"), "{alg:?}: {reason}");
        assert_eq!(last_seen, Some(0));
        assert_eq!(run.iterations, 1);
        // The summary is that of iteration 0, the last finite one: λ0 and its error.
        assert!(run.lambda.iter().all(|v| *v == 0.0));
        assert!((run.error_norm - (1e300 - 1.0)).abs() <= 1e285);
        assert_eq!(run.trajectory.len(), 201);
    }
}

#[test]
fn a_finite_time_blow_up_at_the_start_is_diverged_at_iteration_0() {
    // q0 = 2 with u ≡ 1: q(t) = 2 / (1 − 2t) blows up at t = 0.5 < T.
    let settings = Settings { gamma: 0.1, tol: 1e-6, max_iter: 10, ..Settings::default() };
    let lambda0 = DVector::from_vec(vec![1.0, 0.0, 0.0]);
    let run = planner::solve(&Riccati, &problem(2.0, 1.0), &settings, ALL[0], &lambda0, |_| ControlFlow::Continue(()));
    assert_eq!(run.status, Status::Failed);
    let reason = run.reason.map(|r| r.to_string()).unwrap_or_default();
    assert!(reason.contains("diverged at iteration 0"), "{reason}");
    assert_eq!(run.iterations, 0);
    assert!(run.trajectory.is_empty(), "nothing finite was evaluated");
}

#[test]
fn the_planner_solves_other_systems_too() {
    // Nothing in the planner assumes the ball: q' = q·u reaches y_d = e from q0 = 1 (∫u = 1).
    let settings = Settings { gamma: 0.5, tol: 1e-9, max_iter: 200, ..Settings::default() };
    for alg in ALL {
        let run = planner::solve(
            &Exponential,
            &problem(1.0, std::f64::consts::E),
            &settings,
            alg,
            &DVector::zeros(3),
            |_| ControlFlow::Continue(()),
        );
        assert_eq!(run.status, Status::Converged, "{alg:?}: {:?}", run.reason);
        // ∫₀ᵀ u dt = T·λ_0 (the harmonics integrate to 0) must be ln(e) = 1.
        assert!((run.lambda[0] - 1.0).abs() < 1e-6, "{alg:?}: λ = {}", run.lambda);
    }
}

/// A point in the plane driven directly, q' = u, y = q, with a ground position and no watched
/// angle: its path length must come from the ground position, not from a pole's indices.
struct PlanarPoint;

impl ControlSystem<2, 2, 2> for PlanarPoint {
    type Watched = Unwatched;
    fn name(&self) -> &'static str {
        "planar point"
    }
    fn g(&self, _q: &SVector<f64, 2>) -> SMatrix<f64, 2, 2> {
        SMatrix::identity()
    }
    fn k(&self, q: &SVector<f64, 2>) -> SVector<f64, 2> {
        *q
    }
    fn a(&self, _q: &SVector<f64, 2>, _u: &SVector<f64, 2>) -> SMatrix<f64, 2, 2> {
        SMatrix::zeros()
    }
    fn c(&self, _q: &SVector<f64, 2>) -> SMatrix<f64, 2, 2> {
        SMatrix::identity()
    }
    fn inertia(&self, _q: &SVector<f64, 2>) -> SMatrix<f64, 2, 2> {
        SMatrix::identity()
    }
    fn ground_position(&self, q: &SVector<f64, 2>) -> [f64; 2] {
        [q[0], q[1]]
    }
    fn info(&self) -> SystemInfo {
        test_info("planar point")
    }
    fn watched(&self) -> Option<&Unwatched> {
        None
    }
}

impl SpeedHooks<2, 2, 2> for PlanarPoint {}

#[test]
fn path_length_comes_from_the_ground_position() {
    // With h = 0 the controls are constant, so the converged path is the straight segment from
    // the origin to the target (3, 4): length 5, whatever the inverse.
    let problem =
        Problem { q0: SVector::zeros(), target: SVector::from([3.0, 4.0]), horizon: 1.0, harmonics: 0, steps: 50 };
    let settings = Settings { gamma: 1.0, tol: 1e-12, max_iter: 10, ..Settings::default() };
    let run =
        planner::solve(&PlanarPoint, &problem, &settings, ALL[0], &DVector::zeros(2), |_| ControlFlow::Continue(()));
    assert_eq!(run.status, Status::Converged, "{:?}", run.reason);
    assert!((run.path_length - 5.0).abs() < 1e-9, "path length {}", run.path_length);
    assert!(run.crossings.is_empty() && run.min_margin.is_none(), "no watched angle");
}
