//! Tests of the adjoint integrator (included by `mod.rs` under #[cfg(test)]): against central differences, the forward-sensitivity
//! reference, independent quadratures, and on the pole.

use nalgebra::{DMatrix, DVector, SVector};

use super::*;
use crate::model::ControlSystem;
use crate::systems::ball::RollingBall;

fn paper_q0() -> SVector<f64, 5> {
    SVector::<f64, 5>::new(0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.0)
}

/// A small deterministic pseudo-random sequence (no RNG dependency in unit tests).
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn variational_jacobian_matches_central_differences() {
    let ball = RollingBall::default();
    let basis = FourierBasis::new(2, 2, 2.0);
    let mut it = Integrator::<5, 2, 3>::new(basis, 400);
    let mut seed = 7;
    for _ in 0..5 {
        let lambda = DVector::from_fn(basis.len(), |_, _| lcg(&mut seed));
        it.evaluate(&ball, &paper_q0(), &lambda, Extras::default()).unwrap();
        let j = it.jacobian.clone();
        let eps = 1e-6;
        let mut fd = DMatrix::zeros(3, basis.len());
        for c in 0..basis.len() {
            let mut lp = lambda.clone();
            lp[c] += eps;
            it.evaluate(&ball, &paper_q0(), &lp, Extras::default()).unwrap();
            let yp = it.output;
            let mut lm = lambda.clone();
            lm[c] -= eps;
            it.evaluate(&ball, &paper_q0(), &lm, Extras::default()).unwrap();
            fd.set_column(c, &((yp - it.output) / (2.0 * eps)));
        }
        let rel = (&j - &fd).norm() / j.norm();
        assert!(rel < 1e-6, "relative J vs FD disagreement {rel:e}");
    }
}

#[test]
fn rk4_converges_at_fourth_order() {
    // Halving the step must shrink the end-point error ~16×, against a fine reference.
    let ball = RollingBall::default();
    let basis = FourierBasis::new(2, 2, 2.0);
    let lambda = DVector::from_vec(vec![1.0, 0.3, -0.2, 0.1, 0.0, 0.5, 0.0, 0.4, -0.3, 0.2]);
    let end = |n| {
        let mut it = Integrator::<5, 2, 3>::new(basis, n);
        it.evaluate(&ball, &paper_q0(), &lambda, Extras::default()).unwrap();
        it.trajectory[n]
    };
    let reference = end(4000);
    let e1 = (end(50) - reference).norm();
    let e2 = (end(100) - reference).norm();
    let ratio = e1 / e2;
    assert!(ratio > 12.0 && ratio < 20.0, "RK4 error ratio {ratio}");
}

#[test]
fn restricted_metric_is_the_integral_of_pt_f_p() {
    // Against an independent quadrature: the trapezoid rule over the grid samples of
    // Pᵀ F(q(t)) P, built entry by entry, at a fine step; and exactly symmetric.
    let ball = RollingBall::default();
    let basis = FourierBasis::new(2, 2, 2.0);
    let n = 4000;
    let lambda = DVector::from_vec(vec![1.0, 0.3, -0.2, 0.1, 0.0, 0.5, 0.0, 0.4, -0.3, 0.2]);
    let mut it = Integrator::<5, 2, 3>::new(basis, n);
    it.evaluate(&ball, &paper_q0(), &lambda, Extras { control_metric: true, ..Extras::default() }).unwrap();
    let (s, p) = (basis.len(), basis.per_control());
    let mut reference = DMatrix::<f64>::zeros(s, s);
    let mut phi = vec![0.0; p];
    for (j, q) in it.trajectory.iter().enumerate() {
        let w = if j == 0 || j == n { 0.5 } else { 1.0 } * it.dt();
        basis.phi_into(it.time(j), &mut phi);
        let f = ball.inertia(q);
        for r in 0..s {
            for c in 0..s {
                reference[(r, c)] += w * f[(r / p, c / p)] * phi[r % p] * phi[c % p];
            }
        }
    }
    let rel = (&it.metric - &reference).norm() / reference.norm();
    assert!(rel < 1e-6, "W_F vs trapezoid: relative difference {rel:e}");
    assert_eq!(it.metric, it.metric.transpose());
}

#[test]
fn singular_inertia_is_an_error_not_a_nan() {
    let ball = RollingBall::default();
    let basis = FourierBasis::new(2, 2, 2.0);
    let mut it = Integrator::<5, 2, 3>::new(basis, 100);
    let q0 = SVector::<f64, 5>::zeros(); // q4 = 0: on the North Pole
    let err =
        it.evaluate(&ball, &q0, &basis.paper_lambda0(), Extras { mobility: true, ..Extras::default() }).unwrap_err();
    assert!(matches!(err, IntegrationError::SingularInertia { t, .. } if t == 0.0), "{err}");
    // The plain Jacobian needs no F⁻¹ and still works there.
    it.evaluate(&ball, &q0, &basis.paper_lambda0(), Extras::default()).unwrap();
}

fn random_lambda(seed: &mut u64, s: usize) -> DVector<f64> {
    DVector::from_fn(s, |_, _| lcg(seed))
}

#[test]
fn adjoint_equals_the_forward_sensitivities() {
    // J = C S(T), C S_F(T) and W_F by the forward method must equal the adjoint's to rounding:
    // both are exact derivatives (or quadratures) of the same discrete RK4 scheme.
    let ball = RollingBall::default();
    let mut seed = 3;
    for (h, steps, horizon) in [(2, 300, 2.0), (0, 50, 0.7), (3, 200, 4.0)] {
        let basis = FourierBasis::new(2, h, horizon);
        let mut adj = Integrator::<5, 2, 3>::new(basis, steps);
        let mut fwd = forward::ForwardSensitivity::<5, 2, 3>::new(basis, steps);
        let all = Extras { mobility: true, control_metric: true, barrier_gradient: false };
        for _ in 0..4 {
            let lambda = random_lambda(&mut seed, basis.len());
            adj.evaluate(&ball, &paper_q0(), &lambda, all).unwrap();
            fwd.evaluate(&ball, &paper_q0(), &lambda, all).unwrap();
            let rel = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).norm() / b.norm();
            assert!(rel(&adj.jacobian, &fwd.jacobian) < 1e-12, "J: {:e}", rel(&adj.jacobian, &fwd.jacobian));
            assert!(
                rel(&adj.jacobian_f, &fwd.jacobian_f) < 1e-12,
                "C S_F: {:e}",
                rel(&adj.jacobian_f, &fwd.jacobian_f)
            );
            assert!(rel(&adj.metric, &fwd.metric) < 1e-12, "W_F: {:e}", rel(&adj.metric, &fwd.metric));
            // The same RK4 steps, summed in another order.
            assert!((adj.output - fwd.output).norm() < 1e-13 * fwd.output.norm().max(1.0));
            let q_diff = adj.trajectory.iter().zip(&fwd.trajectory).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
            assert!(q_diff < 1e-12, "trajectories differ by {q_diff:e}");
        }
    }
}

/// h(λ) = Σ_steps Σ_i h b_i log sin²q4(Q_i), computed from the forward pass's stage states.
fn discrete_barrier(it: &Integrator<5, 2, 3>) -> f64 {
    let h = it.dt();
    it.stages.iter().map(|st| (0..4).map(|i| h * B[i] * st[i][3].sin().powi(2).ln()).sum::<f64>()).sum()
}

#[test]
fn barrier_gradient_matches_central_differences() {
    let ball = RollingBall::default();
    let basis = FourierBasis::new(2, 2, 2.0);
    let mut it = Integrator::<5, 2, 3>::new(basis, 400);
    let mut seed = 19;
    let barrier = Extras { barrier_gradient: true, ..Extras::default() };
    for _ in 0..4 {
        // Small λ keep q4 near π/4, off the pole, so h is smooth.
        let lambda = random_lambda(&mut seed, basis.len()) * 0.3;
        it.evaluate(&ball, &paper_q0(), &lambda, barrier).unwrap();
        let grad = it.barrier_gradient.clone();
        let eps = 1e-6;
        let mut fd = DVector::zeros(basis.len());
        for c in 0..basis.len() {
            let mut lp = lambda.clone();
            lp[c] += eps;
            it.forward(&ball, &paper_q0(), &lp).unwrap();
            let hp = discrete_barrier(&it);
            let mut lm = lambda.clone();
            lm[c] -= eps;
            it.forward(&ball, &paper_q0(), &lm).unwrap();
            fd[c] = (hp - discrete_barrier(&it)) / (2.0 * eps);
        }
        let rel = (&grad - &fd).norm() / fd.norm();
        assert!(rel < 1e-6, "∇h vs FD: relative difference {rel:e}");
    }
}

#[test]
fn mobility_matrix_is_positive_semidefinite_by_construction() {
    // Random λ, some of whose paths pass close to the pole: D is symmetric and its eigenvalues
    // are ≥ 0 (to rounding relative to the largest).
    let ball = RollingBall::default();
    let basis = FourierBasis::new(2, 2, 2.0);
    let mut it = Integrator::<5, 2, 3>::new(basis, 500);
    let mut seed = 23;
    let mut near = 0;
    for _ in 0..40 {
        let lambda = random_lambda(&mut seed, basis.len()) * 3.0;
        if it.evaluate(&ball, &paper_q0(), &lambda, Extras { mobility: true, ..Extras::default() }).is_err() {
            continue;
        }
        let min_sin = it.trajectory.iter().map(|q| q[3].sin().abs()).fold(f64::INFINITY, f64::min);
        if min_sin < 1e-2 {
            near += 1;
        }
        let eig = nalgebra::SymmetricEigen::new(it.mobility).eigenvalues;
        let (lo, hi) = (eig.min(), eig.max());
        assert!(lo >= -1e-13 * hi, "D has eigenvalue {lo:e} (largest {hi:e}), min |sin q4| = {min_sin:e}");
    }
    assert!(near > 0, "the sample must include paths near the pole");
}

#[test]
fn the_avx2_backward_pass_gives_the_same_bits_as_the_plain_one() {
    // The dispatch runs the AVX2 build of the pass where the CPU has AVX2; the plain build must
    // give the same numbers to the last bit (the same IEEE operations in the same order).
    let ball = RollingBall::default();
    let basis = FourierBasis::new(2, 2, 2.0);
    let mut it = Integrator::<5, 2, 3>::new(basis, 300);
    let mut seed = 31;
    let all = Extras { mobility: true, control_metric: true, barrier_gradient: true };
    for _ in 0..4 {
        let lambda = random_lambda(&mut seed, basis.len()) * 0.5;
        it.evaluate(&ball, &paper_q0(), &lambda, all).unwrap();
        let dispatched =
            (it.jacobian.clone(), it.jacobian_f.clone(), it.mobility, it.metric.clone(), it.barrier_gradient.clone());
        it.metric.fill(0.0);
        it.backward_with::<RollingBall, true, true, true>(&ball).unwrap();
        symmetrize_from_upper(&mut it.metric);
        assert_eq!(dispatched.0, it.jacobian);
        assert_eq!(dispatched.1, it.jacobian_f);
        assert_eq!(dispatched.2, it.mobility);
        assert_eq!(dispatched.3, it.metric);
        assert_eq!(dispatched.4, it.barrier_gradient);
    }
}

#[test]
fn the_node_margin_gradient_matches_central_differences() {
    // ∂ sin q4(t_j)/∂λ at random λ and nodes, against central differences of the forward pass.
    let ball = RollingBall::default();
    let basis = FourierBasis::new(2, 2, 2.0);
    let mut it = Integrator::<5, 2, 3>::new(basis, 300);
    let mut seed = 11;
    for node in [0, 1, 77, 150, 300] {
        let lambda = DVector::from_fn(basis.len(), |_, _| lcg(&mut seed));
        it.forward(&ball, &paper_q0(), &lambda).unwrap();
        let grad = it.node_margin_gradient(&ball, node).unwrap();
        let eps = 1e-6;
        for c in 0..basis.len() {
            let margin_at = |it: &mut Integrator<5, 2, 3>, l: &DVector<f64>| {
                it.forward(&ball, &paper_q0(), l).unwrap();
                it.trajectory[node][3].sin()
            };
            let (mut lp, mut lm) = (lambda.clone(), lambda.clone());
            lp[c] += eps;
            lm[c] -= eps;
            let fd = (margin_at(&mut it, &lp) - margin_at(&mut it, &lm)) / (2.0 * eps);
            assert!((grad[c] - fd).abs() < 1e-7 * (1.0 + fd.abs()), "node {node}, λ_{c}: {} vs {fd}", grad[c]);
        }
        if node == 0 {
            assert!(grad.iter().all(|&g| g == 0.0), "q(0) = q0 does not depend on λ");
        }
    }
}

#[test]
fn the_forward_pass_to_a_crossing_stops_where_the_node_samples_first_cross() {
    // Against the whole pass and the node margins' first crossing (`find_crossings`' rule), for
    // λ that cross the poles and λ that do not.
    let ball = RollingBall::default();
    let basis = FourierBasis::new(2, 2, 2.0);
    let (mut whole, mut stop) = (Integrator::<5, 2, 3>::new(basis, 200), Integrator::<5, 2, 3>::new(basis, 200));
    let mut seed = 11;
    let mut seen = [0, 0];
    for i in 0..40 {
        let scale = 0.2 + 0.25 * i as f64;
        let lambda = DVector::from_fn(basis.len(), |_, _| scale * lcg(&mut seed));
        whole.forward(&ball, &paper_q0(), &lambda).unwrap();
        let w = ball.watched().unwrap();
        let m: Vec<f64> =
            whole.trajectory.iter().enumerate().map(|(j, q)| w.margin_given_g(q, whole.node_g(j)).0).collect();
        let first = (0..m.len()).find(|&j| if j == 0 { m[0] == 0.0 } else { crosses_between(m[j - 1], m[j]) });
        assert!(stop.finite_by_bound(&ball, &paper_q0(), &lambda));
        let crossed = stop.forward_to_crossing(&ball, &paper_q0(), &lambda).unwrap();
        assert_eq!(crossed, first.is_some(), "λ {i}");
        match first {
            Some(j) => assert_eq!(stop.trajectory.len(), j, "stopped before node {j}"),
            None => {
                assert_eq!(
                    (&stop.trajectory, &stop.rates, &stop.controls),
                    (&whole.trajectory, &whole.rates, &whole.controls)
                );
                assert_eq!(stop.output, whole.output);
            }
        }
        seen[usize::from(crossed)] += 1;
    }
    assert!(seen[0] > 0 && seen[1] > 0, "crossing and crossing-free paths both tried: {seen:?}");
    // The bound refuses what could overflow: a huge λ, a non-finite q0.
    let huge = DVector::from_element(basis.len(), 1e299);
    assert!(!stop.finite_by_bound(&ball, &paper_q0(), &huge));
    assert!(!stop.finite_by_bound(&ball, &SVector::from_element(f64::NAN), &DVector::zeros(basis.len())));
}
