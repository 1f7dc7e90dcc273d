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
#[error("{what} is singular (condition number {condition:.3e}, limit {limit:.0e})")]
pub struct SingularMatrix {
    /// Which matrix ("J W⁻¹ Jᵀ", "the mobility matrix D", "the metric W").
    pub what: &'static str,
    /// Its condition number (∞ when it is not positive definite).
    pub condition: f64,
    /// The limit it passed.
    pub limit: f64,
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
        if !(condition <= MAX_CONDITION) {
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

    #[test]
    fn singular_matrices_are_reported() {
        let j = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]); // rank 1
        let err = weighted_right_inverse(&j, Weight::Identity).unwrap_err();
        assert_eq!(err.what, "J W⁻¹ Jᵀ");
        let nan = DMatrix::from_element(2, 2, f64::NAN);
        assert!(SpdFactor::new(&nan, "x").is_err());
    }
}
