//! The DC inverse as printed (`dc`, `--dc projected`, the default): (3.9)/(3.10) in function
//! space, projected onto the basis in L², J#_DC = G0⁻¹(∫PᵀF⁻¹BᵀΛ dt)D⁻¹ with D the mobility
//! matrix (3.10). Singular where D is (the equilibrated Cholesky factor refuses it and so does
//! its square-root form, [`crate::method::inverse::sqrt`]). Not a right inverse of the
//! λ-Jacobian: J_u Δu = e holds for the control Δu in function space, and its L² projection onto
//! the basis keeps J·J#_DC only close to I.

use nalgebra::DMatrix;

use crate::method::integration::Extras;
use crate::method::inverse::interface::{Info, Inverse, NullSpaceMetric, Quantities, Sharp, Singular};
use crate::method::inverse::machinery::{from_factors, Damping, RightInverse};
use crate::method::inverse::sqrt::projected_dc_inverse_root;
use crate::numerics::spd::{SingularMatrix, SpdFactor};

/// The projected DC inverse.
#[derive(Debug, Clone, Copy, Default)]
pub struct DcProjected;

impl DcProjected {
    /// Its names.
    pub const INFO: Info = Info {
        family: "dc",
        variant: "projected",
        label: "dynamically consistent inverse",
        summary: "(3.9)/(3.10) in function space, projected onto the basis: G0⁻¹(∫PᵀF⁻¹BᵀΛ)D⁻¹",
    };
}

impl Inverse for DcProjected {
    fn needs(&self) -> Extras {
        Extras { mobility: true, ..Extras::NONE }
    }

    fn sharp(&self, q: &Quantities<'_>, damping: Damping) -> Result<Sharp, Singular> {
        match (projected_dc_inverse(q.gram, q.jacobian_f, &q.mobility, damping), q.mobility_root) {
            // Where the equilibrated Cholesky factorisation refuses D, its square-root form.
            (Err(e), Some(root)) => projected_dc_inverse_root(q.gram, q.jacobian_f, root).map_err(|_| e),
            (result, _) => result,
        }
        .map(Sharp::from)
        .map_err(|source| self.singular(source))
    }

    /// W_F, the restricted DC inverse's: J#_DC is not an exact right inverse of the λ-Jacobian,
    /// and the restricted DC's projector keeps the barrier out of the output to first order.
    fn null_space_metric(&self) -> NullSpaceMetric {
        NullSpaceMetric::ControlMetric
    }

    /// A singular D, and a singular JW_F⁻¹Jᵀ of its guard's projector, are a singular mobility
    /// matrix.
    fn singular(&self, source: SingularMatrix) -> Singular {
        Singular::Mobility(source)
    }

    fn is_right_inverse(&self) -> bool {
        false
    }
}

/// The DC inverse as printed (3.9), projected onto the basis by G0⁻¹∫Pᵀ(·):
/// J#_DC = G0⁻¹ (∫ Pᵀ F⁻¹ Bᵀ Λ dt) D⁻¹, with D the mobility matrix (3.10).
pub fn projected_dc_inverse(
    gram: &SpdFactor,
    jacobian_f: &DMatrix<f64>,
    mobility: &DMatrix<f64>,
    damping: Damping,
) -> Result<RightInverse, SingularMatrix> {
    let x = gram.solve(&jacobian_f.transpose());
    from_factors(&x, mobility, "the mobility matrix D", damping)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::basis::FourierBasis;
    use crate::method::integration::Integrator;
    use crate::systems::ball::RollingBall;
    use nalgebra::{DVector, SVector};
    /// (3.9)/(3.10) evaluated the long way, independently of the integrator's S_F and Lyapunov
    /// equation: transition matrices Φ(t_j, 0) by a separate RK4 on Φ' = AΦ along the path,
    /// Φ(T, t_j) = Φ(T, 0)Φ(t_j, 0)⁻¹, and Simpson's rule on the grid.
    #[test]
    fn projected_dc_matches_the_function_space_update_and_reaches_e() {
        use crate::model::ControlSystem;
        let ball = RollingBall::default();
        let steps = 2000;
        let basis = FourierBasis::new(2, 2, 2.0);
        let q0 = SVector::<f64, 5>::new(0.0, 0.0, 0.0, 1.1, 0.0);
        let lambda = DVector::from_vec(vec![1.0, 0.2, -0.1, 0.05, 0.1, 0.3, -0.2, 0.1, 0.0, -0.1]);
        let mut it = Integrator::<5, 2, 3>::new(basis, steps);
        it.evaluate(&ball, &q0, &lambda, Extras { mobility: true, ..Extras::default() }).unwrap();
        let h = it.dt();

        // Independent RK4 of (q, Φ) with controls evaluated directly.
        let (qs, phis) = transition_path(&q0, &lambda, basis, steps);
        assert!((qs[steps] - it.trajectory[steps]).norm() < 1e-12);
        let c = ball.c(&qs[steps]);
        let phi_t = phis[steps];
        // Φ(T, t_j) B(t_j) on the grid.
        let simpson = |j: usize| if j == 0 || j == steps { 1.0 } else if j % 2 == 1 { 4.0 } else { 2.0 } * h / 3.0;
        let mut d = nalgebra::SMatrix::<f64, 3, 3>::zeros();
        let mut kernels = Vec::new();
        for j in 0..=steps {
            let phi_tt = phi_t * phis[j].try_inverse().unwrap();
            let cphib = c * phi_tt * ball.g(&qs[j]); // C Φ(T,t) B, 3 × 2
            let f_inv = ball.inertia(&qs[j]).try_inverse().unwrap();
            d += simpson(j) * cphib * f_inv * cphib.transpose();
            kernels.push((cphib, f_inv));
        }
        let rel = (d - it.mobility).norm() / d.norm();
        assert!(rel < 1e-6, "mobility matrix (3.10): relative difference {rel:e}");

        // Δu(t) = F⁻¹ Bᵀ Φᵀ(T,t) Cᵀ D⁻¹ e satisfies J_u Δu = e; its projection is the step.
        let e = nalgebra::SVector::<f64, 3>::new(0.3, -0.2, 0.5);
        let d_inv_e = d.try_inverse().unwrap() * e;
        let mut ju_du = nalgebra::SVector::<f64, 3>::zeros();
        let mut p_du = DVector::<f64>::zeros(basis.len());
        let mut phi_row = vec![0.0; basis.per_control()];
        for (j, (cphib, f_inv)) in kernels.iter().enumerate() {
            let du = f_inv * cphib.transpose() * d_inv_e;
            ju_du += simpson(j) * cphib * du;
            basis.phi_into(j as f64 * h, &mut phi_row);
            for i in 0..2 {
                for (l, v) in phi_row.iter().enumerate() {
                    p_du[i * basis.per_control() + l] += simpson(j) * v * du[i];
                }
            }
        }
        assert!((ju_du - e).norm() < 1e-6 * e.norm(), "J_u Δu = {ju_du} vs e = {e}");
        let g0 = SpdFactor::new(&basis.gram(steps), "G0").unwrap();
        let want = g0.solve(&DMatrix::from_column_slice(basis.len(), 1, p_du.as_slice()));
        let dm = DMatrix::from_column_slice(3, 3, it.mobility.as_slice());
        let inv = projected_dc_inverse(&g0, &it.jacobian_f, &dm, Damping::None).unwrap();
        let got = &inv.matrix * DMatrix::from_column_slice(3, 1, e.as_slice());
        let rel = (&got - &want).norm() / want.norm();
        assert!(rel < 1e-6, "projected DC step: relative difference {rel:e}");
    }

    /// q(t_j) and the transition matrices Φ(t_j, 0) by an RK4 of (q, Φ' = AΦ) with `steps`
    /// steps and the controls evaluated directly, sharing nothing with the integrator.
    fn transition_path(
        q0: &SVector<f64, 5>,
        lambda: &DVector<f64>,
        basis: FourierBasis,
        steps: usize,
    ) -> (Vec<SVector<f64, 5>>, Vec<nalgebra::SMatrix<f64, 5, 5>>) {
        use crate::model::ControlSystem;
        let ball = RollingBall::default();
        let h = basis.horizon / steps as f64;
        let f = |t: f64, q: &SVector<f64, 5>| ball.g(q) * basis.control::<2>(lambda, t);
        let a = |t: f64, q: &SVector<f64, 5>| ball.a(q, &basis.control::<2>(lambda, t));
        let (mut q, mut phi) = (*q0, nalgebra::SMatrix::<f64, 5, 5>::identity());
        let (mut qs, mut phis) = (vec![q], vec![phi]);
        for j in 0..steps {
            let t = j as f64 * h;
            let (k1, p1) = (f(t, &q), a(t, &q) * phi);
            let q2 = q + 0.5 * h * k1;
            let (k2, p2) = (f(t + 0.5 * h, &q2), a(t + 0.5 * h, &q2) * (phi + 0.5 * h * p1));
            let q3 = q + 0.5 * h * k2;
            let (k3, p3) = (f(t + 0.5 * h, &q3), a(t + 0.5 * h, &q3) * (phi + 0.5 * h * p2));
            let q4 = q + h * k3;
            let (k4, p4) = (f(t + h, &q4), a(t + h, &q4) * (phi + h * p3));
            q += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            phi += h / 6.0 * (p1 + 2.0 * p2 + 2.0 * p3 + p4);
            qs.push(q);
            phis.push(phi);
        }
        (qs, phis)
    }

    /// D (3.10) the long way: an independent RK4 of (q, Φ(t, 0)) with `fine` steps, Φ(T, t_k) =
    /// Φ(T, 0)Φ(t_k, 0)⁻¹, and Simpson's rule over all `fine` + 1 samples.
    fn long_way_mobility(q0: &SVector<f64, 5>, lambda: &DVector<f64>, basis: FourierBasis, fine: usize) -> SMatrix3 {
        use crate::model::ControlSystem;
        let ball = RollingBall::default();
        let h = basis.horizon / fine as f64;
        let (qs, phis) = transition_path(q0, lambda, basis, fine);
        let (q, phi) = (qs[fine], phis[fine]);
        let c = ball.c(&q);
        let mut d = SMatrix3::zeros();
        for k in 0..=fine {
            let w = if k == 0 || k == fine {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            } * h
                / 3.0;
            let cphib = c * phi * phis[k].try_inverse().unwrap() * ball.g(&qs[k]);
            d += w * cphib * ball.inertia(&qs[k]).try_inverse().unwrap() * cphib.transpose();
        }
        d
    }

    type SMatrix3 = nalgebra::SMatrix<f64, 3, 3>;

    #[test]
    fn mobility_matrix_next_to_the_pole_is_positive_definite_and_agrees_with_the_long_way() {
        // The paper's DC run: its first iterate whose path passes within 1e-4 of the pole (it
        // reaches one within a few iterations, where the Lyapunov-integrated D was indefinite).
        use crate::method::planner::{self, Algorithm, Problem, Settings};
        use std::ops::ControlFlow;
        let basis = FourierBasis::new(2, 2, 2.0);
        let q0 = SVector::<f64, 5>::new(0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.0);
        let problem = Problem {
            q0,
            target: SVector::<f64, 3>::new(1.0, 1.0, -std::f64::consts::FRAC_PI_4),
            horizon: 2.0,
            harmonics: 2,
            steps: 1000,
        };
        let settings = Settings { max_iter: 40, ..Settings::default() };
        let mut near = None;
        planner::solve(
            &RollingBall::default(),
            &problem,
            &settings,
            Algorithm::Dc,
            &basis.paper_lambda0(),
            |rec| {
                if near.is_none() && rec.min_margin.is_some_and(|m| m < 1e-4) {
                    near = Some((rec.lambda.clone(), rec.min_margin));
                }
                ControlFlow::Continue(())
            },
        );
        let (lambda, min_sin) = near.expect("an iterate within 1e-4 of the pole");
        let mut it = Integrator::<5, 2, 3>::new(basis, 1000);
        it.evaluate(&RollingBall::default(), &q0, &lambda, Extras { mobility: true, ..Extras::default() }).unwrap();
        let d = it.mobility;
        let eig = nalgebra::SymmetricEigen::new(d).eigenvalues;
        assert!(eig.min() > 0.0, "D must be positive definite: eigenvalues {eig:?} (min |sin q4| {min_sin:?})");
        let dm = DMatrix::from_column_slice(3, 3, d.as_slice());
        assert!(SpdFactor::new(&dm, "D").is_ok(), "and solvable");
        // The long way on the same samples (nodes and midpoints: 2N Simpson intervals). Compared
        // in D's own scale, S(D − D_long)S with S = diag(D_long)^-½, since one direction of D is
        // 1e7 times the others.
        let long = long_way_mobility(&q0, &lambda, basis, 2000);
        let s = SMatrix3::from_diagonal(&long.diagonal().map(|v| 1.0 / v.sqrt()));
        let rel = (s * (d - long) * s).norm();
        // The measurement behind the choice of solver (docs/method.md): plain Cholesky of D against the
        // equilibrated one, on e = (1, 1, 1).
        let e = DVector::from_element(3, 1.0);
        let plain = dm.clone().cholesky().map(|c| c.solve(&e));
        let equilibrated = SpdFactor::new(&dm, "D").map(|f| f.solve_vector(&e));
        if let (Some(p), Ok(q)) = (&plain, &equilibrated) {
            eprintln!("plain vs equilibrated Cholesky: relative difference {:e}", (p - q).norm() / q.norm());
        }
        if let Ok(f) = SpdFactor::new(&dm, "D") {
            eprintln!("condition of D {:e}, of the equilibrated D {:e}", eig.max() / eig.min(), f.condition);
        }
        eprintln!("min |sin q4| {min_sin:?}: D eigenvalues {eig:?}, scaled difference to the long way {rel:e}");
        assert!(
            rel < 1e-2,
            "D vs long way: scaled difference {rel:e}; eigenvalues {eig:?}, long {:?}",
            nalgebra::SymmetricEigen::new(long).eigenvalues
        );
    }
}
