//! The Jacobian transpose (`transpose`): J# = Jᵀ, so that the flow (3.4) is
//!
//! dλ/dθ = −γ Jᵀ e = −γ ∇(½‖K(λ) − y_d‖²),
//!
//! steepest descent of the squared error in the Euclidean metric on λ: the gradient method that
//! textbooks compare with the pseudoinverse (Wolovich & Elliott 1984; Buss 2004). It is **not a
//! right inverse**: J·Jᵀ ≠ I, so de/dθ = −γJJᵀe and the error decays along the eigenvectors of
//! JJᵀ at the rates γσᵢ² rather than at the common rate γ — slowly along a small singular value,
//! and unstably for γσ₁² > 2 at the fixed step. It inverts nothing: it is never singular, damping
//! does not apply, and its records have no condition number. The pole guard's projector uses the
//! metric of its gradient, W = I (the Euclidean pseudoinverse's projector).

use crate::method::inverse::interface::{Info, Inverse, NullSpaceMetric, Quantities, Sharp, Singular};
use crate::method::inverse::machinery::Damping;

/// The Jacobian transpose.
#[derive(Debug, Clone, Copy, Default)]
pub struct Transpose;

impl Transpose {
    /// Its names.
    pub const INFO: Info = Info {
        family: "transpose",
        variant: "euclidean",
        label: "Jacobian transpose",
        summary: "the Jacobian transpose Jᵀ: gradient descent on ½‖e‖² in λ (the guard's projector with W = I)",
    };
}

impl Inverse for Transpose {
    /// Jᵀ; `damping` does not apply, as nothing is inverted.
    fn sharp(&self, q: &Quantities<'_>, _damping: Damping) -> Result<Sharp, Singular> {
        Ok(Sharp { matrix: q.jacobian.transpose(), condition: None, mu: 0.0 })
    }

    /// W = I, the metric in which Jᵀe is the gradient.
    fn null_space_metric(&self) -> NullSpaceMetric {
        NullSpaceMetric::Identity
    }

    fn is_right_inverse(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::basis::FourierBasis;
    use crate::method::integration::{Extras, Integrator};
    use crate::numerics::spd::SpdFactor;
    use crate::systems::ball::RollingBall;
    use nalgebra::{DMatrix, DVector, SVector};

    const STEPS: usize = 400;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// The ball on the paper's problem: q0, y_d, and a random λ near λ0.
    fn case(seed: u64) -> (SVector<f64, 5>, SVector<f64, 3>, DVector<f64>) {
        let q0 = SVector::<f64, 5>::new(0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.0);
        let target = SVector::<f64, 3>::new(1.0, 1.0, -std::f64::consts::FRAC_PI_4);
        let mut s = seed;
        let mut lambda = DVector::from_fn(10, |_, _| 0.4 * lcg(&mut s));
        lambda[0] += 1.0;
        (q0, target, lambda)
    }

    /// φ(λ) = ½‖K(λ) − y_d‖² from a forward pass alone (no J).
    fn half_squared_error(it: &mut Integrator<5, 2, 3>, q0: &SVector<f64, 5>, y: &SVector<f64, 3>, l: &DVector<f64>) -> f64 {
        it.forward(&RollingBall::default(), q0, l).unwrap();
        0.5 * (it.output - y).norm_squared()
    }

    /// Jᵀe from the transpose's J# at λ, with e.
    fn direction(it: &mut Integrator<5, 2, 3>, q0: &SVector<f64, 5>, y: &SVector<f64, 3>, l: &DVector<f64>) -> DVector<f64> {
        it.evaluate(&RollingBall::default(), q0, l, Extras::NONE).unwrap();
        let gram = SpdFactor::new(&it.basis.gram(STEPS), "G0").unwrap();
        let sharp = Transpose.sharp(&Quantities::of(it, &gram), Damping::None).unwrap();
        let e = it.output - y;
        DVector::from_column_slice((&sharp.matrix * DMatrix::from_column_slice(3, 1, e.as_slice())).as_slice())
    }

    #[test]
    fn it_is_the_gradient_of_half_the_squared_error() {
        // ∇φ by central differences of K, coordinate by coordinate, against Jᵀe from the adjoint.
        let mut it = Integrator::<5, 2, 3>::new(FourierBasis::new(2, 2, 2.0), STEPS);
        for seed in [1, 2, 3] {
            let (q0, y, lambda) = case(seed);
            let d = direction(&mut it, &q0, &y, &lambda);
            let h = 1e-6;
            let fd = DVector::from_fn(lambda.len(), |i, _| {
                let (mut plus, mut minus) = (lambda.clone(), lambda.clone());
                plus[i] += h;
                minus[i] -= h;
                (half_squared_error(&mut it, &q0, &y, &plus) - half_squared_error(&mut it, &q0, &y, &minus)) / (2.0 * h)
            });
            let rel = (&fd - &d).norm() / d.norm();
            assert!(rel < 1e-6, "seed {seed}: ∇φ by differences vs Jᵀe: relative difference {rel:e}");
        }
    }

    #[test]
    fn it_is_a_descent_direction_of_the_squared_error() {
        // Along λ(θ) = λ − θJᵀe: d/dθ ½‖e‖² = −‖Jᵀe‖² ≤ 0 at θ = 0, by central differences, and
        // small steps along it lower ‖e‖.
        let mut it = Integrator::<5, 2, 3>::new(FourierBasis::new(2, 2, 2.0), STEPS);
        for seed in [4, 5, 6] {
            let (q0, y, lambda) = case(seed);
            let d = direction(&mut it, &q0, &y, &lambda);
            let h = 1e-6 / d.norm();
            let slope = (half_squared_error(&mut it, &q0, &y, &(&lambda - h * &d))
                - half_squared_error(&mut it, &q0, &y, &(&lambda + h * &d)))
                / (2.0 * h);
            let want = -d.norm_squared();
            assert!(slope < 0.0, "seed {seed}: d/dθ ½‖e‖² = {slope:e}");
            assert!((slope - want).abs() < 1e-6 * want.abs(), "seed {seed}: {slope:e} vs −‖Jᵀe‖² = {want:e}");
            let phi0 = half_squared_error(&mut it, &q0, &y, &lambda);
            let step = 1e-3 / d.norm();
            assert!(half_squared_error(&mut it, &q0, &y, &(&lambda - step * &d)) < phi0, "seed {seed}");
        }
    }
}
