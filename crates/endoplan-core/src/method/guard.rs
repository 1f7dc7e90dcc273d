//! The pole guard's null-space barrier, beyond the paper: the internal endogenous force of
//! (3.7) that pushes the path away from the representation singularity without moving the
//! output to first order.
//!
//! With h(λ) = ∫₀ᵀ log sin²q_a(t) dt (−∞ on the pole) and ∇h = ∫₀ᵀ 2 cot q_a · ∂q_a/∂λ dt (from
//! the integrator's barrier costate), the guarded update is
//!
//! λ ← λ − γ (J#e − κ (I − J#_W J) W⁻¹∇h),
//!
//! an ascent on h projected onto the null space of J in the metric W of the run's inverse, so
//! J·(I − J#_W J) = 0 for the exact right inverse J#_W = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹. The planner adds step
//! rejection (a candidate whose path crosses a pole is not accepted), see
//! [`crate::method::theta_step::fixed`] and [`crate::method::theta_step::adaptive`].

use nalgebra::{DMatrix, DVector};

use crate::method::inverse::machinery::{weighted_right_inverse, Damping, Weight};
use crate::numerics::spd::SingularMatrix;

/// (I − J#_W J) W⁻¹ g: the W-orthogonal projection of the W-gradient W⁻¹g onto the null space
/// of J. With damping, J#_W is the damped inverse and the projection only nearly null.
pub fn null_space_barrier(
    j: &DMatrix<f64>,
    w: &Weight<'_>,
    gradient: &DVector<f64>,
    damping: Damping,
) -> Result<DVector<f64>, SingularMatrix> {
    let g = DMatrix::from_column_slice(gradient.len(), 1, gradient.as_slice());
    let v = w.solve(&g);
    let inv = weighted_right_inverse(j, w, damping)?;
    let projected = &v - &inv.matrix * (j * &v);
    Ok(DVector::from_column_slice(projected.as_slice()))
}

/// The push's weight ρ = min(1, ‖e‖ / (c·‖e0‖)) in the guarded flow (3.4)
/// dλ/dθ = −γ(J#e − κρ(I − J#_W J)W⁻¹∇h), with c = `onset`, the θ-stepper's own
/// ([`crate::method::theta_step::fixed::PUSH_FADE_ONSET`],
/// [`crate::method::theta_step::adaptive::PUSH_FADE_ONSET`]): the push vanishes on the solution
/// set as the flow converges. Without it the push, the projected ascent of h along the solution
/// manifold, never stops, and every step of it leaves the manifold at second order (halving a
/// push quarters its effect on e), which the correction removes only at the rate γ: ‖e‖ stalls
/// where the two balance, and where that stall sits depends on the stepping.
pub fn push_fade(error_norm: f64, initial_error: f64, onset: f64) -> f64 {
    let reference = onset * initial_error;
    if error_norm >= reference || reference.is_nan() || reference <= 0.0 {
        1.0
    } else {
        error_norm / reference
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::spd::SpdFactor;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn the_push_fades_linearly_below_its_onset_and_is_whole_above_it() {
        use crate::method::theta_step::{adaptive, fixed};
        let (fixed, adaptive) = (fixed::PUSH_FADE_ONSET, adaptive::PUSH_FADE_ONSET);
        let e0 = 2.0;
        // The fixed step keeps the whole push down to 1e-2·‖e0‖, the adaptive one fades from ‖e0‖.
        for e in [4.0, 2.0, 0.5, 0.1, 2.0 * fixed] {
            assert_eq!(push_fade(e, e0, fixed), 1.0, "‖e‖ = {e}");
        }
        assert_eq!(push_fade(4.0, e0, adaptive), 1.0);
        assert!((push_fade(0.5, e0, adaptive) - 0.25).abs() < 1e-15);
        assert!((push_fade(0.2 * fixed, e0, fixed) - 0.1).abs() < 1e-15);
        // It vanishes on the solution set, and a degenerate ‖e0‖ leaves the push whole.
        assert_eq!(push_fade(0.0, e0, fixed), 0.0);
        assert_eq!(push_fade(0.0, e0, adaptive), 0.0);
        for bad in [0.0, f64::NAN] {
            assert_eq!(push_fade(1e-3, bad, fixed), 1.0);
        }
    }

    #[test]
    fn the_barrier_term_lies_in_the_null_space_of_j() {
        // J·(I − J#_W J) = 0 for every exact weighted right inverse: W = I and a random SPD W.
        let mut seed = 29;
        for _ in 0..10 {
            let j = DMatrix::from_fn(3, 10, |_, _| lcg(&mut seed));
            let a = DMatrix::from_fn(10, 10, |_, _| lcg(&mut seed));
            let w = &a * a.transpose() + DMatrix::identity(10, 10) * 0.5;
            let wf = SpdFactor::new(&w, "W").unwrap();
            let g = DVector::from_fn(10, |_, _| lcg(&mut seed) * 100.0);
            for weight in [Weight::Identity, Weight::Matrix(&wf)] {
                let n = null_space_barrier(&j, &weight, &g, Damping::None).unwrap();
                let jn = &j * DMatrix::from_column_slice(10, 1, n.as_slice());
                assert!(jn.norm() < 1e-10 * n.norm().max(1.0), "‖J n‖ = {:e}", jn.norm());
                // It is still an ascent direction of h: ⟨∇h, n⟩ ≥ 0 (n = P W⁻¹∇h with P the
                // W-orthogonal projector, so ⟨∇h, n⟩ = ‖P W⁻¹∇h‖²_W).
                assert!(g.dot(&n) >= -1e-9 * g.norm() * n.norm());
            }
        }
    }
}
