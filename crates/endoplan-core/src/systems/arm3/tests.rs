use super::*;
use crate::method::inverse::{weighted_right_inverse, Damping, Weight};
use crate::model::testing::fd_jacobian;
use crate::numerics::spd::SpdFactor;
use nalgebra::DMatrix;
use std::f64::consts::PI;

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// Random joint angles in (−π, π)³, and random rates in (−2, 2)³.
fn random_states(seed: u64, n: usize) -> Vec<(SVector<f64, N>, SVector<f64, N>)> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            let q = SVector::<f64, N>::from_fn(|_, _| PI * lcg(&mut s));
            let dq = SVector::<f64, N>::from_fn(|_, _| 2.0 * lcg(&mut s));
            (q, dq)
        })
        .collect()
}

/// The centre of mass of each link, built from scratch (not from [`Arm3::joints`]).
fn centres(arm: &Arm3, q: &SVector<f64, N>) -> [[f64; 2]; 3] {
    let [l1, l2, l3] = arm.lengths;
    let (t1, t2, t3) = (q[0], q[0] + q[1], q[0] + q[1] + q[2]);
    let e = |t: f64| [t.cos(), t.sin()];
    let (e1, e2, e3) = (e(t1), e(t2), e(t3));
    [
        [0.5 * l1 * e1[0], 0.5 * l1 * e1[1]],
        [l1 * e1[0] + 0.5 * l2 * e2[0], l1 * e1[1] + 0.5 * l2 * e2[1]],
        [l1 * e1[0] + l2 * e2[0] + 0.5 * l3 * e3[0], l1 * e1[1] + l2 * e2[1] + 0.5 * l3 * e3[1]],
    ]
}

/// ½ Σ (m_i |v_ci|² + I_i ω_i²) with v_ci by central differences of the link centres along
/// q' and ω_i = q1' + … + q_i'.
fn kinetic_energy_fd(arm: &Arm3, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> f64 {
    let h = 1e-5;
    let (cp, cm) = (centres(arm, &(q + dq * h)), centres(arm, &(q - dq * h)));
    let mut omega = 0.0;
    let mut t = 0.0;
    for i in 0..3 {
        omega += dq[i];
        let (vx, vy) = ((cp[i][0] - cm[i][0]) / (2.0 * h), (cp[i][1] - cm[i][1]) / (2.0 * h));
        let (m, l) = (arm.masses[i], arm.lengths[i]);
        t += 0.5 * (m * (vx * vx + vy * vy) + m * l * l / 12.0 * omega * omega);
    }
    t
}

fn lopsided_arm() -> Arm3 {
    // Unequal masses and lengths, so that a swapped index shows.
    Arm3 { lengths: [1.3, 0.7, 0.45], masses: [2.1, 0.9, 0.35] }
}

#[test]
fn inertia_matches_the_kinetic_energy_of_the_links() {
    for arm in [Arm3::default(), lopsided_arm()] {
        for (q, dq) in random_states(3, 50) {
            let mq = arm.inertia_matrix(&q);
            let t = 0.5 * (dq.transpose() * mq * dq)[(0, 0)];
            let t_fd = kinetic_energy_fd(&arm, &q, &dq);
            assert!((t - t_fd).abs() < 1e-8 * t_fd.max(1.0), "T = {t} vs {t_fd} at q = {q:?}");
            // Every entry, by polarisation: M_jk = T(e_j + e_k) − T(e_j) − T(e_k).
            let e = |j: usize| SVector::<f64, N>::from_fn(|i, _| f64::from(u8::from(i == j)));
            for j in 0..N {
                for k in 0..N {
                    let want = if j == k {
                        2.0 * kinetic_energy_fd(&arm, &q, &e(j))
                    } else {
                        kinetic_energy_fd(&arm, &q, &(e(j) + e(k)))
                            - kinetic_energy_fd(&arm, &q, &e(j))
                            - kinetic_energy_fd(&arm, &q, &e(k))
                    };
                    assert!((mq[(j, k)] - want).abs() < 1e-8, "M[{j},{k}] = {} vs {want}", mq[(j, k)]);
                }
            }
        }
    }
}

#[test]
fn inertia_matches_explicit_link_jacobians() {
    // M = Σ m_i J_viᵀ J_vi + I_i J_ωiᵀ J_ωi with the centre Jacobians by finite differences.
    let arm = lopsided_arm();
    for (q, _) in random_states(9, 20) {
        let mut want = SMatrix::<f64, N, N>::zeros();
        for i in 0..3 {
            let jv = fd_jacobian(|x| SVector::<f64, 2>::from(centres(&arm, x)[i]), &q, 1e-6);
            let jw = SMatrix::<f64, 1, N>::from_fn(|_, j| f64::from(u8::from(j <= i)));
            let (m, l) = (arm.masses[i], arm.lengths[i]);
            want += m * jv.transpose() * jv + m * l * l / 12.0 * jw.transpose() * jw;
        }
        let got = arm.inertia_matrix(&q);
        assert!((got - want).abs().max() < 1e-8, "{got} vs {want}");
    }
}

#[test]
fn inertia_is_symmetric_positive_definite_and_independent_of_q1() {
    let arm = Arm3::default();
    for (q, _) in random_states(21, 100) {
        let m = arm.inertia_matrix(&q);
        assert_eq!(m, m.transpose());
        let eig = nalgebra::SymmetricEigen::new(m).eigenvalues;
        assert!(eig.min() > 1e-3, "eigenvalues {eig:?} at q = {q:?}");
        let mut q1 = q;
        q1[0] += 1.234;
        assert!((arm.inertia_matrix(&q1) - m).abs().max() < 1e-15);
    }
}

#[test]
fn analytic_c_matches_finite_differences_and_a_is_zero() {
    let arm = Arm3::default();
    for (q, u) in random_states(5, 30) {
        let fd = fd_jacobian(|x| arm.k(x), &q, 1e-6);
        assert!((arm.c(&q) - fd).abs().max() < 1e-9, "{} vs {fd}", arm.c(&q));
        let fd_a = fd_jacobian(|x| arm.g(x) * u, &q, 1e-6);
        assert_eq!(fd_a, SMatrix::<f64, N, N>::zeros());
        assert_eq!(arm.a(&q, &u), SMatrix::<f64, N, N>::zeros());
        let x = SMatrix::<f64, N, 2>::from_fn(|r, c| (r + 2 * c) as f64);
        assert_eq!(arm.a_transpose_mul(&q, &arm.g(&q), &u, &x), arm.a(&q, &u).transpose() * x);
    }
}

#[test]
fn end_effector_and_ground_position_agree_with_the_forward_kinematics() {
    let arm = Arm3::default();
    let q = SVector::<f64, N>::new(0.0, 0.0, 0.0);
    assert!((arm.k(&q) - SVector::<f64, R>::new(2.4, 0.0)).norm() < 1e-15);
    let q = SVector::<f64, N>::new(PI / 2.0, -PI / 2.0, PI);
    // Up 1, right 0.8, back left 0.6: (0.2, 1).
    assert!((arm.k(&q) - SVector::<f64, R>::new(0.2, 1.0)).norm() < 1e-14);
    assert_eq!(arm.ground_position(&q), [arm.k(&q)[0], arm.k(&q)[1]]);
}

#[test]
fn margin_is_the_manipulability_and_sigma_min_the_smallest_singular_value() {
    let arm = lopsided_arm();
    for (q, _) in random_states(7, 50) {
        let c = arm.c(&q);
        let sv = c.singular_values();
        let (lo, hi) = (sv.min(), sv.max());
        let det = (c * c.transpose()).determinant();
        let w = arm.margin(&q);
        assert!((w - det.sqrt()).abs() < 1e-12 * det.sqrt().max(1.0), "w = {w}, √det = {}", det.sqrt());
        assert!((w - lo * hi).abs() < 1e-12, "w = {w}, σ₁σ₂ = {}", lo * hi);
        assert!((arm.sigma_min(&q) - lo).abs() < 1e-12, "σ_min {} vs SVD {lo}", arm.sigma_min(&q));
        assert!(w / c.norm() <= lo * (1.0 + 1e-12) && lo <= w.sqrt() * (1.0 + 1e-12));
    }
}

#[test]
fn margin_gradient_matches_finite_differences() {
    for arm in [Arm3::default(), lopsided_arm()] {
        for (q, _) in random_states(11, 50) {
            if arm.margin(&q) < 1e-3 {
                continue;
            }
            let fd = fd_jacobian(|x| SVector::<f64, 1>::new(arm.margin(x)), &q, 1e-6).transpose();
            let g = arm.margin_gradient(&q);
            assert!((g - fd).abs().max() < 1e-8, "∇w {g} vs {fd} at q = {q:?}");
        }
    }
}

#[test]
fn the_singular_set_is_exactly_q2_and_q3_in_0_and_pi() {
    let arm = Arm3::default();
    // On the set: w = 0 and the SVD's σ_min = 0, for any q1, with the right kind.
    for (q2, q3, kind) in [(0.0, 0.0, 0), (0.0, PI, 1), (PI, 0.0, 1), (PI, PI, 1), (-PI, 2.0 * PI, 1)] {
        let kind = CrossingKind::from_index(kind);
        for q1 in [0.0, 0.7, -2.0] {
            let q = SVector::<f64, N>::new(q1, q2, q3);
            assert!(arm.margin(&q) < 1e-15, "w = {} at {q:?}", arm.margin(&q));
            assert!(arm.c(&q).singular_values().min() < 1e-15);
            assert_eq!(Some(arm.crossing_kind(&q)), kind, "at {q:?}");
        }
    }
    // Exactly on it (sin 0 = 0 in floating point) the gradient is the zero vector.
    assert_eq!(arm.margin_gradient(&SVector::<f64, N>::new(0.7, 0.0, 0.0)).norm(), 0.0);
    // Off it: on a 200 × 200 grid of (q2, q3), σ_min of the SVD is small only next to one
    // of the four points, and w and the SVD agree that C has full rank elsewhere.
    let n = 200;
    let mut near = 0;
    for a in 0..n {
        for b in 0..n {
            let (q2, q3) =
                (-PI + 2.0 * PI * (a as f64 + 0.5) / n as f64, -PI + 2.0 * PI * (b as f64 + 0.5) / n as f64);
            let q = SVector::<f64, N>::new(0.4, q2, q3);
            let s = arm.c(&q).singular_values().min();
            let dist = |x: f64, c: f64| ((x - c).rem_euclid(2.0 * PI)).min((c - x).rem_euclid(2.0 * PI));
            let d = [0.0, PI]
                .iter()
                .map(|&c| dist(q2, c))
                .fold(f64::INFINITY, f64::min)
                .hypot([0.0, PI].iter().map(|&c| dist(q3, c)).fold(f64::INFINITY, f64::min));
            if s < 0.05 {
                near += 1;
                assert!(d < 0.5, "σ_min = {s} at (q2, q3) = ({q2}, {q3}), {d} from the set");
            }
            assert!(arm.margin(&q) > 0.0);
        }
    }
    assert!(near > 0, "the grid passes next to the set");
    // Only one of q2, q3 on {0, π}: full rank.
    for q in [SVector::<f64, N>::new(0.0, 0.0, 0.5), SVector::<f64, N>::new(0.0, 1.0, PI)] {
        assert!(arm.c(&q).singular_values().min() > 0.1);
    }
}

/// Khatib's dynamically consistent inverse (the paper's 2.7): J# = M⁻¹Jᵀ(J M⁻¹ Jᵀ)⁻¹ has
/// J J# = I and J M⁻¹ (I − Jᵀ J#ᵀ) = 0. Computed by the project's weighted right inverse with
/// W = M, compared with plain nalgebra; the Euclidean pseudoinverse fails the second identity.
#[test]
fn khatib_identities_hold_for_the_dc_inverse_and_fail_for_the_pseudoinverse() {
    for arm in [Arm3::default(), lopsided_arm()] {
        for (q, _) in random_states(13, 40) {
            if arm.sigma_min(&q) < 0.05 {
                continue;
            }
            let j = DMatrix::from_column_slice(R, N, arm.c(&q).as_slice());
            let mq = DMatrix::from_column_slice(N, N, arm.inertia_matrix(&q).as_slice());
            let factor = SpdFactor::new(&mq, "M(q)").unwrap();
            let dc = weighted_right_inverse(&j, &Weight::Matrix(&factor), Damping::None).unwrap().matrix;
            // Plain nalgebra: M⁻¹ by LU, the 2 × 2 inverse directly.
            let m_inv = mq.clone().try_inverse().unwrap();
            let plain = &m_inv * j.transpose() * (&j * &m_inv * j.transpose()).try_inverse().unwrap();
            let rel = (&dc - &plain).norm() / plain.norm();
            assert!(rel < 1e-12, "project vs nalgebra DC inverse: {rel:e}");

            let eye = |n| DMatrix::<f64>::identity(n, n);
            let right = |jsharp: &DMatrix<f64>| (&j * jsharp - eye(R)).norm();
            let consistency = |jsharp: &DMatrix<f64>| {
                (&j * &m_inv * (eye(N) - j.transpose() * jsharp.transpose())).norm() / (&j * &m_inv).norm()
            };
            assert!(right(&dc) < 1e-12, "J J# − I = {:e}", right(&dc));
            assert!(consistency(&dc) < 1e-12, "DC residual {:e}", consistency(&dc));

            let pinv = weighted_right_inverse(&j, &Weight::Identity, Damping::None).unwrap().matrix;
            let pinv_plain = j.transpose() * (&j * j.transpose()).try_inverse().unwrap();
            assert!((&pinv - &pinv_plain).norm() < 1e-12 * pinv_plain.norm());
            assert!(right(&pinv) < 1e-12, "the pseudoinverse is a right inverse too");
            assert!(consistency(&pinv) > 1e-3, "pseudoinverse DC residual {:e} at q = {q:?}", consistency(&pinv));
        }
    }
}

#[test]
fn info_is_consistent() {
    let arm = Arm3::default();
    let info = arm.info();
    assert_eq!(info.key, "arm3");
    assert_eq!((info.state.len(), info.controls.len(), info.output.len()), (N, M, R));
    assert_eq!((info.q0.len(), info.target.len()), (N, R));
    let q0 = SVector::<f64, N>::from_column_slice(&info.q0);
    assert!(arm.margin(&q0) > 0.3, "q0 is far from singular: w = {}", arm.margin(&q0));
    let reach: f64 = arm.lengths.iter().sum();
    assert!(info.target[0].hypot(info.target[1]) < 0.7 * reach);
    // The last joint is the end effector k(q).
    let q = SVector::<f64, N>::new(0.3, -1.1, 2.0);
    let (p, y) = (arm.joints(&q), arm.k(&q));
    assert!((p[3][0] - y[0]).abs() < 1e-15 && (p[3][1] - y[1]).abs() < 1e-15);
}

mod planning {
    use super::*;
    use crate::method::basis::FourierBasis;
    use crate::method::planner::{self, Algorithm, Problem, Run, Settings, Status};
    use std::ops::ControlFlow;

    fn default_problem(arm: &Arm3) -> Problem<N, R> {
        crate::method::planner::Problem::default_of(arm, 500)
    }

    fn run(algorithm: Algorithm) -> Run<N, M, R> {
        let arm = Arm3::default();
        let problem = default_problem(&arm);
        let lambda0 = FourierBasis::new(M, problem.harmonics, problem.horizon).paper_lambda0();
        assert_eq!(lambda0.len(), 15);
        let run =
            planner::solve(
                &arm,
                &problem,
                &Settings::default(),
                algorithm,
                &lambda0,
                |_| ControlFlow::Continue(()),
            );
        let dt = run.dt;
        let argmin = |f: &dyn Fn(&SVector<f64, N>) -> f64| {
            run.trajectory.iter().enumerate().map(|(j, q)| (f(q), j as f64 * dt)).fold(
                (f64::INFINITY, 0.0),
                |a, b| {
                    if b.0 < a.0 {
                        b
                    } else {
                        a
                    }
                },
            )
        };
        let (sigma, t_sigma) = argmin(&|q| arm.sigma_min(q));
        let (w, t_w) = argmin(&|q| arm.margin(q));
        eprintln!(
            "arm3 {}: {:?} after {} iterations, ‖e‖ = {:.3e}, {:?}; min w on the final path {:?}, over all \
             iterates {:?}; min w {w:.4} at t = {t_w:.3}, min σ_min(C) {sigma:.4} at t = {t_sigma:.3}; \
             crossings {}; q(T) = {:?}; w(q0) = {:.4}, σ_min(q0) = {:.4}",
            algorithm.run_name(),
            run.status,
            run.iterations,
            run.error_norm,
            run.reason.as_ref().map(|r| r.to_string()),
            run.min_margin,
            run.min_margin_all,
            run.crossings.len(),
            run.trajectory.last().map(|q| q.as_slice().to_vec()),
            arm.margin(&problem.q0),
            arm.sigma_min(&problem.q0),
        );
        run
    }

    #[test]
    fn the_l2_pseudoinverse_reaches_the_default_target() {
        let r = run(Algorithm::Pinv);
        assert_eq!(r.status, Status::Converged, "{:?}", r.reason);
        assert!(r.error_norm < 1e-4);
        assert!(r.min_margin.is_some_and(|m| m > 0.0));
        assert!(r.crossings.is_empty());
    }

    #[test]
    fn the_pseudoinverse_moves_only_the_constant_coefficients() {
        // J = C(q(T))·∫P dt: every harmonic integrates to zero over [0, T], so the L² and the
        // Euclidean pseudoinverse take the same steps, and the harmonics stay at zero.
        let (l2, euclid) = (run(Algorithm::Pinv), run(Algorithm::PinvEuclidean));
        assert_eq!(l2.iterations, euclid.iterations);
        assert!((&l2.lambda - &euclid.lambda).amax() < 1e-12);
        let p = 5;
        for i in 0..M {
            assert!(l2.lambda.rows(i * p + 1, p - 1).amax() < 1e-12, "harmonics of u{}: {}", i + 1, l2.lambda);
        }
    }

    #[test]
    fn the_lambda_jacobian_is_c_at_the_end_times_the_integral_of_p() {
        use crate::method::integration::{Extras, Integrator};
        let arm = Arm3::default();
        let basis = FourierBasis::new(M, 2, 2.0);
        let mut it = Integrator::<N, M, R>::new(basis, 500);
        let mut s = 31;
        for _ in 0..5 {
            let lambda = nalgebra::DVector::from_fn(basis.len(), |_, _| lcg(&mut s));
            let q0 = SVector::<f64, N>::from_fn(|_, _| lcg(&mut s));
            it.evaluate(&arm, &q0, &lambda, Extras::default()).unwrap();
            let q_end = *it.trajectory.last().unwrap();
            // q(T) = q0 + T·(constant coefficients), exactly for the constant rates' part.
            let want_q = q0 + 2.0 * SVector::<f64, N>::from_fn(|i, _| lambda[i * 5]);
            assert!((q_end - want_q).norm() < 1e-12, "{q_end} vs {want_q}");
            let c = arm.c(&q_end);
            let mut want = DMatrix::<f64>::zeros(R, basis.len());
            for i in 0..M {
                for r in 0..R {
                    want[(r, i * 5)] = 2.0 * c[(r, i)];
                }
            }
            assert!((&it.jacobian - &want).amax() < 1e-12, "{} vs {want}", it.jacobian);
        }
    }

    #[test]
    fn the_dc_inverses_on_the_default_problem() {
        // Observed: both converge in as many iterations as the pseudoinverse (477: every
        // right inverse gives e ← (1 − γ)e to first order), to the other elbow (q2 < 0).
        for v in [Algorithm::Dc, Algorithm::DcRestricted] {
            let r = run(v);
            assert_eq!(r.status, Status::Converged, "{v:?}: {:?}", r.reason);
            assert!(r.min_margin.is_some_and(|m| m > 0.5), "{v:?}: min w {:?}", r.min_margin);
        }
    }
}
