//! Right inverses of the Jacobian, all from one piece of machinery:
//!
//! J# = X · Γ⁻¹,  with Γ = J X the r × r matrix that is inverted.
//!
//! - the weighted right inverse J#_W = W⁻¹Jᵀ(J W⁻¹ Jᵀ)⁻¹ takes X = W⁻¹Jᵀ. It is Khatib's
//!   dynamically consistent inverse (2.7) with W = M, the Moore–Penrose inverse in L² restricted
//!   to the basis with W = G0 = ∫PᵀP, the Euclidean pseudoinverse with W = I, and the DC inverse
//!   restricted to the basis with W = ∫PᵀFP, the metric (3.5) on the basis;
//! - the DC inverse as printed (3.9), projected onto the basis, takes X = G0⁻¹ S_Fᵀ Cᵀ and
//!   Γ = D, the mobility matrix (3.10) (see [`crate::integration`] for S_F and D).
//!
//! Every matrix is factorised by Cholesky; a matrix that is not positive definite or whose
//! condition number passes [`MAX_CONDITION`] is reported as singular, never turned into NaN.

use nalgebra::{Cholesky, DMatrix, Dyn, SymmetricEigen};
use thiserror::Error;

/// Condition number past which a matrix is treated as singular.
pub const MAX_CONDITION: f64 = 1e14;

/// A matrix the inverse needed could not be inverted.
#[derive(Debug, Clone, Error, PartialEq)]
#[error("{what} is singular ({})", describe_condition(*.condition, *.limit))]
pub struct SingularMatrix {
    /// Which matrix ("J W⁻¹ Jᵀ", "the mobility matrix D", "the metric W").
    pub what: &'static str,
    /// Its condition number (∞ when it is not positive definite).
    pub condition: f64,
    /// The limit it passed.
    pub limit: f64,
}

fn describe_condition(condition: f64, limit: f64) -> String {
    if condition.is_finite() {
        format!("condition number {condition:.3e} exceeds {limit:.0e}")
    } else {
        "not positive definite to working precision".to_string()
    }
}

/// A symmetric positive definite matrix, factorised, with its condition number.
pub struct SpdFactor {
    chol: Cholesky<f64, Dyn>,
    /// λ_max / λ_min.
    pub condition: f64,
}

impl SpdFactor {
    /// Factorises the symmetric matrix `m`, or reports it singular.
    pub fn new(m: &DMatrix<f64>, what: &'static str) -> Result<Self, SingularMatrix> {
        let singular = |condition| SingularMatrix { what, condition, limit: MAX_CONDITION };
        if !m.iter().all(|v| v.is_finite()) {
            return Err(singular(f64::INFINITY));
        }
        let sym = (m + m.transpose()) * 0.5;
        let eig = SymmetricEigen::new(sym.clone()).eigenvalues;
        let (lo, hi) = eig.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &v| (lo.min(v), hi.max(v.abs())));
        let condition = if lo > 0.0 { hi / lo } else { f64::INFINITY };
        if condition.is_nan() || condition > MAX_CONDITION {
            return Err(singular(condition));
        }
        let chol = Cholesky::new(sym).ok_or(singular(f64::INFINITY))?;
        Ok(Self { chol, condition })
    }

    /// M⁻¹ B.
    pub fn solve(&self, b: &DMatrix<f64>) -> DMatrix<f64> {
        self.chol.solve(b)
    }
}

/// A right inverse J# = X Γ⁻¹ with the conditioning of the matrix Γ it inverted.
#[derive(Debug, Clone)]
pub struct RightInverse {
    /// J#, s × r.
    pub matrix: DMatrix<f64>,
    /// Condition number of Γ.
    pub condition: f64,
}

/// J# = X Γ⁻¹ for symmetric positive definite Γ (the shared core of every inverse here).
pub fn from_factors(
    x: &DMatrix<f64>,
    gamma: &DMatrix<f64>,
    what: &'static str,
) -> Result<RightInverse, SingularMatrix> {
    let g = SpdFactor::new(gamma, what)?;
    // X Γ⁻¹ = (Γ⁻¹ Xᵀ)ᵀ since Γ is symmetric.
    let matrix = g.solve(&x.transpose()).transpose();
    Ok(RightInverse { matrix, condition: g.condition })
}

/// The metric of a weighted right inverse.
pub enum Weight<'a> {
    /// W = I: the Euclidean pseudoinverse Jᵀ(JJᵀ)⁻¹.
    Identity,
    /// A symmetric positive definite W, already factorised.
    Matrix(&'a SpdFactor),
}

/// The weighted right inverse J#_W = W⁻¹Jᵀ(J W⁻¹ Jᵀ)⁻¹ (2.7 with W = M).
pub fn weighted_right_inverse(j: &DMatrix<f64>, w: Weight<'_>) -> Result<RightInverse, SingularMatrix> {
    let x = match w {
        Weight::Identity => j.transpose(),
        Weight::Matrix(f) => f.solve(&j.transpose()),
    };
    let gamma = j * &x;
    from_factors(&x, &gamma, "J W⁻¹ Jᵀ")
}

/// The DC inverse as printed (3.9), projected onto the basis by G0⁻¹∫Pᵀ(·):
/// J#_DC = G0⁻¹ (C S_F)ᵀ D⁻¹, where (C S_F)ᵀ = ∫₀ᵀ Pᵀ F⁻¹ Bᵀ Φᵀ(T,t) dt Cᵀ and D is (3.10).
pub fn projected_dc_inverse(
    gram: &SpdFactor,
    jacobian_f: &DMatrix<f64>,
    mobility: &DMatrix<f64>,
) -> Result<RightInverse, SingularMatrix> {
    let x = gram.solve(&jacobian_f.transpose());
    from_factors(&x, mobility, "the mobility matrix D")
}

/// Smallest singular value of a matrix (0 for an empty one).
pub fn smallest_singular_value(m: &DMatrix<f64>) -> f64 {
    m.clone().singular_values().iter().copied().fold(f64::INFINITY, f64::min).min(f64::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ball::RollingBall;
    use crate::basis::FourierBasis;
    use crate::integration::{Extras, Integrator};
    use nalgebra::{DVector, SVector};

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// (J at a random λ, G0, W_F) on the paper's ball.
    fn random_case(seed: &mut u64) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let basis = FourierBasis::new(2, 2, 2.0);
        let mut it = Integrator::<5, 2, 3>::new(basis, 300);
        let lambda = DVector::from_fn(basis.len(), |_, _| lcg(seed));
        let q0 = SVector::<f64, 5>::new(0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.0);
        it.evaluate(&RollingBall::default(), &q0, &lambda, Extras { dc_projected: false, dc_restricted: true })
            .unwrap();
        (it.jacobian.clone(), basis.gram(300), it.metric.clone())
    }

    #[test]
    fn every_weighted_inverse_is_a_right_inverse() {
        let mut seed = 11;
        for _ in 0..8 {
            let (j, g0, wf) = random_case(&mut seed);
            let g0 = SpdFactor::new(&g0, "G0").unwrap();
            let wf = SpdFactor::new(&wf, "W_F").unwrap();
            for w in [Weight::Identity, Weight::Matrix(&g0), Weight::Matrix(&wf)] {
                let inv = weighted_right_inverse(&j, w).unwrap();
                let err = (&j * &inv.matrix - DMatrix::<f64>::identity(3, 3)).abs().max();
                assert!(err < 1e-9, "J J# − I = {err:e}");
            }
        }
    }

    #[test]
    fn dynamic_consistency_holds_for_its_metric_and_fails_for_euclidean() {
        // J W⁻¹ (I − Jᵀ J#ᵀ) = 0 characterises the W-weighted inverse (2.7).
        let mut seed = 5;
        for _ in 0..8 {
            let (j, _, w) = random_case(&mut seed);
            let s = j.ncols();
            let wf = SpdFactor::new(&w, "W_F").unwrap();
            let w_inv = wf.solve(&DMatrix::identity(s, s));
            let residual = |jsharp: &DMatrix<f64>| {
                (&j * &w_inv * (DMatrix::<f64>::identity(s, s) - j.transpose() * jsharp.transpose())).norm()
                    / (&j * &w_inv).norm()
            };
            let dc = weighted_right_inverse(&j, Weight::Matrix(&wf)).unwrap();
            let euclid = weighted_right_inverse(&j, Weight::Identity).unwrap();
            assert!(residual(&dc.matrix) < 1e-10, "DC residual {:e}", residual(&dc.matrix));
            assert!(residual(&euclid.matrix) > 1e-3, "Euclidean residual {:e}", residual(&euclid.matrix));
        }
    }

    /// (3.9)/(3.10) evaluated the long way, independently of the integrator's S_F and Lyapunov
    /// equation: transition matrices Φ(t_j, 0) by a separate RK4 on Φ' = AΦ along the path,
    /// Φ(T, t_j) = Φ(T, 0)Φ(t_j, 0)⁻¹, and Simpson's rule on the grid.
    #[test]
    fn projected_dc_matches_the_function_space_update_and_reaches_e() {
        use crate::system::ControlSystem;
        let ball = RollingBall::default();
        let steps = 2000;
        let basis = FourierBasis::new(2, 2, 2.0);
        let q0 = SVector::<f64, 5>::new(0.0, 0.0, 0.0, 1.1, 0.0);
        let lambda = DVector::from_vec(vec![1.0, 0.2, -0.1, 0.05, 0.1, 0.3, -0.2, 0.1, 0.0, -0.1]);
        let mut it = Integrator::<5, 2, 3>::new(basis, steps);
        it.evaluate(&ball, &q0, &lambda, Extras { dc_projected: true, dc_restricted: false }).unwrap();
        let h = it.dt();

        // Independent RK4 of (q, Φ) with controls evaluated directly.
        let f = |t: f64, q: &SVector<f64, 5>| ball.g(q) * basis.control::<2>(&lambda, t);
        let mut q = q0;
        let mut phi = nalgebra::SMatrix::<f64, 5, 5>::identity();
        let mut phis = vec![phi];
        let mut qs = vec![q];
        for j in 0..steps {
            let t = j as f64 * h;
            let a = |t: f64, q: &SVector<f64, 5>| ball.a(q, &basis.control::<2>(&lambda, t));
            let (k1, p1) = (f(t, &q), a(t, &q) * phi);
            let q2 = q + 0.5 * h * k1;
            let (k2, p2) = (f(t + 0.5 * h, &q2), a(t + 0.5 * h, &q2) * (phi + 0.5 * h * p1));
            let q3 = q + 0.5 * h * k2;
            let (k3, p3) = (f(t + 0.5 * h, &q3), a(t + 0.5 * h, &q3) * (phi + 0.5 * h * p2));
            let q4 = q + h * k3;
            let (k4, p4) = (f(t + h, &q4), a(t + h, &q4) * (phi + h * p3));
            q += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            phi += h / 6.0 * (p1 + 2.0 * p2 + 2.0 * p3 + p4);
            phis.push(phi);
            qs.push(q);
        }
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
        let inv = projected_dc_inverse(&g0, &it.jacobian_f, &dm).unwrap();
        let got = &inv.matrix * DMatrix::from_column_slice(3, 1, e.as_slice());
        let rel = (&got - &want).norm() / want.norm();
        assert!(rel < 1e-6, "projected DC step: relative difference {rel:e}");
    }

    #[test]
    fn singular_matrices_are_reported() {
        let j = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]); // rank 1
        let err = weighted_right_inverse(&j, Weight::Identity).unwrap_err();
        assert_eq!(err.what, "J W⁻¹ Jᵀ");
        let nan = DMatrix::from_element(2, 2, f64::NAN);
        assert!(SpdFactor::new(&nan, "x").is_err());
    }
}
