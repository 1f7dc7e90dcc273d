//! Symmetric positive definite matrices: the equilibrated, optionally damped Cholesky factor
//! every inverse of [`crate::method::inverse`] solves with ([`SpdFactor`]), the small-matrix
//! inverse of the non-holonomic inertia F(q) ([`cholesky_inverse`]), and the smallest singular
//! value reported per iteration.
//!
//! Every symmetric matrix Γ is solved in its **equilibrated** form: with S = diag(Γ)^-½,
//! Γ⁻¹ = S (SΓS)⁻¹ S, and SΓS (unit diagonal) is factorised by Cholesky; damped least squares
//! replaces (SΓS)⁻¹ by (SΓS + μ²I)⁻¹ in the same scale. A matrix that is not positive definite,
//! or whose scaled condition number passes [`MAX_CONDITION`], is reported as singular, never
//! turned into NaN.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn, SMatrix, SymmetricEigen};
use thiserror::Error;

/// Condition number of the equilibrated matrix past which it is treated as singular.
pub const MAX_CONDITION: f64 = 1e14;

/// A matrix the inverse needed could not be inverted.
#[derive(Debug, Clone, Error, PartialEq)]
#[error("{what} is singular ({})", describe_condition(*.condition, *.limit))]
pub struct SingularMatrix {
    /// Which matrix ("J W⁻¹ Jᵀ", "the mobility matrix D", "the metric W").
    pub what: &'static str,
    /// Its condition number after equilibration (∞ when it is not positive definite).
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

/// A symmetric positive definite matrix Γ, equilibrated (S Γ S with S = diag(Γ)^-½), possibly
/// damped (S Γ S + μ²I), and factorised.
pub struct SpdFactor {
    chol: Cholesky<f64, Dyn>,
    scale: DVector<f64>,
    /// Condition number λ_max / λ_min of the equilibrated (undamped) matrix.
    pub condition: f64,
    /// Smallest eigenvalue of the equilibrated (undamped) matrix (its smallest singular value
    /// when it is positive semi-definite).
    pub sigma_min: f64,
    /// The damping μ applied (0: none).
    pub mu: f64,
}

impl SpdFactor {
    /// Factorises the symmetric matrix `m` without damping, or reports it singular.
    pub fn new(m: &DMatrix<f64>, what: &'static str) -> Result<Self, SingularMatrix> {
        Self::damped(m, what, |_| 0.0)
    }

    /// Factorises S m S + μ²I (S = diag(m)^-½) with μ = `mu_of(σ)`, σ the smallest eigenvalue of
    /// the equilibrated S m S (the damping rule's input), or reports it singular.
    pub fn damped(
        m: &DMatrix<f64>,
        what: &'static str,
        mu_of: impl FnOnce(f64) -> f64,
    ) -> Result<Self, SingularMatrix> {
        let singular = |condition| SingularMatrix { what, condition, limit: MAX_CONDITION };
        if !m.iter().all(|v| v.is_finite()) {
            return Err(singular(f64::INFINITY));
        }
        let n = m.nrows();
        // A zero (or negative) diagonal entry is left unscaled: the matrix is then singular,
        // which only damping can mend.
        let scale = DVector::from_fn(n, |i, _| {
            let d = m[(i, i)];
            if d > f64::MIN_POSITIVE {
                1.0 / d.sqrt()
            } else {
                1.0
            }
        });
        let mut sym = DMatrix::from_fn(n, n, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]) * scale[i] * scale[j]);
        let eig = SymmetricEigen::new(sym.clone()).eigenvalues;
        let (lo, hi) = eig.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &v| (lo.min(v), hi.max(v.abs())));
        let condition = if lo > 0.0 { hi / lo } else { f64::INFINITY };
        let mu = mu_of(lo);
        if mu > 0.0 {
            for i in 0..n {
                sym[(i, i)] += mu * mu;
            }
        } else if condition.is_nan() || condition > MAX_CONDITION {
            return Err(singular(condition));
        }
        let chol = Cholesky::new(sym).ok_or(singular(f64::INFINITY))?;
        Ok(Self { chol, scale, condition, sigma_min: lo, mu })
    }

    /// m⁻¹ B (or its damped counterpart S (SmS + μ²I)⁻¹ S B).
    pub fn solve(&self, b: &DMatrix<f64>) -> DMatrix<f64> {
        let mut x = DMatrix::from_fn(b.nrows(), b.ncols(), |i, j| b[(i, j)] * self.scale[i]);
        self.chol.solve_mut(&mut x);
        for i in 0..x.nrows() {
            for j in 0..x.ncols() {
                x[(i, j)] *= self.scale[i];
            }
        }
        x
    }

    /// m⁻¹ v for one vector.
    pub fn solve_vector(&self, v: &DVector<f64>) -> DVector<f64> {
        let mut x = v.component_mul(&self.scale);
        self.chol.solve_mut(&mut x);
        x.component_mul(&self.scale)
    }
}

/// F⁻¹ by Cholesky, or None when F is singular to working precision: not positive definite, or
/// its Cholesky factor's diagonal spans more than 1/ε in square (the default of
/// `inertia_inverse` of the model).
pub fn cholesky_inverse<const M: usize>(f: SMatrix<f64, M, M>) -> Option<SMatrix<f64, M, M>> {
    let chol = Cholesky::new(f)?;
    let d = chol.l_dirty().diagonal();
    let (lo, hi) = d.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &v| (lo.min(v.abs()), hi.max(v.abs())));
    // NaN compares as not greater: a NaN factor is singular too.
    if (lo * lo).partial_cmp(&(f64::EPSILON * hi * hi)) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    Some(chol.inverse())
}

/// An upper bound on the condition number of the equilibrated S D S (S = diag(D)^-½, unit
/// diagonal) of a symmetric D, from the pivots p_i of its LDLᵀ factorisation: λ_min ≥ Π p_i /
/// λ_max^(r−1) and λ_max ≤ r, so cond ≤ r^r / Π p_i. Infinite when D is not positive definite
/// (a diagonal entry or pivot not positive, or not finite).
pub fn equilibrated_condition_bound<const R: usize>(d: &SMatrix<f64, R, R>) -> f64 {
    let mut m = *d;
    for i in 0..R {
        let s = m[(i, i)];
        if !(s > 0.0 && s.is_finite()) {
            return f64::INFINITY;
        }
    }
    let scale: Vec<f64> = (0..R).map(|i| 1.0 / m[(i, i)].sqrt()).collect();
    for i in 0..R {
        for j in 0..R {
            m[(i, j)] *= scale[i] * scale[j];
        }
    }
    let mut product = 1.0;
    for k in 0..R {
        let p = m[(k, k)];
        if p.is_nan() || p <= 0.0 {
            return f64::INFINITY;
        }
        product *= p;
        for i in k + 1..R {
            let f = m[(i, k)] / p;
            for j in k + 1..R {
                m[(i, j)] -= f * m[(k, j)];
            }
        }
    }
    let bound = (R as f64).powi(R as i32) / product;
    if bound.is_nan() {
        f64::INFINITY
    } else {
        bound
    }
}

/// Smallest singular value of a matrix (0 for an empty one).
pub fn smallest_singular_value(m: &DMatrix<f64>) -> f64 {
    m.clone().singular_values().iter().copied().fold(f64::INFINITY, f64::min).min(f64::MAX)
}
