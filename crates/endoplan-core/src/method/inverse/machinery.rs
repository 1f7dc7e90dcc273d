//! The machinery the inverses share: every one that inverts a matrix does it as
//!
//! J# = X · Γ⁻¹,  with Γ the r × r matrix that is inverted ([`from_factors`]).
//!
//! - the weighted right inverse J#_W = W⁻¹Jᵀ(J W⁻¹ Jᵀ)⁻¹ ([`weighted_right_inverse`]) takes
//!   X = W⁻¹Jᵀ. It is Khatib's dynamically consistent inverse (2.7) with W = M, the Moore–Penrose
//!   inverse in L² restricted to the basis with W = G0 = ∫PᵀP, the Euclidean pseudoinverse with
//!   W = I, and the DC inverse restricted to the basis with W = ∫PᵀFP, the metric (3.5) on the
//!   basis; the pole guard's projector is built from it too;
//! - the DC inverse as printed (3.9), projected onto the basis, takes X = G0⁻¹ ∫PᵀF⁻¹BᵀΛ dt and
//!   Γ = D, the mobility matrix (3.10) (see [`crate::method::inverse::dc_projected`]).
//!
//! Every symmetric matrix is solved in its **equilibrated** form: with S = diag(Γ)^-½,
//! Γ⁻¹ = S (SΓS)⁻¹ S, and SΓS (unit diagonal) is factorised by Cholesky. Next to the pole one
//! direction of D grows like 1/sin²q4 (eigenvalues 0.14, 2.7 and 2.1e7 at the paper's λ₄); the
//! scaling takes that spread out of the factorisation, and the condition number that decides
//! "singular" is that of SΓS. Damped least squares (Nakamura–Hanafusa, Wampler 1986) replaces
//! (SΓS)⁻¹ by (SΓS + μ²I)⁻¹ in the same scale ([`Damping`]). A matrix that is not positive
//! definite, or whose scaled condition number passes
//! [`MAX_CONDITION`](crate::numerics::spd::MAX_CONDITION), is reported as singular, never turned
//! into NaN.

use nalgebra::DMatrix;

use crate::numerics::spd::{SingularMatrix, SpdFactor};

/// Damped least squares: Γ⁻¹ is replaced by (Γ + μ²I)⁻¹ in the equilibrated scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    /// μ = 0: the paper's algorithm.
    None,
    /// μ² = 0 when σ ≥ ε, else (1 − (σ/ε)²)·μ_max², with σ the smallest singular value of the
    /// equilibrated Γ (Maciejewski–Klein; Chiaverini 1997).
    Adaptive {
        /// The threshold ε on σ.
        epsilon: f64,
        /// The largest damping μ_max.
        mu_max: f64,
    },
    /// A fixed μ.
    Fixed(f64),
}

/// μ for `damping` given σ, the smallest eigenvalue of the equilibrated matrix:
/// μ² = (1 − (σ/ε)²)·μ_max² below ε and 0 above it for the adaptive rule (Chiaverini 1997).
pub fn damping_factor(damping: Damping, sigma: f64) -> f64 {
    match damping {
        Damping::None => 0.0,
        Damping::Fixed(mu) => mu,
        Damping::Adaptive { epsilon, mu_max } => {
            let s = sigma.max(0.0);
            if s >= epsilon {
                0.0
            } else {
                mu_max * (1.0 - (s / epsilon).powi(2)).sqrt()
            }
        }
    }
}

/// A right inverse J# = X Γ⁻¹ with the conditioning of the matrix Γ it inverted.
#[derive(Debug, Clone)]
pub struct RightInverse {
    /// J#, s × r.
    pub matrix: DMatrix<f64>,
    /// Condition number of the equilibrated Γ.
    pub condition: f64,
    /// The damping μ applied.
    pub mu: f64,
}

/// J# = X Γ⁻¹ for symmetric positive definite Γ (the shared core of every inverse here).
pub fn from_factors(
    x: &DMatrix<f64>,
    gamma: &DMatrix<f64>,
    what: &'static str,
    damping: Damping,
) -> Result<RightInverse, SingularMatrix> {
    let g = SpdFactor::damped(gamma, what, |sigma| damping_factor(damping, sigma))?;
    // X Γ⁻¹ = (Γ⁻¹ Xᵀ)ᵀ since Γ is symmetric.
    let matrix = g.solve(&x.transpose()).transpose();
    Ok(RightInverse { matrix, condition: g.condition, mu: g.mu })
}

/// The metric of a weighted right inverse.
pub enum Weight<'a> {
    /// W = I: the Euclidean pseudoinverse Jᵀ(JJᵀ)⁻¹.
    Identity,
    /// A symmetric positive definite W, already factorised.
    Matrix(&'a SpdFactor),
}

impl Weight<'_> {
    /// W⁻¹ B.
    pub fn solve(&self, b: &DMatrix<f64>) -> DMatrix<f64> {
        match self {
            Weight::Identity => b.clone(),
            Weight::Matrix(f) => f.solve(b),
        }
    }
}

/// The weighted right inverse J#_W = W⁻¹Jᵀ(J W⁻¹ Jᵀ + damping)⁻¹ (2.7 with W = M).
pub fn weighted_right_inverse(
    j: &DMatrix<f64>,
    w: &Weight<'_>,
    damping: Damping,
) -> Result<RightInverse, SingularMatrix> {
    let x = w.solve(&j.transpose());
    let gamma = j * &x;
    from_factors(&x, &gamma, "J W⁻¹ Jᵀ", damping)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::basis::FourierBasis;
    use crate::method::integration::{Extras, Integrator};
    use crate::numerics::spd::SpdFactor;
    use crate::systems::ball::RollingBall;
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
        it.evaluate(&RollingBall::default(), &q0, &lambda, Extras { control_metric: true, ..Extras::NONE }).unwrap();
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
                let inv = weighted_right_inverse(&j, &w, Damping::None).unwrap();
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
            let dc = weighted_right_inverse(&j, &Weight::Matrix(&wf), Damping::None).unwrap();
            let euclid = weighted_right_inverse(&j, &Weight::Identity, Damping::None).unwrap();
            assert!(residual(&dc.matrix) < 1e-10, "DC residual {:e}", residual(&dc.matrix));
            assert!(residual(&euclid.matrix) > 1e-3, "Euclidean residual {:e}", residual(&euclid.matrix));
        }
    }

    #[test]
    fn singular_matrices_are_reported() {
        let j = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]); // rank 1
        let err = weighted_right_inverse(&j, &Weight::Identity, Damping::None).unwrap_err();
        assert_eq!(err.what, "J W⁻¹ Jᵀ");
        let nan = DMatrix::from_element(2, 2, f64::NAN);
        assert!(SpdFactor::new(&nan, "x").is_err());
    }

    /// A well-conditioned SPD 3 × 3 matrix.
    fn base_matrix() -> DMatrix<f64> {
        DMatrix::from_row_slice(3, 3, &[2.0, 0.3, -0.2, 0.3, 1.5, 0.1, -0.2, 0.1, 1.0])
    }

    #[test]
    fn a_rank_one_spike_of_1e16_is_solved_to_1e_8() {
        // Γ = A + σ e₃e₃ᵀ with σ = 1e16 (condition ≈ 1e16): the shape of D next to the pole,
        // where one direction (mostly ψ) grows like 1/sin²q4. The inverse is known in closed
        // form (Sherman–Morrison): Γ⁻¹ = A⁻¹ − σ A⁻¹e eᵀA⁻¹ / (1 + σ eᵀA⁻¹e).
        let a = base_matrix();
        let sigma = 1e16;
        let e = DVector::from_vec(vec![0.0, 0.0, 1.0]);
        let gamma = &a + sigma * &e * e.transpose();
        let a_inv = a.clone().try_inverse().unwrap();
        let c = e.dot(&(&a_inv * &e));
        // Γ⁻¹b = A⁻¹r with r = b⊥ + e (b_e − σ eᵀA⁻¹b⊥)/(1 + σ eᵀA⁻¹e), b = b_e e + b⊥: the
        // Sherman–Morrison formula rearranged so that no O(1) terms cancel to O(1/σ).
        let known = |b: &DVector<f64>| {
            let b_e = b.dot(&e);
            let b_perp = b - b_e * &e;
            let r = &b_perp + &e * ((b_e - sigma * e.dot(&(&a_inv * &b_perp))) / (1.0 + sigma * c));
            &a_inv * r
        };
        let f = SpdFactor::new(&gamma, "Γ").expect("equilibrated, the spike is harmless");
        assert!(f.condition < 10.0, "scaled condition {}", f.condition);
        for b in [DVector::from_vec(vec![1.0, -2.0, 0.5]), DVector::from_vec(vec![0.0, 0.0, 1.0])] {
            let x = f.solve_vector(&b);
            let want = known(&b);
            let rel = (&x - &want).norm() / want.norm();
            assert!(rel < 1e-8, "relative error {rel:e}");
        }
    }

    #[test]
    fn zero_damping_is_exactly_the_undamped_step() {
        let mut seed = 13;
        let (j, g0, _) = random_case(&mut seed);
        let g0 = SpdFactor::new(&g0, "G0").unwrap();
        let plain = weighted_right_inverse(&j, &Weight::Matrix(&g0), Damping::None).unwrap();
        let zero = weighted_right_inverse(&j, &Weight::Matrix(&g0), Damping::Fixed(0.0)).unwrap();
        assert_eq!(plain.matrix, zero.matrix);
        // Adaptive damping of a well-conditioned Γ is off: σ ≥ ε.
        let adaptive = Damping::Adaptive { epsilon: 1e-6, mu_max: 0.1 };
        let ad = weighted_right_inverse(&j, &Weight::Matrix(&g0), adaptive).unwrap();
        assert_eq!(ad.mu, 0.0);
        assert_eq!(plain.matrix, ad.matrix);
    }

    #[test]
    fn damped_step_tends_to_the_undamped_one() {
        let mut seed = 17;
        let (j, _, _) = random_case(&mut seed);
        let plain = weighted_right_inverse(&j, &Weight::Identity, Damping::None).unwrap().matrix;
        let mut last = f64::INFINITY;
        for mu in [1e-1, 1e-2, 1e-3, 1e-4, 1e-5] {
            let damped = weighted_right_inverse(&j, &Weight::Identity, Damping::Fixed(mu)).unwrap().matrix;
            let d = (&damped - &plain).norm() / plain.norm();
            assert!(d < last, "μ = {mu}: difference {d:e} did not shrink from {last:e}");
            last = d;
        }
        assert!(last < 1e-6, "{last:e}");
    }

    #[test]
    fn damped_step_stays_bounded_on_a_singular_gamma() {
        // J of rank 1: Γ = JJᵀ is singular; the undamped inverse refuses, the damped one gives
        // a finite step whose size is bounded by ‖e‖ / (2μ) in the equilibrated scale.
        let j = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]);
        assert!(weighted_right_inverse(&j, &Weight::Identity, Damping::None).is_err());
        for mu in [1e-1, 1e-3, 1e-6] {
            let inv = weighted_right_inverse(&j, &Weight::Identity, Damping::Fixed(mu)).unwrap();
            assert!(inv.matrix.iter().all(|v| v.is_finite()));
            let step = &inv.matrix * DVector::from_vec(vec![1.0, -1.0]);
            assert!(step.norm() <= 1.0 / mu, "μ = {mu}: ‖J#e‖ = {}", step.norm());
        }
        let adaptive = Damping::Adaptive { epsilon: 1e-3, mu_max: 1e-2 };
        let inv = weighted_right_inverse(&j, &Weight::Identity, adaptive).unwrap();
        assert!((inv.mu - 1e-2).abs() < 1e-12, "full damping on a singular Γ: μ = {}", inv.mu);
    }
}
